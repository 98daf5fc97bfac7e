// Tests of the mesh readers and writers (surfaces: OFF STL PLY OBJ VTP; volumes: VTU MSH MEDIT TETGEN):
// real data with labels, round trips in every format and mode, bad input.
#include "test_support.h"
#include "fixtures/kuhn_grid.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/io/volume_io.h>

#include <CGAL/boost/graph/helpers.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <tuple>

using namespace cgal_vasc;
using namespace cgal_vasc::io;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void spit(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary);
  out << s;
}

/// double -> float -> double. Through a volatile: GCC 12 at -O2 with -frounding-math (which CGAL
/// sets) folds `double(float(x))` into `x`.
double float_rounded(double x) {
  volatile float f = static_cast<float>(x);
  return static_cast<double>(f);
}

std::map<int, std::size_t> label_counts(const Triangle_soup& s) {
  std::map<int, std::size_t> c;
  for (int l : s.labels) ++c[l];
  return c;
}

/// Triangles as coordinates, each rotated so that its smallest corner comes first (orientation
/// kept), with the label; sorted. Compares soups whose vertex numbering or face order differ.
using Canonical = std::vector<std::tuple<std::array<double, 9>, int>>;
Canonical canonical(const Triangle_soup& s) {
  Canonical out;
  for (std::size_t f = 0; f < s.triangles.size(); ++f) {
    std::array<std::array<double, 3>, 3> c;
    for (int k = 0; k < 3; ++k) c[k] = s.points[s.triangles[f][k]];
    int m = 0;
    for (int k = 1; k < 3; ++k)
      if (c[k] < c[m]) m = k;
    std::array<double, 9> v{};
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) v[3 * k + d] = c[(m + k) % 3][d];
    out.emplace_back(v, s.labels.empty() ? wall_label : s.labels[f]);
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// A closed, labelled surface: a box subdivided n x n per side, corners perturbed so that the
/// coordinates are not round numbers; caps on -x (2, "inlet") and +x (3, "outlet"), wall 1.
/// `float_exact` rounds coordinates to float so that binary STL keeps them bit for bit.
Triangle_soup box_surface(int n, bool float_exact) {
  Triangle_soup s;
  std::map<std::array<int, 3>, std::uint32_t> index;
  auto vertex = [&](int i, int j, int k) {
    const std::array<int, 3> key{i, j, k};
    auto it = index.find(key);
    if (it != index.end()) return it->second;
    std::array<double, 3> p{i / double(n) * 3.1 + 0.013 * j, j / double(n) * 1.7 - 0.007 * k, k / double(n) * 2.3 + 1e-9 * i};
    if (float_exact)
      for (double& x : p) x = float_rounded(x);
    const auto id = static_cast<std::uint32_t>(s.points.size());
    s.points.push_back(p);
    index[key] = id;
    return id;
  };
  // each side: axis a fixed at 0 or n, outward normal sign
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int label = axis == 0 ? (side == 0 ? 2 : 3) : wall_label;
      for (int u = 0; u < n; ++u)
        for (int v = 0; v < n; ++v) {
          auto at = [&](int uu, int vv) {
            std::array<int, 3> c{};
            c[axis] = side * n;
            c[(axis + 1) % 3] = uu;
            c[(axis + 2) % 3] = vv;
            return vertex(c[0], c[1], c[2]);
          };
          std::uint32_t a = at(u, v), b = at(u + 1, v), c = at(u + 1, v + 1), d = at(u, v + 1);
          if (side == 0) {
            std::swap(b, d);
          }
          s.triangles.push_back({a, b, c});
          s.triangles.push_back({a, c, d});
          s.labels.push_back(label);
          s.labels.push_back(label);
        }
    }
  s.names = {{1, "wall"}, {2, "inlet"}, {3, "outlet 1"}};
  return s;
}

struct Mode {
  std::string name;
  std::string extension;
  Surface_write_options options;
  bool keeps_indices; ///< same vertex and face numbering after a round trip
  bool float_points;  ///< points stored as float32
};

std::vector<Mode> surface_modes() {
  std::vector<Mode> m;
  Surface_write_options o;
  m.push_back({"off", ".off", o, true, false});
  m.push_back({"obj", ".obj", o, true, false});
  o.binary = false;
  m.push_back({"stl-ascii", ".stl", o, false, false});
  m.push_back({"ply-ascii", ".ply", o, true, false});
  m.push_back({"vtp-ascii", ".vtp", o, true, false});
  o.binary = true;
  m.push_back({"stl-binary", ".stl", o, false, true});
  m.push_back({"ply-binary-le", ".ply", o, true, false});
  o.ply_big_endian = true;
  m.push_back({"ply-binary-be", ".ply", o, true, false});
  o.ply_big_endian = false;
  for (bool compress : {false, true})
    for (bool h64 : {false, true})
      for (auto enc : {Vtk_encoding::inline_base64, Vtk_encoding::appended_raw, Vtk_encoding::appended_base64}) {
        o.compress = compress;
        o.vtk_header_uint64 = h64;
        o.vtk_encoding = enc;
        o.vtk_block_size = 4096; // several zlib blocks even for small meshes
        const std::string e = enc == Vtk_encoding::inline_base64 ? "inline" : enc == Vtk_encoding::appended_raw ? "appended-raw" : "appended-base64";
        m.push_back({"vtp-" + e + (compress ? "-zlib" : "") + (h64 ? "-uint64" : ""), ".vtp", o, true, false});
      }
  return m;
}

void check_round_trip(const Triangle_soup& in, const Triangle_soup& out, const Mode& mode) {
  INFO("mode " << mode.name);
  REQUIRE(out.triangles.size() == in.triangles.size());
  REQUIRE(out.points.size() == in.points.size());
  CHECK(label_counts(out) == label_counts(in));
  if (mode.keeps_indices) {
    CHECK(out.points == in.points); // bit for bit (doubles compared with ==)
    CHECK(out.triangles == in.triangles);
    CHECK(out.labels == in.labels);
  } else {
    Triangle_soup rounded = in;
    if (mode.float_points)
      for (auto& p : rounded.points)
        for (double& x : p) x = float_rounded(x);
    const auto a = canonical(out), b = canonical(rounded);
    for (std::size_t i = 0; i < a.size() && i < b.size(); ++i)
      if (a[i] != b[i]) {
        INFO("first difference at sorted triangle " << i << ": label " << std::get<1>(a[i]) << " vs " << std::get<1>(b[i]) << ", x0 "
                                                    << std::get<0>(a[i])[0] << " vs " << std::get<0>(b[i])[0]);
        CHECK(a[i] == b[i]);
        break;
      }
    CHECK(a == b);
  }
  CHECK(out.names == in.names);
}

template <class F>
void check_format_error(const fs::path& file, F&& read, const std::string& problem) {
  INFO("file " << file << ", expected problem: " << problem);
  try {
    read();
    FAIL("no exception");
  } catch (const Format_error& e) {
    const std::string m = e.what();
    INFO("message: " << m);
    CHECK(m.find(file.string()) != std::string::npos);
    CHECK(m.find(problem) != std::string::npos);
  }
}

void check_bad_surface(const fs::path& file, const std::string& content, const std::string& problem) {
  spit(file, content);
  check_format_error(file, [&] { (void)read_triangle_soup(file); }, problem);
}

} // namespace

// ------------------------------------------------------------------------------------------------

TEST_CASE("surface io: VMTK aorta .vtp and .stl load closed, 12,932 triangles", "[io][real-data]") {
  const auto vtp = read_surface(test::shared_data("vmtk-aorta-mra/aorta-surface.vtp"));
  CHECK(vtp.mesh.number_of_faces() == 12932);
  CHECK(vtp.mesh.number_of_vertices() == 6468);
  CHECK(CGAL::is_closed(vtp.mesh));
  const auto stl = read_surface(test::shared_data("vmtk-aorta-mra/aorta-surface.stl"));
  CHECK(stl.mesh.number_of_faces() == 12932);
  CHECK(stl.mesh.number_of_vertices() == 6468); // welded back to the .vtp's vertices
  CHECK(CGAL::is_closed(stl.mesh));
  // same triangles in both files (the .vtp points are Float32, as the STL's)
  const auto a = read_triangle_soup(test::shared_data("vmtk-aorta-mra/aorta-surface.vtp"));
  const auto b = read_triangle_soup(test::shared_data("vmtk-aorta-mra/aorta-surface.stl"));
  CHECK(canonical(a) == canonical(b));
  const auto labels = vtp.mesh.property_map<Surface_mesh::Face_index, int>(face_label_property);
  REQUIRE(labels.second);
  for (auto f : vtp.mesh.faces()) REQUIRE(labels.first[f] == wall_label);
}

TEST_CASE("surface io: SimVascular demo.vtp keeps its 5 face IDs through every format", "[io][real-data]") {
  const auto path = test::shared_data("simvascular-demo/demo.vtp");
  const Triangle_soup demo = read_triangle_soup(path);
  REQUIRE(demo.triangles.size() == 14634);
  REQUIRE(demo.points.size() == 7319);
  const auto counts = label_counts(demo);
  REQUIRE(counts.size() == 5);
  CHECK(counts.begin()->first == 1);
  CHECK(counts.rbegin()->first == 5);
  std::size_t total = 0;
  for (const auto& [l, c] : counts) {
    CHECK(c > 0);
    total += c;
  }
  CHECK(total == 14634);
  const auto mesh = read_surface(path);
  CHECK(CGAL::is_closed(mesh.mesh));
  test::Temp_dir dir("meshio");
  for (const auto& mode : surface_modes()) {
    const fs::path out = dir / ("demo-" + mode.name + mode.extension);
    write_surface(out, mesh, mode.options);
    const Triangle_soup back = read_triangle_soup(out);
    check_round_trip(demo, back, mode); // demo's points are Float32: exact even in binary STL
    const auto again = read_surface(out);
    CHECK(CGAL::is_closed(again.mesh));
  }
}

TEST_CASE("surface io: round trip in every format and mode keeps points, faces, labels, names", "[io]") {
  test::Temp_dir dir("meshio");
  for (int n : {1, 7}) {
    for (const auto& mode : surface_modes()) {
      const Triangle_soup box = box_surface(n, mode.float_points);
      const fs::path out = dir / ("box-" + std::to_string(n) + mode.name + mode.extension);
      write_triangle_soup(out, box, mode.options);
      check_round_trip(box, read_triangle_soup(out), mode);
      // through Surface_mesh too
      const auto mesh = read_surface(out);
      CHECK(CGAL::is_closed(mesh.mesh));
      CHECK(mesh.mesh.number_of_faces() == box.triangles.size());
    }
  }
}

TEST_CASE("surface io: labels with gaps, label 0 and unnamed labels survive STL and OBJ", "[io]") {
  test::Temp_dir dir("meshio");
  Triangle_soup s = box_surface(2, true);
  for (std::size_t f = 0; f < s.labels.size(); ++f) s.labels[f] = s.labels[f] == 2 ? 7 : (s.labels[f] == 3 ? 0 : s.labels[f]);
  s.names = {{1, "wall"}, {7, "label_x"}, {0, "inlet#2"}};
  for (const auto& mode : surface_modes()) {
    const fs::path out = dir / ("gaps-" + mode.name + mode.extension);
    write_triangle_soup(out, s, mode.options);
    check_round_trip(s, read_triangle_soup(out), mode);
  }
  // unnamed labels
  s.names.clear();
  for (const auto& mode : surface_modes()) {
    const fs::path out = dir / ("unnamed-" + mode.name + mode.extension);
    write_triangle_soup(out, s, mode.options);
    check_round_trip(s, read_triangle_soup(out), mode);
  }
}

TEST_CASE("surface io: point fields as PLY vertex properties and VTP point data", "[io]") {
  test::Temp_dir dir("meshio");
  Triangle_soup s = box_surface(3, false);
  std::vector<double> d(s.points.size());
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = std::sqrt(double(i)) * 0.1;
  s.point_fields["geodesic_distance"] = d;
  for (const auto& mode : surface_modes()) {
    if (mode.extension != ".ply" && mode.extension != ".vtp") continue;
    const fs::path out = dir / ("fields-" + mode.name + mode.extension);
    write_triangle_soup(out, s, mode.options);
    const auto back = read_triangle_soup(out);
    INFO(mode.name);
    REQUIRE(back.point_fields.count("geodesic_distance"));
    CHECK(back.point_fields.at("geodesic_distance") == d);
  }
  // through write_surface's options
  const auto mesh = surface_from_soup(box_surface(3, false), "box");
  Surface_write_options o;
  o.point_fields["curvature"] = d;
  write_surface(dir / "f.vtp", mesh, o);
  const auto m2 = read_surface(dir / "f.vtp");
  const auto pm = m2.mesh.property_map<Surface_mesh::Vertex_index, double>("v:curvature");
  REQUIRE(pm.second);
  CHECK(pm.first[Surface_mesh::Vertex_index(5)] == d[5]);
}

TEST_CASE("surface io: polygons are split as fans, each triangle keeps the label", "[io]") {
  test::Temp_dir dir("meshio");
  spit(dir / "quad.off", "OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 0.5 -1\n4 0 1 2 3 5\n3 0 4 1 2\n");
  const auto s = read_triangle_soup(dir / "quad.off");
  REQUIRE(s.triangles.size() == 3);
  CHECK(s.labels == std::vector<int>{5, 5, 2});
  CHECK(s.triangles[1] == std::array<std::uint32_t, 3>{0, 2, 3});
  spit(dir / "quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\ng cap\nf 1/1/1 2/2/2 3/3/3 4/4/4\ng wall\nf -4 -3 -2\n");
  const auto o = read_triangle_soup(dir / "quad.obj");
  REQUIRE(o.triangles.size() == 3);
  CHECK(o.labels[0] == o.labels[1]);
  CHECK(o.labels[2] != o.labels[0]);
  CHECK(o.names.at(o.labels[0]) == "cap");
}

TEST_CASE("surface io: bad input is refused with the file and the problem named", "[io][bad-input]") {
  test::Temp_dir dir("meshio");
  const std::string off_header = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
  check_bad_surface(dir / "trunc.off", off_header + "3 0 1 2\n3 0 3 1\n", "truncated");
  check_bad_surface(dir / "count.off", "OFF\n5 1 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n", "truncated");
  check_bad_surface(dir / "index.off", off_header + "3 0 1 2\n3 0 3 1\n3 0 2 9\n3 1 3 2\n", "out of range");
  check_bad_surface(dir / "nan.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", "not finite");
  check_bad_surface(dir / "inf.off", "OFF\n3 1 0\n0 0 0\n1e999 0 0\n0 1 0\n3 0 1 2\n", "range");
  check_bad_surface(dir / "edge.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "at least 3");
  check_bad_surface(dir / "repeat.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 1\n", "repeats a vertex");
  check_bad_surface(dir / "magic.off", "PFF\n3 1 0\n", "not an OFF file");
  check_bad_surface(dir / "empty.off", "", "empty");
  check_bad_surface(dir / "index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "out of range");
  check_bad_surface(dir / "nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", "not finite");
  check_bad_surface(dir / "zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "bad vertex index");
  check_bad_surface(dir / "short.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", "at least 3");
  // STL
  check_bad_surface(dir / "trunc-a.stl", "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n", "truncated");
  check_bad_surface(dir / "nan-a.stl", "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 nan\n   vertex 0 1 0\n  endloop\n endfacet\nendsolid x\n", "not finite");
  check_bad_surface(dir / "garbage-a.stl", "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 zero\n", "expected a coordinate");
  {
    Triangle_soup t = box_surface(1, true);
    write_triangle_soup(dir / "good.stl", t);
    const std::string good = slurp(dir / "good.stl");
    check_bad_surface(dir / "trunc-b.stl", good.substr(0, good.size() - 7), "wrong size");
    check_bad_surface(dir / "long-b.stl", good + "xx", "wrong size");
    check_bad_surface(dir / "header-b.stl", good.substr(0, 50), "truncated");
    std::string nan = good;
    const float q = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(&nan[84 + 50 * 3 + 12 + 4], &q, 4);
    check_bad_surface(dir / "nan-b.stl", nan, "NaN");
  }
  // PLY
  const std::string ply_header = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                                 "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  check_bad_surface(dir / "index.ply", ply_header + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "out of range");
  check_bad_surface(dir / "trunc.ply", ply_header + "0 0 0\n1 0 0\n0 1 0\n3 0 1\n", "truncated");
  check_bad_surface(dir / "nan.ply", ply_header + "0 0 0\n1 0 0\nnan 1 0\n3 0 1 2\n", "NaN");
  check_bad_surface(dir / "count.ply", ply_header + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n", "disagree");
  check_bad_surface(dir / "noend.ply", "ply\nformat ascii 1.0\nelement vertex 3\n", "end_header");
  check_bad_surface(dir / "two.ply", ply_header + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "at least 3");
  {
    Triangle_soup t = box_surface(2, false);
    write_triangle_soup(dir / "good.ply", t);
    const std::string good = slurp(dir / "good.ply");
    check_bad_surface(dir / "trunc-b.ply", good.substr(0, good.size() - 10), "truncated");
    Surface_write_options a;
    a.binary = false;
    write_triangle_soup(dir / "good.vtp", t, a);
    const std::string vtp = slurp(dir / "good.vtp");
    check_bad_surface(dir / "trunc-a.vtp", vtp.substr(0, vtp.size() / 2), "truncated");
    std::string fewer = vtp;
    const auto pos = fewer.find("NumberOfPolys=\"");
    fewer.replace(pos, std::strlen("NumberOfPolys=\"48"), "NumberOfPolys=\"50");
    check_bad_surface(dir / "count.vtp", fewer, "expected");
    write_triangle_soup(dir / "goodb.vtp", t);
    const std::string vtpb = slurp(dir / "goodb.vtp");
    check_bad_surface(dir / "trunc-b.vtp", vtpb.substr(0, vtpb.size() - 200), "truncated");
    std::string corrupt = vtpb;
    for (std::size_t i = corrupt.size() - 150; i < corrupt.size() - 100; ++i) corrupt[i] = 'x';
    check_bad_surface(dir / "corrupt.vtp", corrupt, dir.path().string()); // zlib error, the file named
    check_bad_surface(dir / "notvtk.vtp", "<?xml version=\"1.0\"?>\n<Other/>\n", "not a VTK XML file");
  }
  check_bad_surface(dir / "index.vtp",
                    "<VTKFile type=\"PolyData\"><PolyData><Piece NumberOfPoints=\"3\" NumberOfPolys=\"1\"><Points>"
                    "<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 0 0 1 0</DataArray></Points>"
                    "<Polys><DataArray type=\"Int32\" Name=\"connectivity\">0 1 3</DataArray><DataArray type=\"Int32\" Name=\"offsets\">3</DataArray>"
                    "</Polys></Piece></PolyData></VTKFile>",
                    "out of range");
  check_bad_surface(dir / "nan.vtp",
                    "<VTKFile type=\"PolyData\"><PolyData><Piece NumberOfPoints=\"3\" NumberOfPolys=\"1\"><Points>"
                    "<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 nan 0 1 0</DataArray></Points>"
                    "<Polys><DataArray type=\"Int32\" Name=\"connectivity\">0 1 2</DataArray><DataArray type=\"Int32\" Name=\"offsets\">3</DataArray>"
                    "</Polys></Piece></PolyData></VTKFile>",
                    "NaN");
  // a halfedge mesh cannot hold three triangles on one edge
  spit(dir / "fin.off", "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 1 4\n");
  check_format_error(dir / "fin.off", [&] { (void)read_surface(dir / "fin.off"); }, "non-manifold edge");
  CHECK(read_triangle_soup(dir / "fin.off").triangles.size() == 3);
  // missing file
  CHECK_THROWS_AS(read_surface(dir / "missing.stl"), Io_error);
  CHECK_THROWS_AS(read_surface(dir / "x.unknown"), Invalid_input);
}

TEST_CASE("surface io: writers refuse what the format cannot hold, leave no file", "[io][bad-input]") {
  test::Temp_dir dir("meshio");
  Triangle_soup s = box_surface(1, true);
  s.labels[0] = 70000;
  CHECK_THROWS_AS(write_triangle_soup(dir / "big.stl", s), Invalid_input);
  CHECK_FALSE(fs::exists(dir / "big.stl"));
  s = box_surface(1, true);
  s.names[2] = "two\nlines";
  CHECK_THROWS_AS(write_triangle_soup(dir / "name.obj", s), Invalid_input);
  s = box_surface(1, true);
  s.triangles[0][0] = 1000;
  CHECK_THROWS_AS(write_triangle_soup(dir / "index.ply", s), Invalid_input);
  s = box_surface(1, true);
  s.point_fields["short"] = {1.0};
  CHECK_THROWS_AS(write_triangle_soup(dir / "f.vtp", s), Invalid_input);
  CHECK(fs::is_empty(dir.path()));
}

// ================================================================================================
// Volume meshes

namespace {

using volume::Volume_mesh;

double signed_volume(const Volume_mesh& m, const std::array<std::uint32_t, 4>& t) {
  const auto& a = m.points[t[0]];
  double u[3][3];
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) u[r][k] = m.points[t[r + 1]][k] - a[k];
  return (u[0][0] * (u[1][1] * u[2][2] - u[1][2] * u[2][1]) - u[0][1] * (u[1][0] * u[2][2] - u[1][2] * u[2][0]) +
          u[0][2] * (u[1][0] * u[2][1] - u[1][1] * u[2][0])) / 6;
}

/// An n x n x n grid of cubes, each split into 6 tetrahedra around its main diagonal (Kuhn),
/// positively oriented; boundary faces outward with labels 2 (x = 0), 3 (x = max), 1 elsewhere;
/// regions 1 / 2 by the side of x = mid when `with_regions`.
Volume_mesh cube_mesh(int n, bool with_regions) {
  Volume_mesh m;
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        m.points.push_back({i * 1.1 / n + 0.01 * std::sin(j + 2.0 * k) * (i > 0 && i < n), j * 0.7 / n + 1e-3 * std::cos(i + k) * (j > 0 && j < n),
                            k * 2.3 / n + 0.1});
  test::add_kuhn_tetrahedra(m, n);
  if (with_regions)
    for (std::size_t t = 0; t < m.tetrahedra.size(); ++t)
      m.regions.push_back(2 * int((t / 6) % std::size_t(n)) < n ? 1 : 2); // cube i = (t / 6) mod n
  // boundary: faces used once, oriented away from the opposite vertex
  std::map<std::array<std::uint32_t, 3>, std::pair<int, std::array<std::uint32_t, 4>>> faces;
  for (const auto& t : m.tetrahedra)
    for (int o = 0; o < 4; ++o) {
      std::array<std::uint32_t, 3> f{};
      int q = 0;
      for (int k = 0; k < 4; ++k)
        if (k != o) f[q++] = t[k];
      std::array<std::uint32_t, 3> key = f;
      std::sort(key.begin(), key.end());
      auto& e = faces[key];
      ++e.first;
      e.second = {f[0], f[1], f[2], t[o]};
    }
  for (const auto& [key, e] : faces) {
    if (e.first != 1) continue;
    std::array<std::uint32_t, 4> probe = e.second;
    std::array<std::uint32_t, 3> f{probe[0], probe[1], probe[2]};
    if (signed_volume(m, probe) > 0) std::swap(f[1], f[2]); // opposite vertex must be below the face
    double cx = 0;
    for (auto v : f) cx += m.points[v][0] / 3;
    m.boundary_faces.push_back(f);
    m.boundary_labels.push_back(cx < 1e-9 ? 2 : (cx > 1.1 - 1e-9 ? 3 : wall_label));
  }
  m.label_names = {{1, "wall"}, {2, "inlet"}, {3, "outlet 1"}};
  return m;
}

struct Volume_mode {
  std::string name;
  std::string extension;
  Volume_write_options options;
};

std::vector<Volume_mode> volume_modes() {
  std::vector<Volume_mode> v;
  Volume_write_options o;
  o.binary = false;
  v.push_back({"vtu-ascii", ".vtu", o});
  v.push_back({"msh41-ascii", ".msh", o});
  v.push_back({"medit", ".mesh", o});
  v.push_back({"tetgen", ".ele", o});
  o.msh_version = 22;
  v.push_back({"msh22", ".msh", o});
  o.msh_version = 41;
  o.binary = true;
  v.push_back({"msh41-binary", ".msh", o});
  for (bool compress : {false, true})
    for (auto enc : {Vtk_encoding::inline_base64, Vtk_encoding::appended_raw, Vtk_encoding::appended_base64}) {
      o.compress = compress;
      o.vtk_encoding = enc;
      v.push_back({std::string("vtu-") + (enc == Vtk_encoding::inline_base64 ? "inline" : enc == Vtk_encoding::appended_raw ? "raw" : "base64") +
                       (compress ? "-zlib" : ""),
                   ".vtu", o});
    }
  return v;
}

void check_same_volume(const Volume_mesh& a, const Volume_mesh& b) {
  CHECK(b.points == a.points); // bit for bit
  CHECK(b.tetrahedra == a.tetrahedra);
  CHECK(b.boundary_faces == a.boundary_faces);
  CHECK(b.boundary_labels == a.boundary_labels);
  const bool a_zero = std::all_of(a.regions.begin(), a.regions.end(), [](int r) { return r == 0; });
  if (a_zero) CHECK(b.regions.empty());
  else CHECK(b.regions == a.regions);
  CHECK(b.label_names == a.label_names);
}

void check_bad_volume(const fs::path& file, const std::string& content, const std::string& problem) {
  spit(file, content);
  check_format_error(file, [&] { (void)read_volume_mesh(file); }, problem);
}

} // namespace

TEST_CASE("volume io: hand-built meshes are valid test input", "[io]") {
  for (int n : {1, 5}) {
    const auto m = cube_mesh(n, true);
    CHECK(m.tetrahedra.size() == std::size_t(6 * n * n * n));
    CHECK(m.boundary_faces.size() == std::size_t(12 * n * n));
    double volume = 0;
    for (const auto& t : m.tetrahedra) {
      CHECK(signed_volume(m, t) > 0);
      volume += signed_volume(m, t);
    }
    CHECK(volume == Approx(1.1 * 0.7 * 2.3).epsilon(1e-12));
  }
}

TEST_CASE("volume io: round trip in every format keeps points, tetrahedra, boundary faces, labels, regions", "[io]") {
  test::Temp_dir dir("meshio");
  for (int n : {1, 6}) {
    for (bool regions : {false, true}) {
      Volume_mesh m = cube_mesh(n, regions);
      if (regions && n > 1) m.regions[3] = 0; // region 0 beside positive ones
      for (const auto& mode : volume_modes()) {
        INFO("mode " << mode.name << ", n " << n << ", regions " << regions);
        const fs::path out = dir / ("cube" + std::to_string(n) + (regions ? "r" : "") + "-" + mode.name + mode.extension);
        write_volume_mesh(out, m, mode.options);
        check_same_volume(m, read_volume_mesh(out));
      }
    }
  }
}

TEST_CASE("volume io: the .vtu boundary companion is a labelled surface for VMTK/SimVascular", "[io]") {
  test::Temp_dir dir("meshio");
  const Volume_mesh m = cube_mesh(3, true);
  write_volume_mesh(dir / "m.vtu", m);
  REQUIRE(fs::exists(dir / "m_boundary.vtp"));
  const auto boundary = read_surface(dir / "m_boundary.vtp");
  CHECK(CGAL::is_closed(boundary.mesh));
  CHECK(boundary.mesh.number_of_faces() == m.boundary_faces.size());
  CHECK(boundary.names == m.label_names);
  Surface_read_options simvascular;
  simvascular.label_array = "ModelFaceID";
  CHECK(label_counts(read_triangle_soup(dir / "m_boundary.vtp", simvascular)) == label_counts(read_triangle_soup(dir / "m_boundary.vtp")));
  // without the companion: tetrahedra only
  fs::remove(dir / "m_boundary.vtp");
  const auto alone = read_volume_mesh(dir / "m.vtu");
  CHECK(alone.tetrahedra == m.tetrahedra);
  CHECK(alone.boundary_faces.empty());
  // written without it
  Volume_write_options o;
  o.write_boundary_vtp = false;
  write_volume_mesh(dir / "n.vtu", m, o);
  CHECK_FALSE(fs::exists(dir / "n_boundary.vtp"));
  // a VMTK-style grid with triangles among the cells, labels in CellEntityIds
  spit(dir / "vmtk.vtu",
       "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"4\" NumberOfCells=\"2\"><CellData>"
       "<DataArray type=\"Int32\" Name=\"CellEntityIds\">0 4</DataArray></CellData><Points>"
       "<DataArray type=\"Float64\" NumberOfComponents=\"3\">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points><Cells>"
       "<DataArray type=\"Int64\" Name=\"connectivity\">0 1 2 3 0 2 1</DataArray><DataArray type=\"Int64\" Name=\"offsets\">4 7</DataArray>"
       "<DataArray type=\"UInt8\" Name=\"types\">10 5</DataArray></Cells></Piece></UnstructuredGrid></VTKFile>");
  const auto v = read_volume_mesh(dir / "vmtk.vtu");
  CHECK(v.tetrahedra.size() == 1);
  REQUIRE(v.boundary_faces.size() == 1);
  CHECK(v.boundary_labels[0] == 4);
}

TEST_CASE("volume io: bad input is refused with the file and the problem named", "[io][bad-input]") {
  test::Temp_dir dir("meshio");
  const Volume_mesh m = cube_mesh(2, true);
  // truncations of every written format
  for (const auto& mode : volume_modes()) {
    if (mode.extension == ".ele") continue;
    const fs::path good = dir / ("good-" + mode.name + mode.extension);
    write_volume_mesh(good, m, mode.options);
    const std::string bytes = slurp(good);
    fs::path cut = dir / ("cut-" + mode.name + mode.extension);
    spit(cut, bytes.substr(0, bytes.size() * 2 / 3));
    INFO("mode " << mode.name);
    CHECK_THROWS_AS(read_volume_mesh(cut), Format_error);
    try {
      (void)read_volume_mesh(cut);
    } catch (const Format_error& e) {
      CHECK(std::string(e.what()).find(cut.string()) != std::string::npos);
    }
  }
  const std::string medit = "MeshVersionFormatted 2\nDimension 3\nVertices\n4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n";
  check_bad_volume(dir / "index.mesh", medit + "Tetrahedra\n1\n1 2 3 5 0\nEnd\n", "out of range");
  check_bad_volume(dir / "repeat.mesh", medit + "Tetrahedra\n1\n1 2 3 3 0\nEnd\n", "repeats vertex");
  check_bad_volume(dir / "trunc.mesh", medit + "Triangles\n2\n1 2 3 1\n", "truncated");
  check_bad_volume(dir / "nan.mesh", "MeshVersionFormatted 2\nDimension 3\nVertices\n1\n0 nan 0 0\nEnd\n", "not finite");
  check_bad_volume(dir / "dim.mesh", "MeshVersionFormatted 2\nDimension 2\n", "only 3D");
  check_bad_volume(dir / "hex.mesh", medit + "Hexahedra\n1\n1 2 3 4 1 2 3 4 0\nEnd\n", "not supported");
  check_bad_volume(dir / "junk.mesh", "hello\n", "not a Medit file");
  const std::string msh22 = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n$EndNodes\n";
  check_bad_volume(dir / "index.msh", msh22 + "$Elements\n1\n1 4 2 1 1 1 2 3 9\n$EndElements\n", "out of range");
  check_bad_volume(dir / "count.msh", msh22 + "$Elements\n2\n1 4 2 1 1 1 2 3 4\n$EndElements\n", "expected");
  check_bad_volume(dir / "nan.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1\n1 0 inf 0\n$EndNodes\n", "not finite");
  check_bad_volume(dir / "version.msh", "$MeshFormat\n3.0 0 8\n$EndMeshFormat\n", "not supported");
  check_bad_volume(dir / "quad.msh", msh22 + "$Elements\n1\n1 3 2 1 1 1 2 3 4\n$EndElements\n", "not supported");
  check_bad_volume(dir / "junk.msh", "solid x\n", "not a Gmsh file");
  check_bad_volume(dir / "index.vtu",
                   "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"4\" NumberOfCells=\"1\"><Points>"
                   "<DataArray type=\"Float64\" NumberOfComponents=\"3\">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points><Cells>"
                   "<DataArray type=\"Int64\" Name=\"connectivity\">0 1 2 4</DataArray><DataArray type=\"Int64\" Name=\"offsets\">4</DataArray>"
                   "<DataArray type=\"UInt8\" Name=\"types\">10</DataArray></Cells></Piece></UnstructuredGrid></VTKFile>",
                   "out of range");
  check_bad_volume(dir / "wedge.vtu",
                   "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"4\" NumberOfCells=\"1\"><Points>"
                   "<DataArray type=\"Float64\" NumberOfComponents=\"3\">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points><Cells>"
                   "<DataArray type=\"Int64\" Name=\"connectivity\">0 1 2 3</DataArray><DataArray type=\"Int64\" Name=\"offsets\">4</DataArray>"
                   "<DataArray type=\"UInt8\" Name=\"types\">13</DataArray></Cells></Piece></UnstructuredGrid></VTKFile>",
                   "not supported");
  check_bad_volume(dir / "nan.vtu",
                   "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"1\" NumberOfCells=\"0\"><Points>"
                   "<DataArray type=\"Float64\" NumberOfComponents=\"3\">0 nan 0</DataArray></Points></Piece></UnstructuredGrid></VTKFile>",
                   "NaN");
  // TetGen
  spit(dir / "t.node", "4 3 0 0\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n");
  check_bad_volume(dir / "t.ele", "1 4 0\n1 1 2 3 5\n", "out of range");
  check_bad_volume(dir / "t.ele", "2 4 0\n1 1 2 3 4\n", "truncated");
  spit(dir / "t.ele", "1 4 0\n1 1 2 3 4\n");
  check_bad_volume(dir / "t.node", "4 3 0 0\n1 0 0 0\n2 1 0 0\n3 0 1 0\n", "truncated");
  spit(dir / "u.ele", "1 4 0\n1 1 2 3 4\n");
  CHECK_THROWS_AS(read_volume_mesh(dir / "u.ele"), Io_error); // no u.node
  // writers
  Volume_mesh bad = m;
  bad.boundary_labels[0] = 0;
  CHECK_THROWS_AS(write_volume_mesh(dir / "zero.msh", bad), Invalid_input);
  bad = m;
  bad.tetrahedra[0][0] = 1000;
  CHECK_THROWS_AS(write_volume_mesh(dir / "bad.vtu", bad), Invalid_input);
  CHECK_FALSE(fs::exists(dir / "bad.vtu"));
  CHECK_FALSE(fs::exists(dir / "zero.msh"));
}

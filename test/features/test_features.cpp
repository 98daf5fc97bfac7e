// Feature detection (paper 4): ridges, corners, lines, patches on phantoms with known answers.
#include "test_support.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/features/features.h>
#include <cgal_vasc/features/write_features.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/remesh/remesh_surface.h>
#include <cgal_vasc/surface/check_surface.h>
#include <cgal_vasc/volume/test_surfaces.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

using namespace cgal_vasc;
using features::Feature_parameters;
using features::Feature_set;
using features::detect_features;

namespace {

using V = Surface_mesh::Vertex_index;
using H = Surface_mesh::Halfedge_index;
using F = Surface_mesh::Face_index;

/// Closed cube [0, a]^3, each face an n x n grid of squares split into two triangles, outward.
/// Face labels: `labelled` ? 1..6 per side : all wall.
Labelled_surface<> make_cube(double a, int n, bool labelled = false) {
  io::Triangle_soup soup;
  std::map<std::array<long, 3>, std::uint32_t> index;
  auto point = [&](std::array<long, 3> g) {
    auto [it, inserted] = index.emplace(g, std::uint32_t(soup.points.size()));
    if (inserted)
      soup.points.push_back({a * g[0] / n, a * g[1] / n, a * g[2] / n});
    return it->second;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, w = (axis + 2) % 3;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          auto g = [&](int di, int dj) {
            std::array<long, 3> c{};
            c[axis] = side * n;
            c[u] = i + di;
            c[w] = j + dj;
            return point(c);
          };
          std::uint32_t p00 = g(0, 0), p10 = g(1, 0), p11 = g(1, 1), p01 = g(0, 1);
          // (u, w, axis) is right-handed: counter-clockwise in (u, w) faces +axis.
          if (side == 1) {
            soup.triangles.push_back({p00, p10, p11});
            soup.triangles.push_back({p00, p11, p01});
          } else {
            soup.triangles.push_back({p00, p11, p10});
            soup.triangles.push_back({p00, p01, p11});
          }
          const int label = labelled ? 1 + 2 * axis + side : wall_label;
          soup.labels.push_back(label);
          soup.labels.push_back(label);
        }
    }
  return io::surface_from_soup(soup, "cube");
}

/// A flat open square [0, a]^2 at z = 0, n x n squares.
Labelled_surface<> make_plate(double a, int n) {
  io::Triangle_soup soup;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      soup.points.push_back({a * i / n, a * j / n, 0.0});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const std::uint32_t p = std::uint32_t(j * (n + 1) + i);
      soup.triangles.push_back({p, p + 1, p + std::uint32_t(n) + 2});
      soup.triangles.push_back({p, p + std::uint32_t(n) + 2, p + std::uint32_t(n) + 1});
    }
  return io::surface_from_soup(soup, "plate");
}

void scale(Surface_mesh& m, double s) {
  for (V v : m.vertices())
    m.point(v) = Point_3(m.point(v).x() * s, m.point(v).y() * s, m.point(v).z() * s);
}

/// The invariants every feature set must satisfy, whatever the input.
void check_invariants(const Labelled_surface<>& s, const Feature_set& fs, bool label_ridges = true) {
  const Surface_mesh& m = s.mesh;
  REQUIRE(fs.face_patch.size() == m.number_of_faces());
  REQUIRE(fs.ridge_edge.size() == m.number_of_edges());
  REQUIRE(fs.corner_vertex.size() == m.number_of_vertices());
  REQUIRE(fs.edge_line.size() == m.number_of_edges());
  REQUIRE(fs.patch_label.size() == fs.patch_count);
  auto labels = m.property_map<F, int>(face_label_property);
  // Every face in a patch; faces across a non-ridge edge share the patch; each patch is connected
  // (numbered by first face, so patch ids appear in increasing order of first occurrence).
  int next_new = 0;
  for (F f : m.faces()) {
    const int p = fs.face_patch[std::size_t(f)];
    REQUIRE(p >= 0);
    REQUIRE(std::size_t(p) < fs.patch_count);
    if (p == next_new)
      ++next_new;
    REQUIRE(p < next_new);
    if (labels.second && label_ridges)
      CHECK(fs.patch_label[std::size_t(p)] == labels.first[f]);
    for (H h : CGAL::halfedges_around_face(m.halfedge(f), m)) {
      const F g = m.face(m.opposite(h));
      if (g != Surface_mesh::null_face() && !fs.ridge_edge[std::size_t(m.edge(h))])
        REQUIRE(fs.face_patch[std::size_t(g)] == p);
    }
  }
  REQUIRE(std::size_t(next_new) == fs.patch_count);
  // Every ridge edge on exactly one line; lines are chains of ridge edges; open lines end at
  // corners and have no corner inside; closed lines have no corner.
  std::vector<int> seen(m.number_of_edges(), 0);
  for (std::size_t li = 0; li < fs.lines.size(); ++li) {
    const auto& l = fs.lines[li];
    REQUIRE(l.vertices.size() >= 2);
    const std::size_t n = l.vertices.size();
    const std::size_t edges = l.closed ? n : n - 1;
    for (std::size_t k = 0; k < edges; ++k) {
      const auto h = m.halfedge(l.vertices[k], l.vertices[(k + 1) % n]);
      REQUIRE(h != Surface_mesh::null_halfedge());
      const std::size_t e = std::size_t(m.edge(h));
      REQUIRE(fs.ridge_edge[e]);
      REQUIRE(fs.edge_line[e] == int(li));
      ++seen[e];
    }
    for (std::size_t k = 0; k < n; ++k) {
      const bool end = !l.closed && (k == 0 || k + 1 == n);
      CHECK(bool(fs.corner_vertex[std::size_t(l.vertices[k])]) == end);
    }
    const auto h0 = m.halfedge(l.vertices[0], l.vertices[1]);
    auto patch = [&](H h) { return m.face(h) == Surface_mesh::null_face() ? -1 : fs.face_patch[std::size_t(m.face(h))]; };
    CHECK(l.left_patch == patch(h0));
    CHECK(l.right_patch == patch(m.opposite(h0)));
  }
  for (auto e : m.edges()) {
    CHECK(seen[std::size_t(e)] == (fs.ridge_edge[std::size_t(e)] ? 1 : 0));
    if (!fs.ridge_edge[std::size_t(e)])
      CHECK(fs.edge_line[std::size_t(e)] == -1);
  }
}

} // namespace

TEST_CASE("features: capped cylinder gives 3 patches and 2 closed rim lines", "[features]") {
  auto s = volume::make_capped_cylinder(3.0, 20.0, 48);
  for (double factor : {1.0, 1e-3, 1e3}) {
    INFO("scale " << factor);
    auto t = s;
    scale(t.mesh, factor);
    const Feature_set fs = detect_features(t);
    check_invariants(t, fs);
    CHECK(fs.patch_count == 3);
    REQUIRE(fs.lines.size() == 2);
    CHECK(fs.corner_count() == 0);
    std::multiset<int> labels(fs.patch_label.begin(), fs.patch_label.end());
    CHECK(labels == std::multiset<int>{1, 2, 3});
    for (const auto& l : fs.lines) {
      CHECK(l.closed);
      CHECK(l.vertices.size() == 48);
      CHECK(l.left_patch != l.right_patch);
      // One side is the wall, the other a cap.
      std::set<int> sides{fs.patch_label[std::size_t(l.left_patch)], fs.patch_label[std::size_t(l.right_patch)]};
      CHECK(sides.count(1) == 1);
      // The rim is a circle of radius 3 * factor.
      for (V v : l.vertices) {
        const Point_3& p = t.mesh.point(v);
        CHECK(std::hypot(p.x(), p.y()) == Approx(3.0 * factor).epsilon(1e-9));
      }
    }
    CHECK(fs.statistics.closed_lines == 2);
    CHECK(fs.statistics.ridges_border == 0);
  }
  SECTION("the rims are ridges by angle too, without the labels") {
    Feature_parameters p;
    p.label_boundaries_are_ridges = false;
    const Feature_set fs = detect_features(s, p);
    check_invariants(s, fs, false);
    CHECK(fs.patch_count == 3);
    CHECK(fs.lines.size() == 2);
    CHECK(fs.statistics.ridges_label == 0);
    CHECK(fs.statistics.ridges_angle == 96);
  }
  SECTION("a tolerance of 180 degrees without labels gives one patch") {
    Feature_parameters p;
    p.label_boundaries_are_ridges = false;
    p.ridge_angle_deg = 180.0;
    const Feature_set fs = detect_features(s, p);
    check_invariants(s, fs, false);
    CHECK(fs.patch_count == 1);
    CHECK(fs.lines.empty());
    CHECK(fs.ridge_count() == 0);
    CHECK(fs.patch_label == std::vector<int>{wall_label}); // the most frequent label
  }
  SECTION("a tolerance of 180 degrees keeps the label boundaries") {
    Feature_parameters p;
    p.ridge_angle_deg = 180.0;
    const Feature_set fs = detect_features(s, p);
    CHECK(fs.patch_count == 3);
    CHECK(fs.lines.size() == 2);
  }
}

TEST_CASE("features: a sphere is one patch without lines", "[features]") {
  for (int subdivisions : {3, 4, 5}) { // dihedral angles about 6, 3, 1.5 degrees
    auto s = volume::make_sphere_surface(5.0, subdivisions);
    const Feature_set fs = detect_features(s);
    INFO("subdivisions " << subdivisions);
    check_invariants(s, fs);
    CHECK(fs.patch_count == 1);
    CHECK(fs.lines.empty());
    CHECK(fs.corner_count() == 0);
    CHECK(fs.patch_label == std::vector<int>{wall_label});
  }
  SECTION("a tolerance below the dihedral angle of a coarse sphere makes every edge a ridge") {
    auto s = volume::make_sphere_surface(5.0, 0); // icosahedron: 20 faces, dihedral 41.8 degrees
    Feature_parameters p;
    p.ridge_angle_deg = 30.0;
    const Feature_set fs = detect_features(s, p);
    check_invariants(s, fs);
    CHECK(fs.patch_count == 20);
    CHECK(fs.ridge_count() == 30);
    CHECK(fs.corner_count() == 12); // every vertex on 5 ridges
    CHECK(fs.lines.size() == 30);
  }
}

TEST_CASE("features: a cube has 6 patches, 12 lines, 8 corners", "[features]") {
  for (int n : {1, 4}) {
    for (bool labelled : {false, true}) {
      INFO("n " << n << " labelled " << labelled);
      auto s = make_cube(10.0, n, labelled);
      const Feature_set fs = detect_features(s);
      check_invariants(s, fs);
      CHECK(fs.patch_count == 6);
      REQUIRE(fs.lines.size() == 12);
      CHECK(fs.corner_count() == 8);
      CHECK(fs.statistics.corners_junction == 8);
      CHECK(fs.ridge_count() == std::size_t(12 * n));
      for (const auto& l : fs.lines) {
        CHECK(!l.closed);
        CHECK(l.vertices.size() == std::size_t(n + 1));
        CHECK(l.left_patch != l.right_patch);
      }
      if (labelled) {
        std::set<int> labels(fs.patch_label.begin(), fs.patch_label.end());
        CHECK(labels == std::set<int>{1, 2, 3, 4, 5, 6});
      }
    }
  }
  SECTION("corners of type (c): two ridges turning") {
    // Remove one face side's worth of labels: with a large ridge angle no edge is a ridge by angle,
    // and a label boundary around a square on one face gives 4 turn corners.
    auto s = make_cube(10.0, 4);
    auto labels = face_labels(s.mesh);
    for (F f : s.mesh.faces()) {
      const Point_3 c = CGAL::centroid(s.mesh.point(s.mesh.source(s.mesh.halfedge(f))),
                                       s.mesh.point(s.mesh.target(s.mesh.halfedge(f))),
                                       s.mesh.point(s.mesh.target(s.mesh.next(s.mesh.halfedge(f)))));
      if (c.z() > 9.99 && c.x() > 2.5 && c.x() < 7.5 && c.y() > 2.5 && c.y() < 7.5)
        labels[f] = 7;
    }
    Feature_parameters p;
    p.ridge_angle_deg = 180.0;
    const Feature_set fs = detect_features(s, p);
    check_invariants(s, fs);
    CHECK(fs.patch_count == 2);
    CHECK(fs.corner_count() == 4);
    CHECK(fs.statistics.corners_turn == 4);
    CHECK(fs.lines.size() == 4);
    p.corner_angle_deg = 180.0; // no turn is a corner: one closed loop
    const Feature_set loop = detect_features(s, p);
    check_invariants(s, loop);
    CHECK(loop.corner_count() == 0);
    REQUIRE(loop.lines.size() == 1);
    CHECK(loop.lines[0].closed);
    CHECK(loop.lines[0].vertices.size() == 8);
  }
}

TEST_CASE("features: an open plate has border lines and 4 corners", "[features]") {
  auto s = make_plate(4.0, 4);
  const Feature_set fs = detect_features(s);
  check_invariants(s, fs);
  CHECK(fs.patch_count == 1);
  CHECK(fs.corner_count() == 4);
  CHECK(fs.lines.size() == 4);
  CHECK(fs.statistics.ridges_border == 16);
  for (const auto& l : fs.lines)
    CHECK((l.left_patch == -1) != (l.right_patch == -1));
}

TEST_CASE("features: a crease inside a patch is a line used twice", "[features]") {
  // A plate with a tent: vertices on x = 4, 2 <= y <= 6 raised by 0.3 (spacing 1). The crease along
  // the tent's top folds by 2 atan(0.3) = 33 degrees, its feet by 16.7: at 25 degrees only the top
  // is a ridge, a line with free ends (corners of type a) inside the one patch.
  auto s = make_plate(8.0, 8);
  for (V v : s.mesh.vertices()) {
    const Point_3 p = s.mesh.point(v);
    if (std::abs(p.x() - 4.0) < 1e-9 && p.y() > 1.5 && p.y() < 6.5)
      s.mesh.point(v) = Point_3(p.x(), p.y(), 0.3);
  }
  Feature_parameters p;
  p.ridge_angle_deg = 25.0;
  const Feature_set fs = detect_features(s, p);
  check_invariants(s, fs);
  CHECK(fs.patch_count == 1);
  CHECK(fs.statistics.embedded_lines >= 1);
  std::size_t inside = 0;
  for (const auto& l : fs.lines)
    if (l.left_patch == l.right_patch && l.left_patch == 0)
      ++inside;
  CHECK(inside >= 1);
}

TEST_CASE("features: simplify_features merges patches too small for the size, never across labels", "[features][remesh]") {
  // Cube 1 x 1 x 1, 4 x 4 squares per side: at 30 degrees 6 patches, 12 lines, 8 corners.
  const auto cube = make_cube(1.0, 4);
  Feature_parameters p;
  p.ridge_angle_deg = 30.0;
  const Feature_set fs = detect_features(cube, p);
  REQUIRE(fs.patch_count == 6);
  REQUIRE(fs.lines.size() == 12);
  // size 0.4: each side has area 1 > 4 h^2 = 0.64 and mean width 2 A / P = 0.5 > h: unchanged
  const auto keep = remesh::simplify_features(cube, fs, remesh::uniform_size(0.4));
  INFO(remesh::to_string(keep.statistics));
  CHECK(keep.statistics.merged_patches == 0);
  CHECK(keep.features.patch_count == 6);
  CHECK(keep.features.lines.size() == 12);
  CHECK(keep.features.face_patch == fs.face_patch);
  // size 2: every side is small (area 1 < 16); they merge, smallest first, into one patch, no line
  const auto one = remesh::simplify_features(cube, fs, remesh::uniform_size(2.0));
  INFO(remesh::to_string(one.statistics));
  check_invariants(cube, one.features);
  CHECK(one.statistics.merged_patches == 5);
  CHECK(one.features.patch_count == 1);
  CHECK(one.features.lines.empty());
  // size 0.6 (area 1 < 1.44): merging stops once the merged patch is big enough, whatever is left
  // is a valid feature set whose patches are unions of the old ones
  const auto some = remesh::simplify_features(cube, fs, remesh::uniform_size(0.6));
  check_invariants(cube, some.features);
  CHECK(some.features.patch_count < 6);
  for (F f : cube.mesh.faces())
    for (F g : cube.mesh.faces())
      if (fs.face_patch[std::size_t(f)] == fs.face_patch[std::size_t(g)])
        REQUIRE(some.features.face_patch[std::size_t(f)] == some.features.face_patch[std::size_t(g)]);
  // six labels: nothing merges across a label boundary (the small patches are counted, kept)
  const auto labelled = make_cube(1.0, 4, true);
  const auto six = remesh::simplify_features(labelled, detect_features(labelled, p), remesh::uniform_size(2.0));
  check_invariants(labelled, six.features);
  CHECK(six.features.patch_count == 6);
  CHECK(six.statistics.merged_patches == 0);
  CHECK(six.statistics.unmergeable_patches == 6);
  // bad input
  CHECK_THROWS_AS(remesh::simplify_features(cube, fs, remesh::uniform_size(-1.0)), Invalid_input);
  CHECK_THROWS_AS(remesh::simplify_features(cube, fs, remesh::Size_function{}), Invalid_input);
  CHECK_THROWS_AS(remesh::simplify_features(make_cube(1.0, 2), fs, remesh::uniform_size(1.0)), Invalid_input);
  remesh::Simplify_parameters bad;
  bad.min_patch_area_rel = std::nan("");
  CHECK_THROWS_AS(remesh::simplify_features(cube, fs, remesh::uniform_size(1.0), bad), Invalid_input);
}

TEST_CASE("features: a line inside a patch is refused by remesh, dropped by simplify_features", "[features][remesh]") {
  // The tent plate of the test above: at 25 degrees the tent's top is a line inside the one patch.
  auto s = make_plate(8.0, 8);
  for (V v : s.mesh.vertices()) {
    const Point_3 q = s.mesh.point(v);
    if (std::abs(q.x() - 4.0) < 1e-9 && q.y() > 1.5 && q.y() < 6.5)
      s.mesh.point(v) = Point_3(q.x(), q.y(), 0.3);
  }
  Feature_parameters p;
  p.ridge_angle_deg = 25.0;
  const Feature_set fs = detect_features(s, p);
  REQUIRE(fs.statistics.embedded_lines >= 1);
  CHECK_THROWS_AS(remesh::remesh_surface(s, fs, remesh::uniform_size(1.0)), Invalid_input);
  const auto simple = remesh::simplify_features(s, fs, remesh::uniform_size(1.0));
  INFO(remesh::to_string(simple.statistics));
  check_invariants(s, simple.features);
  CHECK(simple.statistics.embedded_lines_before == fs.statistics.embedded_lines);
  CHECK(simple.features.patch_count == 1);
  for (const auto& l : simple.features.lines) CHECK(l.left_patch != l.right_patch);
  const auto r = remesh::remesh_surface(s, simple.features, remesh::uniform_size(1.0));
  INFO(remesh::to_string(r.statistics));
  const auto rep = surface::check_surface(r.surface.mesh);
  INFO(surface::to_text(rep, true));
  CHECK(rep.valid(true));
}

TEST_CASE("features: bad input throws Invalid_input", "[features][bad-input]") {
  auto s = volume::make_capped_cylinder(3.0, 20.0, 24);
  SECTION("non-finite or out-of-range angles") {
    for (double a : {std::nan(""), -1.0, 181.0, double(INFINITY)}) {
      Feature_parameters p;
      p.ridge_angle_deg = a;
      CHECK_THROWS_AS(detect_features(s, p), Invalid_input);
      Feature_parameters q;
      q.corner_angle_deg = a;
      CHECK_THROWS_AS(detect_features(s, q), Invalid_input);
    }
  }
  SECTION("removed elements") {
    s.mesh.remove_face(*s.mesh.faces().begin());
    CHECK_THROWS_AS(detect_features(s), Invalid_input);
  }
  SECTION("empty mesh") {
    Labelled_surface<> empty;
    CHECK_THROWS_AS(detect_features(empty), Invalid_input);
  }
  SECTION("a quad face") {
    Labelled_surface<> q;
    auto a = q.mesh.add_vertex(Point_3(0, 0, 0)), b = q.mesh.add_vertex(Point_3(1, 0, 0)),
         c = q.mesh.add_vertex(Point_3(1, 1, 0)), d = q.mesh.add_vertex(Point_3(0, 1, 0));
    q.mesh.add_face(a, b, c, d);
    CHECK_THROWS_AS(detect_features(q), Invalid_input);
  }
  SECTION("a NaN coordinate") {
    s.mesh.point(*s.mesh.vertices().begin()) = Point_3(std::nan(""), 0, 0);
    CHECK_THROWS_AS(detect_features(s), Invalid_input);
  }
  SECTION("writers refuse a feature set of another mesh") {
    test::Temp_dir dir("features");
    const Feature_set fs = detect_features(s);
    auto other = volume::make_sphere_surface(1.0, 1);
    CHECK_THROWS_AS(features::write_patches(dir / "p.vtp", other, fs), Invalid_input);
    CHECK_THROWS_AS(features::write_feature_lines(dir / "l.vtp", other.mesh, fs), Invalid_input);
    CHECK_THROWS_AS(features::write_patches(dir / "p.stl", s, fs), Invalid_input);
    CHECK_THROWS_AS(features::write_feature_lines(dir / "l.txt", s.mesh, fs), Invalid_input);
    CHECK(!std::filesystem::exists(dir / "p.vtp"));
  }
}

namespace {
/// Number of polylines and of their points in a .vtp or .vtk line file written by write_feature_lines.
std::pair<long, long> count_lines(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  if (path.extension() == ".vtp") {
    auto value = [&](const std::string& key) {
      const auto p = text.find(key + "=\"");
      return p == std::string::npos ? -1L : std::stol(text.substr(p + key.size() + 2));
    };
    return {value("NumberOfLines"), value("NumberOfPoints")};
  }
  const auto pl = text.find("\nLINES ");
  const auto pp = text.find("\nPOINTS ");
  return {pl == std::string::npos ? -1L : std::stol(text.substr(pl + 7)),
          pp == std::string::npos ? -1L : std::stol(text.substr(pp + 8))};
}
} // namespace

TEST_CASE("features: patch and line files read back", "[features]") {
  test::Temp_dir dir("features");
  auto s = make_cube(10.0, 3, true);
  const Feature_set fs = detect_features(s);
  features::write_patches(dir / "cube.vtp", s, fs);
  features::write_feature_lines(dir / "lines.vtp", s.mesh, fs);
  features::write_feature_lines(dir / "lines.vtk", s.mesh, fs);
  // Patch ids as labels, through the project's own VTP reader.
  io::Surface_read_options ro;
  ro.label_array = "patch";
  const auto back = io::read_surface(dir / "cube.vtp", ro);
  REQUIRE(back.mesh.number_of_faces() == s.mesh.number_of_faces());
  auto patch = back.mesh.property_map<F, int>(face_label_property);
  REQUIRE(patch.second);
  std::size_t i = 0;
  for (F f : back.mesh.faces())
    CHECK(patch.first[f] == fs.face_patch[i++]);
  const auto labels_back = io::read_surface(dir / "cube.vtp"); // CellEntityIds: the labels
  auto lb = labels_back.mesh.property_map<F, int>(face_label_property).first;
  auto la = s.mesh.property_map<F, int>(face_label_property).first;
  auto fa = s.mesh.faces().begin();
  for (F f : labels_back.mesh.faces())
    CHECK(lb[f] == la[*fa++]);
  // 12 lines of 4 points each share the 8 corners: 8 + 12 * 2 points.
  CHECK(count_lines(dir / "lines.vtp") == std::pair<long, long>{12, 32});
  CHECK(count_lines(dir / "lines.vtk") == std::pair<long, long>{12, 32});
}

TEST_CASE("features: real surfaces (VMTK aorta, SimVascular demo with face ids)", "[features][real-data]") {
  {
    const auto s = io::read_surface(test::shared_data("vmtk-aorta-mra/aorta-surface.vtp"));
    for (double angle : {10.0, 30.0, 180.0}) {
      Feature_parameters p;
      p.ridge_angle_deg = angle;
      const Feature_set fs = detect_features(s, p);
      check_invariants(s, fs);
      WARN("aorta-surface.vtp at " << angle << " degrees: " << fs.patch_count << " patches, " << fs.lines.size()
                                   << " lines, " << fs.corner_count() << " corners, " << fs.ridge_count()
                                   << " ridge edges of " << s.mesh.number_of_edges());
      if (angle == 180.0) {
        CHECK(fs.patch_count == 1); // one label, closed: no ridge at all
        CHECK(fs.lines.empty());
      }
    }
  }
  {
    io::Surface_read_options ro;
    ro.label_array = "ModelFaceID";
    const auto s = io::read_surface(test::shared_data("simvascular-demo/demo.vtp"), ro);
    Feature_parameters p;
    p.ridge_angle_deg = 180.0; // label boundaries only: one patch per face id
    const Feature_set fs = detect_features(s, p);
    check_invariants(s, fs);
    std::set<int> labels(fs.patch_label.begin(), fs.patch_label.end());
    CHECK(fs.patch_count == labels.size());
    CHECK(labels.size() == 5);
    CHECK(fs.statistics.closed_lines == 4); // every cap rim a loop
    const Feature_set detail = detect_features(s);
    check_invariants(s, detail);
    WARN("demo.vtp at 10 degrees: " << detail.patch_count << " patches, " << detail.lines.size() << " lines, "
                                    << detail.corner_count() << " corners");
  }
}

TEST_CASE("features: vasc patch writes patches and lines", "[features][tool]") {
  test::Temp_dir dir("patch");
  io::write_surface(dir / "cyl.vtp", volume::make_capped_cylinder(3.0, 20.0, 48));
  const auto r = test::run_vasc("patch \"" + (dir / "cyl.vtp").string() + "\" \"" + (dir / "out.vtp").string() + "\"");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(r.output.find("patches 3 lines 2 corners 0") != std::string::npos);
  CHECK(count_lines(dir / "out.lines.vtp") == std::pair<long, long>{2, 96});
  io::Surface_read_options ro;
  ro.label_array = "patch";
  const auto back = io::read_surface(dir / "out.vtp", ro);
  std::set<int> ids;
  auto pm = back.mesh.property_map<F, int>(face_label_property).first;
  for (F f : back.mesh.faces())
    ids.insert(pm[f]);
  CHECK(ids == std::set<int>{0, 1, 2});
  const auto legacy = test::run_vasc("patch \"" + (dir / "cyl.vtp").string() + "\" \"" + (dir / "o2.vtp").string() +
                                     "\" --lines \"" + (dir / "l.vtk").string() + "\" --ridge-angle 180 --no-label-ridges");
  REQUIRE(legacy.exit_code == 0);
  CHECK(legacy.output.find("patches 1 lines 0 corners 0") != std::string::npos);
  CHECK(count_lines(dir / "l.vtk") == std::pair<long, long>{0, 0});
  SECTION("bad input: exit code non-zero, one-line error") {
    CHECK(test::run_vasc("patch \"" + (dir / "missing.vtp").string() + "\" \"" + (dir / "x.vtp").string() + "\"").exit_code != 0);
    const auto bad = test::run_vasc("patch \"" + (dir / "cyl.vtp").string() + "\" \"" + (dir / "x.vtp").string() +
                                    "\" --ridge-angle 200");
    CHECK(bad.exit_code != 0);
    CHECK(bad.output.find("ridge_angle_deg") != std::string::npos);
    CHECK(!std::filesystem::exists(dir / "x.vtp"));
  }
}

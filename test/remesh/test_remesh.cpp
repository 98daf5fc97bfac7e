// Tests of the remesh stage: advancing-front re-triangulation on discrete surface patches (paper 4).
#include "test_support.h"

#include <cgal_vasc/aft/test_surfaces.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/cut/cap_holes.h>
#include <cgal_vasc/cut/cut_surface.h>
#include <cgal_vasc/cut/labels.h>
#include <cgal_vasc/features/features.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/quality/quality.h>
#include <cgal_vasc/remesh/remesh_surface.h>
#include <cgal_vasc/surface/check_surface.h>
#include <cgal_vasc/volume/tetgen_mesher.h>

#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>

#include <CGAL/boost/graph/Euler_operations.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

using namespace cgal_vasc;
using namespace cgal_vasc::remesh;

namespace {

Labelled_surface<Surface_mesh> labelled(Surface_mesh m) {
  Labelled_surface<Surface_mesh> s;
  s.mesh = std::move(m);
  face_labels(s.mesh);
  s.names = {{1, "wall"}, {2, "inlet"}, {3, "outlet_1"}};
  return s;
}

void require_valid(const Surface_mesh& m, bool allow_open = false) {
  const auto rep = surface::check_surface(m);
  INFO(surface::to_text(rep, allow_open));
  REQUIRE(rep.valid(allow_open));
}

// Histogram of edge length / size (issue 8: "report the histograms"), printed by the tests.
std::string ratio_histogram(const std::vector<double>& r) {
  const double edges[] = {0.0, 0.5, 0.7, 0.85, 1.0, 1.15, 1.4, 2.0, 1e300};
  std::ostringstream o;
  for (int b = 0; b + 1 < 9; ++b) {
    std::size_t k = 0;
    for (double x : r)
      if (x >= edges[b] && x < edges[b + 1]) ++k;
    o << "[" << edges[b] << ", " << (b + 2 < 9 ? std::to_string(edges[b + 1]).substr(0, 4) : std::string("inf")) << "): "
      << k << (b + 2 < 9 ? "  " : "");
  }
  return o.str();
}

double share_within(const std::vector<double>& r, double lo, double hi) {
  std::size_t k = 0;
  for (double x : r)
    if (x >= lo && x <= hi) ++k;
  return r.empty() ? 0.0 : double(k) / double(r.size());
}

std::set<int> label_set(const Surface_mesh& m) {
  std::set<int> s;
  auto lab = m.property_map<Surface_mesh::Face_index, int>(face_label_property).first;
  for (auto f : m.faces()) s.insert(lab[f]);
  return s;
}

struct Sphere_distance {
  double max = 0, mean = 0;
};
Sphere_distance sphere_distance(const Surface_mesh& m, double r) {
  Sphere_distance d;
  for (auto v : m.vertices()) {
    const double e = std::abs(std::sqrt((m.point(v) - CGAL::ORIGIN).squared_length()) - r);
    d.max = std::max(d.max, e);
    d.mean += e;
  }
  d.mean /= double(m.number_of_vertices());
  return d;
}

std::vector<Point_3> line_points(const Surface_mesh& m, const std::vector<Surface_mesh::Vertex_index>& vs) {
  std::vector<Point_3> p;
  for (auto v : vs) p.push_back(m.point(v));
  return p;
}

} // namespace

TEST_CASE("remesh: sphere, one patch seeded, quadratic placement closer to the sphere than linear", "[remesh]") {
  const double R = 10.0, h = 1.0;
  const auto input = labelled(aft::make_icosphere(R, 2)); // old edges ~2.7 mm: coarser than the new size
  const auto fs = label_features(input);
  REQUIRE(fs.patch_count == 1);
  REQUIRE(fs.lines.empty());
  Remesh_parameters pq;
  const auto q = remesh_surface(input, fs, uniform_size(h), pq);
  INFO(to_string(q.statistics));
  require_valid(q.surface.mesh);
  CHECK(q.statistics.seeded_patches == 1);
  CHECK(label_set(q.surface.mesh) == std::set<int>{1});
  const auto ratios = edge_size_ratios(q.surface.mesh, uniform_size(h));
  CHECK(share_within(ratios, 0.7, 1.4) >= 0.9);

  Remesh_parameters pl;
  pl.placement = Placement::linear;
  const auto l = remesh_surface(input, fs, uniform_size(h), pl);
  require_valid(l.surface.mesh);
  const auto dq = sphere_distance(q.surface.mesh, R), dl = sphere_distance(l.surface.mesh, R);
  INFO("quadratic: max " << dq.max << " mean " << dq.mean << "; linear: max " << dl.max << " mean " << dl.mean);
  CHECK(dq.mean < 0.5 * dl.mean);
  CHECK(dq.max < dl.max);
  // the old triangles' chord error is ~R (1 - cos(theta/2)); the quadric removes most of it
  CHECK(dq.max < 0.05 * h);
  const auto qq = quality::measure_quality(q.surface.mesh);
  CHECK(qq.min_angle.min > 20.0);
}

TEST_CASE("remesh: capped cylinder, 3 patches, 2 rims kept within 1% of the size", "[remesh]") {
  const double R = 5.0, Lz = 8.0, h = 0.25;
  const auto input = labelled(aft::make_capped_cylinder(R, Lz, 256));
  const auto fs = label_features(input);
  REQUIRE(fs.patch_count == 3);
  REQUIRE(fs.lines.size() == 2);
  {
    // issue 8: at 10 degrees detect_features gives the same 3 patches and 2 rims, and
    // simplify_features leaves them as they are at this size
    features::Feature_parameters fp;
    fp.ridge_angle_deg = 10.0;
    const auto f10 = simplify_features(input, features::detect_features(input, fp), uniform_size(h));
    CHECK(f10.statistics.merged_patches == 0);
    CHECK(f10.features.patch_count == 3);
    CHECK(f10.features.lines.size() == 2);
    CHECK(f10.features.face_patch == fs.face_patch);
  }
  const auto r = remesh_surface(input, fs, uniform_size(h));
  INFO(to_string(r.statistics));
  require_valid(r.surface.mesh);
  CHECK(label_set(r.surface.mesh) == std::set<int>{1, 2, 3});
  CHECK(r.surface.names == input.names);
  REQUIRE(r.lines.size() == 2);
  for (const auto& nl : r.lines) {
    const auto& ol = fs.lines[nl.source_line];
    const double hd = polyline_hausdorff(line_points(input.mesh, ol.vertices), ol.closed,
                                         line_points(r.surface.mesh, nl.vertices), nl.closed);
    INFO("rim Hausdorff " << hd << " mm, size " << h);
    CHECK(hd < 0.01 * h);
  }
  // every rim edge of the new mesh separates two labels: the rims are edges of the new mesh
  const auto ratios = edge_size_ratios(r.surface.mesh, uniform_size(h));
  WARN("capped cylinder, uniform size " << h << ": edge / size histogram " << ratio_histogram(ratios)
                                        << "; share in [0.7, 1.4] " << share_within(ratios, 0.7, 1.4));
  CHECK(share_within(ratios, 0.7, 1.4) >= 0.9);
  const auto qq = quality::measure_quality(r.surface.mesh);
  CHECK(qq.min_angle.min > 15.0);
}

TEST_CASE("remesh: a point-source size field is honoured", "[remesh]") {
  const double R = 10.0;
  const auto input = labelled(aft::make_icosphere(R, 3));
  const Point_3 source(0, 0, R);
  // Löhner-type point source: h0 within r0, growing linearly with the distance beyond it
  const Size_function field = [source](const Point_3& p) {
    const double d = std::sqrt(CGAL::squared_distance(p, source));
    return std::min(2.5, 0.5 + 0.15 * std::max(0.0, d - 2.0));
  };
  const auto fs = label_features(input);
  const auto r = remesh_surface(input, fs, field);
  INFO(to_string(r.statistics));
  require_valid(r.surface.mesh);
  const auto ratios = edge_size_ratios(r.surface.mesh, field);
  WARN("point source: edge / size histogram " << ratio_histogram(ratios) << "; share in [0.7, 1.4] "
                                              << share_within(ratios, 0.7, 1.4));
  CHECK(share_within(ratios, 0.7, 1.4) >= 0.9);
}

TEST_CASE("remesh: bad input throws typed exceptions", "[remesh][bad-input]") {
  auto input = labelled(aft::make_icosphere(5.0, 1));
  const auto fs = label_features(input);
  CHECK_THROWS_AS(remesh_surface(input, fs, uniform_size(0.0)), Invalid_input);
  CHECK_THROWS_AS(remesh_surface(input, fs, uniform_size(-1.0)), Invalid_input);
  CHECK_THROWS_AS(remesh_surface(input, fs, uniform_size(std::nan(""))), Invalid_input);
  CHECK_THROWS_AS(remesh_surface(input, fs, Size_function{}), Invalid_input);
  CHECK_THROWS_AS(remesh_surface(input, fs, uniform_size(1e-5)), Resource_error);
  {
    // features of another mesh
    const auto other = labelled(aft::make_icosphere(5.0, 2));
    CHECK_THROWS_AS(remesh_surface(input, label_features(other), uniform_size(1.0)), Invalid_input);
  }
  {
    // open surface whose border is not a feature line
    auto open = input;
    CGAL::Euler::remove_face(open.mesh.halfedge(*open.mesh.faces().begin()), open.mesh);
    open.mesh.collect_garbage();
    features::Feature_set none;
    none.ridge_edge.assign(open.mesh.number_of_edges(), 0);
    none.corner_vertex.assign(open.mesh.number_of_vertices(), 0);
    none.face_patch.assign(open.mesh.number_of_faces(), 0);
    none.patch_label = {1};
    none.patch_count = 1;
    CHECK_THROWS_AS(remesh_surface(open, none, uniform_size(1.0)), Invalid_input);
    // with its border as a line it is accepted and stays open with the same border
    const auto r = remesh_surface(open, label_features(open), uniform_size(1.0));
    require_valid(r.surface.mesh, true);
  }
  {
    // non-manifold vertex: two triangles sharing one vertex
    Labelled_surface<Surface_mesh> bow;
    auto& m = bow.mesh;
    const auto o = m.add_vertex(Point_3(0, 0, 0));
    const auto a = m.add_vertex(Point_3(1, 0, 0)), b = m.add_vertex(Point_3(0, 1, 0));
    const auto c = m.add_vertex(Point_3(-1, 0, 0)), d = m.add_vertex(Point_3(0, -1, 0));
    m.add_face(o, a, b);
    m.add_face(o, c, d);
    face_labels(m);
    CHECK_THROWS_AS(remesh_surface(bow, label_features(bow), uniform_size(0.5)), Invalid_input);
  }
}

namespace {

struct Quality_row {
  double min_angle = 0, share30 = 0;
};
Quality_row quality_row(const Surface_mesh& m) {
  Quality_row r;
  r.min_angle = 180;
  std::size_t above = 0;
  for (auto f : m.faces()) {
    std::vector<Point_3> p;
    for (auto v : CGAL::vertices_around_face(m.halfedge(f), m)) p.push_back(m.point(v));
    double a = 180;
    for (int i = 0; i < 3; ++i) {
      const Vector_3 u = p[(i + 1) % 3] - p[i], w = p[(i + 2) % 3] - p[i];
      a = std::min(a, std::acos(std::clamp(u * w / std::sqrt(u.squared_length() * w.squared_length()), -1.0, 1.0)) *
                          180.0 / 3.14159265358979323846);
    }
    r.min_angle = std::min(r.min_angle, a);
    if (a > 30.0) ++above;
  }
  r.share30 = double(above) / double(m.number_of_faces());
  return r;
}

/// Remeshes at `h`, checks validity, labels, sizes, and that TetGen meshes the result.
void remesh_real(const Labelled_surface<Surface_mesh>& input, double h, bool compare_isotropic) {
  const auto fs = label_features(input);
  const auto r = remesh_surface(input, fs, uniform_size(h));
  INFO("size " << h << ": " << to_string(r.statistics));
  std::string why;
  const bool ok = valid_like_input(r.surface.mesh, input.mesh, &why);
  INFO(why);
  REQUIRE(ok);
  CHECK(label_set(r.surface.mesh) == label_set(input.mesh));
  CHECK(share_within(edge_size_ratios(r.surface.mesh, uniform_size(h)), 0.7, 1.4) >= 0.9);
  for (const auto& nl : r.lines) {
    const auto& ol = fs.lines[nl.source_line];
    const double hd = polyline_hausdorff(line_points(input.mesh, ol.vertices), ol.closed,
                                         line_points(r.surface.mesh, nl.vertices), nl.closed);
    // a rim of radius R discretised at chords l has the chord error l^2 / (8 R) (doc/remesh.md):
    // the new rim must stay within 1.5 times that, and within 1 % of the size where it allows
    const auto op = line_points(input.mesh, ol.vertices), np = line_points(r.surface.mesh, nl.vertices);
    double perimeter = 0, lmax = 0;
    for (std::size_t i = 0; i < op.size(); ++i) perimeter += std::sqrt(CGAL::squared_distance(op[i], op[(i + 1) % op.size()]));
    for (std::size_t i = 0; i < np.size(); ++i) lmax = std::max(lmax, std::sqrt(CGAL::squared_distance(np[i], np[(i + 1) % np.size()])));
    const double radius = perimeter / (2 * 3.14159265358979323846);
    INFO("rim radius " << radius << " mm, longest chord " << lmax << " mm, Hausdorff " << hd << " mm");
    // measured on the real rims: up to 0.21 h (the cut rims zigzag at the old edge scale, which a
    // chord of size h cannot follow; doc/remesh.md); the 1 % bound holds on the smooth phantom rims
    CHECK(hd < std::max(0.25 * h, 1.5 * lmax * lmax / (8 * radius)));
  }
  const auto ours = quality_row(r.surface.mesh);
  CHECK(ours.min_angle > 25.0);
  if (compare_isotropic) {
    const auto iso = isotropic_reference(input, h);
    const auto ref = quality_row(iso.mesh);
    INFO("ours: min angle " << ours.min_angle << ", > 30 deg " << ours.share30 << "; isotropic_remeshing: "
                            << ref.min_angle << ", " << ref.share30);
    CHECK(ours.min_angle >= ref.min_angle);
    CHECK(ours.share30 >= ref.share30);
  }
  // the volume mesher accepts it (TetGen wants an outward surface)
  Labelled_surface<Surface_mesh> outward = r.surface;
  surface::Check_parameters cp;
  cp.self_intersections = false;
  if (surface::check_surface(outward.mesh, cp).inward_components > 0)
    CGAL::Polygon_mesh_processing::reverse_face_orientations(outward.mesh);
  volume::Tetgen_parameters tp;
  tp.keep_surface = true;
  const auto vm = volume::tetgen_mesh(outward, tp);
  CHECK(vm.tetrahedra.size() > 0);
}

} // namespace

TEST_CASE("remesh fold repair: a fin in a flat fan is collapsed, fixed points never move", "[remesh][fold]") {
  // A hexagonal fan around c (points 1..6, counter-clockwise, normals +z) whose first triangle is
  // split at a point q 0.05 from c but across the side c-p1, inside the neighbour's sector: the
  // triangle (c, p1, q) is flipped (normal -z) and folds against its three neighbours (a fin).
  std::vector<Point_3> pts{{0, 0, 0}};
  for (int i = 0; i < 6; ++i) pts.emplace_back(std::cos(i * M_PI / 3), std::sin(i * M_PI / 3), 0.0);
  pts.emplace_back(0.05 * std::cos(-0.3), 0.05 * std::sin(-0.3), 0.002); // q = 7
  std::vector<std::array<int, 3>> tris{{0, 1, 7}, {7, 1, 2}, {0, 7, 2}};
  for (int i = 1; i < 6; ++i) tris.push_back({0, 1 + i, 1 + (i + 1) % 6});
  auto max_normal_angle = [](const std::vector<Point_3>& P, const std::vector<std::array<int, 3>>& T,
                             const std::vector<char>& alive) {
    double worst = 0;
    for (std::size_t a = 0; a < T.size(); ++a)
      for (std::size_t b = a + 1; b < T.size(); ++b) {
        if (!alive[a] || !alive[b]) continue;
        int shared = 0;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) shared += T[a][i] == T[b][j];
        if (shared != 2) continue;
        const Vector_3 na = CGAL::cross_product(P[T[a][1]] - P[T[a][0]], P[T[a][2]] - P[T[a][0]]);
        const Vector_3 nb = CGAL::cross_product(P[T[b][1]] - P[T[b][0]], P[T[b][2]] - P[T[b][0]]);
        worst = std::max(worst, std::acos(std::clamp(na * nb / std::sqrt(na.squared_length() * nb.squared_length()), -1.0, 1.0)) *
                                    180 / M_PI);
      }
    return worst;
  };
  std::vector<char> alive(tris.size(), 1);
  REQUIRE(max_normal_angle(pts, tris, alive) > 170); // the fin is there
  SECTION("collapsed: no fold left, two triangles fewer, q or c gone, all normals up") {
    std::vector<char> fixed(pts.size(), 0);
    auto t = tris;
    const std::size_t n = detail::collapse_folds(pts, fixed, t, alive, uniform_size(0.3), 30.0, 0.5);
    CHECK(n == 1);
    CHECK(std::count(alive.begin(), alive.end(), 1) == 6);
    CHECK(max_normal_angle(pts, t, alive) < 1e-6);
    std::set<int> used;
    for (std::size_t i = 0; i < t.size(); ++i)
      if (alive[i]) {
        used.insert(t[i].begin(), t[i].end());
        const Vector_3 nn = CGAL::cross_product(pts[t[i][1]] - pts[t[i][0]], pts[t[i][2]] - pts[t[i][0]]);
        CHECK(nn.z() > 0);
      }
    CHECK(used.size() == 7);
  }
  SECTION("c and q fixed (on a line): nothing moves") {
    std::vector<char> fixed(pts.size(), 0);
    fixed[0] = fixed[7] = 1;
    auto t = tris;
    // the other sides of the fin's triangles are long (1 mm) against 0.5 x size 0.3
    CHECK(detail::collapse_folds(pts, fixed, t, alive, uniform_size(0.3), 30.0, 0.5) == 0);
    CHECK(t == tris);
    CHECK(std::count(alive.begin(), alive.end(), 1) == 8);
  }
  SECTION("a side longer than max_edge_rel x size is not collapsed") {
    std::vector<char> fixed(pts.size(), 0);
    auto t = tris;
    CHECK(detail::collapse_folds(pts, fixed, t, alive, uniform_size(0.05), 30.0, 0.5) == 0);
    CHECK(t == tris);
  }
  SECTION("fold_deg 0 turns it off") {
    std::vector<char> fixed(pts.size(), 0);
    auto t = tris;
    CHECK(detail::collapse_folds(pts, fixed, t, alive, uniform_size(0.3), 0.0, 0.5) == 0);
    CHECK(t == tris);
  }
}

TEST_CASE("remesh real data: VMTK aorta, ends cut and capped, at 1.0 and 0.6 mm, beside isotropic_remeshing",
          "[remesh][real-data]") {
  auto s = io::read_surface(test::shared_data("vmtk-aorta-mra/aorta-surface.vtp"));
  cut::cut_vessel_ends(s, 1.0);
  cut::cap_holes(s);
  cut::order_cap_labels(s);
  REQUIRE(label_set(s.mesh).size() >= 4);
  remesh_real(s, 1.0, true);
  remesh_real(s, 0.6, true);
}

TEST_CASE("remesh real data: intracranial PC-MRA (carotid.vtk) surface from vasc run, at 1.0 and 0.6 mm",
          "[remesh][real-data]") {
  test::Temp_dir dir("remesh_icr");
  const auto run = test::run_vasc("run \"" + test::source_file("examples/intracranial-carotid.json").string() +
                                  "\" -o \"" + dir.path().string() + "\" --to cap");
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  const auto s = io::read_surface(dir / "surface_capped.vtp");
  REQUIRE(label_set(s.mesh).size() >= 3);
  remesh_real(s, 1.0, false);
  remesh_real(s, 0.6, false);
  // Regression: with linear placement at 1 mm the wall's front ran over itself (thin vessels) and,
  // after a retreat, threw "the boundary of patch 0 does not form loops" as Invalid_input. The
  // relinking is now a one-to-one matching at each vertex, and a failed patch is rolled back and
  // meshed again (other placement, then a smaller size): the result is valid.
  Remesh_parameters pl;
  pl.placement = Placement::linear;
  const auto r = remesh_surface(s, label_features(s), uniform_size(1.0), pl);
  INFO(to_string(r.statistics));
  std::string why;
  const bool ok = valid_like_input(r.surface.mesh, s.mesh, &why);
  INFO(why);
  CHECK(ok);
  CHECK(label_set(r.surface.mesh) == label_set(s.mesh));
}

TEST_CASE("remesh real data: the wall of examples/vmtk-aorta.json's capped surface at 1.0 mm (the front ran over itself)",
          "[remesh][real-data]") {
  // Regression (issue 8/7): on the capped surface of `vasc run examples/vmtk-aorta.json` (genus 1,
  // one end 0.26 mm across left closed by the cap stage) the wall's front ran over itself at 1 mm
  // with every placement: where the wall turns by 60-70 degrees within one element the side's
  // tangent-plane projection folds, so the front-only tests passed triangles lying over triangles
  // already made; and the front around the thin closed end stalled, its retreats grew until the
  // triangle budget ran out. Now candidates are also tested against the patch's triangles
  // (overlaps_mesh) and small stalled loops are filled as polygons before any retreat.
  test::Temp_dir dir("remesh_aorta_run");
  const auto run = test::run_vasc("run \"" + test::source_file("examples/vmtk-aorta.json").string() + "\" -o \"" +
                                  dir.path().string() + "\" --to cap --quiet");
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  const auto s = io::read_surface(dir / "surface_capped.vtp");
  REQUIRE(label_set(s.mesh).size() >= 4);
  for (const Placement placement : {Placement::quadratic, Placement::linear}) {
    Remesh_parameters p;
    p.placement = placement;
    const auto r = remesh_surface(s, label_features(s), uniform_size(1.0), p);
    INFO((placement == Placement::quadratic ? "quadratic: " : "linear: ") << to_string(r.statistics));
    std::string why;
    const bool ok = valid_like_input(r.surface.mesh, s.mesh, &why);
    INFO(why);
    CHECK(ok);
    CHECK(r.statistics.patch_retries == 0); // the first attempt holds (no fallback hides the failure)
    CHECK(label_set(r.surface.mesh) == label_set(s.mesh));
    CHECK(share_within(edge_size_ratios(r.surface.mesh, uniform_size(1.0)), 0.7, 1.4) >= 0.9);
    // the number of triangles matches the area (no double coverage): area / (sqrt(3)/4 h^2) within 25 %
    const double expected = CGAL::Polygon_mesh_processing::area(s.mesh) / (0.433 * 1.0 * 1.0);
    CHECK(double(r.surface.mesh.number_of_faces()) < 1.25 * expected);
    CHECK(double(r.surface.mesh.number_of_faces()) > 0.75 * expected);
  }
  // Below 180 degrees (issue 8): at 30 degrees detect_features finds tens of patches and hundreds
  // of lines, most inside a patch or around patches a few elements across; simplify_features
  // merges the small ones at the size and drops the lines inside a patch; the result remeshes.
  features::Feature_parameters fp;
  fp.ridge_angle_deg = 30.0;
  const auto raw = features::detect_features(s, fp);
  const auto simple = simplify_features(s, raw, uniform_size(1.0));
  INFO(to_string(simple.statistics));
  CHECK(simple.features.patch_count < raw.patch_count);
  CHECK(simple.features.patch_count > label_features(s).patch_count); // some ridges are kept
  const auto r = remesh_surface(s, simple.features, uniform_size(1.0));
  INFO("ridge angle 30: " << to_string(r.statistics));
  std::string why;
  const bool ok = valid_like_input(r.surface.mesh, s.mesh, &why);
  INFO(why);
  CHECK(ok);
  CHECK(label_set(r.surface.mesh) == label_set(s.mesh));
  CHECK(share_within(edge_size_ratios(r.surface.mesh, uniform_size(1.0)), 0.7, 1.4) >= 0.9);
}

TEST_CASE("vasc remesh: writes a valid labelled surface; bad options exit non-zero", "[remesh][tool]") {
  test::Temp_dir dir("remesh_tool");
  Labelled_surface<Surface_mesh> s = labelled(aft::make_capped_cylinder(3.0, 6.0, 48));
  io::write_surface(dir / "in.vtp", s);
  const auto ok = test::run_vasc("remesh \"" + (dir / "in.vtp").string() + "\" \"" + (dir / "out.vtp").string() +
                                 "\" --size 0.5 --placement linear");
  INFO(ok.output);
  REQUIRE(ok.exit_code == 0);
  const auto out = io::read_surface(dir / "out.vtp");
  require_valid(out.mesh);
  CHECK(label_set(out.mesh) == std::set<int>{1, 2, 3});
  CHECK(test::run_vasc("remesh \"" + (dir / "in.vtp").string() + "\" \"" + (dir / "bad.vtp").string() +
                       "\" --size -1").exit_code != 0);
  CHECK(test::run_vasc("remesh \"" + (dir / "in.vtp").string() + "\" \"" + (dir / "bad.vtp").string() +
                       "\" --size 0.5 --placement cubic").exit_code != 0);
  CHECK(!std::filesystem::exists(dir / "bad.vtp"));
  // --ridge-angle below 180: detect_features, then simplify_features at --size
  const auto ridge = test::run_vasc("remesh \"" + (dir / "in.vtp").string() + "\" \"" + (dir / "r30.vtp").string() +
                                    "\" --size 0.5 --ridge-angle 30 --report");
  INFO(ridge.output);
  REQUIRE(ridge.exit_code == 0);
  CHECK(ridge.output.find("features: ") != std::string::npos);
  const auto r30 = io::read_surface(dir / "r30.vtp");
  require_valid(r30.mesh);
  CHECK(label_set(r30.mesh) == std::set<int>{1, 2, 3});
  CHECK(test::run_vasc("remesh \"" + (dir / "in.vtp").string() + "\" \"" + (dir / "bad.vtp").string() +
                       "\" --size 0.5 --ridge-angle -3").exit_code != 0);
  CHECK(test::run_vasc("remesh \"" + (dir / "in.vtp").string() + "\" \"" + (dir / "bad.vtp").string() +
                       "\" --size 0.5 --fold-repair 95").exit_code != 0);
  CHECK(!std::filesystem::exists(dir / "bad.vtp"));
}

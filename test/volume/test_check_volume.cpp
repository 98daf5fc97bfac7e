// Tests of the volume-mesh validator and quality report on hand-built meshes: good ones pass,
// each kind of defect fails the check that names it.
#include "test_support.h"
#include "fixtures/kuhn_grid.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/volume/bench_volume.h>
#include <cgal_vasc/volume/boundary.h>
#include <cgal_vasc/volume/check_volume_mesh.h>
#include <cgal_vasc/volume/test_surfaces.h>
#include <cgal_vasc/volume/volume_quality.h>

#include <CGAL/Kernel/global_functions.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <sstream>

using namespace cgal_vasc;
using namespace cgal_vasc::volume;

namespace {

/// n^3 cubes of side h (origin `offset`), each split into the 6 Kuhn tetrahedra around its main
/// diagonal; boundary faces labelled 2 on x = min, 3 on x = max, 1 (wall) elsewhere.
Volume_mesh make_box(int n, double h, std::array<double, 3> offset = {0, 0, 0}) {
  Volume_mesh m;
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        m.points.push_back({offset[0] + i * h, offset[1] + j * h, offset[2] + k * h});
  test::add_kuhn_tetrahedra(m, n);
  m.boundary_faces = extract_boundary_faces(m.tetrahedra);
  const double lo = offset[0], hi = offset[0] + n * h;
  for (const auto& f : m.boundary_faces) {
    const double x0 = m.points[f[0]][0], x1 = m.points[f[1]][0], x2 = m.points[f[2]][0];
    m.boundary_labels.push_back(x0 == lo && x1 == lo && x2 == lo ? 2 : (x0 == hi && x1 == hi && x2 == hi ? 3 : 1));
  }
  m.label_names = {{1, "wall"}, {2, "inlet"}, {3, "outlet_1"}};
  return m;
}

std::vector<std::string> failed_checks(const Volume_check_report& r) {
  std::vector<std::string> out;
  for (const auto& c : r.checks)
    if (!c.passed)
      out.push_back(c.name);
  return out;
}

} // namespace

TEST_CASE("check_volume_mesh: a Kuhn-subdivided box passes every check", "[volume]") {
  for (double scale : {1e-8, 1e-3, 1.0, 1e3, 1e8}) {
    INFO("scale " << scale);
    const Volume_mesh m = make_box(3, scale, {7.0 * scale, -3.0 * scale, 11.0 * scale});
    const auto r = check_volume_mesh(m);
    INFO(to_text(r));
    CHECK(r.passed());
    CHECK(r.checks.size() == 9);
    CHECK(r.inverted_tetrahedra == 0);
    CHECK(r.boundary_faces == 6 * 9 * 2);
    CHECK(r.boundary_components == 1);
    CHECK(r.boundary_euler_characteristic == 2);
    CHECK(r.tetrahedra_components == 1);
    CHECK(r.cells_volume == Approx(27.0 * scale * scale * scale).epsilon(1e-12));
    CHECK(r.volume_difference_rel < 1e-12);
    CHECK(r.faces_per_label.at(2) == 18);
    CHECK(r.faces_per_label.at(3) == 18);
    CHECK(r.faces_per_label.at(1) == 72);
  }
}

TEST_CASE("check_volume_mesh: conformity identical, split and approximating", "[volume]") {
  const Volume_mesh fine = make_box(4, 0.5);
  const auto own = boundary_surface(fine);
  const auto coarse = boundary_surface(make_box(1, 2.0));
  REQUIRE(coarse.mesh.number_of_faces() == 12);

  auto identical = check_volume_mesh(fine, own.mesh);
  INFO(to_text(identical));
  CHECK(identical.passed());
  CHECK(identical.conformity == Conformity::identical);
  CHECK(identical.identical_faces == fine.boundary_faces.size());

  Check_volume_parameters need_identical;
  need_identical.conformity = Conformity_requirement::identical;
  auto split = check_volume_mesh(fine, coarse.mesh);
  INFO(to_text(split));
  CHECK(split.passed());
  CHECK(split.conformity == Conformity::split);
  CHECK(split.faces_outside_input == 0);
  CHECK(split.uncovered_input_faces == 0);
  CHECK(split.label_mismatches == 0);
  CHECK_FALSE(check_volume_mesh(fine, coarse.mesh, need_identical).passed("conformity"));

  // Input whose squares are split along the other diagonal: boundary faces straddle coplanar
  // input triangles (what TetGen does when it merges coplanar facets): still "split".
  Surface_mesh mirrored = coarse.mesh;
  for (auto v : mirrored.vertices())
    mirrored.point(v) = Point_3(2.0 - mirrored.point(v).x(), mirrored.point(v).y(), mirrored.point(v).z());
  CGAL::Polygon_mesh_processing::reverse_face_orientations(mirrored);
  {
    auto labels = mirrored.property_map<Surface_mesh::Face_index, int>(face_label_property).first;
    for (auto f : mirrored.faces())
      labels[f] = labels[f] == 2 ? 3 : (labels[f] == 3 ? 2 : labels[f]);
  }
  auto across = check_volume_mesh(fine, mirrored);
  INFO(to_text(across));
  CHECK(across.passed());
  CHECK(across.conformity == Conformity::split);
  CHECK(across.faces_across_input_edges > 0);
  CHECK(across.coverage_difference_rel < 1e-12);

  // Shifted input: not conforming; accepted only as an approximation within the shift.
  Surface_mesh shifted = coarse.mesh;
  for (auto v : shifted.vertices())
    shifted.point(v) = shifted.point(v) + Vector_3(0.0, 0.0, 0.1);
  auto moved = check_volume_mesh(fine, shifted);
  CHECK(moved.conformity == Conformity::approximating);
  CHECK_FALSE(moved.passed("conformity"));
  CHECK(moved.max_distance_to_input == Approx(0.1));
  Check_volume_parameters approx;
  approx.conformity = Conformity_requirement::approximate;
  approx.approximation_tolerance = 0.11;
  CHECK(check_volume_mesh(fine, shifted, approx).passed("conformity"));
  approx.approximation_tolerance = 0.05;
  CHECK_FALSE(check_volume_mesh(fine, shifted, approx).passed("conformity"));

  // A mesh that covers only part of the input: input triangles not covered.
  Volume_mesh half = make_box(2, 0.5); // [0,1]^3 inside the [0,2]^3 input
  auto partial = check_volume_mesh(half, coarse.mesh);
  CHECK(partial.conformity == Conformity::approximating);
  CHECK_FALSE(partial.passed("conformity"));

  // A reversed input surface: every face reversed.
  Surface_mesh reversed = coarse.mesh;
  CGAL::Polygon_mesh_processing::reverse_face_orientations(reversed);
  auto rev = check_volume_mesh(fine, reversed);
  CHECK(rev.reversed_faces == fine.boundary_faces.size());
  CHECK_FALSE(rev.passed("conformity"));
}

TEST_CASE("check_volume_mesh: each defect fails its check", "[volume][bad-input]") {
  const Volume_mesh good = make_box(3, 1.0);
  REQUIRE(check_volume_mesh(good).passed());

  SECTION("an inverted tetrahedron") {
    Volume_mesh m = good;
    std::swap(m.tetrahedra[5][0], m.tetrahedra[5][1]);
    const auto r = check_volume_mesh(m);
    CHECK(r.inverted_tetrahedra == 1);
    CHECK_FALSE(r.passed("orientation"));
    CHECK_FALSE(r.passed("interior_faces"));
    CHECK_FALSE(r.passed());
  }
  SECTION("a zero-volume tetrahedron") {
    Volume_mesh m;
    m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
    m.tetrahedra = {{0, 1, 2, 3}};
    m.boundary_faces = extract_boundary_faces(m.tetrahedra);
    m.boundary_labels.assign(m.boundary_faces.size(), 1);
    const auto r = check_volume_mesh(m);
    CHECK(r.zero_volume_tetrahedra == 1);
    CHECK_FALSE(r.passed("orientation"));
    CHECK_FALSE(r.passed("volume"));
  }
  SECTION("a missing tetrahedron (inside)") {
    Volume_mesh m = good;
    // Cell (1,1,1) of the 3x3x3 box touches no boundary: its tetrahedra are 6*13 .. 6*13+5.
    m.tetrahedra.erase(m.tetrahedra.begin() + 6 * 13);
    const auto r = check_volume_mesh(m);
    CHECK(r.unlisted_boundary_faces == 4);
    CHECK_FALSE(r.passed("boundary_faces"));
    CHECK_FALSE(r.passed("volume"));
    CHECK(r.volume_difference_rel == Approx(1.0 / 6.0 / 27.0));
    CHECK(r.passed("boundary_closed_manifold"));
    CHECK(r.passed("orientation"));
  }
  SECTION("a duplicated boundary face") {
    Volume_mesh m = good;
    m.boundary_faces.push_back(m.boundary_faces[3]);
    m.boundary_labels.push_back(m.boundary_labels[3]);
    const auto r = check_volume_mesh(m);
    CHECK(r.duplicate_listed_faces == 1);
    CHECK_FALSE(r.passed("boundary_faces"));
    CHECK_FALSE(r.passed("boundary_closed_manifold"));
    CHECK(r.non_manifold_boundary_edges == 3);
  }
  SECTION("a face shared by three tetrahedra") {
    Volume_mesh m = good;
    const auto t = m.tetrahedra[6 * 13];
    m.points.push_back({1.5, 1.5, 1.5});
    m.tetrahedra.push_back({t[1], t[2], t[3], std::uint32_t(m.points.size() - 1)});
    const auto r = check_volume_mesh(m);
    CHECK(r.faces_on_more_than_two_tetrahedra >= 1);
    CHECK_FALSE(r.passed("interior_faces"));
  }
  SECTION("a hole in the boundary") {
    Volume_mesh m = good;
    m.boundary_faces.erase(m.boundary_faces.begin() + 7);
    m.boundary_labels.erase(m.boundary_labels.begin() + 7);
    const auto r = check_volume_mesh(m);
    CHECK(r.unlisted_boundary_faces == 1);
    CHECK(r.open_boundary_edges == 3);
    CHECK_FALSE(r.passed("boundary_faces"));
    CHECK_FALSE(r.passed("boundary_closed_manifold"));
    CHECK_FALSE(r.passed("volume"));
  }
  SECTION("an interior face listed as boundary") {
    Volume_mesh m = good;
    const auto t = m.tetrahedra[6 * 13];
    m.boundary_faces.push_back(outward_faces(t)[0]);
    m.boundary_labels.push_back(1);
    const auto r = check_volume_mesh(m);
    CHECK(r.listed_faces_not_on_boundary == 1);
    CHECK_FALSE(r.passed("boundary_faces"));
  }
  SECTION("a boundary face listed inward") {
    Volume_mesh m = good;
    std::swap(m.boundary_faces[2][0], m.boundary_faces[2][1]);
    const auto r = check_volume_mesh(m);
    CHECK(r.inward_listed_faces == 1);
    CHECK_FALSE(r.passed("boundary_outward"));
    CHECK(r.inconsistent_boundary_edges == 3);
    CHECK_FALSE(r.passed("boundary_closed_manifold"));
  }
  SECTION("all boundary faces inward") {
    Volume_mesh m = good;
    for (auto& f : m.boundary_faces)
      std::swap(f[0], f[1]);
    const auto r = check_volume_mesh(m);
    CHECK(r.enclosed_volume < 0.0);
    CHECK_FALSE(r.passed("boundary_outward"));
    CHECK(r.passed("boundary_closed_manifold"));
  }
  SECTION("a face labelled 0, a label without a name, a wrong label array") {
    Volume_mesh m = good;
    m.boundary_labels[4] = 0;
    auto r = check_volume_mesh(m);
    CHECK(r.unlabelled_faces == 1);
    CHECK_FALSE(r.passed("labels"));
    m.boundary_labels[4] = 9;
    r = check_volume_mesh(m);
    CHECK(r.unnamed_label_faces == 1);
    CHECK_FALSE(r.passed("labels"));
    m.boundary_labels.pop_back();
    r = check_volume_mesh(m);
    CHECK_FALSE(r.passed("labels"));
    CHECK_FALSE(r.passed("indices"));
  }
  SECTION("a mislabelled face against the labelled input surface") {
    const auto input = boundary_surface(good);
    Volume_mesh m = good;
    auto it = std::find(m.boundary_labels.begin(), m.boundary_labels.end(), 1);
    REQUIRE(it != m.boundary_labels.end());
    *it = 2; // a wall face called inlet: a valid, named label, but not the input's
    const auto r = check_volume_mesh(m, input.mesh);
    CHECK(r.passed("labels"));
    CHECK(r.label_mismatches == 1);
    CHECK_FALSE(r.passed("conformity"));
    CHECK(r.conformity == Conformity::identical);
  }
  SECTION("unused and duplicate points") {
    Volume_mesh m = good;
    m.points.push_back({100, 100, 100});
    auto r = check_volume_mesh(m);
    CHECK(r.unused_points == 1);
    CHECK_FALSE(r.passed("points"));
    m.points.back() = m.points[5];
    r = check_volume_mesh(m);
    CHECK(r.duplicate_points == 1);
    CHECK_FALSE(r.passed("points"));
  }
  SECTION("out-of-range and repeated indices, non-finite points: no crash, failed report") {
    Volume_mesh m = good;
    m.tetrahedra.push_back({0, 1, 2, 999999});
    m.tetrahedra.push_back({0, 0, 1, 2});
    m.boundary_faces.push_back({0, 999999, 1});
    m.boundary_labels.push_back(1);
    auto r = check_volume_mesh(m);
    CHECK(r.bad_tetrahedra == 2);
    CHECK(r.bad_boundary_faces == 1);
    CHECK_FALSE(r.passed("indices"));
    Volume_mesh n = good;
    n.points[0][1] = std::numeric_limits<double>::quiet_NaN();
    r = check_volume_mesh(n);
    CHECK(r.non_finite_points == 1);
    CHECK_FALSE(r.passed());
    CHECK_FALSE(check_volume_mesh(Volume_mesh{}).passed());
  }
  SECTION("JSON says which check failed") {
    Volume_mesh m = good;
    std::swap(m.tetrahedra[0][2], m.tetrahedra[0][3]);
    const auto j = nlohmann::json::parse(to_json(check_volume_mesh(m)));
    CHECK(j["passed"] == false);
    CHECK(j["checks"]["orientation"]["passed"] == false);
    CHECK(j["checks"]["orientation"]["failures"] == 1);
    CHECK(j["checks"]["points"]["passed"] == true);
    CHECK(j["inverted_tetrahedra"] == 1);
  }
}

TEST_CASE("volume_quality: Kuhn tetrahedra, a sliver at the wall, JSON", "[volume]") {
  const Volume_mesh box = make_box(2, 1.0);
  Volume_quality_parameters prm;
  prm.requested_size = 1.0;
  const auto q = volume_quality(box, prm);
  // A Kuhn tetrahedron has dihedral angles 45, 60 and 90 degrees; radius-edge ratio
  // R / l_min = (sqrt(3) / 2) / 1.
  CHECK(q.min_dihedral == Approx(45.0));
  CHECK(q.max_dihedral == Approx(90.0));
  CHECK(q.max_radius_edge_ratio == Approx(std::sqrt(3.0) / 2.0));
  CHECK(q.slivers == 0);
  CHECK(q.min_edge == Approx(1.0));
  CHECK(q.max_edge == Approx(std::sqrt(3.0)));
  CHECK(q.total_volume == Approx(8.0));
  std::size_t histogram_total = 0;
  for (auto n : q.dihedral_histogram)
    histogram_total += n;
  CHECK(histogram_total == 6 * box.tetrahedra.size());

  // Regular tetrahedron: radius ratio 1, dihedral acos(1/3) = 70.53 degrees.
  Volume_mesh regular;
  regular.points = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  regular.tetrahedra = {{0, 1, 2, 3}};
  if (CGAL::orientation(Point_3(1, 1, 1), Point_3(1, -1, -1), Point_3(-1, 1, -1), Point_3(-1, -1, 1)) ==
      CGAL::NEGATIVE)
    std::swap(regular.tetrahedra[0][0], regular.tetrahedra[0][1]);
  const auto qr = volume_quality(regular);
  CHECK(qr.min_radius_ratio == Approx(1.0));
  CHECK(qr.min_dihedral == Approx(70.528779).epsilon(1e-6));
  CHECK(qr.max_radius_edge_ratio == Approx(std::sqrt(6.0) / 4.0));

  // A sliver: four nearly coplanar points on the wall.
  Volume_mesh sliver;
  sliver.points = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0.01}, {0, 1, 0}};
  sliver.tetrahedra = {{0, 1, 2, 3}};
  auto P = [&](int i) { return Point_3(sliver.points[i][0], sliver.points[i][1], sliver.points[i][2]); };
  if (CGAL::orientation(P(0), P(1), P(2), P(3)) == CGAL::NEGATIVE)
    std::swap(sliver.tetrahedra[0][0], sliver.tetrahedra[0][1]);
  sliver.boundary_faces = extract_boundary_faces(sliver.tetrahedra);
  sliver.boundary_labels = {1, 2, 2, 2};
  const auto qs = volume_quality(sliver);
  CHECK(qs.slivers == 1);
  CHECK(qs.slivers_with_wall_face == 1);
  CHECK(qs.slivers_with_wall_vertex == 1);
  CHECK(qs.min_dihedral < 2.0);
  CHECK(qs.faces_per_label.at(2) == 3);
  const auto j = nlohmann::json::parse(to_json(qs));
  CHECK(j["slivers"]["count"] == 1);
  CHECK(j["faces_per_label"]["1"] == 1);
  CHECK_FALSE(to_text(qs).empty());

  Volume_mesh bad = box;
  bad.tetrahedra[0][0] = 12345;
  CHECK_THROWS_AS(volume_quality(bad), Invalid_input);
}

namespace {
/// A fake mesher for the bench calibration: a Kuhn box with about count(size) tetrahedra.
Volume_mesh box_with_about(double count) {
  const int n = std::max(1, int(std::lround(std::cbrt(count / 6.0))));
  return make_box(n, 10.0 / n);
}
std::size_t occurrences(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t i = s.find(what); i != std::string::npos; i = s.find(what, i + 1))
    ++n;
  return n;
}
} // namespace

TEST_CASE("bench volume: next_bench_size fits the power law and bounds the step", "[volume]") {
  // n = 1000 s^-3: one point suffices (alpha 3).
  CHECK(next_bench_size({{1.0, 1000.0}}, 8000.0) == Approx(0.5));
  // n = 1000 s^-4 through two points below the target: the fitted alpha 4 gives the exact size.
  CHECK(next_bench_size({{1.0, 1000.0}, {0.5, 16000.0}}, 256000.0) == Approx(0.25));
  // n = 1000 s^-2 below the target is read as a floor plus s^-3 (F = 571, C = 428.6: the two
  // laws agree on both points): the size where F + C s^-3 = 16000, short of 0.25 (n = 10.9 K).
  CHECK(next_bench_size({{1.0, 1000.0}, {0.5, 4000.0}}, 16000.0) == Approx(std::cbrt(3000.0 / 7.0 / (16000.0 - 4000.0 + 24000.0 / 7.0))));
  // Above the target a flat slope (a count floor) is alpha 1: from the largest size, 8 x up at most.
  CHECK(next_bench_size({{1.0, 1000.0}, {0.5, 1000.0}}, 100.0) == Approx(8.0));
  // Below the target a flat or falling slope (TetGen's count at coarse sizes) is alpha 3 from
  // the smallest size, not a step past the target.
  CHECK(next_bench_size({{1.0, 32500.0}, {0.6875, 28700.0}}, 100000.0) == Approx(0.6875 * std::cbrt(0.287)));
  // Bracketed: the secant in log-log (here n = 1000 s^-3 exactly) ...
  CHECK(next_bench_size({{1.0, 1000.0}, {0.25, 64000.0}}, 8000.0) == Approx(0.5));
  // ... kept inside the inner 80 % of the bracket in log size ...
  CHECK(next_bench_size({{1.0, 1000.0}, {0.5, 1e6}}, 1001.0) == Approx(0.5 * std::pow(2.0, 0.9)));
  // ... and bisected when not monotone (the smaller size gave fewer tetrahedra).
  CHECK(next_bench_size({{0.5, 1000.0}, {1.0, 64000.0}}, 8000.0) == Approx(std::sqrt(0.5)));
  // Downwards at most max_shrink per step.
  CHECK(next_bench_size({{1.0, 1000.0}}, 1e9, 0.45) == Approx(0.45));
  CHECK(next_bench_size({{1.0, 1000.0}}, 1e9) == Approx(0.3));
  // Iterating on a law with a floor (TetGen-like: boundary triangles and -q fix a minimum)
  // reaches 0.7-1.4 x the target in a few steps where the cube law alone does not.
  auto law = [](double s) { return 20000.0 + 3000.0 / (s * s); };
  std::vector<Volume_bench_point> pts{{1.0, law(1.0)}};
  int steps = 0;
  while (!(pts.back().tetrahedra >= 0.7e5 && pts.back().tetrahedra <= 1.4e5) && steps < 6) {
    const double s = next_bench_size(pts, 1e5);
    pts.push_back({s, law(s)});
    ++steps;
  }
  // (The floor model assumes s^-3 above the floor: on this s^-2 law it needs a third step.)
  CHECK(steps <= 3);
  CHECK(pts.back().tetrahedra >= 0.7e5);
  CHECK(pts.back().tetrahedra <= 1.4e5);
  // Across targets: runs on a count floor (1000 at every size) do not hide the slope measured
  // below the floor's sizes: the fit starts from the smallest size and its size neighbour.
  CHECK(next_bench_size({{0.5, 8000.0}, {1.0, 1000.0}, {2.0, 1000.0}, {4.0, 1000.0}}, 64000.0) == Approx(0.25));
  // The session-5 bug: TetGen's 100 K runs on the capped Y all sat on its floor (~255-266 K at
  // 1-9.5 mm) and the 1.5 M runs fitted on the last two of them ended at 0.38 x. With a law
  // 250 K + 5000 s^-3 and those points, the target is reached within 3 runs.
  {
    auto floor_law = [](double s) { return 250000.0 + 5000.0 / (s * s * s); };
    std::vector<Volume_bench_point> fp{{1.0, floor_law(1.0)}, {1.3659, floor_law(1.3659)},
                                       {3.6378, floor_law(3.6378)}, {9.5068, floor_law(9.5068)}};
    int runs = 0;
    while (!(fp.back().tetrahedra >= 0.7 * 1.5e6 && fp.back().tetrahedra <= 1.4 * 1.5e6) && runs < 6) {
      const double s = next_bench_size(fp, 1.5e6);
      fp.push_back({s, floor_law(s)});
      ++runs;
      CHECK(fp.back().tetrahedra <= 1.4 * 1.5e6); // never past the target on the way
    }
    CHECK(runs <= 3);
    CHECK(fp.back().tetrahedra >= 0.7 * 1.5e6);
  }
  CHECK_THROWS_AS(next_bench_size({}, 10.0), Invalid_input);
  CHECK_THROWS_AS(next_bench_size({{0.0, 10.0}}, 10.0), Invalid_input);
  CHECK_THROWS_AS(next_bench_size({{1.0, 10.0}}, -1.0), Invalid_input);
  CHECK(bench_voxel_size(1000.0, 1000000, 1.0) == Approx(0.1));
  CHECK(bench_voxel_size(1000.0, 10, 1.0) == Approx(1.0));
}

TEST_CASE("bench volume: calibration reaches the target, carries over, reports a floor", "[volume]") {
  Volume_bench_case c;
  c.name = "box";
  c.surface = make_capped_cylinder(2.0, 20.0, 16);
  c.nominal_size = 1.0;
  const Volume_bench_mesher floor_law{"floor law", [](const Volume_bench_case&, double s) {
                                        return box_with_about(4000.0 + 600.0 / (s * s));
                                      }};
  const Volume_bench_mesher constant{"constant", [](const Volume_bench_case&, double) { return box_with_about(60000.0); }};
  Volume_bench_options o;
  o.targets = {15000, 60000};
  const auto rows = run_volume_bench({c}, {floor_law, constant}, o);
  REQUIRE(rows.size() == 4);
  for (const auto& r : rows) {
    INFO(r.target << " " << r.mesher << ": " << r.calibration << " " << r.error);
    REQUIRE(r.ok);
    CHECK(r.peak_rss_bytes > 0);
    CHECK(occurrences(r.calibration, " [m]") >= 1);
    CHECK(occurrences(r.calibration, " [m]") <= 3);
  }
  // floor law: both targets reached; the second target starts from the first's points (no pilot).
  CHECK(rows[0].within_tolerance);
  CHECK(rows[2].within_tolerance);
  CHECK(occurrences(rows[2].calibration, ";") + 1 == occurrences(rows[2].calibration, " [m]"));
  // constant: 60000 is 4 x 15000, never within: a count floor, found after two measured runs
  // (sizes 1.59 and 6.35 mm, both 60000) instead of spending the third; at 60000 it is within.
  CHECK_FALSE(rows[1].within_tolerance);
  CHECK(rows[1].count_floor);
  CHECK(occurrences(rows[1].calibration, " [m]") == 2);
  CHECK(rows[1].calibration.find("count floor") != std::string::npos);
  CHECK_FALSE(rows[0].count_floor);
  CHECK_FALSE(rows[3].count_floor);
  CHECK(rows[3].within_tolerance);
  CHECK(rows[3].mesher == "constant");
  CHECK(rows[3].target == 60000);
  std::ostringstream out;
  print_volume_bench(out, rows);
  CHECK(out.str().find("(off target, count floor)") != std::string::npos);
  // run_if leaves out (target, case, mesher) triples: "constant" at 60000 only.
  o.run_if = [](std::size_t target, const Volume_bench_case&, const Volume_bench_mesher& m) {
    return m.name != "constant" || target == 60000;
  };
  const auto filtered = run_volume_bench({c}, {floor_law, constant}, o);
  REQUIRE(filtered.size() == 3);
  CHECK(filtered[0].mesher == "floor law");
  CHECK(filtered[1].mesher == "floor law");
  CHECK(filtered[2].mesher == "constant");
  CHECK(filtered[2].target == 60000);
  o.targets = {50};
  CHECK_THROWS_AS(run_volume_bench({c}, {constant}, o), Invalid_input);
}

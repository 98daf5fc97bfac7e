// Tests of the cut stage: geodesic distance, cuts (geodesic contour, plane + box, automatic
// ends), planar caps and boundary labels, on phantoms with known axes and radii.
#include "test_support.h"

#include "cut/cut_phantoms.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/cut/cap_holes.h>
#include <cgal_vasc/cut/cut_surface.h>
#include <cgal_vasc/cut/geodesic_distance.h>
#include <cgal_vasc/cut/labels.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/phantom/phantom.h>
#include <cgal_vasc/surface/check_surface.h>

#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>
#include <map>
#include <set>

using namespace cgal_vasc;
using namespace cgal_vasc::cut;
using cgal_vasc::test::Vessel_segment;

namespace {

using V = Surface_mesh::Vertex_index;
using F = Surface_mesh::Face_index;

/// Closed, 2-manifold, outward, no self-intersection (exact predicates), no degenerate face.
void check_valid_closed(const Surface_mesh& m) {
  const auto report = surface::check_surface(m);
  INFO(surface::to_text(report));
  CHECK(report.valid());
}

double angle_deg(const Vector_3& a, const Vector_3& b) {
  const double c = std::abs(a * b) / std::sqrt(a.squared_length() * b.squared_length());
  return std::acos(std::min(1.0, c)) * 180.0 / M_PI;
}

double bbox_size(const Surface_mesh& m) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (V v : m.vertices())
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], m.point(v)[k]);
      hi[k] = std::max(hi[k], m.point(v)[k]);
    }
  return std::sqrt(CGAL::square(hi[0] - lo[0]) + CGAL::square(hi[1] - lo[1]) + CGAL::square(hi[2] - lo[2]));
}

struct Cap_geometry {
  double area = 0, planarity = 0;
  Vector_3 normal{0, 0, 0};
  Point_3 centroid;
  std::size_t rim_on_wall = 0;
};

/// Per label != wall: area, plane fit (normal from the faces, max vertex distance from the plane).
std::map<int, Cap_geometry> caps_of(const Labelled_surface<Surface_mesh>& s) {
  std::map<int, Cap_geometry> out;
  for (const auto& li : label_infos(s)) {
    if (li.id == wall_label)
      continue;
    Cap_geometry g;
    g.area = li.area;
    g.normal = Vector_3(li.normal[0], li.normal[1], li.normal[2]);
    g.centroid = Point_3(li.centroid[0], li.centroid[1], li.centroid[2]);
    out[li.id] = g;
  }
  auto labels = s.mesh.property_map<F, int>(face_label_property).first;
  for (F f : s.mesh.faces()) {
    auto it = out.find(labels[f]);
    if (it == out.end())
      continue;
    for (V v : s.mesh.vertices_around_face(s.mesh.halfedge(f)))
      it->second.planarity = std::max(it->second.planarity, std::abs((s.mesh.point(v) - it->second.centroid) * it->second.normal));
  }
  return out;
}

std::set<int> label_set(const Labelled_surface<Surface_mesh>& s) {
  std::set<int> out;
  auto labels = s.mesh.property_map<F, int>(face_label_property).first;
  for (F f : s.mesh.faces())
    out.insert(labels[f]);
  return out;
}

/// A point on the wall of segment `s`, at distance `from_end` from its end b along the axis.
Point_3 wall_point(const Vessel_segment& s, double from_end) {
  const Vector_3 ax = s.axis();
  const Vector_3 perp = std::abs(ax.y()) < 0.9 ? CGAL::cross_product(ax, Vector_3(0, 1, 0)) : CGAL::cross_product(ax, Vector_3(1, 0, 0));
  return s.b - from_end * ax + s.r * perp / std::sqrt(perp.squared_length());
}

const std::vector<Vessel_segment>& y_phantom() {
  static const auto segs = test::y_segments(14.0, 14.0, 2.0, 1.6, 35.0);
  return segs;
}
const Surface_mesh& y_mesh() {
  static const Surface_mesh m = test::capsule_union(y_phantom(), 0.25);
  return m;
}

/// The checks of "Done means" on a capped Y: one wall, three caps, planar, normal along the axis,
/// area of the analytic cross-section, closed manifold outward and free of self-intersections.
void check_capped_y(const Labelled_surface<Surface_mesh>& s, double max_angle_deg) {
  const double size = bbox_size(s.mesh);
  CHECK(label_set(s) == std::set<int>{1, 2, 3, 4});
  const auto caps = caps_of(s);
  REQUIRE(caps.size() == 3);
  for (const auto& [id, g] : caps) {
    // which vessel: the one whose end is nearest to the cap centroid
    const Vessel_segment* best = nullptr;
    double bd = 1e300;
    for (const auto& seg : y_phantom()) {
      const double d = CGAL::squared_distance(seg.b, g.centroid);
      if (d < bd) {
        bd = d;
        best = &seg;
      }
    }
    INFO("cap " << id << " area " << g.area << " vs " << M_PI * best->r * best->r << ", planarity " << g.planarity
                << ", normal angle " << angle_deg(g.normal, best->axis()) << " deg");
    CHECK(g.planarity < 1e-9 * size);
    CHECK(angle_deg(g.normal, best->axis()) < max_angle_deg);
    CHECK(g.area == Approx(M_PI * best->r * best->r).epsilon(0.02));
    // outward: the cap normal points away from the vessel body (towards the removed end)
    CHECK(g.normal * best->axis() > 0);
  }
  check_valid_closed(s.mesh);
}

} // namespace

TEST_CASE("geodesic distance: heat method vs the exact geodesic of a cylinder", "[cut]") {
  const double r = 3.0;
  Surface_mesh tube = test::open_tube(r, 0, 30, 48, 60);
  const V src(0); // (r, 0, 0) on the first ring
  for (Heat_variant variant : {Heat_variant::intrinsic_delaunay, Heat_variant::direct}) {
    const auto d = geodesic_distance(tube, {src}, Geodesic_params{variant});
    REQUIRE(d.size() == tube.num_vertices());
    CHECK(d[src] == 0.0);
    double max_rel = 0;
    for (V v : tube.vertices()) {
      const Point_3& p = tube.point(v);
      double dth = std::abs(std::atan2(p.y(), p.x()));
      const double exact = std::hypot(r * dth, p.z());
      if (exact > 5.0)
        max_rel = std::max(max_rel, std::abs(d[v] - exact) / exact);
    }
    INFO("variant " << int(variant) << " max relative error " << max_rel);
    CHECK(max_rel < 0.05);
  }
}

TEST_CASE("geodesic distance: unreachable components are +infinity, written as -1", "[cut]") {
  Surface_mesh two = test::open_tube(1.0, 0, 5, 12, 5);
  const auto n0 = two.number_of_vertices();
  Surface_mesh other = test::open_tube(1.0, 10, 15, 12, 5);
  two.join(other);
  const auto d = geodesic_distance(two, {V(0)});
  CHECK(std::isfinite(d[std::size_t(n0) - 1]));
  CHECK(std::isinf(d[n0]));
  const auto field = to_point_field(d);
  CHECK(field[n0] == -1.0);
  CHECK(field[0] == 0.0);
  CHECK_THROWS_AS(geodesic_distance(two, {}), Invalid_input);
  CHECK_THROWS_AS(geodesic_distance(two, {V(999999)}), Invalid_input);
}

TEST_CASE("cap: an open tube gets two planar caps, closed, of the analytic volume", "[cut]") {
  const double r = 2.0, L = 12.0;
  Labelled_surface<Surface_mesh> s;
  s.mesh = test::open_tube(r, 0, L, 40, 24);
  auto stats = cap_holes(s);
  CHECK(stats.capped == 2);
  for (const auto& loop : stats.loops) {
    CHECK(loop.outcome == Cap_outcome::capped);
    CHECK(loop.rim_snapped);
    CHECK(loop.min_angle_deg > 20.0);
    CHECK(loop.interior_vertices > 0);
  }
  order_cap_labels(s);
  CHECK(label_set(s) == std::set<int>{1, 2, 3});
  CHECK(s.names.at(2) == "inlet");
  CHECK(s.names.at(3) == "outlet_1");
  check_valid_closed(s.mesh);
  // the 40-gon inscribed in the circle
  const double polygon_area = 0.5 * 40 * r * r * std::sin(2 * M_PI / 40);
  CHECK(test::enclosed_volume(s.mesh) == Approx(M_PI * r * r * L).epsilon(0.01));
  for (const auto& [id, g] : caps_of(s)) {
    CHECK(g.area == Approx(polygon_area).epsilon(1e-9));
    CHECK(g.planarity < 1e-12);
    CHECK(angle_deg(g.normal, Vector_3(0, 0, 1)) < 1e-9);
  }
}

TEST_CASE("plane + box cut: only the branch inside the box is cut, then capped", "[cut]") {
  Labelled_surface<Surface_mesh> s;
  s.mesh = y_mesh();
  const auto& segs = y_phantom();
  // The plane z = 9 crosses both branches; the box holds only the branch with x > 0.
  Cut_plane plane{Point_3(0, 0, 9.0), Vector_3(0, 0, 1)};
  Box box{{0.5, -5, 5}, {20, 5, 13}};
  const auto faces_before = s.mesh.number_of_faces();
  auto r = cut_by_plane(s, plane, box);
  CHECK(r.loops_cut == 1);
  CHECK(r.faces_removed > 0);
  CHECK(s.mesh.number_of_faces() < faces_before);
  // the other branch (x < 0) still reaches its tip
  double min_x_top = 0, max_z_pos = -1e300;
  for (V v : s.mesh.vertices()) {
    const Point_3& p = s.mesh.point(v);
    if (p.x() < 0)
      min_x_top = std::max(min_x_top, p.z());
    else if (p.x() > 0.5)
      max_z_pos = std::max(max_z_pos, p.z());
  }
  CHECK(min_x_top > segs[2].b.z());
  CHECK(max_z_pos <= 9.0 + 1e-12);
  auto stats = cap_holes(s);
  CHECK(stats.capped == 1);
  check_valid_closed(s.mesh);
}

TEST_CASE("geodesic cut: a Y cut at its three ends gives one wall and three planar caps", "[cut]") {
  Labelled_surface<Surface_mesh> s;
  s.mesh = y_mesh();
  const auto& segs = y_phantom();
  std::vector<double> angles;
  for (const auto& seg : segs) {
    const Point_3 at = wall_point(seg, 3.0 * seg.r + seg.r); // 1.5 diameters from the tip's start
    auto r = cut_by_geodesic_contour(s, at, std::nullopt);
    angles.push_back(angle_deg(r.plane.normal, seg.axis()));
    INFO("contour level " << r.level << ", " << r.contour_components << " level-set pieces, angle " << angles.back()
         << ", axis ratio " << r.axis_eigen_ratio << ", from elements " << r.normal_from_elements << ", rms "
         << r.contour_plane_rms << ", faces " << r.contour_faces);
    CHECK(r.loops_cut == 1);
    CHECK(r.faces_removed > 0);
    CHECK(angles.back() < 5.0);
  }
  cap_holes(s);
  order_cap_labels(s);
  check_capped_y(s, 5.0);
  // the inlet is the largest cap: the trunk (radius 2 vs 1.6)
  const auto infos = label_infos(s);
  CHECK(infos[1].name == "inlet");
  CHECK(infos[1].centroid[2] < 0);
}

TEST_CASE("geodesic cut: explicit source, and a source on the wrong side is refused", "[cut]") {
  Labelled_surface<Surface_mesh> s;
  s.mesh = y_mesh();
  const auto& segs = y_phantom();
  const Point_3 at = wall_point(segs[1], 4 * segs[1].r);
  // Source at the tip of the same branch: the part beyond the contour is the body of the Y,
  // which holds the other two tips; allowed (it is the user's choice) and it keeps the tip.
  Labelled_surface<Surface_mesh> copy = s;
  auto r = cut_by_geodesic_contour(copy, at, segs[0].b);
  CHECK(r.loops_cut == 1);
  CHECK(angle_deg(r.plane.normal, segs[1].axis()) < 5.0);
  CHECK_THROWS_AS(cut_by_geodesic_contour(s, Point_3(500, 500, 500), std::nullopt), Invalid_input);
}

TEST_CASE("auto-ends: a closed Y has three tips, each cut at N diameters and capped", "[cut]") {
  Labelled_surface<Surface_mesh> s;
  s.mesh = y_mesh();
  const auto tips = geodesic_extremities(s.mesh);
  CHECK(tips.size() == 3);
  auto stats = cut_vessel_ends(s, 1.5);
  CHECK(stats.cut == 3);
  for (const auto& e : stats.ends) {
    CHECK_FALSE(e.open_loop);
    // diameter estimate within 10% of one of the two analytic diameters
    const bool ok = std::abs(e.diameter - 4.0) < 0.4 || std::abs(e.diameter - 3.2) < 0.32;
    INFO("estimated diameter " << e.diameter);
    CHECK(ok);
  }
  cap_holes(s);
  order_cap_labels(s);
  check_capped_y(s, 5.0);
}

TEST_CASE("auto-ends: an open tube is cut at N diameters from each open loop", "[cut]") {
  Labelled_surface<Surface_mesh> s;
  s.mesh = test::open_tube(1.0, 0, 20, 32, 64);
  auto stats = cut_vessel_ends(s, 2.0);
  CHECK(stats.cut == 2);
  double zmin = 1e300, zmax = -1e300;
  for (V v : s.mesh.vertices()) {
    zmin = std::min(zmin, s.mesh.point(v).z());
    zmax = std::max(zmax, s.mesh.point(v).z());
  }
  CHECK(zmin == Approx(4.0).margin(0.3));
  CHECK(zmax == Approx(16.0).margin(0.3));
  cap_holes(s);
  check_valid_closed(s.mesh);
  CHECK_THROWS_AS(cut_vessel_ends(s, 0.0), Invalid_input);
}

TEST_CASE("cut near a node (Fig. 9): vertices near the plane are snapped, no sliver is created", "[cut]") {
  Labelled_surface<Surface_mesh> s;
  s.mesh = test::open_tube(1.0, 0, 10, 24, 20); // rings every 0.5 mm
  // a plane 1e-6 mm above ring 10 (z = 5): the ring is merged into the cut
  auto r = cut_by_plane(s, Cut_plane{Point_3(0, 0, 5.0 + 1e-6), Vector_3(0, 0, 1)}, Box{{-2, -2, -1}, {2, 2, 11}});
  CHECK(r.vertices_snapped == 24);
  CHECK(r.vertices_created == 0);
  // a slanted plane: every created vertex is at least snap_fraction * edge from the old ones
  Labelled_surface<Surface_mesh> t;
  t.mesh = test::open_tube(1.0, 0, 10, 24, 20);
  const std::vector<Point_3> before(t.mesh.points().begin(), t.mesh.points().end());
  auto r2 = cut_by_plane(t, Cut_plane{Point_3(0, 0, 5.1), Vector_3(0.3, 0.1, 1)}, Box{{-2, -2, -1}, {2, 2, 11}});
  CHECK(r2.vertices_created > 0);
  std::set<Point_3> old(before.begin(), before.end());
  double min_gap = 1e300;
  for (V v : t.mesh.vertices()) {
    if (old.count(t.mesh.point(v)))
      continue;
    for (V w : t.mesh.vertices_around_target(t.mesh.halfedge(v)))
      min_gap = std::min(min_gap, std::sqrt(CGAL::squared_distance(t.mesh.point(v), t.mesh.point(w))));
  }
  CHECK(min_gap > 0.1 * 0.26 * 0.5);
  cap_holes(t);
  check_valid_closed(t.mesh);
}

TEST_CASE("cut: bad input is refused and leaves the surface untouched", "[cut][bad-input]") {
  Labelled_surface<Surface_mesh> s;
  s.mesh = test::open_tube(1.0, 0, 10, 24, 20);
  const auto nf = s.mesh.number_of_faces();
  CHECK_THROWS_AS(cut_by_plane(s, Cut_plane{Point_3(0, 0, 5), Vector_3(0, 0, 0)}, Box{{-2, -2, -1}, {2, 2, 11}}), Invalid_input);
  CHECK_THROWS_AS(cut_by_plane(s, Cut_plane{Point_3(0, 0, 50), Vector_3(0, 0, 1)}, Box{{-2, -2, -1}, {2, 2, 11}}), Invalid_input);
  CHECK_THROWS_AS(cut_by_plane(s, Cut_plane{Point_3(0, 0, 5), Vector_3(0, 0, 1)}, Box{{2, 2, 2}, {-2, -2, -2}}), Invalid_input);
  // a box holding only half of the loop: the cut cannot separate anything
  CHECK_THROWS_AS(cut_by_plane(s, Cut_plane{Point_3(0, 0, 5.2), Vector_3(0, 0, 1)}, Box{{0.2, -2, -1}, {2, 2, 11}}),
                  Algorithm_failure);
  CHECK(s.mesh.number_of_faces() == nf);
  Labelled_surface<Surface_mesh> empty;
  CHECK_THROWS_AS(cut_by_geodesic_contour(empty, Point_3(0, 0, 0), std::nullopt), Invalid_input);
  CHECK_THROWS_AS(cap_holes(s, Cap_params{1e-6, -1.0}), Invalid_input);
}

TEST_CASE("cut: the same result at scale 1e-3 and 1e3", "[cut]") {
  for (double scale : {1e-3, 1e3}) {
    Labelled_surface<Surface_mesh> s;
    s.mesh = test::open_tube(1.0 * scale, 0, 20 * scale, 32, 64);
    auto stats = cut_vessel_ends(s, 2.0);
    CHECK(stats.cut == 2);
    cap_holes(s);
    order_cap_labels(s);
    check_valid_closed(s.mesh);
    for (const auto& [id, g] : caps_of(s)) {
      CHECK(g.planarity < 1e-9 * 20 * scale);
      CHECK(g.area == Approx(M_PI * scale * scale).epsilon(0.02));
    }
  }
}

TEST_CASE("labels: stable numbering, renaming and the JSON sidecar round trip", "[cut]") {
  Labelled_surface<Surface_mesh> s;
  s.mesh = test::open_tube(2.0, 0, 12, 40, 24);
  cap_holes(s);
  // two caps of equal area: the tie is broken by the centroid (z = 0 first)
  order_cap_labels(s);
  auto infos = label_infos(s);
  REQUIRE(infos.size() == 3);
  CHECK(infos[0].name == "wall");
  CHECK(infos[1].centroid[2] == Approx(0).margin(1e-9));
  CHECK(infos[2].centroid[2] == Approx(12));
  CHECK(infos[1].equivalent_diameter == Approx(2 * std::sqrt(infos[1].area / M_PI)));
  // permuting the ids gives the same numbering again
  auto labels = face_labels(s.mesh);
  for (F f : s.mesh.faces())
    if (labels[f] != wall_label)
      labels[f] = labels[f] == 2 ? 17 : 9;
  order_cap_labels(s);
  auto again = label_infos(s);
  CHECK(again[1].centroid == infos[1].centroid);
  // a chosen inlet
  order_cap_labels(s, Label_order_params{3});
  CHECK(label_infos(s)[1].centroid[2] == Approx(12));
  CHECK_THROWS_AS(order_cap_labels(s, Label_order_params{1}), Invalid_input);
  rename_label(s, 3, "iliac");
  CHECK(s.names.at(3) == "iliac");
  CHECK_THROWS_AS(rename_label(s, 42, "x"), Invalid_input);
  CHECK_THROWS_AS(rename_label(s, 2, "iliac"), Invalid_input);
  test::Temp_dir dir("cut");
  const auto side = label_sidecar_path(dir / "a.vtp");
  CHECK(side.filename() == "a.vtp.labels.json");
  write_label_sidecar(side, s, "a.vtp");
  const auto back = read_label_sidecar(side);
  const auto now = label_infos(s);
  REQUIRE(back.size() == now.size());
  for (std::size_t i = 0; i < now.size(); ++i) {
    CHECK(back[i].id == now[i].id);
    CHECK(back[i].name == now[i].name);
    CHECK(back[i].area == Approx(now[i].area));
    CHECK(back[i].faces == now[i].faces);
    CHECK(back[i].normal == now[i].normal);
  }
}

TEST_CASE("labels: a malformed sidecar is refused with the file and field named", "[cut][bad-input]") {
  test::Temp_dir dir("cut");
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  CHECK_THROWS_AS(read_label_sidecar(dir / "missing.json"), Io_error);
  CHECK_THROWS_AS(read_label_sidecar(write("a.json", "{not json")), Format_error);
  CHECK_THROWS_AS(read_label_sidecar(write("b.json", "{\"format\":\"other\",\"labels\":[]}")), Format_error);
  CHECK_THROWS_AS(read_label_sidecar(write("c.json", "{\"format\":\"cgal_vasc.labels\",\"labels\":[{\"id\":1}]}")),
                  Format_error);
  try {
    read_label_sidecar(write("d.json", "{\"format\":\"cgal_vasc.labels\",\"labels\":[{\"id\":\"x\"}]}"));
    FAIL("no exception");
  } catch (const Format_error& e) {
    CHECK(std::string(e.what()).find("d.json") != std::string::npos);
    CHECK(std::string(e.what()).find("labels[0]") != std::string::npos);
  }
}

TEST_CASE("geodesic cut: the carotid Y phantom cut near its three ends, against its analytic end axes", "[cut]") {
  phantom::Y_bifurcation y;
  const auto bx = y.bounds();
  const Point_3 c(y.parameters().bifurcation[0], y.parameters().bifurcation[1], y.parameters().bifurcation[2]);
  double R = 0;
  for (int k = 0; k < 3; ++k)
    R = std::max({R, std::abs(bx.min[k] - c[k]), std::abs(bx.max[k] - c[k])});
  Labelled_surface<Surface_mesh> s;
  s.mesh = test::mesh_implicit([&](const Point_3& p) { return y.signed_distance({p.x(), p.y(), p.z()}); }, c,
                               R * 1.8, 0.5);
  const double size = bbox_size(s.mesh);
  const auto branches = y.branches();
  REQUIRE(branches.size() == 3);
  // the open ends: the common carotid's start (inlet), the internal and external carotids' ends
  const std::vector<phantom::Vessel_end> ends{branches[0].start, branches[1].end, branches[2].end};
  for (const auto& e : ends) {
    const Vector_3 dir(e.direction[0], e.direction[1], e.direction[2]);
    const Vector_3 perp = std::abs(dir.y()) < 0.9 ? CGAL::cross_product(dir, Vector_3(0, 1, 0)) : CGAL::cross_product(dir, Vector_3(1, 0, 0));
    // a click on the wall, three diameters in from the flat end
    const Point_3 at = Point_3(e.point[0], e.point[1], e.point[2]) - 6.0 * e.radius * dir +
                       e.radius * perp / std::sqrt(perp.squared_length());
    auto r = cut_by_geodesic_contour(s, at, std::nullopt);
    INFO(e.name << ": normal angle " << angle_deg(r.plane.normal, dir) << " deg");
    CHECK(angle_deg(r.plane.normal, dir) < 5.0);
    CHECK(r.plane.normal * dir > 0);
  }
  cap_holes(s);
  order_cap_labels(s);
  CHECK(label_set(s) == std::set<int>{1, 2, 3, 4});
  const auto caps = caps_of(s);
  for (const auto& [id, g] : caps) {
    const phantom::Vessel_end* best = nullptr;
    double bd = 1e300;
    for (const auto& e : ends) {
      const double d = CGAL::squared_distance(Point_3(e.point[0], e.point[1], e.point[2]), g.centroid);
      if (d < bd) {
        bd = d;
        best = &e;
      }
    }
    const Vector_3 dir(best->direction[0], best->direction[1], best->direction[2]);
    INFO("cap " << id << " (" << best->name << ") area " << g.area << " vs " << M_PI * best->radius * best->radius
                << ", angle " << angle_deg(g.normal, dir) << ", planarity " << g.planarity);
    CHECK(g.planarity < 1e-9 * size);
    CHECK(angle_deg(g.normal, dir) < 5.0);
    CHECK(g.area == Approx(M_PI * best->radius * best->radius).epsilon(0.02));
  }
  CHECK(s.names.at(2) == "inlet");
  check_valid_closed(s.mesh);
}

TEST_CASE("real data: VMTK aorta surface, every end cut at one diameter and capped", "[cut][real-data]") {
  Labelled_surface<Surface_mesh> s;
  s.mesh = test::read_cgal_surface(test::shared_data("vmtk-aorta-mra/aorta-surface.stl").string());
  REQUIRE(s.mesh.number_of_faces() > 10000);
  const auto before = surface::check_surface(s.mesh, surface::Check_parameters{false, true});
  INFO("input: " << surface::to_text(before, true));
  auto stats = cut_vessel_ends(s, 1.0);
  INFO("ends " << stats.ends.size() << ", cut " << stats.cut << ", too short " << stats.branch_too_short
               << ", not separating " << stats.not_separating << ", overlapping " << stats.overlaps_previous);
  CHECK(stats.cut >= 3);
  auto caps = cap_holes(s);
  CHECK(caps.capped == stats.cut);
  order_cap_labels(s);
  check_valid_closed(s.mesh);
  // one label per opening, planar caps
  CHECK(label_set(s).size() == 1 + stats.cut);
  const double size = bbox_size(s.mesh);
  for (const auto& [id, g] : caps_of(s)) {
    INFO("cap " << id << " area " << g.area << " planarity " << g.planarity);
    CHECK(g.planarity < 1e-9 * size);
  }
}

// ------------------------------------------------------------------------------------------ tools
namespace {
nlohmann::json labels_json(const std::string& surface) {
  const auto r = test::run_vasc("labels \"" + surface + "\" --json");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return nlohmann::json::parse(r.output);
}
} // namespace

TEST_CASE("tools: vasc cut, cap and labels on the Y phantom", "[cut][tool]") {
  test::Temp_dir dir("cut_tool");
  Labelled_surface<Surface_mesh> s;
  s.mesh = y_mesh();
  io::write_surface(dir / "y.off", s);
  const auto& segs = y_phantom();
  auto fmt = [](const Point_3& p) {
    std::ostringstream o;
    o.precision(17);
    o << p.x() << "," << p.y() << "," << p.z();
    return o.str();
  };
  std::string in = (dir / "y.off").string();
  for (int i = 0; i < 3; ++i) {
    const std::string out = (dir / ("cut" + std::to_string(i) + ".vtp")).string();
    const auto r = test::run_vasc("cut \"" + in + "\" \"" + out + "\" --at " + fmt(wall_point(segs[i], 4 * segs[i].r)) +
                                  (i == 0 ? " --distance-field \"" + (dir / "d.vtp").string() + "\"" : std::string()));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    in = out;
  }
  CHECK(std::filesystem::exists(dir / "d.vtp"));
  const auto d = io::read_surface(dir / "d.vtp");
  CHECK(d.mesh.number_of_vertices() == s.mesh.number_of_vertices());
  const std::string capped = (dir / "capped.vtp").string();
  auto r = test::run_vasc("cap \"" + in + "\" \"" + capped + "\"");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(r.output.find("inlet") != std::string::npos);
  auto j = labels_json(capped);
  REQUIRE(j["labels"].size() == 4);
  CHECK(j["labels"][0]["name"] == "wall");
  CHECK(j["labels"][1]["name"] == "inlet");
  CHECK(j["labels"][1]["centroid"][2].get<double>() < 0); // the trunk: largest cap
  CHECK(j["labels"][3]["name"] == "outlet_2");
  // the surface read back holds the same labels
  const auto back = io::read_surface(capped);
  CHECK(label_set(back) == std::set<int>{1, 2, 3, 4});
  check_valid_closed(back.mesh);
  // rename, then the sidecar has the new name
  r = test::run_vasc("labels \"" + capped + "\" --rename 3=ica");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(read_label_sidecar(label_sidecar_path(capped))[2].name == "ica");
  // a chosen inlet
  r = test::run_vasc("cap \"" + in + "\" \"" + (dir / "capped2.vtp").string() + "\" --inlet 4");
  REQUIRE(r.exit_code == 0);
  // plane + box and auto-ends
  r = test::run_vasc("cut \"" + (dir / "y.off").string() + "\" \"" + (dir / "p.vtp").string() +
                     "\" --plane 0,0,9,0,0,1 --box 0.5,-5,5,20,5,13");
  INFO(r.output);
  CHECK(r.exit_code == 0);
  r = test::run_vasc("cut \"" + (dir / "y.off").string() + "\" \"" + (dir / "a.vtp").string() + "\" --auto-ends 1.5");
  INFO(r.output);
  CHECK(r.exit_code == 0);
  r = test::run_vasc("geodesic \"" + (dir / "y.off").string() + "\" \"" + (dir / "g.vtp").string() + "\" --source 0,0,-14");
  CHECK(r.exit_code == 0);
}

TEST_CASE("tools: bad arguments give a one-line error and exit 1", "[cut][tool][bad-input]") {
  test::Temp_dir dir("cut_tool");
  Labelled_surface<Surface_mesh> s;
  s.mesh = test::open_tube(1.0, 0, 10, 24, 20);
  io::write_surface(dir / "t.off", s);
  const std::string in = (dir / "t.off").string(), out = (dir / "o.vtp").string();
  CHECK(test::run_vasc("cut \"" + in + "\" \"" + out + "\"").exit_code == 1);
  CHECK(test::run_vasc("cut \"" + in + "\" \"" + out + "\" --plane 1,2,3").exit_code == 1);
  CHECK(test::run_vasc("cut \"" + in + "\" \"" + out + "\" --plane 0,0,5,0,0,0").exit_code == 1);
  CHECK(test::run_vasc("cut \"" + in + "\" \"" + out + "\" --auto-ends -1").exit_code == 1);
  {
    const auto r = test::run_vasc("cut \"" + in + "\" \"" + out + "\" --auto-ends 1 --min-diameter-edges -2");
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("minimum end diameter"));
  }
  CHECK(test::run_vasc("cut \"" + in + "\" \"" + out + "\" --at 100,100,100").exit_code == 1);
  CHECK(test::run_vasc("cap \"" + in + "\" \"" + out + "\" --inlet 99").exit_code == 1);
  CHECK(test::run_vasc("cap \"" + in + "\" \"" + out + "\" --inlet x").exit_code == 1);
  CHECK(test::run_vasc("labels \"" + in + "\" --rename 7=x").exit_code == 1);
  CHECK(test::run_vasc("labels \"" + in + "\" --rename nonsense").exit_code == 1);
  CHECK(test::run_vasc("cap \"" + (dir / "missing.off").string() + "\" \"" + out + "\"").exit_code == 1);
  CHECK_FALSE(std::filesystem::exists(out));
}

TEST_CASE("tools: vasc cap refuses to close a sheet into an invalid shell, and a defective input", "[cut][tool][bad-input]") {
  // The corpus run found `vasc cap` writing zero-volume / inward "closed" surfaces from open sheets
  // (CGAL's plane.off, quad.off, triangle.off): the output is now checked with exact predicates.
  test::Temp_dir dir("cut_tool_sheet");
  const std::string out = (dir / "c.vtp").string();
  for (const auto& [name, text] :
       {std::pair<std::string, std::string>{"triangle.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"},
        {"quad.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n"}}) {
    INFO(name);
    std::ofstream(dir / name) << text;
    const auto r = test::run_vasc("cap \"" + (dir / name).string() + "\" \"" + out + "\"");
    INFO(r.output);
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains(name) && Catch::Contains("invalid closed surface"));
    CHECK_FALSE(std::filesystem::exists(out));
  }
  // an open tube crossing itself: refused before capping, naming the input
  Labelled_surface<Surface_mesh> s;
  s.mesh = test::open_tube(1.0, 0, 10, 24, 20);
  Labelled_surface<Surface_mesh> t;
  t.mesh = test::open_tube(1.0, 0, 10, 24, 20);
  for (auto v : t.mesh.vertices()) {
    const auto& p = t.mesh.point(v);
    t.mesh.point(v) = Point_3(p.z() - 5, p.y(), p.x() + 5); // the same tube turned across the first
  }
  s.mesh.join(t.mesh);
  io::write_surface(dir / "crossing.off", s);
  const auto r = test::run_vasc("cap \"" + (dir / "crossing.off").string() + "\" \"" + out + "\"");
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains("self-intersecting"));
  CHECK_FALSE(std::filesystem::exists(out));
}

TEST_CASE("tools: SimVascular demo.vtp keeps its five face ids through vasc read, write and read", "[cut][tool][real-data]") {
  test::Temp_dir dir("cut_tool");
  const auto demo = test::shared_data("simvascular-demo/demo.vtp").string();
  const auto before = labels_json(demo);
  REQUIRE(before["labels"].size() == 5);
  // vasc geodesic reads the surface and writes it back with its labels (and a point field)
  const std::string out = (dir / "demo_out.vtp").string();
  const auto r = test::run_vasc("geodesic \"" + demo + "\" \"" + out + "\" --source 0,0,0");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto after = labels_json(out);
  REQUIRE(after["labels"].size() == 5);
  for (std::size_t i = 0; i < 5; ++i) {
    CHECK(after["labels"][i]["id"] == before["labels"][i]["id"]);
    CHECK(after["labels"][i]["faces"] == before["labels"][i]["faces"]);
    CHECK(after["labels"][i]["area"].get<double>() == Approx(before["labels"][i]["area"].get<double>()));
  }
  // the ids are the five of the file: 1..5
  for (std::size_t i = 0; i < 5; ++i)
    CHECK(before["labels"][i]["id"] == int(i) + 1);
}

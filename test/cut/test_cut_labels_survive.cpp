// "Labels survive" (issue 5): smoothing and improvement after capping keep every face's label,
// keep caps planar and rims on their cap plane. Needs the smooth and improve stages: the test is
// compiled as soon as their headers are on main (until then this translation unit is empty).
#if __has_include(<cgal_vasc/smooth/smooth_surface.h>) && __has_include(<cgal_vasc/improve/improve_surface.h>)
#include "test_support.h"

#include "cut/cut_phantoms.h"
#include "fixtures/real_data.h"

#include <cgal_vasc/cut/cap_holes.h>
#include <cgal_vasc/cut/cut_surface.h>
#include <cgal_vasc/cut/labels.h>
#include <cgal_vasc/improve/improve_surface.h>
#include <cgal_vasc/smooth/smooth_surface.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/segment/segment.h>
#include <cgal_vasc/surface/check_surface.h>
#include <cgal_vasc/surface/tessellate_direct.h>
#include <cgal_vasc/surface/topology.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <iostream>

#include <fstream>
#include <map>
#include <set>
#include <sstream>

using namespace cgal_vasc;

namespace {
/// The capsule-union Y phantom cut by geodesic contours 4 radii from its three tips and capped.
/// `phantom`: the uncut surface (built here when empty).
Labelled_surface<Surface_mesh> capped_y(const Surface_mesh& phantom = Surface_mesh()) {
  const auto segs = test::y_segments(14.0, 14.0, 2.0, 1.6, 35.0);
  Labelled_surface<Surface_mesh> s;
  s.mesh = phantom.is_empty() ? test::capsule_union(segs, 0.25) : phantom;
  for (const auto& seg : segs) {
    const Vector_3 ax = seg.axis();
    const Vector_3 perp = CGAL::cross_product(ax, Vector_3(0, 1, 0));
    (void)cut::cut_by_geodesic_contour(s, seg.b - 4 * seg.r * ax + seg.r * perp / std::sqrt(perp.squared_length()),
                                       std::nullopt);
  }
  cut::cap_holes(s);
  cut::order_cap_labels(s);
  return s;
}
} // namespace

TEST_CASE("cut and cap give the same surface bit for bit when run again in the same process", "[cut][determinism]") {
  // Three geodesic cuts (heat method, contour extraction, snapping) and the caps (constrained
  // Delaunay refinement) of one surface, three times in one process with other allocations in
  // between: the same points, in the same order, and the same faces each time. (The surface is
  // built once: CGAL's Surface_mesher behind the phantom is the part that is not reproducible in
  // one process, test/cut/cut_phantoms.cpp.)
  const Surface_mesh phantom = test::capsule_union(test::y_segments(14.0, 14.0, 2.0, 1.6, 35.0), 0.25);
  auto fingerprint = [](Labelled_surface<Surface_mesh> s) {
    const auto labels = face_labels(s.mesh);
    std::vector<double> out;
    for (auto v : s.mesh.vertices()) {
      const Point_3& p = s.mesh.point(v);
      out.insert(out.end(), {p.x(), p.y(), p.z()});
    }
    for (auto f : s.mesh.faces()) {
      for (auto v : CGAL::vertices_around_face(s.mesh.halfedge(f), s.mesh)) out.push_back(double(v.idx()));
      out.push_back(double(labels[f]));
    }
    return out;
  };
  const auto first = fingerprint(capped_y(phantom));
  REQUIRE(first.size() > 10000);
  for (int run = 1; run < 3; ++run) {
    std::vector<std::vector<char>> noise; // other allocations between the runs move every later block
    for (int k = 0; k < 50 * run; ++k) noise.emplace_back(777 * (k + 1));
    const auto again = fingerprint(capped_y(phantom));
    REQUIRE(again.size() == first.size());
    CHECK(std::memcmp(again.data(), first.data(), first.size() * sizeof(double)) == 0);
  }
  // The phantom builder returns its surface in the address-independent order (a fixed point of it).
  const Surface_mesh reordered = test::canonical_order(phantom);
  CHECK(std::equal(reordered.points().begin(), reordered.points().end(), phantom.points().begin()));
}

TEST_CASE("labels survive smoothing and improvement after capping", "[cut][smooth][improve]") {
  using F = Surface_mesh::Face_index;
  using V = Surface_mesh::Vertex_index;
  auto s = capped_y();
  const auto before = cut::label_infos(s);
  REQUIRE(before.size() == 4);
  double size = 0;
  {
    const auto bb = CGAL::bbox_3(s.mesh.points().begin(), s.mesh.points().end());
    size = std::sqrt(CGAL::square(bb.xmax() - bb.xmin()) + CGAL::square(bb.ymax() - bb.ymin()) +
                     CGAL::square(bb.zmax() - bb.zmin()));
  }
  std::map<int, std::pair<Point_3, Vector_3>> planes;
  for (const auto& l : before)
    if (l.id != wall_label)
      planes[l.id] = {Point_3(l.centroid[0], l.centroid[1], l.centroid[2]), Vector_3(l.normal[0], l.normal[1], l.normal[2])};

  (void)smooth::smooth_surface(s.mesh);
  (void)improve::improve_surface(s.mesh);
  if (s.mesh.has_garbage())
    s.mesh.collect_garbage();

  const auto report = surface::check_surface(s.mesh);
  INFO(surface::to_text(report));
  CHECK(report.valid());
  const auto after = cut::label_infos(s);
  REQUIRE(after.size() == before.size());
  auto labels = s.mesh.property_map<F, int>(face_label_property).first;
  std::set<V> rim;
  for (F f : s.mesh.faces()) {
    const int id = labels[f];
    if (id == wall_label) {
      // a wall face never lies inside a cap's disc: its centroid is off every cap plane
      const auto c = CGAL::centroid(s.mesh.point(s.mesh.source(s.mesh.halfedge(f))), s.mesh.point(s.mesh.target(s.mesh.halfedge(f))),
                                    s.mesh.point(s.mesh.target(s.mesh.next(s.mesh.halfedge(f)))));
      for (const auto& [cid, pl] : planes)
        if (std::abs((c - pl.first) * pl.second) < 1e-9 * size)
          CHECK(std::sqrt(CGAL::squared_distance(c, pl.first)) > 2.5); // farther than any cap radius
      continue;
    }
    REQUIRE(planes.count(id) == 1);
    for (V v : s.mesh.vertices_around_face(s.mesh.halfedge(f))) {
      const auto& pl = planes[id];
      const double dist = std::abs((s.mesh.point(v) - pl.first) * pl.second);
      INFO("cap " << id << " vertex " << std::size_t(v) << " off its plane by " << dist);
      CHECK(dist < 1e-9 * size); // caps stay planar, rims stay on the cap plane
    }
  }
  for (std::size_t i = 0; i < before.size(); ++i) {
    CHECK(after[i].id == before[i].id);
    CHECK(after[i].name == before[i].name);
    if (after[i].id != wall_label) {
      CHECK(after[i].area == Approx(before[i].area).epsilon(0.01));
      const Vector_3 a(after[i].normal[0], after[i].normal[1], after[i].normal[2]), b(before[i].normal[0], before[i].normal[1], before[i].normal[2]);
      CHECK(a * b > std::cos(1e-6));
    }
  }
}

TEST_CASE("labels survive vasc smooth and vasc improve after capping (.vtp arrays, .stl solids, sidecar)", "[cut][smooth][improve][tool]") {
  using F = Surface_mesh::Face_index;
  auto s = capped_y();
  cut::rename_label(s, 3, "left_branch"); // a user's name must survive too
  const auto before = cut::label_infos(s);
  REQUIRE(before.size() == 4);
  { // In the CI run of 2026-12-15 the crotch of this capped Y folded under the raw lambda|mu scheme
    // (`vasc smooth` wrote 5 self-intersecting pairs; the phantom was then clock-seeded, now seed 0,
    // which does not fold): whatever the raw scheme does, the guarded result is valid.
    Surface_mesh raw = s.mesh, guarded = s.mesh;
    smooth::Smoothing_parameters p;
    p.keep_valid = false;
    (void)smooth::smooth_surface(raw, p);
    const auto rr = surface::check_surface(raw);
    WARN("capped Y, raw lambda|mu: " << rr.self_intersecting_pairs << " self-intersecting pairs");
    const auto st = smooth::smooth_surface(guarded);
    const auto rg = surface::check_surface(guarded);
    INFO(surface::to_text(rg) << "\n" << smooth::to_string(st));
    CHECK(rg.valid());
    CHECK(st.guard.new_pairs == rr.self_intersecting_pairs);
  }
  test::Temp_dir dir("labels_survive_tools");
  const auto capped = dir / "capped.vtp";
  cut::write_labelled_surface(capped, s, true);
  REQUIRE(std::filesystem::exists(cut::label_sidecar_path(capped)));
  auto r = test::run_vasc("smooth \"" + capped.string() + "\" \"" + (dir / "smooth.vtp").string() + "\"");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r = test::run_vasc("improve \"" + (dir / "smooth.vtp").string() + "\" \"" + (dir / "improved.vtp").string() + "\"");
  REQUIRE(r.exit_code == 0);
  r = test::run_vasc("smooth \"" + (dir / "improved.vtp").string() + "\" \"" + (dir / "again.stl").string() + "\"");
  REQUIRE(r.exit_code == 0);
  {
    std::ifstream in(dir / "improved.vtp", std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    CHECK(text.str().find("Name=\"CellEntityIds\"") != std::string::npos);
  }
  for (const auto* name : {"smooth.vtp", "improved.vtp", "again.stl"}) {
    const auto path = dir / name;
    INFO(path);
    REQUIRE(std::filesystem::exists(cut::label_sidecar_path(path)));
    const auto side = cut::read_label_sidecar(cut::label_sidecar_path(path));
    const auto back = cut::read_labelled_surface(path);
    const auto after = cut::label_infos(back);
    REQUIRE(after.size() == before.size());
    REQUIRE(side.size() == before.size());
    double size = 0;
    {
      const auto bb = CGAL::bbox_3(back.mesh.points().begin(), back.mesh.points().end());
      size = std::sqrt(CGAL::square(bb.xmax() - bb.xmin()) + CGAL::square(bb.ymax() - bb.ymin()) +
                       CGAL::square(bb.zmax() - bb.zmin()));
    }
    for (std::size_t i = 0; i < before.size(); ++i) {
      CHECK(after[i].id == before[i].id);
      CHECK(after[i].name == before[i].name);
      CHECK(side[i].id == before[i].id);
      CHECK(side[i].name == before[i].name);
      // the sidecar is computed from the double coordinates before writing; STL stores floats
      CHECK(side[i].area == Approx(after[i].area).epsilon(std::string(name) == "again.stl" ? 1e-5 : 1e-9));
      if (before[i].id == wall_label)
        continue;
      CHECK(after[i].area == Approx(before[i].area).epsilon(0.02));
      const Vector_3 nb(before[i].normal[0], before[i].normal[1], before[i].normal[2]);
      const Point_3 cb(before[i].centroid[0], before[i].centroid[1], before[i].centroid[2]);
      auto labels = back.mesh.property_map<F, int>(face_label_property).first;
      double worst = 0;
      for (F f : back.mesh.faces())
        if (labels[f] == before[i].id)
          for (auto v : back.mesh.vertices_around_face(back.mesh.halfedge(f)))
            worst = std::max(worst, std::abs((back.mesh.point(v) - cb) * nb));
      // caps stay on their plane (STL stores float coordinates: 1e-6 relative)
      CHECK(worst < (std::string(name) == "again.stl" ? 1e-6 : 1e-9) * size);
    }
    const auto report = surface::check_surface(back.mesh);
    INFO(surface::to_text(report));
    CHECK(report.valid());
  }
}

TEST_CASE("real data: aorta.mha segmented, tessellated, smoothed, improved, every end cut and capped, labelled", "[cut][smooth][improve][real-data]") {
  using F = Surface_mesh::Face_index;
  const auto t0 = std::chrono::steady_clock::now();
  auto s = test::segmented_vmtk_aorta(); // segment stage (doc/image.md), direct tessellation
  (void)smooth::smooth_surface(s.mesh);
  (void)improve::improve_surface(s.mesh);
  if (s.mesh.has_garbage())
    s.mesh.collect_garbage();
  {
    const auto r = surface::check_surface(s.mesh);
    INFO("smoothed + improved: " << surface::to_text(r));
    REQUIRE(r.valid());
  }
  const Surface_mesh wall = s.mesh; // the closed vessel before cutting, for the vessel directions
  const double n_diameters = 1.0;
  const auto ends = cut::cut_vessel_ends(s, n_diameters);
  INFO("ends " << ends.ends.size() << ", cut " << ends.cut << ", too short " << ends.branch_too_short
               << ", not separating " << ends.not_separating << ", overlapping " << ends.overlaps_previous);
  CHECK(ends.cut >= 3); // aorta, two iliac arteries at least (renal stubs may be too short)
  const auto caps = cut::cap_holes(s);
  CHECK(caps.capped == ends.cut);
  cut::order_cap_labels(s);
  const auto r = surface::check_surface(s.mesh);
  INFO(surface::to_text(r));
  CHECK(r.valid());
  const auto infos = cut::label_infos(s);
  CHECK(infos.size() == 1 + ends.cut); // one label per opening
  CHECK(infos.front().id == wall_label);
  CHECK(infos.front().name == "wall");
  if (infos.size() > 1)
    CHECK(infos[1].name == "inlet");
  // cut plane vs vessel direction: the direction is the line from the cap centroid to the centroid
  // of the (uncut, smoothed) wall vertices between 1 and 2 cap diameters from it on the kept side
  double size = 0;
  {
    const auto bb = CGAL::bbox_3(s.mesh.points().begin(), s.mesh.points().end());
    size = std::sqrt(CGAL::square(bb.xmax() - bb.xmin()) + CGAL::square(bb.ymax() - bb.ymin()) +
                     CGAL::square(bb.zmax() - bb.zmin()));
  }
  auto labels = s.mesh.property_map<F, int>(face_label_property).first;
  std::vector<double> angles;
  for (const auto& l : infos) {
    if (l.id == wall_label)
      continue;
    const Point_3 c(l.centroid[0], l.centroid[1], l.centroid[2]);
    const Vector_3 n(l.normal[0], l.normal[1], l.normal[2]); // outward: away from the kept vessel
    double worst = 0;
    for (F f : s.mesh.faces())
      if (labels[f] == l.id)
        for (auto v : s.mesh.vertices_around_face(s.mesh.halfedge(f)))
          worst = std::max(worst, std::abs((s.mesh.point(v) - c) * n));
    CHECK(worst < 1e-9 * size); // planar cap
    const double D = l.equivalent_diameter;
    // no cap of a voxel spike: every cap is at least as wide as the tip bound (2 mean edge lengths;
    // with no bound this chain gave a 0.15 mm outlet of 4 triangles)
    CHECK(ends.min_tip_diameter > 0);
    CHECK(D >= 0.8 * ends.min_tip_diameter); // the end's estimate and the cap's area differ a little
    Vector_3 sum(0, 0, 0);
    std::size_t count = 0;
    for (auto v : wall.vertices()) {
      const Vector_3 d = wall.point(v) - c;
      const double len = std::sqrt(d.squared_length());
      if (len >= D && len <= 2 * D && d * n < 0) {
        sum = sum + d;
        ++count;
      }
    }
    REQUIRE(count > 0);
    const Vector_3 axis = sum / std::sqrt(sum.squared_length());
    const double angle = std::acos(std::min(1.0, std::abs(axis * n))) * 180.0 / 3.14159265358979323846;
    angles.push_back(angle);
    std::cout << "aorta.mha chain: cap " << l.id << " (" << l.name << ") diameter " << D << " mm, area " << l.area
              << " mm^2, planarity " << worst << " mm, angle between cut normal and vessel direction " << angle
              << " deg\n";
  }
  REQUIRE(!angles.empty());
  std::sort(angles.begin(), angles.end());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "aorta.mha chain: " << angles.size() << " caps, cut-plane angle to the vessel direction median "
            << angles[angles.size() / 2] << " deg, max " << angles.back() << " deg; " << s.mesh.number_of_faces()
            << " faces; " << seconds << " s\n";
  CHECK(angles[angles.size() / 2] < 15.0);
}
#endif

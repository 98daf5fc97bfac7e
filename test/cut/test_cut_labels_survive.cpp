// "Labels survive" (issue 5): smoothing and improvement after capping keep every face's label,
// keep caps planar and rims on their cap plane. Needs the smooth and improve stages: the test is
// compiled as soon as their headers are on main (until then this translation unit is empty).
#if __has_include(<cgal_vasc/smooth/smooth_surface.h>) && __has_include(<cgal_vasc/improve/improve_surface.h>)
#include "test_support.h"

#include "cut/cut_phantoms.h"

#include <cgal_vasc/cut/cap_holes.h>
#include <cgal_vasc/cut/cut_surface.h>
#include <cgal_vasc/cut/labels.h>
#include <cgal_vasc/improve/improve_surface.h>
#include <cgal_vasc/smooth/smooth_surface.h>
#include <cgal_vasc/surface/check_surface.h>

#include <map>
#include <set>

using namespace cgal_vasc;

TEST_CASE("labels survive smoothing and improvement after capping", "[cut][smooth][improve]") {
  using F = Surface_mesh::Face_index;
  using V = Surface_mesh::Vertex_index;
  const auto segs = test::y_segments(14.0, 14.0, 2.0, 1.6, 35.0);
  Labelled_surface<Surface_mesh> s;
  s.mesh = test::capsule_union(segs, 0.25);
  for (const auto& seg : segs) {
    const Vector_3 ax = seg.axis();
    const Vector_3 perp = CGAL::cross_product(ax, Vector_3(0, 1, 0));
    (void)cut::cut_by_geodesic_contour(s, seg.b - 4 * seg.r * ax + seg.r * perp / std::sqrt(perp.squared_length()),
                                       std::nullopt);
  }
  cut::cap_holes(s);
  cut::order_cap_labels(s);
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
#endif

// Procedural phantoms of the cut tests (the heavy CGAL instantiations live here, once).
#include "cut/cut_phantoms.h"

#include <CGAL/Complex_2_in_triangulation_3.h>
#include <CGAL/IO/facets_in_complex_2_to_triangle_mesh.h>
#include <CGAL/Implicit_surface_3.h>
#include <CGAL/Polygon_mesh_processing/IO/polygon_mesh_io.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Surface_mesh_default_triangulation_3.h>
#include <CGAL/Random.h>
#include <CGAL/make_surface_mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace cgal_vasc::test {

namespace PMP = CGAL::Polygon_mesh_processing;

Surface_mesh open_tube(double r, double z0, double z1, int n_theta, int n_z) {
  Surface_mesh m;
  std::vector<std::vector<Surface_mesh::Vertex_index>> ring(n_z + 1);
  for (int j = 0; j <= n_z; ++j)
    for (int i = 0; i < n_theta; ++i) {
      const double t = 2 * M_PI * (i + 0.5 * (j % 2)) / n_theta;
      ring[j].push_back(m.add_vertex(Point_3(r * std::cos(t), r * std::sin(t), z0 + (z1 - z0) * j / n_z)));
    }
  for (int j = 0; j < n_z; ++j)
    for (int i = 0; i < n_theta; ++i) {
      const int i1 = (i + 1) % n_theta;
      auto a = ring[j][i], b = ring[j][i1], c = ring[j + 1][i1], d = ring[j + 1][i];
      if (j % 2 == 0) { // upper ring shifted by half a step: split so that triangles are near-equilateral
        m.add_face(a, b, d);
        m.add_face(b, c, d);
      } else {
        m.add_face(a, b, c);
        m.add_face(a, c, d);
      }
    }
  return m;
}

// The same surface with its vertices sorted by coordinates and its faces by their vertex triples
// (each rotated to start at its smallest index): the order no longer depends on memory addresses.
// CGAL's Surface_mesher keeps its facets in handle-ordered sets and the complex is read out in the
// triangulation's memory order, so two calls in one process gave the same points with faces in a
// different order (and the heat method's sums, hence the geodesic cuts, differed in the last
// bits); the first call in a process can also give other points (refinement ties broken by
// address): a test that needs one surface twice must build it once and copy it.
Surface_mesh canonical_order(const Surface_mesh& m) {
  using V = Surface_mesh::Vertex_index;
  std::vector<V> vs(m.vertices().begin(), m.vertices().end());
  auto xyz = [&](V v) { return std::array<double, 3>{m.point(v).x(), m.point(v).y(), m.point(v).z()}; };
  std::sort(vs.begin(), vs.end(), [&](V a, V b) { return xyz(a) < xyz(b); });
  std::vector<std::uint32_t> rank(m.num_vertices());
  for (std::size_t i = 0; i < vs.size(); ++i) rank[vs[i].idx()] = static_cast<std::uint32_t>(i);
  std::vector<std::array<std::uint32_t, 3>> faces;
  for (auto f : m.faces()) {
    std::array<std::uint32_t, 3> t{};
    int k = 0;
    for (V v : CGAL::vertices_around_face(m.halfedge(f), m)) t[k++] = rank[v.idx()];
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    faces.push_back(t);
  }
  std::sort(faces.begin(), faces.end());
  Surface_mesh out;
  for (V v : vs) out.add_vertex(m.point(v));
  for (const auto& t : faces)
    if (out.add_face(V(t[0]), V(t[1]), V(t[2])) == Surface_mesh::null_face())
      throw std::runtime_error("canonical_order: the surface is not a 2-manifold");
  return out;
}

namespace {
using Tr = CGAL::Surface_mesh_default_triangulation_3;
using C2t3 = CGAL::Complex_2_in_triangulation_3<Tr>;
using GT = Tr::Geom_traits;

struct Implicit {
  const std::function<double(const Point_3&)>* f;
  GT::FT operator()(const GT::Point_3& p) const { return (*f)(Point_3(p.x(), p.y(), p.z())); }
};

struct Capsules {
  std::vector<Vessel_segment> segs;
  GT::FT operator()(const GT::Point_3& p) const {
    double best = 1e300;
    for (const auto& s : segs) {
      const double ax = s.b.x() - s.a.x(), ay = s.b.y() - s.a.y(), az = s.b.z() - s.a.z();
      const double px = p.x() - s.a.x(), py = p.y() - s.a.y(), pz = p.z() - s.a.z();
      const double t = std::clamp((ax * px + ay * py + az * pz) / (ax * ax + ay * ay + az * az), 0.0, 1.0);
      const double dx = px - t * ax, dy = py - t * ay, dz = pz - t * az;
      best = std::min(best, std::sqrt(dx * dx + dy * dy + dz * dz) - s.r);
    }
    return best;
  }
};

// CGAL's Surface_mesher on the implicit function `f` (negative inside) within `bound`: facet angle
// 25 deg, radius `edge`, distance edge/20; outward oriented.
template <class F>
Surface_mesh mesh_oracle(const F& f, const GT::Sphere_3& bound, double edge) {
  Tr tr;
  C2t3 c2t3(tr);
  CGAL::Implicit_surface_3<GT, F> surface(f, bound, 1e-6);
  CGAL::Surface_mesh_default_criteria_3<Tr> criteria(25.0, edge, edge * 0.05);
  // The oracle's initial points come from CGAL's default random generator, seeded from the clock:
  // a fixed seed makes the phantom the same in every run (it was not: the capped Y folded in one
  // run and not in the next).
  CGAL::get_default_random() = CGAL::Random(0);
  CGAL::make_surface_mesh(c2t3, surface, criteria, CGAL::Manifold_tag());
  Surface_mesh m;
  CGAL::facets_in_complex_2_to_triangle_mesh(c2t3, m);
  if (!PMP::is_outward_oriented(m))
    PMP::reverse_face_orientations(m);
  return canonical_order(m);
}
} // namespace

Surface_mesh mesh_implicit(const std::function<double(const Point_3&)>& f, const Point_3& centre, double radius,
                           double edge) {
  return mesh_oracle(Implicit{&f}, GT::Sphere_3(GT::Point_3(centre.x(), centre.y(), centre.z()), radius * radius), edge);
}

Surface_mesh capsule_union(const std::vector<Vessel_segment>& segments, double edge) {
  Capsules f{segments};
  // bounding sphere centred at the first segment's start (inside the union)
  const GT::Point_3 c(segments[0].a.x(), segments[0].a.y(), segments[0].a.z());
  double R = 0;
  for (const auto& s : segments)
    R = std::max({R, std::sqrt(CGAL::squared_distance(s.a, segments[0].a)) + s.r,
                  std::sqrt(CGAL::squared_distance(s.b, segments[0].a)) + s.r});
  R *= 1.2;
  return mesh_oracle(f, GT::Sphere_3(c, R * R), edge);
}

std::vector<Vessel_segment> y_segments(double trunk_length, double branch_length, double r_trunk, double r_branch,
                                       double angle_deg) {
  const double a = angle_deg * M_PI / 180;
  const Point_3 o(0, 0, 0);
  return {Vessel_segment{o, Point_3(0, 0, -trunk_length), r_trunk},
          Vessel_segment{o, Point_3(branch_length * std::sin(a), 0, branch_length * std::cos(a)), r_branch},
          Vessel_segment{o, Point_3(-branch_length * std::sin(a), 0, branch_length * std::cos(a)), r_branch}};
}

double enclosed_volume(const Surface_mesh& mesh) { return PMP::volume(mesh); }

Surface_mesh read_cgal_surface(const std::string& path) {
  Surface_mesh m;
  if (!CGAL::Polygon_mesh_processing::IO::read_polygon_mesh(path, m))
    throw std::runtime_error("cannot read " + path);
  if (CGAL::is_closed(m) && !PMP::is_outward_oriented(m)) // VMTK's aorta-surface.stl is inward
    PMP::reverse_face_orientations(m);
  return m;
}

} // namespace cgal_vasc::test

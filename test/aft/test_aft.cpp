// Tests of the advancing-front tetrahedral mesher (issue 9).
#include "test_support.h"

#include <cgal_vasc/aft/advancing_front_mesh.h>
#include <cgal_vasc/aft/internal/aft_internal.h>
#include <cgal_vasc/aft/test_surfaces.h>
#include <cgal_vasc/core/exceptions.h>

#include <CGAL/Polygon_mesh_processing/measure.h>

#include <cmath>
#include <map>

using namespace cgal_vasc;
using namespace cgal_vasc::aft;

namespace {

double enclosed_volume(const Surface_mesh& m) { return CGAL::Polygon_mesh_processing::volume(m); }

double tet_volume_sum(const volume::Volume_mesh& vm) {
  double s = 0;
  for (const auto& t : vm.tetrahedra) {
    const auto &a = vm.points[t[0]], &b = vm.points[t[1]], &c = vm.points[t[2]], &d = vm.points[t[3]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
    s += (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])) / 6.0;
  }
  return s;
}

// The judge: exact positivity + face pairing (a rigorous tiling certificate), boundary faces equal to
// the input triangles with their labels, volume sum equal to the enclosed volume.
void require_valid(const Surface_mesh& surface, const volume::Volume_mesh& vm) {
  std::vector<Point_3> P;
  for (const auto& p : vm.points) P.emplace_back(p[0], p[1], p[2]);
  std::vector<internal::Tet> T(vm.tetrahedra.begin(), vm.tetrahedra.end());
  const std::string problem = internal::verify_tiling(P, T, vm.boundary_faces);
  INFO(problem);
  REQUIRE(problem.empty());
  // Boundary faces are the input triangles, same order and orientation, with their labels.
  REQUIRE(vm.boundary_faces.size() == surface.number_of_faces());
  REQUIRE(vm.boundary_labels.size() == vm.boundary_faces.size());
  auto [labels, has] = surface.property_map<Surface_mesh::Face_index, int>(face_label_property);
  REQUIRE(has);
  std::size_t i = 0;
  std::map<Surface_mesh::Vertex_index, std::uint32_t> index;
  for (auto v : surface.vertices()) index.emplace(v, static_cast<std::uint32_t>(index.size()));
  for (auto f : surface.faces()) {
    std::array<std::uint32_t, 3> t{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(surface.halfedge(f), surface)) t[k++] = index[v];
    REQUIRE(vm.boundary_faces[i] == t);
    REQUIRE(vm.boundary_labels[i] == labels[f]);
    for (int j = 0; j < 3; ++j) {
      const Point_3& p = surface.point(*std::next(surface.vertices().begin(), 0) /*unused*/);
      (void)p;
    }
    ++i;
  }
  for (auto v : surface.vertices()) {
    const auto& q = vm.points[index[v]];
    REQUIRE(Point_3(q[0], q[1], q[2]) == surface.point(v));
  }
  const double V = enclosed_volume(surface);
  REQUIRE(std::abs(tet_volume_sum(vm) - V) <= 1e-9 * std::abs(V));
}

} // namespace

TEST_CASE("aft: icosphere meshes into a valid boundary-conforming tiling", "[aft]") {
  const Surface_mesh s = make_icosphere(10.0, 3);
  Aft_statistics st;
  const auto vm = advancing_front_mesh(s, {}, &st);
  INFO(st.summary());
  require_valid(s, vm);
  CHECK(st.interior_points > 0);
  CHECK(st.min_dihedral_deg > 5.0);
}

TEST_CASE("aft: capped cylinder keeps wall and cap labels", "[aft]") {
  const Surface_mesh s = make_capped_cylinder(2.0, 10.0, 24);
  Aft_statistics st;
  const auto vm = advancing_front_mesh(s, {}, &st);
  INFO(st.summary());
  require_valid(s, vm);
  std::map<int, int> count;
  for (int l : vm.boundary_labels) ++count[l];
  CHECK(count.size() == 3);
}

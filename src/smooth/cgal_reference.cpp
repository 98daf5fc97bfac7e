// CGAL's smoothing and remeshing, instantiated once for the default Surface_mesh (see cgal_reference.h).
#include <cgal_vasc/smooth/cgal_reference.h>

#include <cgal_vasc/core/exceptions.h>

#include <CGAL/Polygon_mesh_processing/angle_and_area_smoothing.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Polygon_mesh_processing/smooth_shape.h>
#include <CGAL/Polygon_mesh_processing/tangential_relaxation.h>
#include <CGAL/boost/graph/helpers.h>

#include <cmath>

namespace cgal_vasc::smooth {

namespace PMP = CGAL::Polygon_mesh_processing;

const char* to_string(Cgal_method method) {
  switch (method) {
  case Cgal_method::smooth_shape:
    return "CGAL smooth_shape";
  case Cgal_method::angle_smoothing_relaxation:
    return "CGAL angle_and_area_smoothing + tangential_relaxation";
  case Cgal_method::isotropic_remeshing:
    return "CGAL isotropic_remeshing";
  }
  return "?";
}

void run_cgal_reference(Surface_mesh& mesh, Cgal_method method, const Cgal_reference_parameters& p) {
  if (mesh.number_of_faces() == 0 || !CGAL::is_triangle_mesh(mesh))
    throw Invalid_input("CGAL reference smoothing: the mesh is empty or not a triangle mesh");
  double sum = 0;
  std::size_t n = 0;
  for (auto e : mesh.edges()) {
    sum += std::sqrt(CGAL::squared_distance(mesh.point(mesh.vertex(e, 0)), mesh.point(mesh.vertex(e, 1))));
    ++n;
  }
  const double mean_edge = n ? sum / double(n) : 1.0;
  switch (method) {
  case Cgal_method::smooth_shape:
    PMP::smooth_shape(mesh, p.shape_time_rel * mean_edge * mean_edge,
                      CGAL::parameters::number_of_iterations(unsigned(p.iterations)));
    break;
  case Cgal_method::angle_smoothing_relaxation:
    PMP::angle_and_area_smoothing(mesh, CGAL::parameters::number_of_iterations(unsigned(p.iterations))
                                            .use_area_smoothing(false)
                                            .do_project(p.project));
    PMP::tangential_relaxation(mesh, CGAL::parameters::number_of_iterations(unsigned(p.iterations)));
    break;
  case Cgal_method::isotropic_remeshing:
    PMP::isotropic_remeshing(faces(mesh), p.target_edge_rel * mean_edge, mesh,
                             CGAL::parameters::number_of_iterations(unsigned(p.remeshing_iterations))
                                 .do_project(p.project));
    mesh.collect_garbage();
    break;
  }
}

} // namespace cgal_vasc::smooth

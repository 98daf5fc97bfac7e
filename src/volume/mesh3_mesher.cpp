// CGAL Mesh_3 backends: parameter checks, serial/parallel dispatch, label recovery. The Mesh_3
// instantiations themselves are in mesh3_{surface,image}_{serial,parallel}.cpp.
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/volume/mesh3_mesher.h>

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/boost/graph/helpers.h>

#include <cmath>

namespace cgal_vasc::volume {

namespace internal {
Volume_mesh mesh3_surface_serial(const Labelled_surface<>& surface, const Mesh3_parameters& p, Mesh3_statistics& s,
                                 Logger& logger);
Volume_mesh mesh3_image_serial(const image::Label_image& labels, const Mesh3_parameters& p,
                               const Labelled_surface<>* label_source, Mesh3_statistics& s, Logger& logger);
#ifdef CGAL_VASC_MESH3_PARALLEL
Volume_mesh mesh3_surface_parallel(const Labelled_surface<>& surface, const Mesh3_parameters& p, Mesh3_statistics& s,
                                   Logger& logger);
Volume_mesh mesh3_image_parallel(const image::Label_image& labels, const Mesh3_parameters& p,
                                 const Labelled_surface<>* label_source, Mesh3_statistics& s, Logger& logger);
#endif

void validate(const Mesh3_parameters& p) {
  auto positive = [](double x, const char* name) {
    if (!(x > 0.0) || !std::isfinite(x))
      throw Invalid_input(std::string("mesh3: ") + name + " must be a positive number (mm), got " + std::to_string(x));
  };
  auto non_negative = [](double x, const char* name) {
    if (!(x >= 0.0) || !std::isfinite(x))
      throw Invalid_input(std::string("mesh3: ") + name + " must be >= 0, got " + std::to_string(x));
  };
  positive(p.size, "size");
  non_negative(p.facet_size, "facet_size");
  non_negative(p.facet_distance, "facet_distance");
  non_negative(p.cell_size, "cell_size");
  non_negative(p.edge_size, "edge_size");
  non_negative(p.optimiser_time_limit, "optimiser_time_limit");
  if (!(p.facet_angle > 0.0 && p.facet_angle <= 35.0))
    throw Invalid_input("mesh3: facet_angle must be in (0, 35] degrees (termination is guaranteed up to 30), got " +
                        std::to_string(p.facet_angle));
  if (!(p.cell_radius_edge_ratio >= 1.0))
    throw Invalid_input("mesh3: cell_radius_edge_ratio must be >= 1 (termination is guaranteed from 2), got " +
                        std::to_string(p.cell_radius_edge_ratio));
  if (!(p.feature_angle >= 0.0 && p.feature_angle < 180.0))
    throw Invalid_input("mesh3: feature_angle must be in [0, 180) degrees");
  if (!(p.relative_error_bound > 0.0 && p.relative_error_bound < 1.0))
    throw Invalid_input("mesh3: relative_error_bound must be in (0, 1)");
}

void label_from_nearest_face(Volume_mesh& mesh, const Labelled_surface<>& source) {
  using Primitive = CGAL::AABB_face_graph_triangle_primitive<Surface_mesh>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
  const Surface_mesh& m = source.mesh;
  if (m.number_of_faces() == 0)
    throw Invalid_input("mesh3: the label source surface has no faces");
  const auto labels = m.property_map<Surface_mesh::Face_index, int>(face_label_property);
  Tree tree(faces(m).first, faces(m).second, m);
  tree.accelerate_distance_queries();
  mesh.boundary_labels.resize(mesh.boundary_faces.size());
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    const auto& a = mesh.points[mesh.boundary_faces[f][0]];
    const auto& b = mesh.points[mesh.boundary_faces[f][1]];
    const auto& c = mesh.points[mesh.boundary_faces[f][2]];
    const Point_3 centroid((a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3);
    const auto face = tree.closest_point_and_primitive(centroid).second;
    mesh.boundary_labels[f] = labels.second ? labels.first[face] : wall_label;
  }
}
} // namespace internal

bool mesh3_parallel_available() {
#ifdef CGAL_VASC_MESH3_PARALLEL
  return true;
#else
  return false;
#endif
}

namespace {
// The part both forms share: statistics, serial or parallel (when TBB is there and asked for),
// the time and one log line. `mesh_it` meshes, serial or parallel as the statistics say, and fills them.
template <class Mesh_it>
Volume_mesh run_mesh3(const char* form, const Mesh3_parameters& p, Mesh3_statistics* statistics, Logger& logger,
                      Mesh_it mesh_it) {
  Mesh3_statistics s;
  s.form = form;
  s.tbb_available = mesh3_parallel_available();
  s.parallel = p.parallel && s.tbb_available;
  const Stopwatch clock;
  Volume_mesh mesh = mesh_it(s);
  s.seconds = clock.seconds();
  logger.info("mesh3 (" + s.form + " form): " + std::to_string(mesh.tetrahedra.size()) + " tetrahedra, " +
              std::to_string(mesh.boundary_faces.size()) + " boundary faces in " + std::to_string(s.seconds) + " s (" +
              (s.parallel ? "parallel" : "serial") + ")");
  if (statistics)
    *statistics = s;
  return mesh;
}
} // namespace

Volume_mesh mesh3_from_surface(const Labelled_surface<>& surface, const Mesh3_parameters& p, Mesh3_statistics* statistics,
                               Logger& logger) {
  internal::validate(p);
  const Surface_mesh& m = surface.mesh;
  if (m.number_of_faces() == 0 || !CGAL::is_triangle_mesh(m) || !CGAL::is_closed(m))
    throw Invalid_input("mesh3_from_surface: the surface must be a closed triangle mesh");
  return run_mesh3("surface", p, statistics, logger, [&](Mesh3_statistics& s) {
#ifdef CGAL_VASC_MESH3_PARALLEL
    if (s.parallel)
      return internal::mesh3_surface_parallel(surface, p, s, logger);
#endif
    return internal::mesh3_surface_serial(surface, p, s, logger);
  });
}

Volume_mesh mesh3_from_image(const image::Label_image& labels, const Mesh3_parameters& p,
                             const Labelled_surface<>* label_source, Mesh3_statistics* statistics, Logger& logger) {
  internal::validate(p);
  if (labels.empty())
    throw Invalid_input("mesh3_from_image: the label image is empty");
  labels.geometry().validate("mesh3_from_image label image");
  if (std::none_of(labels.values().begin(), labels.values().end(), [](std::uint8_t v) { return v != 0; }))
    throw Invalid_input("mesh3_from_image: the label image has no labelled voxel");
  return run_mesh3("image", p, statistics, logger, [&](Mesh3_statistics& s) {
#ifdef CGAL_VASC_MESH3_PARALLEL
    if (s.parallel)
      return internal::mesh3_image_parallel(labels, p, label_source, s, logger);
#endif
    return internal::mesh3_image_serial(labels, p, label_source, s, logger);
  });
}

} // namespace cgal_vasc::volume

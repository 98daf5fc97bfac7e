// The reference remesher: CGAL::Polygon_mesh_processing::isotropic_remeshing (one instantiation).
#include <cgal_vasc/remesh/remesh_surface.h>

#include <cgal_vasc/core/exceptions.h>

#include <CGAL/Polygon_mesh_processing/remesh.h>

namespace cgal_vasc::remesh {

Labelled_surface<Surface_mesh> isotropic_reference(const Labelled_surface<Surface_mesh>& input,
                                                   double target_edge_length_mm, unsigned iterations) {
  if (!(target_edge_length_mm > 0)) throw Invalid_input("isotropic_reference: the target edge length must be positive");
  Labelled_surface<Surface_mesh> out = input;
  Surface_mesh& m = out.mesh;
  auto labels = face_labels(m, wall_label);
  auto constrained = m.add_property_map<Surface_mesh::Edge_index, bool>("e:remesh_constrained", false).first;
  for (auto e : m.edges()) {
    const auto h = m.halfedge(e);
    if (m.is_border(e) || labels[m.face(h)] != labels[m.face(m.opposite(h))]) constrained[e] = true;
  }
  namespace PMP = CGAL::Polygon_mesh_processing;
  PMP::isotropic_remeshing(faces(m), target_edge_length_mm, m,
                           CGAL::parameters::number_of_iterations(iterations)
                               .edge_is_constrained_map(constrained)
                               .face_patch_map(labels)
                               .protect_constraints(false));
  m.remove_property_map(constrained);
  m.collect_garbage();
  return out;
}

} // namespace cgal_vasc::remesh

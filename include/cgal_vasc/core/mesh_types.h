/// \file mesh_types.h
/// \brief The default kernel and surface mesh type, and the boundary labels that travel with a mesh.
///
/// Algorithms are templates over a kernel K and a mesh type (FaceGraph / the Surface_mesh
/// interface); these are the defaults that src/ instantiates once so that tools and tests link fast.
///
/// Boundary labels ("never lost"): every face of a surface carries an int label in the face
/// property named `face_label_property` ("f:label"): wall = 1, caps 2, 3, ... (0 = unlabelled).
/// Names live in a Label_table beside the mesh. Every stage that copies, splits or rebuilds faces
/// must carry the label of the face it came from.
#pragma once

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

#include <map>
#include <string>

namespace cgal_vasc {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point_3 = Kernel::Point_3;
using Vector_3 = Kernel::Vector_3;
using Surface_mesh = CGAL::Surface_mesh<Point_3>;

/// \brief Name of the int face property holding boundary labels.
inline constexpr const char* face_label_property = "f:label";
/// \brief Label of the vessel wall.
inline constexpr int wall_label = 1;
/// \brief Label id -> name ("wall", "inlet", "outlet_1", ...).
using Label_table = std::map<int, std::string>;

/// \brief A surface and the names of its labels.
template <class Mesh = Surface_mesh>
struct Labelled_surface {
  Mesh mesh;
  Label_table names;
};

/// \brief The face label map of `mesh`, created with `default_label` on every face if missing.
template <class Mesh>
typename Mesh::template Property_map<typename Mesh::Face_index, int> face_labels(Mesh& mesh,
                                                                               int default_label = wall_label) {
  return mesh.template add_property_map<typename Mesh::Face_index, int>(face_label_property, default_label).first;
}

} // namespace cgal_vasc

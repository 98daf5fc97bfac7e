/// \file boundary.h
/// \brief Boundary faces of a set of tetrahedra, and the boundary of a Volume_mesh as a labelled
/// Surface_mesh.
#pragma once

#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/volume/volume_mesh.h>

#include <array>
#include <cstdint>
#include <vector>

namespace cgal_vasc::volume {

/// \brief The outward-oriented faces of `tetrahedra[t]` (t, face opposite vertex i) for
/// i = 0..3: {1,2,3}, {0,3,2}, {0,1,3}, {0,2,1} (outward when the tet is positively oriented).
inline std::array<std::array<std::uint32_t, 3>, 4> outward_faces(const std::array<std::uint32_t, 4>& t) {
  return {{{t[1], t[2], t[3]}, {t[0], t[3], t[2]}, {t[0], t[1], t[3]}, {t[0], t[2], t[1]}}};
}

/// \brief Faces of exactly one tetrahedron, oriented outward (as the tetrahedron sees them),
/// sorted by their vertex triple. Faces of three or more tetrahedra are not returned.
std::vector<std::array<std::uint32_t, 3>> extract_boundary_faces(
    const std::vector<std::array<std::uint32_t, 4>>& tetrahedra);

/// \brief The boundary faces of `mesh` as a Surface_mesh with "f:label" (only the points used by
/// boundary faces; names copied). \throw Invalid_input on out-of-range indices or a
/// non-manifold boundary that Surface_mesh cannot hold.
Labelled_surface<> boundary_surface(const Volume_mesh& mesh);

/// \brief Removes points no tetrahedron uses and renumbers (boundary faces follow).
void remove_unused_points(Volume_mesh& mesh);

} // namespace cgal_vasc::volume

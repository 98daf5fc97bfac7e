/// \file border_cycles.h
/// \brief The open boundary loops of a mesh (internal; shared by cutting and capping).
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <vector>

namespace cgal_vasc::cut::internal {

/// \brief Every border cycle of `m` as the source vertices of its border halfedges, in the order
/// of the border (which runs opposite to the faces beside it). Defined in src/cut/cut_surface.cpp.
std::vector<std::vector<Surface_mesh::Vertex_index>> border_cycles(const Surface_mesh& m);

} // namespace cgal_vasc::cut::internal

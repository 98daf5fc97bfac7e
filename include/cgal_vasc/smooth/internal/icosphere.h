/// \file icosphere.h
/// \brief A test surface of the smooth stage. (Surface files are read and written through
/// cut::read_labelled_surface / cut::write_labelled_surface, over io/surface_io.h.)
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <filesystem>

namespace cgal_vasc::smooth::internal {

/// \brief A subdivided icosahedron on the sphere of radius `radius` centred at the origin
/// (20 * 4^level triangles, outward), for tests and benchmarks.
Surface_mesh make_icosphere(int level, double radius);

} // namespace cgal_vasc::smooth::internal

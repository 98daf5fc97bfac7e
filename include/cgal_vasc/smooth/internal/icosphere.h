/// \file surface_file.h
/// \brief Surface reading and writing for the smooth/improve/quality tools until the io stage's
/// read_surface/write_surface (io/surface_io.h) are on main: CGAL's readers and writers by
/// extension (.off .stl .ply .obj); labels travel through PLY ("label" face property).
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <filesystem>

namespace cgal_vasc::smooth::internal {

/// \throw Io_error if the file cannot be read; Format_error if it is not a triangle surface.
Labelled_surface<Surface_mesh> read_surface_file(const std::filesystem::path& path);
/// \brief Writes atomically. \throw Io_error, Invalid_input for an unknown extension.
void write_surface_file(const std::filesystem::path& path, const Labelled_surface<Surface_mesh>& surface);

/// \brief A subdivided icosahedron on the sphere of radius `radius` centred at the origin
/// (20 * 4^level triangles, outward), for tests and benchmarks.
Surface_mesh make_icosphere(int level, double radius);

} // namespace cgal_vasc::smooth::internal

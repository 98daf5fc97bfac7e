/// \file volume_io.h
/// \brief Read and write tetrahedral meshes with boundary labels; the format is chosen from the
/// file name: .vtu (VTK XML UnstructuredGrid, with a companion boundary .vtp carrying labels),
/// .msh (Gmsh 4.1 by default, 2.2 on request; physical groups named after the labels), .mesh
/// (Medit, references = labels), .node/.ele/.face (TetGen; give the .ele or the basename).
#pragma once

#include <cgal_vasc/volume/volume_mesh.h>

#include <filesystem>

namespace cgal_vasc::io {

struct Volume_write_options {
  bool binary = true;          ///< .vtu appended binary, .msh binary
  int msh_version = 41;        ///< 41 or 22
  bool write_boundary_vtp = true; ///< .vtu: also write <name>_boundary.vtp with labels
};

/// \throw Io_error, Format_error (naming the file and the problem).
volume::Volume_mesh read_volume_mesh(const std::filesystem::path& path);

/// \throw Io_error, Invalid_input.
void write_volume_mesh(const std::filesystem::path& path, const volume::Volume_mesh& mesh,
                       const Volume_write_options& options = {});

/// \brief True if the file name has a volume-mesh extension (.vtu .msh .mesh .ele .node).
bool is_volume_mesh_path(const std::filesystem::path& path);

} // namespace cgal_vasc::io

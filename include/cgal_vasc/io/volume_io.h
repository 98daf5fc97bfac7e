/// \file volume_io.h
/// \brief Read and write tetrahedral meshes with boundary labels; the format is chosen from the
/// file name: .vtu (VTK XML UnstructuredGrid, with a companion boundary .vtp carrying labels),
/// .msh (Gmsh 4.1 by default, 2.2 on request; physical groups named after the labels), .mesh
/// (Medit, references = labels), .node/.ele/.face (TetGen; give the .ele, .node or .face name).
///
/// What each format stores (doc/mesh_formats.md):
/// - .vtu: points (Float64), tetrahedra (VTK_TETRA), cell data `ModelRegionID` (regions, 0 when
///   none) and `GlobalElementID`, point data `GlobalNodeID` (1-based, as SimVascular writes them);
///   `<name>_boundary.vtp` beside it: the boundary triangles with `CellEntityIds` = labels, the
///   same in `ModelFaceID`, `GlobalNodeID` into the .vtu, label names in field data. The reader
///   also takes VMTK-style .vtu files holding triangles (VTK_TRIANGLE cells) beside the tetrahedra.
/// - .msh 4.1 (ASCII or binary) and 2.2 (ASCII): one surface entity per label whose physical tag
///   is the label (label name in $PhysicalNames), one volume entity per region with physical tag
///   = region (named `region_R`; region 0 gets a free tag, its name keeps the id). Element tags
///   keep the order of the faces and tetrahedra. Labels must be positive.
/// - .mesh: Vertices, Triangles (reference = label), Tetrahedra (reference = region), label
///   names in `# cgal_vasc label ID NAME` comments.
/// - TetGen: .node, .ele (region as the one attribute), .face (boundary marker = label).
///
/// Readers check: vertex indices in range, no repeated vertex in an element, finite coordinates,
/// counts that agree with the data; they do not check orientation (that is the validator's work).
#pragma once

#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/volume/volume_mesh.h>

#include <filesystem>

namespace cgal_vasc::io {

struct Volume_write_options {
  bool binary = true;          ///< .vtu appended binary, .msh binary (4.1 only; 2.2 is always ASCII)
  int msh_version = 41;        ///< 41 or 22
  bool write_boundary_vtp = true; ///< .vtu: also write <name>_boundary.vtp with labels
  bool compress = true;        ///< .vtu/.vtp binary: zlib (vtkZLibDataCompressor)
  Vtk_encoding vtk_encoding = Vtk_encoding::appended_raw; ///< .vtu/.vtp binary encoding
};

/// \throw Io_error, Format_error (naming the file and the problem).
volume::Volume_mesh read_volume_mesh(const std::filesystem::path& path);

/// \throw Io_error, Invalid_input.
void write_volume_mesh(const std::filesystem::path& path, const volume::Volume_mesh& mesh,
                       const Volume_write_options& options = {});

/// \brief True if the file name has a volume-mesh extension (.vtu .msh .mesh .ele .node .face).
bool is_volume_mesh_path(const std::filesystem::path& path);

/// \brief The companion boundary file of a .vtu: `dir/name.vtu` -> `dir/name_boundary.vtp`.
std::filesystem::path boundary_vtp_path(const std::filesystem::path& vtu_path);

} // namespace cgal_vasc::io

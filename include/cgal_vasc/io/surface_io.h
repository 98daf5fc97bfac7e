/// \file surface_io.h
/// \brief Read and write triangle surfaces with their boundary labels; the format is chosen
/// from the file name: .off, .stl (ASCII or binary), .ply (ASCII or binary), .obj, .vtp.
///
/// Labels (core/mesh_types.h, face property "f:label") and their names (Label_table) are stored
/// as follows (details and what other tools read: doc/mesh_formats.md):
/// - .vtp: an Int32 cell data array (`CellEntityIds` by default, as VMTK writes it; read:
///   CellEntityIds, then ModelFaceID as SimVascular writes it, or the array named in the options);
///   names in field data arrays `LabelIds` (Int32) and `LabelNames` (String).
/// - .stl ASCII: one `solid NAME` per label; binary: the label in the 2-byte attribute field and
///   the names in the 80-byte header when they fit.
/// - .ply: an int face property `label`; names in `comment cgal_vasc label ID NAME` lines.
/// - .off: the Geomview colour-map index after the face's vertex indices (`3 a b c LABEL`);
///   names in `# cgal_vasc label ID NAME` comment lines.
/// - .obj: one group `g NAME` per label; names and ids in `# cgal_vasc label ID NAME` comments.
///
/// Every reader first produces a Triangle_soup (no halfedge structure), then read_surface()
/// builds the Surface_mesh. Polygons with more than three vertices are split as a fan from their
/// first vertex (each triangle keeps the polygon's label); faces with fewer than three vertices,
/// repeated vertices, vertex indices out of range, NaN/Inf coordinates, truncated data and counts
/// that disagree with the data are refused with Format_error naming the file and the problem.
/// STL, a soup format, is welded: corners with exactly equal coordinates become one vertex.
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace cgal_vasc::io {

/// \brief Triangles over an indexed point set with one label per triangle: what every surface
/// reader produces and every surface writer consumes (also used for boundary .vtp files of
/// volume meshes).
struct Triangle_soup {
  std::vector<std::array<double, 3>> points;             ///< mm
  std::vector<std::array<std::uint32_t, 3>> triangles;   ///< indices into points
  std::vector<int> labels;                               ///< one per triangle (empty = all wall_label)
  Label_table names;                                     ///< label id -> name
  /// Per-vertex scalar fields (one value per point): .vtp point data, .ply vertex properties.
  std::map<std::string, std::vector<double>> point_fields;
};

/// \brief How VTK XML files (.vtp, .vtu) store binary data arrays.
enum class Vtk_encoding {
  inline_base64,   ///< format="binary": base64 inside each DataArray
  appended_raw,    ///< format="appended", <AppendedData encoding="raw">: the most compact
  appended_base64  ///< format="appended", <AppendedData encoding="base64">: valid XML
};

struct Surface_write_options {
  bool binary = true;            ///< STL/PLY/VTP: binary (default) or ASCII
  bool compress = true;          ///< VTP: zlib-compressed data (vtkZLibDataCompressor), binary only
  std::string label_array = "CellEntityIds"; ///< VTP: name of the cell data array holding labels
  /// Extra per-vertex scalar fields written as point data (.vtp) or vertex properties (.ply),
  /// e.g. a geodesic distance. Each vector has one value per vertex, in vertex index order.
  std::map<std::string, std::vector<double>> point_fields;
  Vtk_encoding vtk_encoding = Vtk_encoding::appended_raw; ///< VTP, when `binary`
  bool vtk_header_uint64 = false;  ///< VTP: header_type UInt64 instead of UInt32
  bool ply_big_endian = false;     ///< PLY binary: binary_big_endian instead of little
  std::size_t vtk_block_size = 32768; ///< VTP compressed: uncompressed bytes per zlib block (VTK's default)
};

struct Surface_read_options {
  /// VTP (and PLY face property): the int cell array read as labels; empty = `CellEntityIds`,
  /// else `ModelFaceID`, else (PLY) `label`; no such array = every face wall_label.
  std::string label_array;
};

/// \brief Reads a surface file into a soup (no mesh building).
/// \throw Io_error if the file cannot be read; Format_error if it is malformed (the message names
/// the file and what is wrong).
Triangle_soup read_triangle_soup(const std::filesystem::path& path, const Surface_read_options& options = {});

/// \brief Writes a soup (atomically). `options.point_fields` is ignored: the soup's own fields are written.
/// \throw Io_error, Invalid_input if the format cannot hold it (e.g. a label outside 0..65535 in
/// binary STL, a name with a line break, an index out of range).
void write_triangle_soup(const std::filesystem::path& path, const Triangle_soup& soup,
                         const Surface_write_options& options = {});

/// \brief Reads a surface; faces get the labels found in the file (wall_label when none).
/// \throw Io_error if the file cannot be read; Format_error if it is malformed (the message names
/// the file and what is wrong: truncated, index out of range, NaN coordinate, a non-manifold edge
/// or inconsistent orientation that a halfedge mesh cannot hold).
Labelled_surface<Surface_mesh> read_surface(const std::filesystem::path& path,
                                            const Surface_read_options& options = {});

/// \brief Writes a surface and its labels (atomically).
/// \throw Io_error, Invalid_input if the format cannot hold the mesh.
void write_surface(const std::filesystem::path& path, const Labelled_surface<Surface_mesh>& surface,
                   const Surface_write_options& options = {});

/// \brief The soup of a surface: points in vertex iteration order, faces in face iteration order,
/// labels from "f:label" (wall_label if the property is missing).
Triangle_soup soup_from_surface(const Labelled_surface<Surface_mesh>& surface);

/// \brief Builds a Surface_mesh (vertex i = point i, face f = triangle f) with the "f:label" property.
/// \throw Format_error naming `what` if a triangle repeats a vertex, has an index out of range, or
/// cannot be added (non-manifold edge, inconsistent orientation).
Labelled_surface<Surface_mesh> surface_from_soup(const Triangle_soup& soup, const std::string& what);

/// \brief True if the file name has a surface extension (.off .stl .ply .obj .vtp).
bool is_surface_path(const std::filesystem::path& path);

} // namespace cgal_vasc::io

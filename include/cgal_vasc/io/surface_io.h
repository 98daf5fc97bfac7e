/// \file surface_io.h
/// \brief Read and write triangle surfaces with their boundary labels; the format is chosen
/// from the file name: .off, .stl (ASCII or binary), .ply (ASCII or binary), .obj, .vtp.
///
/// Labels (core/mesh_types.h, face property "f:label") are read from and written to: VTK XML
/// PolyData cell data (CellEntityIds as VMTK writes it, ModelFaceID as SimVascular writes it, or
/// another int cell array named in the options), STL as one solid per label (solid name = label
/// name), PLY as an int face property "label", OFF/OBJ as documented in doc/io.md.
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace cgal_vasc::io {

struct Surface_write_options {
  bool binary = true;            ///< STL/PLY/VTP: binary (default) or ASCII
  bool compress = true;          ///< VTP: zlib-compressed appended data
  std::string label_array = "CellEntityIds"; ///< VTP: name of the cell data array holding labels
  /// Extra per-vertex scalar fields written as point data (.vtp) or vertex properties (.ply),
  /// e.g. a geodesic distance. Each vector has one value per vertex, in vertex index order.
  std::map<std::string, std::vector<double>> point_fields;
};

/// \brief Reads a surface; faces get the labels found in the file (wall_label when none).
/// \throw Io_error if the file cannot be read; Format_error if it is malformed (the message names
/// the file and what is wrong: truncated, index out of range, NaN coordinate, non-triangle face).
Labelled_surface<Surface_mesh> read_surface(const std::filesystem::path& path);

/// \brief Writes a surface and its labels (atomically).
/// \throw Io_error, Invalid_input if the format cannot hold the mesh.
void write_surface(const std::filesystem::path& path, const Labelled_surface<Surface_mesh>& surface,
                   const Surface_write_options& options = {});

} // namespace cgal_vasc::io

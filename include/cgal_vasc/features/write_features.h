/// \file write_features.h
/// \brief Files a person can open in ParaView: the surface with its patch ids, and the feature lines
/// as polylines (`vasc patch`).
#pragma once

#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/features/features.h>

#include <filesystem>

namespace cgal_vasc::features {

/// \brief Writes the surface as VTK XML PolyData (.vtp, ASCII, atomically) with two Int32 cell data
/// arrays: `patch` (Feature_set::face_patch) and `CellEntityIds` (the boundary labels, as
/// io::write_surface names them), and an Int32 point data array `corner` (1 at corners).
/// io::read_surface(path, {"patch"}) reads the patch ids back as labels.
/// \throw Invalid_input if `features` does not match the mesh (sizes), or the extension is not .vtp;
/// Io_error if the file cannot be written.
void write_patches(const std::filesystem::path& path, const Labelled_surface<Surface_mesh>& surface,
                   const Feature_set& features);

/// \brief Writes the feature lines as polylines: .vtp (VTK XML PolyData `<Lines>`) or .vtk (legacy
/// ASCII POLYDATA LINES). A closed line repeats its first point at the end (VTK polylines have no
/// closed flag). Cell data (Int32): `line` (index), `closed` (0/1), `left_patch`, `right_patch`;
/// point data (Int32): `corner` (1 at corners), `vertex` (index of the vertex in the surface).
/// \throw Invalid_input for another extension or mismatched sizes; Io_error if it cannot be written.
void write_feature_lines(const std::filesystem::path& path, const Surface_mesh& mesh, const Feature_set& features);

} // namespace cgal_vasc::features

// Internal declarations of the volume mesh formats (src/io/volume_*.cpp). Not installed.
#pragma once

#include "surface_internal.h"

#include <cgal_vasc/io/volume_io.h>

namespace cgal_vasc::io::internal {

/// Checks indices, repeated vertices, finite points, label/region sizes. \throw Format_error naming `file`.
void check_volume(const volume::Volume_mesh& mesh, const std::string& file);
/// Same before writing. \throw Invalid_input naming `file`.
void check_volume_for_writing(const volume::Volume_mesh& mesh, const std::string& file);

volume::Volume_mesh read_msh(const std::string& bytes, const std::string& file);
std::string write_msh(const volume::Volume_mesh& mesh, const Volume_write_options& options, const std::string& file);

} // namespace cgal_vasc::io::internal

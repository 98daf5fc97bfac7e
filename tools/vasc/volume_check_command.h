/// \file volume_check_command.h
/// \brief The volume-mesh part of `vasc check` (implemented in cmd_volume.cpp; the command itself
/// lives in cmd_surface.cpp and dispatches here on a volume-mesh extension: .vtu .msh .mesh
/// .node .ele .face).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace vasc {

/// \brief Options of `vasc check` that only volume meshes use.
struct Volume_check_options {
  std::string surface;              ///< input surface the mesh was made from (conformity, volume)
  std::string conformity = "auto";  ///< auto | identical | conforming | approximate | report
  double tolerance = 0.0;           ///< mm, for approximate (0: 1% of the surface's bounding-box diagonal)
};

/// \brief Adds --surface, --conformity, --tolerance to `vasc check`.
void add_volume_check_options(CLI::App& app, Volume_check_options& options);

/// \brief Reads a volume mesh, prints every check (text or JSON) and throws cgal_vasc::Error
/// (exit non-zero) if any fails.
void check_volume_file(const std::string& file, bool json, const Volume_check_options& options);

} // namespace vasc

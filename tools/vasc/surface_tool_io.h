/// \file surface_tool_io.h
/// \brief How the surface tools (smooth, improve, quality, cut, cap) read surfaces: labels from
/// the file, names from `<surface>.labels.json`, and the `--orient keep|outward` option.
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <CLI/CLI.hpp>

#include <string>

namespace vasc {

/// \brief Adds `--orient keep|outward` (default keep) bound to `orient`.
void add_orient_option(CLI::App& app, std::string& orient);

/// \brief cut::read_labelled_surface with `orient` ("keep" or "outward"); logs what was reoriented.
/// \throw cgal_vasc::Invalid_input for another `orient`, and what the reader throws.
cgal_vasc::Labelled_surface<cgal_vasc::Surface_mesh> read_tool_surface(const std::string& path, const std::string& orient);

/// \brief The pre- and post-condition of the vertex-moving tools: no self-intersecting pair and no
/// degenerate face (exact predicates; open borders and orientation are not this check's concern).
/// Before the stage (`after` false): throws Invalid_input naming `path` and the first defect.
/// After it (`after` true): throws Algorithm_failure (`stage` made the defect; nothing is written).
void require_no_defects(const cgal_vasc::Surface_mesh& mesh, const std::string& path, const std::string& stage,
                        bool after = false);

} // namespace vasc

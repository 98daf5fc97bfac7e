// Surface reading for the surface tools (see surface_tool_io.h).
#include "surface_tool_io.h"

#include "command.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/cut/labels.h>
#include <cgal_vasc/surface/check_surface.h>

namespace vasc {

void add_orient_option(CLI::App& app, std::string& orient) {
  app.add_option("--orient", orient,
                 "keep: the file's orientation; outward: reorient every component outward first "
                 "(e.g. VMTK's inward aorta-surface.stl; open components by their fan-closed loops)")
      ->capture_default_str();
}

cgal_vasc::Labelled_surface<cgal_vasc::Surface_mesh> read_tool_surface(const std::string& path, const std::string& orient) {
  if (orient != "keep" && orient != "outward")
    throw cgal_vasc::Invalid_input("--orient: expected 'keep' or 'outward', got '" + orient + "'");
  cgal_vasc::cut::Surface_load_options lo;
  lo.orient_outward = orient == "outward";
  cgal_vasc::cut::Surface_load_report lr;
  auto s = cgal_vasc::cut::read_labelled_surface(path, lo, &lr);
  if (lr.reversed_components > 0)
    logger().info(path + ": " + std::to_string(lr.reversed_components) + " component(s) reoriented outward");
  return s;
}

void require_no_defects(const cgal_vasc::Surface_mesh& mesh, const std::string& path, const std::string& stage,
                        bool after) {
  cgal_vasc::surface::Check_parameters cp;
  cp.allow_open = true;
  cp.max_listed = 1;
  const auto r = cgal_vasc::surface::check_surface(mesh, cp);
  if (r.self_intersecting_pairs == 0 && r.degenerate_faces == 0)
    return;
  std::string first;
  for (const auto& p : r.problems)
    if (p.find("self-intersect") != std::string::npos || p.find("degenerate") != std::string::npos) {
      first = ": " + p;
      break;
    }
  const std::string what = std::to_string(r.self_intersecting_pairs) + " self-intersecting face pairs and " +
                           std::to_string(r.degenerate_faces) + " degenerate faces" + first;
  if (after)
    throw cgal_vasc::Algorithm_failure(stage + " of '" + path + "' made " + what + " (nothing written)");
  throw cgal_vasc::Invalid_input("'" + path + "' has " + what + "; " + stage +
                                 " would keep them: repair the surface first (vasc check lists the defects)");
}

} // namespace vasc


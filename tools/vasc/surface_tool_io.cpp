// Surface reading for the surface tools (see surface_tool_io.h).
#include "surface_tool_io.h"

#include "command.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/cut/labels.h>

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

} // namespace vasc

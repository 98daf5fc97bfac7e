// vasc improve IN OUT: guarded edge collapse, diagonal swap, centroid smoothing (section 3.5).
#include "command.h"
#include "surface_tool_io.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/improve/improve_surface.h>
#include <cgal_vasc/quality/quality.h>
#include <cgal_vasc/cut/labels.h>

#include <iostream>
#include <memory>

namespace {

using namespace cgal_vasc;

struct Improve_options {
  std::string in, out;
  improve::Improve_parameters p;
  double voxel_size = 1.0;
  bool report = false;
  std::string orient = "keep";
};

void setup_improve(CLI::App& app) {
  auto o = std::make_shared<Improve_options>();
  app.add_option("IN", o->in, "input surface (.vtp .stl .ply .off .obj; labels and <IN>.labels.json names read)")
      ->required();
  app.add_option("OUT", o->out, "output surface (.vtp .stl .ply .off .obj; labels kept, <OUT>.labels.json when capped)")
      ->required();
  vasc::add_orient_option(app, o->orient);
  app.add_option("--edge-ratio", o->p.edge_ratio_tolerance,
                 "collapse an element's shortest edge when longest/shortest exceeds this (eq. 9, section 3.5)");
  app.add_option("--small-element-ratio", o->p.small_element_ratio,
                 "collapse all edges of an element whose longest edge is below this fraction of the mean edge "
                 "around it (Figure 7b; project default)");
  app.add_option("--max-normal-turn", o->p.max_normal_turn_degrees,
                 "degrees: refuse any operation that turns an element normal by more (section 3.5)");
  app.add_option("--swap-min-gain", o->p.swap_min_gain_degrees, "degrees: least decrease of the maximum angle for a swap");
  app.add_option("--collapse-passes", o->p.collapse_passes, "mark-and-collapse passes");
  app.add_option("--swap-passes", o->p.swap_passes, "swap sweeps");
  app.add_option("--centroid-passes", o->p.centroid_passes, "centroid (element) smoothing sweeps (0: none)");
  app.add_flag("!--centroid-full", o->p.centroid_tangential,
               "move to the centroid itself (the paper; shrinks) instead of its tangential part");
  app.add_flag("--report", o->report, "print counts per refusal reason, quality before/after, fidelity to the input");
  app.add_option("--voxel-size", o->voxel_size, "voxel size in mm, for distances in voxels in the report")
      ->check(CLI::PositiveNumber);
  app.callback([o]() {
    improve::check_parameters(o->p);
    auto s = vasc::read_tool_surface(o->in, o->orient);
    vasc::require_no_defects(s.mesh, o->in, "improvement");
    const Surface_mesh before = s.mesh;
    const auto st = improve::improve_surface(s.mesh, o->p, vasc::logger());
    if (s.mesh.has_garbage())
      s.mesh.collect_garbage();
    vasc::require_no_defects(s.mesh, o->in, "improvement", true);
    cut::write_labelled_surface(o->out, s);
    if (o->report) {
      std::cout << improve::to_string(st);
      const auto qb = quality::measure_quality(before), qa = quality::measure_quality(s.mesh);
      std::cout << "before:\n" << quality::to_string(qb) << "after:\n" << quality::to_string(qa);
      quality::Fidelity_parameters fp;
      fp.voxel_size = o->voxel_size;
      std::cout << quality::to_string(quality::measure_fidelity(s.mesh, before, fp));
    }
  });
}

} // namespace

VASC_COMMAND("improve", 60, "edge collapse, diagonal swap and centroid smoothing with normal guards (paper 3.5)",
             setup_improve);

// vasc quality SURFACE [--reference REF] [--voxel-size MM] [--json]: element quality and fidelity.
#include "command.h"
#include "surface_tool_io.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/quality/quality.h>
#include <cgal_vasc/cut/labels.h>

#include <iostream>
#include <memory>

namespace {

struct Quality_options {
  std::string surface, reference;
  double voxel_size = 1.0;
  bool json = false, no_self_intersections = false;
  std::string orient = "keep";
};

void setup_quality(CLI::App& app) {
  auto o = std::make_shared<Quality_options>();
  app.add_option("SURFACE", o->surface, "triangle surface (.vtp .stl .ply .off .obj)")->required();
  vasc::add_orient_option(app, o->orient);
  app.add_option("--reference", o->reference,
                 "also measure the distance to this surface (e.g. the unsmoothed one or the iso-surface)");
  app.add_option("--voxel-size", o->voxel_size, "voxel size in mm, to report distances in voxels")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("--json", o->json, "print JSON instead of text");
  app.add_flag("--no-self-intersections", o->no_self_intersections, "skip the (exact, slower) self-intersection test");
  app.callback([o]() {
    using namespace cgal_vasc;
    const auto s = vasc::read_tool_surface(o->surface, o->orient);
    quality::Quality_parameters qp;
    qp.check_self_intersections = !o->no_self_intersections;
    const auto q = quality::measure_quality(s.mesh, qp);
    if (o->reference.empty()) {
      std::cout << (o->json ? quality::to_json(q) : quality::to_string(q)) << "\n";
      return;
    }
    const auto r = vasc::read_tool_surface(o->reference, o->orient);
    quality::Fidelity_parameters fp;
    fp.voxel_size = o->voxel_size;
    const auto f = quality::measure_fidelity(s.mesh, r.mesh, fp);
    if (o->json)
      std::cout << "{\"quality\": " << quality::to_json(q) << ",\n\"fidelity\": " << quality::to_json(f) << "}\n";
    else
      std::cout << quality::to_string(q) << quality::to_string(f);
  });
}

} // namespace

VASC_COMMAND("quality", 95, "element quality (max angle, min angle, aspect ratio, histograms) and fidelity of a surface",
             setup_quality);

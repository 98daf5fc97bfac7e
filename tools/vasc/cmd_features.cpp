// vasc patch / bench features: feature lines and discrete surface patches (paper 4).
#include "command.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/features/features.h>
#include <cgal_vasc/features/write_features.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/volume/test_surfaces.h>

#include <chrono>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

namespace {

using namespace cgal_vasc;
namespace fs = std::filesystem;

void add_feature_options(CLI::App& app, features::Feature_parameters& p) {
  app.add_option("--ridge-angle", p.ridge_angle_deg,
                 "paper 4: an edge whose face normals differ by more than this is a ridge, degrees (10 keeps detail, "
                 "180 gives one patch per label)")
      ->capture_default_str();
  app.add_option("--corner-angle", p.corner_angle_deg,
                 "paper 4 (c): two ridges at a vertex turning by more than this make a corner, degrees")
      ->capture_default_str();
  app.add_flag("!--no-label-ridges", p.label_boundaries_are_ridges,
               "do not make label boundaries (cap rims) ridges whatever their angle");
}

std::string summary(const features::Feature_set& f) {
  const auto& s = f.statistics;
  std::ostringstream o;
  o << f.patch_count << " patches, " << f.lines.size() << " lines (" << s.closed_lines << " closed, "
    << s.embedded_lines << " inside one patch), " << f.corner_count() << " corners (" << s.corners_end << " ends, "
    << s.corners_junction << " junctions, " << s.corners_turn << " turns), " << f.ridge_count() << " ridge edges ("
    << s.ridges_border << " border, " << s.ridges_label << " label, " << s.ridges_angle << " angle)";
  if (s.degenerate_faces)
    o << ", " << s.degenerate_faces << " degenerate faces";
  return o.str();
}

void setup_patch(CLI::App& app) {
  struct Options {
    std::string in, out, lines;
    features::Feature_parameters params;
  };
  auto o = std::make_shared<Options>();
  app.add_option("input", o->in, "input surface (.vtp .stl .ply .off .obj), labels from its file")->required();
  app.add_option("output", o->out,
                 "output .vtp: the surface with cell data 'patch' (patch id) and 'CellEntityIds' (labels), "
                 "point data 'corner'")
      ->required();
  app.add_option("--lines", o->lines,
                 "feature lines as polylines, .vtp or .vtk (default: <output stem>.lines.vtp)");
  add_feature_options(app, o->params);
  app.callback([o] {
    const auto s = io::read_surface(o->in);
    const auto t0 = std::chrono::steady_clock::now();
    const auto f = features::detect_features(s, o->params);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    fs::path lines = o->lines;
    if (lines.empty()) {
      lines = fs::path(o->out);
      lines.replace_extension();
      lines += ".lines.vtp";
    }
    features::write_patches(o->out, s, f);
    features::write_feature_lines(lines, s.mesh, f);
    std::ostringstream r;
    r << o->in << ": " << summary(f) << "; " << std::fixed << std::setprecision(3) << seconds << " s; wrote " << o->out
      << " and " << lines.string();
    vasc::logger().info(r.str());
    std::cout << "patches " << f.patch_count << " lines " << f.lines.size() << " corners " << f.corner_count() << "\n";
  });
}
VASC_COMMAND("patch", 65, "feature lines (ridges, corners) and discrete surface patches (paper 4), written for viewing",
             setup_patch);

void setup_bench(CLI::App& app) {
  struct Options {
    std::string in;
    int repeat = 5;
    features::Feature_parameters params;
  };
  auto o = std::make_shared<Options>();
  app.add_option("--surface", o->in, "also time this surface file");
  app.add_option("--repeat", o->repeat, "runs per input (the best is reported)")->capture_default_str();
  add_feature_options(app, o->params);
  app.callback([o] {
    std::vector<std::pair<std::string, Labelled_surface<>>> inputs;
    inputs.emplace_back("sphere r 5, 81,920 faces", volume::make_sphere_surface(5.0, 6));
    inputs.emplace_back("capped cylinder r 3 x 60, 256 around", volume::make_capped_cylinder(3.0, 60.0, 256));
    if (!o->in.empty())
      inputs.emplace_back(o->in, io::read_surface(o->in));
    std::cout << std::left << std::setw(44) << "input" << std::right << std::setw(10) << "edges" << std::setw(12)
              << "best s" << std::setw(14) << "edges/s" << "  result\n";
    for (const auto& [name, s] : inputs) {
      double best = 1e300;
      features::Feature_set f;
      for (int r = 0; r < std::max(1, o->repeat); ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        f = features::detect_features(s, o->params);
        best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
      const double edges = double(s.mesh.number_of_edges());
      std::cout << std::left << std::setw(44) << name << std::right << std::setw(10) << s.mesh.number_of_edges()
                << std::setw(12) << std::setprecision(4) << best << std::setw(14) << std::setprecision(3)
                << std::scientific << edges / best << std::defaultfloat << "  " << f.patch_count << " patches, "
                << f.lines.size() << " lines, " << f.corner_count() << " corners\n";
    }
  });
}
VASC_COMMAND("bench features", 965, "feature detection speed (edges per second) on phantoms and an optional surface",
             setup_bench);

} // namespace

// vasc bench volume: TetGen and CGAL Mesh_3 (surface and image forms) side by side.
#include "command.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/volume/bench_volume.h>
#include <cgal_vasc/volume/mesh3_mesher.h>
#ifdef CGAL_VASC_HAVE_TETGEN
#include <cgal_vasc/volume/tetgen_mesher.h>
#endif

#include <iostream>
#include <memory>

namespace {

using namespace cgal_vasc;
using namespace cgal_vasc::volume;

// The meshers of the benchmark table (the advancing-front mesher registers itself elsewhere).
#ifdef CGAL_VASC_HAVE_TETGEN
[[maybe_unused]] const int tetgen_registration = register_volume_bench_mesher(
    {"tetgen",
     [](const Volume_bench_case& c, double size) {
       Tetgen_parameters p;
       p.target_edge_length = size;
       p.isolate = false; // the benchmark already runs each mesher in its own process
       p.time_limit = 0;
       return tetgen_mesh(c.surface, p);
     },
     true});
[[maybe_unused]] const int tetgen_y_registration = register_volume_bench_mesher(
    {"tetgen -Y",
     [](const Volume_bench_case& c, double size) {
       Tetgen_parameters p;
       p.keep_surface = true;
       p.target_edge_length = size;
       p.isolate = false;
       p.time_limit = 0;
       return tetgen_mesh(c.surface, p);
     },
     true});
#endif
[[maybe_unused]] const int mesh3_surface_registration = register_volume_bench_mesher(
    {mesh3_parallel_available() ? "mesh3 surface (parallel)" : "mesh3 surface (serial)",
     [](const Volume_bench_case& c, double size) {
       Mesh3_parameters p;
       p.size = size;
       return mesh3_from_surface(c.surface, p);
     },
     false});
[[maybe_unused]] const int mesh3_surface_serial_registration =
    mesh3_parallel_available()
        ? register_volume_bench_mesher({"mesh3 surface (serial)",
                                        [](const Volume_bench_case& c, double size) {
                                          Mesh3_parameters p;
                                          p.size = size;
                                          p.parallel = false;
                                          return mesh3_from_surface(c.surface, p);
                                        },
                                        false})
        : 0;
[[maybe_unused]] const int mesh3_image_registration = register_volume_bench_mesher(
    {mesh3_parallel_available() ? "mesh3 image (parallel)" : "mesh3 image (serial)",
     [](const Volume_bench_case& c, double size) {
       Mesh3_parameters p;
       p.size = size;
       return mesh3_from_image(c.labels, p, &c.surface);
     },
     false});

void setup_bench_volume(CLI::App& app) {
  struct Options {
    std::size_t tets = 100000;
    bool large = false;
    std::size_t large_tets = 1500000;
    std::vector<std::string> only;
    double time_limit = 1800.0;
  };
  auto o = std::make_shared<Options>();
  app.add_option("--tets", o->tets, "Target number of tetrahedra of each measured run (count)");
  app.add_flag("--large", o->large, "Also run at --large-tets (the paper's carotid size; slow)");
  app.add_option("--large-tets", o->large_tets, "Target number of tetrahedra of the large runs (count)");
  app.add_option("--only", o->only, "Run only these meshers (names as printed)");
  app.add_option("--time-limit", o->time_limit, "Wall-clock limit of each run, s");
  app.callback([o]() {
    auto& log = vasc::logger();
    const auto cases = standard_volume_bench_cases();
    std::vector<std::size_t> targets{o->tets};
    if (o->large)
      targets.push_back(o->large_tets);
    std::cout << "vasc bench volume: meshers at a comparable number of tetrahedra; each measured run in a forked\n"
                 "child (time = the mesher call; peak = the child's ru_maxrss, which includes the parent's\n"
                 "resident pages at fork, "
              << (peak_memory_bytes() / 1048576) << " MiB now). Mesh_3 parallel available: "
              << (mesh3_parallel_available() ? "yes (TBB)" : "no") << ".\n"
              << "Sizes calibrated per mesher (tets ~ size^-3). Sliver: min dihedral < 10 degrees; (wall) = with a "
                 "vertex on the wall. check = check_volume_mesh against the surface (conforming for TetGen, within "
                 "size/2 for Mesh_3).\n";
    for (std::size_t target : targets) {
      Volume_bench_options options;
      options.target_tetrahedra = target;
      options.only = o->only;
      options.time_limit = o->time_limit;
      std::cout << "\n## target " << target << " tetrahedra\n";
      const auto rows = run_volume_bench(cases, volume_bench_meshers(), options, log);
      print_volume_bench(std::cout, rows);
    }
  });
}

} // namespace

VASC_COMMAND("bench volume", 900, "Benchmark TetGen and CGAL Mesh_3 (surface, image) on capped phantoms", setup_bench_volume);

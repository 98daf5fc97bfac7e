// `vasc bench aft`: our advancing-front tetrahedral mesher (issue 9) on synthetic closed labelled
// surfaces (icosphere, capped cylinder), with the validator's verdict and the quality report.
#include "command.h"

#include <cgal_vasc/aft/advancing_front_mesh.h>
#include <cgal_vasc/aft/test_surfaces.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/volume/check_volume_mesh.h>
#include <cgal_vasc/volume/volume_quality.h>

#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

namespace {

struct Bench_options {
  std::string surface = "sphere";
  int level = 4;
  double size_mm = 0;
  int improve_passes = 4;
  bool histogram = true;
};

cgal_vasc::Surface_mesh bench_surface(const Bench_options& o) {
  using namespace cgal_vasc;
  if (o.surface == "sphere") return aft::make_icosphere(10.0, o.level);
  if (o.surface == "cylinder") return aft::make_capped_cylinder(3.0, 30.0, 12 * o.level);
  throw Invalid_input("bench aft: unknown --surface '" + o.surface + "' (sphere, cylinder)");
}

void run_bench(const Bench_options& o) {
  using namespace cgal_vasc;
  const Surface_mesh surface = bench_surface(o);
  aft::Aft_parameters prm;
  prm.size_mm = o.size_mm;
  prm.improve_passes = o.improve_passes;
  aft::Aft_statistics st;
  const auto vm = aft::advancing_front_mesh(surface, prm, &st, vasc::logger());
  volume::Check_volume_parameters cp;
  cp.conformity = volume::Conformity_requirement::identical;
  const auto check = volume::check_volume_mesh(vm, surface, cp);
  const auto q = volume::volume_quality(vm);
  std::printf("surface %s level %d: %zu boundary faces, cores %u\n", o.surface.c_str(), o.level,
              surface.number_of_faces(), std::thread::hardware_concurrency());
  std::printf("%-6s %10s %10s %12s %9s %9s %8s %10s %7s\n", "mesher", "tets", "seconds", "tets/s", "min_dih",
              "max_dih", "slivers", "wall_sliv", "check");
  std::printf("%-6s %10zu %10.3f %12.0f %9.2f %9.2f %8zu %10zu %7s\n", "aft", vm.tetrahedra.size(), st.seconds_total,
              vm.tetrahedra.size() / st.seconds_total, q.min_dihedral, q.max_dihedral, q.slivers,
              q.slivers_with_wall_vertex, check.passed() ? "pass" : "FAIL");
  std::cout << st.summary() << "\n";
  if (o.histogram) {
    std::printf("dihedral histogram (10-degree bins, all 6 angles per tet):\n");
    for (std::size_t b = 0; b < q.dihedral_histogram.size(); ++b)
      std::printf("  [%3zu,%3zu) %zu\n", b * 10, b * 10 + 10, q.dihedral_histogram[b]);
  }
  if (!check.passed()) throw Algorithm_failure("bench aft: the mesh failed the check:\n" + volume::to_text(check));
}

void setup_bench_aft(CLI::App& app) {
  auto o = std::make_shared<Bench_options>();
  app.add_option("--surface", o->surface, "Synthetic surface: sphere (radius 10 mm) or cylinder (radius 3 mm, length 30 mm)");
  app.add_option("--level", o->level, "Surface resolution: icosphere subdivisions, or cylinder points around / 12");
  app.add_option("--size", o->size_mm, "Target edge length in mm (0 = mean boundary edge length)");
  app.add_option("--improve-passes", o->improve_passes, "Quality improvement passes (swaps + smoothing)");
  app.callback([o] { run_bench(*o); });
}

} // namespace

VASC_COMMAND("bench aft", 95, "Advancing-front mesher on synthetic surfaces: speed, dihedral angles, slivers", setup_bench_aft);

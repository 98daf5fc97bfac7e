// `vasc bench aft`: our advancing-front tetrahedral mesher (issue 9) on synthetic closed labelled
// surfaces (icosphere, capped cylinder), with the validator's verdict and the quality report.
#include "command.h"

#include <cgal_vasc/aft/advancing_front_mesh.h>
#include <cgal_vasc/aft/test_surfaces.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/volume/check_volume_mesh.h>
#include <cgal_vasc/volume/volume_quality.h>
#if defined(CGAL_VASC_HAVE_TETGEN)
#include <cgal_vasc/volume/tetgen_mesher.h>
#endif

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

namespace {

// CPU seconds of the calling thread (both meshers run in this thread: the figure that the other
// engineers' concurrent builds on the shared machine disturb least).
double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Bench_options {
  std::string surface = "sphere";
  int level = 4;
  double size_mm = 0;
  int improve_passes = 4;
  bool histogram = true;
  int repeat = 1;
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
  // With --repeat N each mesher runs N times and the fastest run counts (the machine is shared).
  volume::Volume_mesh vm;
  double aft_cpu = 1e300, aft_wall = 1e300;
  for (int r = 0; r < std::max(1, o.repeat); ++r) {
    const double cpu0 = thread_cpu_seconds();
    vm = aft::advancing_front_mesh(surface, prm, &st, vasc::logger());
    aft_cpu = std::min(aft_cpu, thread_cpu_seconds() - cpu0);
    aft_wall = std::min(aft_wall, st.seconds_total);
  }
  volume::Check_volume_parameters cp;
  cp.conformity = volume::Conformity_requirement::identical;
  const auto check = volume::check_volume_mesh(vm, surface, cp);
  const auto q = volume::volume_quality(vm);
  double load[1] = {0};
  if (getloadavg(load, 1) < 1) load[0] = -1;
  std::printf("surface %s level %d: %zu boundary faces, size %.4g mm, cores %u, load average %.1f\n", o.surface.c_str(),
              o.level, static_cast<std::size_t>(surface.number_of_faces()), st.mean_boundary_edge_mm,
              std::thread::hardware_concurrency(), load[0]);
  std::printf("%-22s %9s %9s %10s %9s %10s %8s %8s %8s %10s %6s\n", "mesher", "tets", "wall_s", "tets/s", "cpu_s",
              "tets/cpu_s", "min_dih", "max_dih", "slivers", "wall_sliv", "check");
  auto row = [](const char* name, const volume::Volume_mesh& m, double seconds, double cpu,
                const volume::Volume_quality_report& r, bool ok) {
    std::printf("%-22s %9zu %9.3f %10.0f %9.3f %10.0f %8.2f %8.2f %8zu %10zu %6s\n", name, m.tetrahedra.size(), seconds,
                m.tetrahedra.size() / seconds, cpu, m.tetrahedra.size() / cpu, r.min_dihedral, r.max_dihedral,
                r.slivers, r.slivers_with_wall_vertex, ok ? "pass" : "FAIL");
  };
  row("aft", vm, aft_wall, aft_cpu, q, check.passed());
  std::vector<std::pair<std::string, std::vector<std::size_t>>> histograms = {{"aft", q.dihedral_histogram}};
#if defined(CGAL_VASC_HAVE_TETGEN)
  {
    Labelled_surface<> ls;
    ls.mesh = surface;
    volume::Tetgen_parameters tp;
    tp.keep_surface = true;            // -Y
    tp.max_radius_edge_ratio = 1.414;  // -q1.414
    tp.min_dihedral_angle = 0.0;       // TetGen's default angle
    tp.target_edge_length = st.mean_boundary_edge_mm;
    tp.isolate = false;
    volume::Tetgen_statistics ts;
    volume::Volume_mesh tm;
    double tetgen_cpu = 1e300, tetgen_wall = 1e300;
    for (int r = 0; r < std::max(1, o.repeat); ++r) {
      const double tcpu0 = thread_cpu_seconds();
      tm = volume::tetgen_mesh(ls, tp, &ts);
      tetgen_cpu = std::min(tetgen_cpu, thread_cpu_seconds() - tcpu0);
      tetgen_wall = std::min(tetgen_wall, ts.seconds);
    }
    const auto tc = volume::check_volume_mesh(tm, surface, cp);
    const auto tq = volume::volume_quality(tm);
    row(("tetgen " + ts.switches).substr(0, 22).c_str(), tm, tetgen_wall, tetgen_cpu, tq, tc.passed());
    histograms.push_back({"tetgen", tq.dihedral_histogram});
    std::printf("aft/tetgen speed ratio (tets/s) %.3f wall, %.3f cpu; min dihedral %.2f vs %.2f, slivers %zu vs %zu (wall %zu vs %zu)\n",
                (vm.tetrahedra.size() / aft_wall) / (tm.tetrahedra.size() / tetgen_wall),
                (vm.tetrahedra.size() / aft_cpu) / (tm.tetrahedra.size() / tetgen_cpu), q.min_dihedral,
                tq.min_dihedral, q.slivers, tq.slivers, q.slivers_with_wall_vertex, tq.slivers_with_wall_vertex);
  }
#else
  std::printf("tetgen: not built (CGAL_VASC_WITH_TETGEN off or libtet missing)\n");
#endif
  std::cout << st.summary() << "\n";
  if (o.histogram) {
    std::printf("dihedral histogram (all 6 angles per tet), bins of %zu degrees:\n", 180 / q.dihedral_histogram.size());
    for (std::size_t b = 0; b < q.dihedral_histogram.size(); ++b) {
      std::printf("  [%3zu,%3zu)", b * 180 / q.dihedral_histogram.size(), (b + 1) * 180 / q.dihedral_histogram.size());
      for (const auto& h : histograms) std::printf(" %s %9zu", h.first.c_str(), b < h.second.size() ? h.second[b] : 0);
      std::printf("\n");
    }
  }
  if (!check.passed()) throw Algorithm_failure("bench aft: the mesh failed the check:\n" + volume::to_text(check));
}

void setup_bench_aft(CLI::App& app) {
  auto o = std::make_shared<Bench_options>();
  app.add_option("--surface", o->surface, "Synthetic surface: sphere (radius 10 mm) or cylinder (radius 3 mm, length 30 mm)");
  app.add_option("--level", o->level, "Surface resolution: icosphere subdivisions, or cylinder points around / 12");
  app.add_option("--size", o->size_mm, "Target edge length in mm (0 = mean boundary edge length)");
  app.add_option("--improve-passes", o->improve_passes, "Quality improvement passes (swaps + smoothing)");
  app.add_option("--repeat", o->repeat, "Runs of each mesher; the fastest (wall and CPU seconds separately) is reported");
  app.callback([o] { run_bench(*o); });
}

} // namespace

VASC_COMMAND("bench aft", 95, "Advancing-front mesher on synthetic surfaces: speed, dihedral angles, slivers", setup_bench_aft);

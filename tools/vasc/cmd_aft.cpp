// `vasc bench aft`: our advancing-front tetrahedral mesher (issue 9) on synthetic closed labelled
// surfaces (icosphere, capped cylinder), with the validator's verdict and the quality report.
#include "command.h"

#include <cgal_vasc/core/cpu_time.h>
#include <cgal_vasc/aft/advancing_front_mesh.h>
#include <cgal_vasc/aft/test_surfaces.h>
#include <cgal_vasc/aft/tetgen_cavity_filler.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/volume/check_volume_mesh.h>
#include <cgal_vasc/volume/mesh3_mesher.h>
#include <cgal_vasc/volume/test_surfaces.h>
#include <cgal_vasc/volume/volume_quality.h>
#if defined(CGAL_VASC_HAVE_TETGEN)
#include <cgal_vasc/volume/tetgen_mesher.h>
#endif

#include <CGAL/Polygon_mesh_processing/orientation.h>

#include <algorithm>
#include <map>
#include <cstdio>
#include <sys/resource.h>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

namespace {

// CPU seconds of the children this process has waited for: the last-resort TetGen filler runs in
// forked children, whose time is the mesher's too.
double waited_children_cpu_seconds() {
  rusage u{};
  if (getrusage(RUSAGE_CHILDREN, &u) != 0)
    return 0;
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Timed in CPU seconds of the calling thread (thread_cpu_seconds, core/cpu_time.h): both meshers
// run in this thread, and it is the figure that other work on a shared machine disturbs least.
struct Bench_options {
  std::string surface = "sphere";
  int level = 4;
  double size_mm = 0;
  int improve_passes = 4;
  bool histogram = true;
  int repeat = 1;
  bool reorient = false, mesh3 = true, tetgen_quality = true;
  int worst = 8;
  double optimise_below = -1, insert_below = -1, insert_later_below = -1, smooth_below = -1, repair_below = -1;
  bool only_aft = false;
  bool no_tetgen_cavity_fill = false; // the default of vasc volume --mesher aft: aft::tool_cavity_filler
  int regions = 1, threads = 0;        // aft's two-region path (session 9)
  double region_margin = -1;           // slab half-width / size (default: the library's)
  int improve_pieces = 0;              // aft with two regions: pieces of the improvement (0: the library's)
  bool no_region_stalls = false;       // aft with two regions: stalls left to the seam (session 9's rule)
  bool no_insert_refine_refusal = false; // aft: every apex search refined (the same mesh; speed comparison)
  std::string region_split;            // aft with two regions: "boundary" / "volume" median plane ("": the library's)
};

cgal_vasc::Labelled_surface<> bench_surface(const Bench_options& o) {
  using namespace cgal_vasc;
  Labelled_surface<> ls;
  if (o.surface == "sphere") {
    ls.mesh = aft::make_icosphere(10.0, o.level);
  } else if (o.surface == "cylinder") {
    ls.mesh = aft::make_capped_cylinder(3.0, 30.0, 12 * o.level);
  } else if (o.surface == "y") {
    // The capped Y of vasc bench volume (radius 2, daughters 1.6, length 12 mm, 30 degrees), 14 x level around.
    ls = volume::make_capped_y_bifurcation(2.0, 1.6, 12.0, 30.0, 14 * o.level);
  } else {
    ls = io::read_surface(o.surface);
    if (o.reorient && !CGAL::Polygon_mesh_processing::is_outward_oriented(ls.mesh))
      CGAL::Polygon_mesh_processing::reverse_face_orientations(ls.mesh);
  }
  return ls;
}

// Quality figures of one mesher's result beside the bound the input triangles put on it.
struct Mesher_figures {
  std::string name;
  std::size_t tets = 0;
  double wall = 0, cpu = 0;
  cgal_vasc::volume::Volume_quality_report q;
  bool ok = false;
  double min_dihedral = 180;           // atan2-accurate
  double min_dihedral_wall = 180;      // tets with a vertex on a wall face
  double min_dihedral_boundary_tet = 180; // tets with a boundary face
  double worst_fraction_of_bound = -1; // min over boundary faces of (its tet's min dihedral / the face's bound); conforming only
  std::size_t below_bound_half = 0;    // boundary faces whose tet reaches less than half of the face's bound
  std::array<std::size_t, 6> low{};    // per-tet min dihedral in [0,0.01), [0.01,0.1), [0.1,1), [1,5), [5,10), >= 10
};

Mesher_figures measure(const std::string& name, const cgal_vasc::volume::Volume_mesh& m, double wall, double cpu,
                       bool ok, const std::vector<double>* face_bound) {
  using namespace cgal_vasc;
  Mesher_figures f;
  f.name = name;
  f.tets = m.tetrahedra.size();
  f.wall = wall;
  f.cpu = cpu;
  f.ok = ok;
  f.q = volume::volume_quality(m);
  std::vector<std::uint8_t> on_wall(m.points.size(), 0);
  std::map<std::array<std::uint32_t, 3>, std::size_t> bface;
  for (std::size_t i = 0; i < m.boundary_faces.size(); ++i) {
    auto t = m.boundary_faces[i];
    if (i < m.boundary_labels.size() && m.boundary_labels[i] == wall_label)
      for (auto v : t) on_wall[v] = 1;
    std::sort(t.begin(), t.end());
    bface.emplace(t, i);
  }
  auto P = [&](std::uint32_t v) { return Point_3(m.points[v][0], m.points[v][1], m.points[v][2]); };
  double worst_frac = 1e300;
  for (const auto& t : m.tetrahedra) {
    const double md = aft::min_dihedral_deg(P(t[0]), P(t[1]), P(t[2]), P(t[3]));
    f.min_dihedral = std::min(f.min_dihedral, md);
    if (on_wall[t[0]] || on_wall[t[1]] || on_wall[t[2]] || on_wall[t[3]]) f.min_dihedral_wall = std::min(f.min_dihedral_wall, md);
    const int bin = md < 0.01 ? 0 : md < 0.1 ? 1 : md < 1 ? 2 : md < 5 ? 3 : md < 10 ? 4 : 5;
    ++f.low[bin];
    static constexpr int fv[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
    for (const auto& k : fv) {
      std::array<std::uint32_t, 3> key{t[k[0]], t[k[1]], t[k[2]]};
      std::sort(key.begin(), key.end());
      const auto it = bface.find(key);
      if (it == bface.end()) continue;
      f.min_dihedral_boundary_tet = std::min(f.min_dihedral_boundary_tet, md);
      if (face_bound && it->second < face_bound->size()) {
        const double b = (*face_bound)[it->second];
        const double frac = b > 0 ? md / b : 1.0;
        worst_frac = std::min(worst_frac, frac);
        if (frac < 0.5) ++f.below_bound_half;
      }
    }
  }
  if (face_bound) f.worst_fraction_of_bound = worst_frac;
  return f;
}

void run_bench(const Bench_options& o) {
  using namespace cgal_vasc;
  const Labelled_surface<> input = bench_surface(o);
  const Surface_mesh& surface = input.mesh;
  aft::Aft_parameters prm;
  prm.size_mm = o.size_mm;
  prm.improve_passes = o.improve_passes;
  prm.regions = o.regions;
  prm.threads = o.threads;
  if (o.region_margin > 0) prm.region_margin_rel = o.region_margin;
  if (o.improve_pieces > 0) prm.improve_pieces = o.improve_pieces;
  if (o.no_region_stalls) prm.region_stalls = false;
  if (o.no_insert_refine_refusal) prm.improve_insert_refine_refusal = false;
  if (!o.region_split.empty())
    prm.region_split_rule = o.region_split == "volume" ? aft::Region_split::volume_median : aft::Region_split::boundary_median;
  if (o.optimise_below >= 0) prm.improve_optimise_below_deg = o.optimise_below;
  if (o.insert_below >= 0) prm.improve_insert_below_deg = o.insert_below;
  if (o.repair_below >= 0) prm.improve_repair_below_deg = o.repair_below;
  if (o.insert_later_below >= 0) prm.improve_insert_later_below_deg = o.insert_later_below;
  if (o.smooth_below >= 0) prm.improve_smooth_below_deg = o.smooth_below;
  const aft::Tool_cavity_filler last_resort = aft::tool_cavity_filler(o.no_tetgen_cavity_fill);
  prm.cavity_filler = last_resort.filler; // counted in aft's time (its forked children's CPU too)
  aft::Aft_statistics st;
  // With --repeat N each mesher runs N times and the fastest run counts (the machine is shared).
  volume::Volume_mesh vm;
  double aft_cpu = 1e300, aft_wall = 1e300;
  for (int r = 0; r < std::max(1, o.repeat); ++r) {
    const double cpu0 = thread_cpu_seconds() + waited_children_cpu_seconds();
    vm = aft::advancing_front_mesh(surface, prm, &st, vasc::logger());
    // With two threads the other region's CPU seconds (its own thread) count too.
    aft_cpu = std::min(aft_cpu, thread_cpu_seconds() + waited_children_cpu_seconds() - cpu0 + st.cpu_seconds_other_threads);
    aft_wall = std::min(aft_wall, st.seconds_total);
  }
  volume::Check_volume_parameters cp;
  cp.conformity = volume::Conformity_requirement::identical;
  const auto check = volume::check_volume_mesh(vm, surface, cp);
  {
    // FNV-1a over the bits of every point and the tetrahedra: equal fingerprints = the same mesh bit for bit.
    std::uint64_t h = 1469598103934665603ull;
    auto mix = [&](const void* data, std::size_t n) {
      const auto* b = static_cast<const unsigned char*>(data);
      for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
    };
    for (const auto& p : vm.points) mix(p.data(), sizeof(double) * 3);
    for (const auto& t : vm.tetrahedra) mix(t.data(), sizeof(std::uint32_t) * 4);
    std::printf("aft mesh fingerprint %016llx (%zu points, %zu tetrahedra)\n", static_cast<unsigned long long>(h),
                vm.points.size(), vm.tetrahedra.size());
  }
  double load[1] = {0};
  if (getloadavg(load, 1) < 1) load[0] = -1;
  // The bound each input triangle puts on the tetrahedron built on it (needles and caps force small angles).
  std::vector<double> bound;
  double min_bound = 180;
  std::size_t bound_below_10 = 0;
  for (const auto& t : vm.boundary_faces) {
    auto P = [&](std::uint32_t v) { return Point_3(vm.points[v][0], vm.points[v][1], vm.points[v][2]); };
    bound.push_back(aft::face_dihedral_bound_deg(P(t[0]), P(t[1]), P(t[2])));
    min_bound = std::min(min_bound, bound.back());
    if (bound.back() < 10) ++bound_below_10;
  }
  // Every mesher gets the same target size: --size, else the mean boundary edge.
  const double target_size = o.size_mm > 0 ? o.size_mm : st.mean_boundary_edge_mm;
  std::printf("surface %s level %d: %zu boundary faces, mean boundary edge %.4g mm, target size %.4g mm, cores %u, "
              "load average %.1f\n", o.surface.c_str(), o.level, static_cast<std::size_t>(surface.number_of_faces()),
              st.mean_boundary_edge_mm, target_size, std::thread::hardware_concurrency(), load[0]);
  std::printf("aft's last-resort cavity filler: %s (%zu cavity fills, %zu tetrahedra)\n", last_resort.name.c_str(),
              st.cavity_fills, st.tetrahedra_by_cavity_filler);
  std::printf("bound of the input triangles on their tetrahedron's min dihedral (best apex, pattern search): "
              "min %.3g deg, %zu faces with a bound below 10 deg\n", min_bound, bound_below_10);
  std::vector<Mesher_figures> rows;
  rows.push_back(measure("aft", vm, aft_wall, aft_cpu, check.passed(), &bound));
  {
    // The worst tetrahedra of ours: what forces them (boundary points, a boundary face and its bound).
    const std::size_t nb = surface.number_of_vertices();
    auto P = [&](std::uint32_t v) { return Point_3(vm.points[v][0], vm.points[v][1], vm.points[v][2]); };
    std::vector<std::pair<double, std::size_t>> worst;
    for (std::size_t t = 0; t < vm.tetrahedra.size(); ++t) {
      const auto& T = vm.tetrahedra[t];
      worst.push_back({aft::min_dihedral_deg(P(T[0]), P(T[1]), P(T[2]), P(T[3])), t});
    }
    const std::size_t k = std::min<std::size_t>(o.worst, worst.size());
    std::partial_sort(worst.begin(), worst.begin() + k, worst.end());
    std::map<std::array<std::uint32_t, 3>, std::size_t> bface;
    for (std::size_t i = 0; i < vm.boundary_faces.size(); ++i) {
      auto f = vm.boundary_faces[i];
      std::sort(f.begin(), f.end());
      bface.emplace(f, i);
    }
    for (std::size_t i = 0; i < k; ++i) {
      const auto& T = vm.tetrahedra[worst[i].second];
      int on_boundary = 0;
      for (auto v : T) on_boundary += v < nb;
      double lmin = 1e300, lmax = 0;
      for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b) {
          const double l = std::sqrt(CGAL::squared_distance(P(T[a]), P(T[b])));
          lmin = std::min(lmin, l);
          lmax = std::max(lmax, l);
        }
      std::string faces;
      static constexpr int fv[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
      for (const auto& f : fv) {
        std::array<std::uint32_t, 3> key{T[f[0]], T[f[1]], T[f[2]]};
        std::sort(key.begin(), key.end());
        const auto it = bface.find(key);
        if (it != bface.end()) faces += " face " + std::to_string(it->second) + " (bound " + std::to_string(bound[it->second]) + " deg)";
      }
      std::printf("aft worst %zu: min dihedral %.3g deg, %d boundary points, edges %.3g..%.3g mm, at (%.3f, %.3f, %.3f)%s\n",
                  i, worst[i].first, on_boundary, lmin, lmax, vm.points[T[0]][0], vm.points[T[0]][1], vm.points[T[0]][2],
                  faces.c_str());
    }
  }
#if defined(CGAL_VASC_HAVE_TETGEN)
  volume::Volume_mesh tm;
  for (int variant = 0; variant < (o.only_aft ? 0 : o.tetgen_quality ? 2 : 1); ++variant) {
    Labelled_surface<> ls = input;
    volume::Tetgen_parameters tp;
    tp.keep_surface = true;                    // -Y
    tp.max_radius_edge_ratio = 1.414;          // -q1.414
    tp.min_dihedral_angle = variant ? 10 : 0;  // -q1.414/10 (vasc volume's default) or TetGen's default angle
    tp.target_edge_length = target_size; // -a: the regular tetrahedron of the same size as ours
    tp.isolate = false;
    volume::Tetgen_statistics ts;
    double tetgen_cpu = 1e300, tetgen_wall = 1e300;
    try {
      for (int r = 0; r < std::max(1, o.repeat); ++r) {
        const double tcpu0 = thread_cpu_seconds();
        tm = volume::tetgen_mesh(ls, tp, &ts);
        tetgen_cpu = std::min(tetgen_cpu, thread_cpu_seconds() - tcpu0);
        tetgen_wall = std::min(tetgen_wall, ts.seconds);
      }
    } catch (const std::exception& e) {
      std::printf("tetgen %s: failed: %s\n", ts.switches.c_str(), e.what());
      continue;
    }
    const auto tc = volume::check_volume_mesh(tm, surface, cp);
    rows.push_back(measure(("tetgen " + ts.switches).substr(0, 24), tm, tetgen_wall, tetgen_cpu, tc.passed(), &bound));
  }
#else
  std::printf("tetgen: not built (CGAL_VASC_WITH_TETGEN off or libtet missing)\n");
#endif
  if (o.mesh3 && !o.only_aft) {
    volume::Mesh3_parameters mp;
    mp.size = target_size;
    mp.parallel = false; // one thread, like the others
    volume::Mesh3_statistics ms;
    try {
      const double c0 = thread_cpu_seconds();
      const auto mm = volume::mesh3_from_surface(input, mp, &ms);
      const double c1 = thread_cpu_seconds() - c0;
      volume::Check_volume_parameters mcp;
      mcp.conformity = volume::Conformity_requirement::approximate;
      mcp.approximation_tolerance = 0.5 * mp.size;
      const auto mc = volume::check_volume_mesh(mm, surface, mcp);
      rows.push_back(measure("mesh3 (approximates)", mm, ms.seconds, c1, mc.passed(), nullptr));
    } catch (const std::exception& e) {
      std::printf("mesh3: failed: %s\n", e.what());
    }
  }
  std::printf("%-24s %9s %8s %9s %8s %9s %9s %9s %9s %8s %8s %8s %6s\n", "mesher", "tets", "wall_s", "tets/s", "cpu_s",
              "tets/cpu", "min_dih", "wall_min", "bface_min", "max_dih", "slivers", "wall_sl", "check");
  for (const auto& r : rows)
    std::printf("%-24s %9zu %8.3f %9.0f %8.3f %9.0f %9.3g %9.3g %9.3g %8.2f %8zu %8zu %6s\n", r.name.c_str(), r.tets,
                r.wall, r.tets / r.wall, r.cpu, r.tets / r.cpu, r.min_dihedral, r.min_dihedral_wall,
                r.min_dihedral_boundary_tet, r.q.max_dihedral, r.q.slivers, r.q.slivers_with_wall_vertex,
                r.ok ? "pass" : "FAIL");
  std::printf("against the faces' bound (conforming meshers): worst tet on a boundary face reaches this fraction of its "
              "face's bound; faces whose tet reaches under half of it\n");
  for (const auto& r : rows)
    if (r.worst_fraction_of_bound >= 0)
      std::printf("  %-24s worst fraction %.3g, under half: %zu\n", r.name.c_str(), r.worst_fraction_of_bound,
                  r.below_bound_half);
  std::printf("per-tet min dihedral: [0,0.01) [0.01,0.1) [0.1,1) [1,5) [5,10) >=10 degrees\n");
  for (const auto& r : rows)
    std::printf("  %-24s %7zu %7zu %7zu %7zu %7zu %9zu\n", r.name.c_str(), r.low[0], r.low[1], r.low[2], r.low[3],
                r.low[4], r.low[5]);
  if (rows.size() > 1)
    for (std::size_t i = 1; i < rows.size(); ++i)
      std::printf("aft/%s speed ratio (tets/s) %.3f wall, %.3f cpu (aft: %d region%s on %d thread%s; %s serial)\n",
                  rows[i].name.c_str(), (rows[0].tets / rows[0].wall) / (rows[i].tets / rows[i].wall),
                  (rows[0].tets / rows[0].cpu) / (rows[i].tets / rows[i].cpu), prm.regions, prm.regions == 1 ? "" : "s",
                  st.threads_used, st.threads_used == 1 ? "" : "s", rows[i].name.rfind("mesh3", 0) == 0 ? "Mesh_3 run" : "TetGen is");
  std::cout << st.summary() << "\n";
  if (o.histogram) {
    const std::size_t bins = rows[0].q.dihedral_histogram.size();
    std::printf("dihedral histogram (all 6 angles per tet), bins of %zu degrees:\n", 180 / bins);
    std::printf("  %-10s", "bin");
    for (const auto& r : rows) std::printf(" %24s", r.name.c_str());
    std::printf("\n");
    for (std::size_t b = 0; b < bins; ++b) {
      std::printf("  [%3zu,%3zu)", b * 180 / bins, (b + 1) * 180 / bins);
      for (const auto& r : rows) std::printf(" %24zu", b < r.q.dihedral_histogram.size() ? r.q.dihedral_histogram[b] : 0);
      std::printf("\n");
    }
  }
  if (!check.passed()) throw Algorithm_failure("bench aft: the mesh failed the check:\n" + volume::to_text(check));
}

void setup_bench_aft(CLI::App& app) {
  auto o = std::make_shared<Bench_options>();
  app.add_option("--surface", o->surface, "sphere (radius 10 mm), cylinder (radius 3 mm, length 30 mm), y (capped Y: radius 2/1.6 mm, length 12 mm, 30 deg) or a closed labelled surface file");
  app.add_option("--optimise-below", o->optimise_below, "aft: max-min smoothing of points whose worst tetrahedron is below this, degrees (default: the library's)");
  app.add_option("--smooth-below", o->smooth_below, "aft: smoothing tries points whose worst tetrahedron is below this, degrees (0: swap target + 10; default: the library's)");
  app.add_option("--insert-below", o->insert_below, "aft: sliver removal by point insertion below this, degrees (0: off; default: the library's)");
  app.add_option("--repair-below", o->repair_below,
                 "aft: sliver repair (a target's edge collapsed to a point placed by max-min) below this, degrees (0: off; default: the library's)");
  app.add_option("--insert-later-below", o->insert_later_below, "aft: from the second improvement pass on, insertion targets only below this too, degrees (default: the library's)");
  app.add_flag("--only-aft", o->only_aft, "run our mesher only (no TetGen, no Mesh_3)");
  app.add_flag("--no-tetgen-cavity-fill", o->no_tetgen_cavity_fill, cgal_vasc::aft::tool_cavity_filler_flag_help());
  app.add_option("--worst", o->worst, "list this many of our worst tetrahedra (what forces them)");
  app.add_flag("--reorient", o->reorient, "reverse an inward-oriented surface file (VMTK's STL)");
  app.add_flag("!--no-mesh3", o->mesh3, "skip CGAL Mesh_3 (serial, surface form, same size)");
  app.add_flag("!--no-tetgen-quality", o->tetgen_quality, "skip the second TetGen run (-q1.414/10)");
  app.add_option("--level", o->level, "Surface resolution: icosphere subdivisions, or cylinder points around / 12");
  app.add_option("--size", o->size_mm, "Target edge length in mm (0 = mean boundary edge length)");
  app.add_option("--improve-passes", o->improve_passes, "Quality improvement passes (swaps + smoothing)");
  app.add_option("--aft-regions", o->regions, "aft: 1 = serial front; 2 = two regions advanced independently, then the seam (doc/aft.md, session 9)");
  app.add_option("--threads", o->threads, "aft with --aft-regions 2: regions run at once (0 = automatic, 1 = one after the other: the same mesh)");
  app.add_option("--region-margin", o->region_margin, "aft with --aft-regions 2: half-width of the slab between the regions, relative to the size");
  app.add_flag("--no-insert-refine-refusal", o->no_insert_refine_refusal, "aft: the sliver insertion refines every apex search (no refusal after the coarse step; the same mesh, slower)");
  app.add_flag("--no-region-stalls", o->no_region_stalls, "aft with --aft-regions 2: a region leaves its stalls to the seam (no retreat, no star fill in the regions; session 9's rule)");
  app.add_option("--region-split", o->region_split,
                 "aft with --aft-regions 2: the regions' plane through the median of the boundary points (boundary) or of the enclosed volume (volume); default the library's")
      ->check(CLI::IsMember({"boundary", "volume"}));
  app.add_option("--improve-pieces", o->improve_pieces, "aft with --aft-regions 2: pieces of the improvement along the longest axis (2..250; default the library's, 8)");
  app.add_option("--repeat", o->repeat, "Runs of each mesher; the fastest (wall and CPU seconds separately) is reported");
  app.callback([o] { run_bench(*o); });
}

} // namespace

VASC_COMMAND("bench aft", 95, "Advancing-front mesher on synthetic surfaces: speed, dihedral angles, slivers", setup_bench_aft);

// vasc smooth IN OUT: non-shrinking lambda|mu smoothing (section 3.2); vasc bench smooth.
#include "command.h"
#include "surface_tool_io.h"

#include <cgal_vasc/core/cpu_time.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/improve/improve_surface.h>
#include <cgal_vasc/phantom/phantom.h>
#include <cgal_vasc/phantom/rasterize.h>
#include <cgal_vasc/surface/tessellate_direct.h>
#include <cgal_vasc/quality/quality.h>
#include <cgal_vasc/cut/labels.h>
#include <cgal_vasc/smooth/cgal_reference.h>
#include <cgal_vasc/smooth/smooth_surface.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/segment/segment.h>
#include <cgal_vasc/surface/marching_tetrahedra.h>
#include <cgal_vasc/surface/topology.h>

#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

namespace {

using namespace cgal_vasc;

struct Smooth_options {
  std::string in, out;
  smooth::Smoothing_parameters p;
  std::string scheme = "taubin", weights = "inverse-distance", sphere = "repulsion", rim = "slide";
  double sphere_scale = -1;
  double voxel_size = 1.0;
  bool report = false;
  bool no_guard = false;
  double max_volume_change = 0.5;
  std::string orient = "keep";
};

template <class E>
E parse_enum(const std::string& text, const std::map<std::string, E>& names, const std::string& what) {
  const auto it = names.find(text);
  if (it == names.end()) {
    std::string list;
    for (const auto& [k, v] : names)
      list += (list.empty() ? "" : ", ") + k;
    throw Invalid_input(what + ": unknown value '" + text + "' (" + list + ")");
  }
  return it->second;
}

void add_smoothing_options(CLI::App& app, Smooth_options& o) {
  app.add_option("--scheme", o.scheme, "taubin (section 3.2, non-shrinking) or laplacian (eq. 5 only)")
      ->capture_default_str();
  app.add_option("--weights", o.weights, "inverse-distance (eq. 7, phi = 1/|xi-xj|) or uniform")->capture_default_str();
  app.add_option("--lambda", o.p.lambda, "shrinking factor, eq. 5 (Taubin 1995, pass-band 0.1)")->capture_default_str();
  app.add_option("--mu", o.p.mu, "un-shrinking factor, eq. 8 (mu < -lambda)")->capture_default_str();
  app.add_option("--iterations", o.p.iterations, "lambda|mu iterations (two steps each)")->capture_default_str();
  app.add_option("--sphere", o.sphere,
                 "sphere-neighbour term: repulsion (default; doc/smooth.md), attraction (literal reading), off")
      ->capture_default_str();
  app.add_option("--sphere-scale", o.sphere_scale, "scale of the sphere term in both steps (section 3.2: 0.3)");
  app.add_option("--sphere-scale-lambda", o.p.sphere_scale_lambda, "scale of the sphere term in the lambda step")
      ->capture_default_str();
  app.add_option("--sphere-scale-mu", o.p.sphere_scale_mu, "scale of the sphere term in the mu step")
      ->capture_default_str();
  app.add_option("--sphere-exclude-rings", o.p.sphere_exclude_rings,
                 "points within this many rings of a vertex never act through the sphere term")
      ->capture_default_str();
  app.add_option("--rim", o.rim, "rim vertices (where two labels meet): slide (along the rim) or fixed")
      ->capture_default_str();
  app.add_option("--threads", o.p.threads,
                 "threads of the smoothing steps (0 = all cores; the result is the same bit for bit for any value)")
      ->capture_default_str();
}

void finish_smoothing_options(Smooth_options& o) {
  o.p.scheme = parse_enum<smooth::Smoothing_scheme>(
      o.scheme, {{"taubin", smooth::Smoothing_scheme::taubin}, {"laplacian", smooth::Smoothing_scheme::laplacian}},
      "--scheme");
  o.p.weights = parse_enum<smooth::Edge_weights>(
      o.weights, {{"inverse-distance", smooth::Edge_weights::inverse_distance}, {"uniform", smooth::Edge_weights::uniform}},
      "--weights");
  o.p.sphere = parse_enum<smooth::Sphere_term>(o.sphere,
                                               {{"repulsion", smooth::Sphere_term::repulsion},
                                                {"attraction", smooth::Sphere_term::attraction},
                                                {"off", smooth::Sphere_term::off}},
                                               "--sphere");
  o.p.rim = parse_enum<smooth::Rim_motion>(o.rim, {{"slide", smooth::Rim_motion::slide}, {"fixed", smooth::Rim_motion::fixed}},
                                           "--rim");
  if (o.sphere_scale >= 0)
    o.p.sphere_scale_lambda = o.p.sphere_scale_mu = o.sphere_scale;
  smooth::check_parameters(o.p);
}

void print_quality_line(std::ostream& out, const char* when, const quality::Surface_quality& q) {
  out << "  " << when << ": " << q.faces << " faces, max angle mean " << q.max_angle.mean << " p95 "
      << q.max_angle.p95 << " max " << q.max_angle.max << ", min angle min " << q.min_angle.min << ", "
      << (q.closed ? "closed" : "open") << ", " << (q.self_intersecting ? "SELF-INTERSECTING" : "no self-intersections")
      << ", volume " << q.volume << "\n";
}

void setup_smooth(CLI::App& app) {
  auto o = std::make_shared<Smooth_options>();
  app.add_option("IN", o->in, "input surface (.vtp .stl .ply .off .obj; labels and <IN>.labels.json names read)")
      ->required();
  app.add_option("OUT", o->out, "output surface (.vtp .stl .ply .off .obj; labels kept, <OUT>.labels.json when capped)")
      ->required();
  add_smoothing_options(app, *o);
  vasc::add_orient_option(app, o->orient);
  app.add_flag("--no-validity-guard", o->no_guard,
               "study the raw scheme: do not move vertices near new self-intersections back (the output is "
               "still checked and refused if invalid)");
  app.add_option("--max-volume-change", o->max_volume_change,
                 "refuse (nothing written) when the enclosed volume of a closed surface changes by more than this "
                 "fraction: the mesh is too coarse for lambda|mu, whose filter then shrinks it toward a point")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--report", o->report, "print what changed: constraints, sphere term, quality, fidelity to the input");
  app.add_option("--voxel-size", o->voxel_size, "voxel size in mm, for distances in voxels in the report")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.callback([o]() {
    finish_smoothing_options(*o);
    o->p.keep_valid = !o->no_guard;
    auto s = vasc::read_tool_surface(o->in, o->orient);
    vasc::require_no_defects(s.mesh, o->in, "smoothing");
    const Surface_mesh before = s.mesh;
    const auto st = smooth::smooth_surface(s.mesh, o->p, vasc::logger());
    vasc::require_no_defects(s.mesh, o->in, "smoothing", true);
    if (CGAL::is_closed(before)) {
      const double v0 = CGAL::Polygon_mesh_processing::volume(before), v1 = CGAL::Polygon_mesh_processing::volume(s.mesh);
      if (v0 != 0 && std::abs(v1 / v0 - 1) > o->max_volume_change) {
        std::ostringstream m;
        m << "smoothing of '" << o->in << "' changed the enclosed volume from " << v0 << " to " << v1 << " mm^3 ("
          << std::showpos << std::setprecision(3) << 100 * (v1 / v0 - 1) << std::noshowpos
          << " %, more than --max-volume-change " << o->max_volume_change
          << "): the mesh is too coarse for lambda|mu smoothing (refine it first, e.g. vasc remesh); nothing written";
        throw Algorithm_failure(m.str());
      }
    }
    cut::write_labelled_surface(o->out, s);
    if (o->report) {
      std::cout << smooth::to_string(st) << "\n";
      print_quality_line(std::cout, "before", quality::measure_quality(before));
      print_quality_line(std::cout, "after ", quality::measure_quality(s.mesh));
      quality::Fidelity_parameters fp;
      fp.voxel_size = o->voxel_size;
      std::cout << quality::to_string(quality::measure_fidelity(s.mesh, before, fp));
    }
  });
}

// ------------------------------------------------------------------------------------------------
// vasc bench smooth

struct Bench_options {
  std::vector<std::string> surfaces;
  int iterations = 30;
  int repeat = 3;
  long phantom_triangles = 1000000;
  bool improve = true;
  double skin = smooth::Smoothing_parameters{}.sphere_skin_rel;
  int threads = 2; // the parallel run of the defaults (wall time)
  bool morton = false; // also time a Morton-renumbered run (session 8: no gain; kept as a measurement)
};

double process_cpu_seconds() { // every thread of the process (the parallel run)
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

struct Timing {
  double cpu = 1e300;     // best thread CPU time of the calling thread (serial runs)
  double wall = 1e300;    // best wall time
  double process = 1e300; // best process CPU time (all threads)
};

// The vertices renumbered along a Morton (Z-order) curve of cells of twice the mean edge length:
// new_of[old] = new. Stencil rows keep their entry order (mapped to the new ids), so every
// per-vertex stencil sum is the same arithmetic in the same order.
std::vector<std::uint32_t> morton_order(const smooth::Smoothing_arrays& a) {
  const std::size_t n = a.size();
  double lo[3] = {1e300, 1e300, 1e300}, sum = 0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d)
      lo[d] = std::min(lo[d], a.xyz[3 * i + d]);
    for (auto k = a.ring_offsets[i]; k < a.ring_offsets[i + 1]; ++k) {
      const std::size_t j = a.ring[k];
      double l2 = 0;
      for (int d = 0; d < 3; ++d)
        l2 += (a.xyz[3 * j + d] - a.xyz[3 * i + d]) * (a.xyz[3 * j + d] - a.xyz[3 * i + d]);
      sum += std::sqrt(l2);
      ++count;
    }
  }
  const double inv = count ? double(count) / (2 * sum) : 1.0;
  auto spread = [](std::uint64_t v) { // 21 bits -> every third bit
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
  };
  std::vector<std::pair<std::uint64_t, std::uint32_t>> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t c[3];
    for (int d = 0; d < 3; ++d)
      c[d] = std::uint64_t(std::min(2097151.0, std::max(0.0, (a.xyz[3 * i + d] - lo[d]) * inv)));
    key[i] = {spread(c[0]) | spread(c[1]) << 1 | spread(c[2]) << 2, std::uint32_t(i)};
  }
  std::sort(key.begin(), key.end());
  std::vector<std::uint32_t> new_of(n);
  for (std::size_t k = 0; k < n; ++k)
    new_of[key[k].second] = std::uint32_t(k);
  return new_of;
}

// a renumbered by new_of (positions, both CSRs, modes, axes).
smooth::Smoothing_arrays renumbered(const smooth::Smoothing_arrays& a, const std::vector<std::uint32_t>& new_of) {
  const std::size_t n = a.size();
  std::vector<std::uint32_t> old_of(n);
  for (std::size_t i = 0; i < n; ++i)
    old_of[new_of[i]] = std::uint32_t(i);
  smooth::Smoothing_arrays b;
  b.xyz.resize(3 * n);
  b.axis.resize(3 * n);
  b.mode.resize(n);
  auto csr = [&](const std::vector<std::uint32_t>& off, const std::vector<std::uint32_t>& v,
                 std::vector<std::uint32_t>& boff, std::vector<std::uint32_t>& bv) {
    boff.assign(n + 1, 0);
    bv.resize(v.size());
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = old_of[k];
      boff[k + 1] = boff[k] + (off[i + 1] - off[i]);
      for (auto e = off[i]; e < off[i + 1]; ++e)
        bv[boff[k] + (e - off[i])] = new_of[v[e]];
    }
  };
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = old_of[k];
    for (int d = 0; d < 3; ++d) {
      b.xyz[3 * k + d] = a.xyz[3 * i + d];
      b.axis[3 * k + d] = a.axis[3 * i + d];
    }
    b.mode[k] = a.mode[i];
  }
  csr(a.ring_offsets, a.ring, b.ring_offsets, b.ring);
  csr(a.stencil_offsets, a.stencil, b.stencil_offsets, b.stencil);
  return b;
}

void bench_one(const std::string& name, const Surface_mesh& input, const Bench_options& o) {
  std::cout << "== " << name << ": " << num_vertices(input) << " vertices, " << num_faces(input) << " triangles, "
            << o.iterations << " iterations (x2 steps)\n";
  Stopwatch clock;
  const auto classification = smooth::classify_vertices(input);
  smooth::Smoothing_parameters defaults;
  const auto base = smooth::make_smoothing_arrays(input, classification, defaults);
  const double build_s = clock.seconds();
  const double updates = double(base.size()) * 2.0 * o.iterations;
  // Best of `repeat` runs in thread CPU time (the machine is shared: time spent descheduled is not
  // the kernel's); the copies of the input are made outside the timed part, for both.
  // Wall and process CPU time are recorded too (best of each), for the parallel run.
  auto best_of = [&](auto&& prepare, auto&& run) {
    Timing best;
    for (int r = 0; r < o.repeat; ++r) {
      prepare();
      const double c0 = thread_cpu_seconds(), p0 = process_cpu_seconds();
      Stopwatch wall;
      run();
      best.wall = std::min(best.wall, wall.seconds());
      best.cpu = std::min(best.cpu, thread_cpu_seconds() - c0);
      best.process = std::min(best.process, process_cpu_seconds() - p0);
    }
    return best;
  };
  std::vector<double> x;
  const Timing ref = best_of([&] { x = base.xyz; }, [&] {
    smooth::reference_taubin_uniform(x, base.ring_offsets, base.ring, defaults.lambda, defaults.mu, o.iterations);
  });
  const double t_ref = ref.cpu;
  smooth::Smoothing_arrays a;
  auto ours = [&](smooth::Edge_weights w, smooth::Sphere_term sph, smooth::Smoothing_statistics* keep, int threads) {
    smooth::Smoothing_parameters p;
    p.weights = w;
    p.sphere = sph;
    p.iterations = o.iterations;
    p.sphere_skin_rel = o.skin;
    p.threads = threads;
    return best_of([&] { a = base; }, [&] {
      smooth::Smoothing_statistics st;
      smooth::smooth_arrays(a, p, st);
      if (keep)
        *keep = st;
    });
  };
  smooth::Smoothing_statistics sphere_stats, parallel_stats;
  const double t_uniform = ours(smooth::Edge_weights::uniform, smooth::Sphere_term::off, nullptr, 1).cpu;
  const double t_inv = ours(smooth::Edge_weights::inverse_distance, smooth::Sphere_term::off, nullptr, 1).cpu;
  const Timing full = ours(smooth::Edge_weights::inverse_distance, smooth::Sphere_term::repulsion, &sphere_stats, 1);
  const double t_full = full.cpu;
  const std::vector<double> serial_result = a.xyz;
  const Timing par = ours(smooth::Edge_weights::inverse_distance, smooth::Sphere_term::repulsion, &parallel_stats,
                         o.threads);
  const bool same_bits = a.xyz == serial_result;
  auto line = [&](const char* what, double t) {
    std::cout << "  " << std::left << std::setw(46) << what << std::right << std::scientific << std::setprecision(3)
              << updates / t << " vertex updates/s  " << std::fixed << std::setprecision(3) << t << " CPU s  ratio "
              << t_ref / t << "\n";
  };
  std::cout << "  adjacency (CSR) + constraints built once in " << std::fixed << std::setprecision(3) << build_s << " s\n";
  line("reference: plain uniform Taubin, CSR", t_ref);
  line("ours: uniform weights, no sphere term", t_uniform);
  line("ours: 1/d weights, no sphere term", t_inv);
  line("ours: 1/d weights + sphere term (defaults)", t_full);
  std::cout << "  sphere term cost: " << std::setprecision(3) << t_full - t_inv << " s (" << std::setprecision(1)
            << 100.0 * (t_full - t_inv) / t_inv << " % of the 1/d run), " << sphere_stats.sphere_rebuilds
            << " list builds taking " << std::setprecision(3) << sphere_stats.sphere_seconds << " s, "
            << sphere_stats.sphere_requeries << " single-vertex searches (fast set up to " << sphere_stats.sphere_fast_max
            << "), "
            << sphere_stats.sphere_candidates << " candidate pairs, " << sphere_stats.sphere_interactions
            << " active pair-steps\n";
  std::cout << "  parallel (" << parallel_stats.threads << " threads, defaults): wall " << std::fixed << std::setprecision(3)
            << par.wall << " s, process CPU " << par.process << " s, result " << (same_bits ? "identical" : "DIFFERENT")
            << " to the serial one\n  wall-time ratios to the SERIAL reference loop (wall " << ref.wall
            << " s): serial defaults " << ref.wall / full.wall << " (wall " << full.wall << " s), "
            << parallel_stats.threads << " threads " << ref.wall / par.wall << "; speed-up " << full.wall / par.wall
            << "\n";
  std::cout << "  (vertices x iterations per second: ours " << std::scientific << std::setprecision(3)
            << double(base.size()) * o.iterations / t_full << ", reference "
            << double(base.size()) * o.iterations / t_ref << ")\n";
  // Morton renumbering for the whole run (arrays permuted in and positions permuted back out, both
  // inside the timed part): the 1/d loop keeps every sum's order, so its result must be the same
  // bits; the sphere term sums its neighbours in index order, so there it may differ by rounding.
  // Measured in session 8 (doc/smooth.md): no gain, slower on the ball; only with --morton.
  if (o.morton) {
    auto morton = [&](smooth::Sphere_term sph, std::vector<double>& result) {
      smooth::Smoothing_parameters p;
      p.sphere = sph;
      p.iterations = o.iterations;
      p.sphere_skin_rel = o.skin;
      return best_of([] {}, [&] {
        const auto new_of = morton_order(base);
        auto b = renumbered(base, new_of);
        smooth::Smoothing_statistics st;
        smooth::smooth_arrays(b, p, st);
        result.resize(base.xyz.size());
        for (std::size_t i = 0; i < base.size(); ++i)
          for (int d = 0; d < 3; ++d)
            result[3 * i + d] = b.xyz[3 * new_of[i] + d];
      }).cpu;
    };
    std::vector<double> plain_inv, r_inv, r_full;
    a = base;
    {
      smooth::Smoothing_parameters p;
      p.sphere = smooth::Sphere_term::off;
      p.iterations = o.iterations;
      smooth::Smoothing_statistics st;
      smooth::smooth_arrays(a, p, st);
      plain_inv = a.xyz;
    }
    const double t_m_inv = morton(smooth::Sphere_term::off, r_inv);
    const double t_m_full = morton(smooth::Sphere_term::repulsion, r_full);
    double dmax = 0;
    for (std::size_t k = 0; k < r_full.size(); ++k)
      dmax = std::max(dmax, std::abs(r_full[k] - serial_result[k]));
    line("ours: 1/d weights, Morton-renumbered run", t_m_inv);
    line("ours: defaults, Morton-renumbered run", t_m_full);
    std::cout << "  Morton renumbering: 1/d result " << (r_inv == plain_inv ? "identical" : "DIFFERENT")
              << " to the plain run; defaults: largest coordinate difference " << std::scientific
              << std::setprecision(3) << dmax << " (mesh units)\n";
  }
  if (o.improve) {
    Surface_mesh smoothed = input;
    (void)smooth::smooth_surface(smoothed, defaults);
    // Thread CPU time, with and without the self-intersection guard (same input, same run).
    for (const bool guard : {false, true}) {
      Surface_mesh m = smoothed;
      improve::Improve_parameters ip;
      ip.no_self_intersection = guard;
      const double c0 = thread_cpu_seconds();
      const auto st = improve::improve_surface(m, ip);
      const double t = thread_cpu_seconds() - c0;
      std::size_t tried = 0, done = st.collapses() + st.swaps() + st.moves();
      for (auto n : st.collapse)
        tried += n;
      for (auto n : st.swap)
        tried += n;
      for (auto n : st.move)
        tried += n;
      const std::size_t refused = st.collapse[std::size_t(improve::Collapse_result::self_intersection)] +
                                  st.swap[std::size_t(improve::Swap_result::self_intersection)] +
                                  st.move[std::size_t(improve::Move_result::self_intersection)];
      std::cout << "  improvement after smoothing, self-intersection guard " << (guard ? "on " : "off") << ": "
                << std::fixed << std::setprecision(3) << t << " CPU s, " << std::scientific << double(tried) / t
                << " operations tried/s, " << double(done) / t << " done/s (" << st.collapses() << " collapses, "
                << st.swaps() << " swaps, " << st.moves() << " centroid moves, " << refused
                << " refused as self-intersecting)\n";
    }
  }
}

void setup_bench_smooth(CLI::App& app) {
  auto o = std::make_shared<Bench_options>();
  app.add_option("--surface", o->surfaces, "surfaces to time (default: VMTK's aorta-surface.stl from the shared data)");
  app.add_option("--iterations", o->iterations, "lambda|mu iterations per run")->capture_default_str();
  app.add_option("--repeat", o->repeat, "runs per configuration (the best is reported)")->capture_default_str();
  app.add_option("--phantom-triangles", o->phantom_triangles,
                 "about this many triangles in the synthetic phantom (a voxelised ball, direct tessellation; 0: none)")
      ->capture_default_str();
  app.add_flag("!--no-improve", o->improve, "skip the improvement timing");
  app.add_option("--sphere-skin", o->skin,
                 "Verlet skin of the sphere search, relative to the mean edge length (performance only)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("--morton", o->morton,
               "also time a run with the vertices renumbered along a Morton curve (a measured negative result, doc/smooth.md)");
  app.add_option("--threads", o->threads,
                 "threads of the parallel run of the defaults (timed in wall time beside the serial runs)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  app.callback([o]() {
    std::vector<std::string> files = o->surfaces;
    if (files.empty())
      files.push_back(std::string(CGAL_VASC_SOURCE_DIR) + "/../shared/data/vmtk-aorta-mra/aorta-surface.stl");
    for (const auto& f : files)
      bench_one(f, cut::read_labelled_surface(f).mesh, *o);
    if (o->phantom_triangles > 0) {
      // A voxelised ball, directly tessellated: about 12 pi R^2 triangles for radius R voxels.
      const double radius = std::sqrt(double(o->phantom_triangles) / (12.0 * 3.14159265358979323846));
      const phantom::Sphere ball({0.31, 0.17, 0.23}, radius);
      Surface_mesh mesh;
      surface::tessellate_direct_mesh(phantom::rasterize_labels(ball, phantom::grid_around(ball, {1, 1, 1}, 2.0)), mesh);
      bench_one("voxelised ball phantom, radius " + std::to_string(radius) + " voxels, direct tessellation", mesh, *o);
    }
  });
}

// ------------------------------------------------------------------------------------------------
// vasc bench chain: tessellate -> smooth -> improve on the real segmentations, beside CGAL's own
// smoothing and remeshing on the same input, same metrics (issue 4).

struct Chain_options {
  std::vector<std::string> datasets{"aorta", "carotid", "avm"};
  std::string data_dir = std::string(CGAL_VASC_SOURCE_DIR) + "/../shared/data";
  bool self_intersections = true;
};

struct Chain_input {
  std::string name;
  image::Label_image labels;
};

// The segmentations (segment stage): doc/image.md (aorta: crop, normalise, region growing from the
// recorded seed, binarize); carotid.vtk and AVM.nii.gz: binarize (eq. 3) at the thresholds that
// the surface stage's real-data tests use (speed >= 200; real value >= 150).
Chain_input chain_segmentation(const std::string& which, const std::string& dir) {
  segment::Segment_parameters p;
  std::string file;
  if (which == "aorta") {
    file = dir + "/vmtk-aorta-mra/aorta.mha";
    segment::Crop_parameters c;
    c.box.low = {56, 84, 9};
    c.box.high = {94, 178, 23};
    p.crop = c;
    p.operations = {segment::Operation::normalise, segment::Operation::grow, segment::Operation::binarize};
    p.grow.seeds = {segment::Seed{{76.0 - 56, 119.0 - 84, 15.0 - 9}, segment::Seed::Units::voxels, {}, {}}};
  } else if (which == "carotid" || which == "avm") {
    file = dir + (which == "carotid" ? "/intracranial-pcmra/carotid.vtk" : "/cta-brain-avm/AVM.nii.gz");
    p.operations = {segment::Operation::binarize};
    p.binarize = segment::Binarize_parameters{which == "carotid" ? 200.0 : 150.0, 1e30};
  } else {
    throw Invalid_input("bench chain: unknown data set '" + which + "' (aorta, carotid, avm)");
  }
  auto r = segment::run_segmentation(io::read_image(file), p);
  return {which + " (" + file.substr(file.rfind('/') + 1) + ")", std::move(r.labels)};
}

void bench_chain(const Chain_options& o) {
  std::printf("vasc bench chain: segmentation -> direct tessellation (largest component) -> smoothing/improvement;\n"
              "distances from the vertices to the segmentation's iso-surface (marching tetrahedra of the labels at 0.5),\n"
              "in mm and in voxels (smallest spacing); volume change against the voxel-face surface\n");
  for (const auto& which : o.datasets) {
    Stopwatch clock;
    const auto in = chain_segmentation(which, o.data_dir);
    const double voxel = in.labels.geometry().min_spacing();
    auto soup = surface::tessellate_direct(in.labels);
    surface::Component_selection sel;
    sel.keep_largest = 1;
    surface::select_components(soup, sel);
    Surface_mesh voxel_faces;
    surface::to_mesh(soup, voxel_faces);
    image::Image_f f(in.labels.geometry(), 0.0f);
    for (std::size_t n = 0; n < f.size(); ++n)
      f[n] = in.labels[n] ? 1.0f : 0.0f;
    Surface_mesh iso;
    surface::to_mesh(surface::marching_tetrahedra(f), iso);
    quality::Quality_parameters qp;
    qp.check_self_intersections = o.self_intersections;
    const double v0 = quality::measure_quality(voxel_faces, qp).volume;
    std::printf("\n== %s: spacing %.3f x %.3f x %.3f mm, %zu triangles, %zu vertices (segmentation + tessellation %.2f s)\n",
                in.name.c_str(), in.labels.geometry().spacing[0], in.labels.geometry().spacing[1],
                in.labels.geometry().spacing[2], soup.triangles.size(), soup.points.size(), clock.seconds());
    std::printf("  %-52s %7s | %-26s | %7s %7s | %6s %6s %6s | %4s %5s\n", "method", "time s",
                "to iso-surface max/p95/mean", "max vx", "dV %", "minang", "maxang", "p95", "self", "faces");
    auto row = [&](const std::string& name, const Surface_mesh& m, double seconds) {
      const auto q = quality::measure_quality(m, qp);
      std::vector<Point_3> pts(m.points().begin(), m.points().end());
      std::vector<double> d = quality::distances_to_mesh(pts, iso);
      const auto s = quality::summarize(d);
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.3f/%.3f/%.3f mm", s.max, s.p95, s.mean);
      std::printf("  %-52s %7.2f | %-26s | %7.3f %+7.2f | %6.2f %6.1f %6.1f | %4s %5zu\n", name.c_str(), seconds, buf,
                  s.max / voxel, 100.0 * (q.volume - v0) / v0, q.min_angle.min, q.max_angle.mean, q.max_angle.p95,
                  !q.self_intersections_checked ? "-" : (q.self_intersecting ? "YES" : "no"), q.faces);
    };
    row("voxel faces (input)", voxel_faces, 0.0);
    {
      Surface_mesh m = voxel_faces;
      Stopwatch c;
      (void)smooth::smooth_surface(m, smooth::Smoothing_parameters{});
      const double ts = c.seconds();
      row("ours: lambda|mu 1/d + sphere term (defaults)", m, ts);
      c.restart();
      (void)improve::improve_surface(m, improve::Improve_parameters{});
      if (m.has_garbage())
        m.collect_garbage();
      row("ours: + improve (collapse, swap, centroid)", m, ts + c.seconds());
    }
    for (const auto method : {smooth::Cgal_method::smooth_shape, smooth::Cgal_method::angle_smoothing_relaxation,
                              smooth::Cgal_method::isotropic_remeshing}) {
      Surface_mesh m = voxel_faces;
      Stopwatch c;
      try {
        smooth::run_cgal_reference(m, method);
      } catch (const std::exception& e) {
        std::printf("  %-52s failed: %s\n", smooth::to_string(method), e.what());
        continue;
      }
      row(smooth::to_string(method), m, c.seconds());
    }
  }
}

void setup_bench_chain(CLI::App& app) {
  auto o = std::make_shared<Chain_options>();
  app.add_option("--datasets", o->datasets, "aorta (vmtk-aorta-mra), carotid (intracranial-pcmra), avm (cta-brain-avm)")
      ->delimiter(',');
  app.add_option("--data", o->data_dir, "the shared data folder")->capture_default_str();
  app.add_flag("!--no-self-intersections", o->self_intersections, "skip the exact self-intersection test");
  app.callback([o] { bench_chain(*o); });
}

} // namespace


VASC_COMMAND("smooth", 40, "non-shrinking lambda|mu smoothing with the sphere-neighbour term (paper 3.2)", setup_smooth);
VASC_COMMAND("bench chain", 945, "tessellate -> smooth -> improve on the real data beside CGAL smoothing/remeshing",
             setup_bench_chain);
VASC_COMMAND("bench smooth", 940, "smoothing and improvement throughput beside a plain CSR Taubin loop", setup_bench_smooth);

// Quality improvement by regions (Aft_parameters::regions = 2; doc/aft.md, sessions 10-12): the
// tetrahedra are cut along the longest axis of the boundary's bounding box into two sides of the
// plane that halves the estimated work (improve_pieces 0, session 12: improvement_work_cut) or into
// improve_pieces pieces of equal tetrahedron counts (cuts at the quantiles of the centroids); a tetrahedron
// strictly between two cuts belongs to that piece, one across a cut to none (C). The pieces are
// improved by improve_tetrahedra, each as a mesh of its own whose points on its boundary are
// fixed, taken in index order by whichever of the two threads is free (session 11; session 10 had
// two sides of the regions' plane, and the sides' CPU was 60 / 40 on the aorta); then the slabs around
// the cuts (the tetrahedra touching a point of C, slab_layers rings), in which the former
// interface points are interior and may move, the same way. The pieces are merged back.
//
// Why a sub-mesh's improvement leaves its boundary as it is (improve_tetrahedra.cpp, checked in
// session 10): an edge is removed only when the tetrahedra around it (those of the sub-mesh)
// close a ring, which they do only when the edge is interior to the sub-mesh; a face is swapped
// (2-3) only when two tetrahedra of the sub-mesh share it; an insertion cavity is a set of the
// sub-mesh's tetrahedra replaced by the star of its faces seen once, and a cut face of the
// sub-mesh is seen once in any cavity that contains its tetrahedron, so it stays as a face of the
// star; only points with movable = true move, and here a point is movable only when every
// tetrahedron around it in the whole mesh is in the sub-mesh. So the cut faces, their edges and
// points are unchanged and the pieces fit together again; each piece changes only its own
// tetrahedra and private points, so they do not interfere. verify_tiling checks the result.
//
// Determinism: the pieces (and the slabs) share nothing mutable (each has its own statistics and
// copies, and reads the mesh only), so a piece's result does not depend on the thread that ran it
// or when; the merge numbers them in index order, so the mesh does not depend on the thread count.
#include <cgal_vasc/aft/internal/aft_internal.h>
#include <cgal_vasc/core/cpu_time.h>
#include <cgal_vasc/core/logger.h>


#include <algorithm>
#include <atomic>
#include <functional>
#include <cmath>

namespace cgal_vasc::aft::internal {

namespace {
constexpr u32 none = 0xffffffffu;
// Rings of tetrahedra around C's points that make the serial slab (1: the tetrahedra touching a
// point of a straddling tetrahedron).
constexpr int slab_layers = 1;

// The improvement's quality measure (improve_tetrahedra.cpp: acos, atan2 below 1 degree).
double tet_quality(const std::vector<Point_3>& P, const Tet& t) {
  const double q = min_dihedral(P[t[0]], P[t[1]], P[t[2]], P[t[3]]);
  return q < 1.0 ? min_dihedral_deg(P[t[0]], P[t[1]], P[t[2]], P[t[3]]) : q;
}

struct Figures {
  double min = 180, sum = 0;
  std::size_t count = 0, slivers = 0, slivers_at_boundary = 0;
  // One tetrahedron of quality q (a sliver below 10 degrees; at the boundary: a fixed point).
  void add(double q, bool at_boundary) {
    min = std::min(min, q);
    sum += q;
    ++count;
    slivers += q < 10;
    slivers_at_boundary += q < 10 && at_boundary;
  }
  // The figures of another range after this one's.
  void merge(const Figures& o) {
    min = std::min(min, o.min);
    sum += o.sum;
    count += o.count;
    slivers += o.slivers;
    slivers_at_boundary += o.slivers_at_boundary;
  }
};
bool has_fixed_point(const std::vector<std::uint8_t>& movable, const Tet& x) {
  return !movable[x[0]] || !movable[x[1]] || !movable[x[2]] || !movable[x[3]];
}

// Figures of the tetrahedra with `select(t)` (all when select is empty); at the boundary = with a
// point not movable in the whole mesh.
Figures figures_of_range(const std::vector<Point_3>& P, const std::vector<Tet>& T, const std::vector<std::uint8_t>& movable,
                         const std::vector<std::uint8_t>* select, std::uint8_t value, std::size_t t0, std::size_t t1,
                         std::vector<double>* quality) {
  Figures f;
  for (std::size_t t = t0; t < t1; ++t) {
    if (select && (*select)[t] != value) continue;
    const double q = tet_quality(P, T[t]);
    if (quality) (*quality)[t] = q;
    f.add(q, q < 10 && has_fixed_point(movable, T[t]));
  }
  return f;
}

// The same figures, the tetrahedra in two halves side by side (session 11: five passes over the
// whole mesh were serial; only the mean's rounding depends on the split, and it is a fixed split).
// `quality` (when given, of T's size): each selected tetrahedron's quality.
Figures figures(const Aft_parameters& prm, Aft_statistics& st, const std::vector<Point_3>& P, const std::vector<Tet>& T,
                const std::vector<std::uint8_t>& movable, const std::vector<std::uint8_t>* select, std::uint8_t value,
                std::vector<double>* quality = nullptr) {
  Figures a, b;
  const std::size_t half = T.size() / 2;
  double cpu = 0;
  run_side_by_side(prm, [&] { a = figures_of_range(P, T, movable, select, value, 0, half, quality); },
                   [&] { b = figures_of_range(P, T, movable, select, value, half, T.size(), quality); }, cpu);
  st.cpu_seconds_other_threads += cpu;
  a.merge(b);
  return a;
}

// One pass for two figures (session 12: the phase after the pieces needs both): of the whole mesh
// and of the tetrahedra with label[t] == 0, in two halves side by side.
void figures_whole_and_unlabelled(const Aft_parameters& prm, Aft_statistics& st, const std::vector<Point_3>& P,
                                  const std::vector<Tet>& T, const std::vector<std::uint8_t>& movable,
                                  const std::vector<std::uint8_t>& label, Figures& whole, Figures& unlabelled) {
  Figures w[2], u[2];
  auto run = [&](std::size_t t0, std::size_t t1, Figures& fw, Figures& fu) {
    for (std::size_t t = t0; t < t1; ++t) {
      const double q = tet_quality(P, T[t]);
      const bool at_boundary = q < 10 && has_fixed_point(movable, T[t]);
      fw.add(q, at_boundary);
      if (label[t] == 0) fu.add(q, at_boundary);
    }
  };
  const std::size_t half = T.size() / 2;
  double cpu = 0;
  run_side_by_side(prm, [&] { run(0, half, w[0], u[0]); }, [&] { run(half, T.size(), w[1], u[1]); }, cpu);
  st.cpu_seconds_other_threads += cpu;
  w[0].merge(w[1]);
  u[0].merge(u[1]);
  whole = w[0];
  unlabelled = u[0];
}

void set_mesh_figures(Improve_pass_record& r, const Figures& f) {
  r.min_dihedral_deg = f.min;
  r.mean_min_dihedral_deg = f.count ? f.sum / f.count : 0;
  r.slivers = f.slivers;
  r.slivers_at_boundary = f.slivers_at_boundary;
}

struct Sub {
  std::vector<u32> global; // local point -> global point (the input points of the sub-mesh)
  std::size_t n_fixed = 0; // local points [0, n_fixed) are fixed; they come first and stay in order
  std::vector<Point_3> P;
  std::vector<Tet> T;
  std::vector<std::uint8_t> mov;
  std::size_t n_input_tets = 0;
  Aft_statistics st;
};

// The sub-mesh of the tetrahedra with label[t] == value. A point is movable in it when it is
// movable in the whole mesh and every tetrahedron around it has the label.
void extract(const std::vector<Point_3>& P, const std::vector<Tet>& T, const std::vector<std::uint8_t>& movable,
             const std::vector<std::uint8_t>& label, std::uint8_t value, Sub& s) {
  std::vector<u32> total(P.size(), 0), in(P.size(), 0);
  for (std::size_t t = 0; t < T.size(); ++t)
    for (u32 v : T[t]) {
      ++total[v];
      if (label[t] == value) ++in[v];
    }
  std::vector<u32> local(P.size(), none);
  s.global.clear();
  for (int pass = 0; pass < 2; ++pass) // fixed points first, then the movable ones
    for (u32 v = 0; v < P.size(); ++v) {
      if (in[v] == 0) continue;
      const bool mov = movable[v] && in[v] == total[v];
      if (mov != (pass == 1)) continue;
      local[v] = static_cast<u32>(s.global.size());
      s.global.push_back(v);
    }
  s.n_fixed = 0;
  s.P.clear();
  s.mov.clear();
  for (u32 v : s.global) {
    const bool mov = movable[v] && in[v] == total[v];
    s.P.push_back(P[v]);
    s.mov.push_back(mov ? 1 : 0);
    if (!mov) ++s.n_fixed;
  }
  s.T.clear();
  for (std::size_t t = 0; t < T.size(); ++t)
    if (label[t] == value) {
      const Tet& x = T[t];
      s.T.push_back({local[x[0]], local[x[1]], local[x[2]], local[x[3]]});
    }
  s.n_input_tets = s.T.size();
}

// Puts the improved sub-meshes back: the points private to a sub-mesh (its movable ones) are
// replaced by what it returned (appended, in sub-mesh order), its tetrahedra by its tetrahedra;
// every other point keeps its relative order (the boundary points stay first).
void merge(std::vector<Point_3>& P, std::vector<Tet>& T, std::vector<std::uint8_t>& movable,
           const std::vector<std::uint8_t>& label, const std::vector<Sub*>& subs, const std::vector<std::uint8_t>& values) {
  std::vector<std::uint8_t> privat(P.size(), 0);
  for (const Sub* s : subs)
    for (std::size_t i = s->n_fixed; i < s->global.size(); ++i) privat[s->global[i]] = 1;
  std::vector<u32> remap(P.size(), none);
  std::vector<Point_3> np;
  std::vector<std::uint8_t> nm;
  np.reserve(P.size());
  for (u32 v = 0; v < P.size(); ++v)
    if (!privat[v]) {
      remap[v] = static_cast<u32>(np.size());
      np.push_back(P[v]);
      nm.push_back(movable[v]);
    }
  std::vector<Tet> nt;
  nt.reserve(T.size());
  for (std::size_t t = 0; t < T.size(); ++t) {
    if (std::find(values.begin(), values.end(), label[t]) != values.end()) continue;
    const Tet& x = T[t];
    nt.push_back({remap[x[0]], remap[x[1]], remap[x[2]], remap[x[3]]});
  }
  for (const Sub* s : subs) {
    std::vector<u32> g(s->P.size());
    for (std::size_t i = 0; i < s->P.size(); ++i) {
      if (i < s->n_fixed) {
        g[i] = remap[s->global[i]];
      } else {
        g[i] = static_cast<u32>(np.size());
        np.push_back(s->P[i]);
        nm.push_back(1);
      }
    }
    for (const Tet& x : s->T) nt.push_back({g[x[0]], g[x[1]], g[x[2]], g[x[3]]});
  }
  P.swap(np);
  T.swap(nt);
  movable.swap(nm);
}

// Pass i of the sub-meshes run side by side as one record: operations, tries and CPU summed; mesh
// figures from each sub-mesh's record after its pass i (its last when it stopped earlier) and the
// figures of the rest, which the phase does not change: min of the minima, slivers summed, mean
// weighted by the sub-meshes' input sizes. A sub-mesh counts at its boundary the slivers with a
// point fixed in it (its cut points included), so slivers_at_boundary is an upper bound in these
// records; the last record of each phase is replaced by the exact figures of the merged mesh.
void append_phase_log(std::vector<Improve_pass_record>& log, const std::vector<const Sub*>& subs, const Figures& rest) {
  std::size_t passes = 0;
  for (const Sub* s : subs) passes = std::max(passes, s->st.improve_pass_log.size());
  for (std::size_t i = 1; i < passes; ++i) {
    Improve_pass_record r;
    Figures f = rest;
    for (const Sub* s : subs) {
      const auto& sl = s->st.improve_pass_log;
      if (sl.empty()) continue;
      if (i < sl.size()) {
        const Improve_pass_record& x = sl[i];
        r.swaps += x.swaps;
        r.moves += x.moves;
        r.inserted += x.inserted;
        r.swap_tries += x.swap_tries;
        r.smooth_tries += x.smooth_tries;
        r.insert_tries += x.insert_tries;
        r.cpu_swap += x.cpu_swap;
        r.cpu_smooth += x.cpu_smooth;
        r.cpu_insert += x.cpu_insert;
      }
      const Improve_pass_record& m = sl[std::min(i, sl.size() - 1)];
      f.min = std::min(f.min, m.min_dihedral_deg);
      f.sum += m.mean_min_dihedral_deg * static_cast<double>(s->n_input_tets);
      f.count += s->n_input_tets;
      f.slivers += m.slivers;
      f.slivers_at_boundary += m.slivers_at_boundary;
    }
    set_mesh_figures(r, f);
    log.push_back(r);
  }
}

void run_sub(Sub& s, const Aft_parameters& prm) {
  if (s.T.empty()) return;
  improve_tetrahedra(s.P, s.T, s.mov, prm, s.st);
}
// Tasks 0..n-1, each writing only its own results: with the threads resolved as run_side_by_side
// does, to 2, this thread and one worker each take the next task in index order until none is left
// (so the load balances itself); otherwise all in order. Which thread runs a task does not change
// its result. `cpu[0]`, `cpu[1]`: thread CPU seconds of this thread's and the worker's share.
void run_tasks(const Aft_parameters& prm, std::size_t n, const std::function<void(std::size_t)>& task, double cpu[2]) {
  std::atomic<std::size_t> next{0};
  auto take = [&] {
    for (std::size_t i; (i = next.fetch_add(1)) < n;) task(i);
  };
  const Cpu_stopwatch mine;
  run_side_by_side(prm, take, take, cpu[1]);
  cpu[0] = mine.seconds();
}

// One phase: the sub-meshes labelled 1..n (label[t] = k + 1; 0 = left alone) extracted (reads only)
// and improved by whichever thread takes each (run_tasks), merged back in label order; their counts
// summed into `st`, their pass records appended as the phase's, the threads' CPU added. `rest`: the
// figures of the tetrahedra labelled 0 when known (else computed here). With `exact_last`, the last
// record appended is replaced by the merged mesh's exact figures; otherwise the caller does that
// (`appended` tells whether there is one). Returns the tetrahedra the sub-meshes held.
std::size_t improve_labelled(const Aft_parameters& prm, Aft_statistics& st, std::vector<Point_3>& points,
                             std::vector<Tet>& tets, std::vector<std::uint8_t>& movable,
                             const std::vector<std::uint8_t>& label, std::size_t n, const Figures* known_rest,
                             bool exact_last, bool& appended) {
  std::vector<Sub> parts(n);
  const Figures rest = known_rest ? *known_rest : figures(prm, st, points, tets, movable, &label, 0);
  double cpu[2] = {0, 0};
  run_tasks(prm, n, [&](std::size_t k) {
    extract(points, tets, movable, label, static_cast<std::uint8_t>(k + 1), parts[k]);
    run_sub(parts[k], prm);
  }, cpu);
  st.cpu_seconds_other_threads += cpu[1];
  st.cpu_seconds_improve_caller += cpu[0];
  st.cpu_seconds_improve_worker += cpu[1];
  std::vector<Sub*> subs;
  std::vector<const Sub*> csubs;
  std::vector<std::uint8_t> values;
  std::size_t held = 0;
  for (std::size_t k = 0; k < n; ++k) {
    subs.push_back(&parts[k]);
    csubs.push_back(&parts[k]);
    values.push_back(static_cast<std::uint8_t>(k + 1));
    add_counts(st, parts[k].st);
    held += parts[k].n_input_tets;
  }
  const std::size_t log_before = st.improve_pass_log.size();
  append_phase_log(st.improve_pass_log, csubs, rest);
  merge(points, tets, movable, label, subs, values);
  appended = st.improve_pass_log.size() > log_before;
  if (appended && exact_last) set_mesh_figures(st.improve_pass_log.back(), figures(prm, st, points, tets, movable, nullptr, 0));
  return held;
}

} // namespace

void add_counts(Aft_statistics& st, const Aft_statistics& s) {
  // The front's (a region's mesher)
  st.tetrahedra_by_front += s.tetrahedra_by_front;
  st.postponed_faces += s.postponed_faces;
  st.retreats += s.retreats;
  st.tetrahedra_removed_by_retreat += s.tetrahedra_removed_by_retreat;
  st.star_fills += s.star_fills;
  st.tetrahedra_by_star_fill += s.tetrahedra_by_star_fill;
  st.region_left_outside += s.region_left_outside;
  st.region_left_candidate += s.region_left_candidate;
  st.region_left_margin += s.region_left_margin;
  st.region_left_stalled += s.region_left_stalled;
  for (std::size_t k = 0; k < st.refusals.size(); ++k) st.refusals[k] += s.refusals[k];
  // The improvement's (a sub-mesh's)
  st.swaps_2_3 += s.swaps_2_3;
  st.swaps_3_2 += s.swaps_3_2;
  st.swaps_4_4 += s.swaps_4_4;
  st.swaps_5_6 += s.swaps_5_6;
  st.swaps_6_8_7_10 += s.swaps_6_8_7_10;
  st.smoothing_moves += s.smoothing_moves;
  st.optimised_points += s.optimised_points;
  st.inserted_points += s.inserted_points;
  st.insert_cavities_refused_by_wedge += s.insert_cavities_refused_by_wedge;
  st.insert_refinements_refused += s.insert_refinements_refused;
  st.repair_cavities += s.repair_cavities;
  st.repaired_points += s.repaired_points;
}

std::uint64_t improvement_work(double quality, bool fixed_point, double target_deg) {
  return 1 + (quality < target_deg ? improvement_work_target : 0) +
         (quality < improvement_work_sliver_deg && fixed_point ? improvement_work_fixed_sliver : 0);
}

// The histogram of the centroids in 4096 bins over [lo, hi] (the boundary's extent, which holds
// every point) is summed in two halves side by side (integer weights: the same sums in any order),
// then the bin where the sum reaches half is sorted by (centroid, index).
double improvement_work_cut(const Aft_parameters& prm, const std::vector<Point_3>& P, const std::vector<Tet>& T,
                            const std::vector<std::uint8_t>& movable, const std::vector<double>& quality, int axis,
                            double lo, double hi, double fallback, double* cpu_other_threads) {
  constexpr int bins = 4096;
  if (T.empty() || !(hi > lo)) return fallback;
  const double scale = bins / (hi - lo);
  auto centroid = [&](const Tet& x) { return (P[x[0]][axis] + P[x[1]][axis] + P[x[2]][axis] + P[x[3]][axis]) / 4; };
  auto bin_of = [&](double c) {
    return static_cast<int>(std::min<double>(bins - 1, std::max<double>(0, std::floor((c - lo) * scale))));
  };
  auto work = [&](std::size_t t) {
    return improvement_work(quality[t], has_fixed_point(movable, T[t]), prm.improve_target_dihedral_deg);
  };
  std::vector<std::uint16_t> bin(T.size());
  std::vector<std::uint64_t> ha(bins, 0), hb(bins, 0);
  auto weigh = [&](std::size_t t0, std::size_t t1, std::vector<std::uint64_t>& h) {
    for (std::size_t t = t0; t < t1; ++t) {
      const int b = bin_of(centroid(T[t]));
      bin[t] = static_cast<std::uint16_t>(b);
      h[static_cast<std::size_t>(b)] += work(t);
    }
  };
  const std::size_t half = T.size() / 2;
  double cpu = 0;
  run_side_by_side(prm, [&] { weigh(0, half, ha); }, [&] { weigh(half, T.size(), hb); }, cpu);
  if (cpu_other_threads) *cpu_other_threads += cpu;
  std::uint64_t total = 0;
  for (int b = 0; b < bins; ++b) total += ha[b] += hb[b];
  // The first bin at which the sum reaches half, then the tetrahedron in it at which it does.
  std::uint64_t below = 0;
  int b = 0;
  while (b < bins - 1 && 2 * (below + ha[b]) < total) below += ha[b++];
  std::vector<std::pair<double, std::size_t>> in;
  for (std::size_t t = 0; t < T.size(); ++t)
    if (bin[t] == b) in.emplace_back(centroid(T[t]), t);
  std::sort(in.begin(), in.end());
  for (const auto& [c, t] : in) {
    below += work(t);
    if (2 * below >= total) return c;
  }
  return in.empty() ? fallback : in.back().first;
}

double improve_tetrahedra_by_regions(std::vector<Point_3>& points, std::vector<Tet>& tets,
                                     const std::vector<std::uint8_t>& movable_in, const Aft_parameters& prm,
                                     Aft_statistics& st) {
  std::vector<std::uint8_t> movable = movable_in;
  // The axis: the longest of the boundary points' bounding box (region_plane's).
  std::vector<Point_3> bpts;
  for (std::size_t v = 0; v < points.size(); ++v)
    if (!movable[v]) bpts.push_back(points[v]);
  int axis = 0;
  double split = 0;
  region_plane(bpts, axis, split);
  double lo = 1e300, hi = -1e300;
  for (const Point_3& p : bpts) {
    lo = std::min(lo, p[axis]);
    hi = std::max(hi, p[axis]);
  }
  // improve_pieces 0: the two sides of the regions' plane (session 10); else that many pieces.
  const std::size_t K = prm.improve_pieces == 0 ? 2 : static_cast<std::size_t>(std::max(2, std::min(prm.improve_pieces, 250)));

  st.improve_pass_log.clear();
  Improve_pass_record first;
  std::vector<double> quality(tets.size());
  const Figures before = figures(prm, st, points, tets, movable, nullptr, 0, &quality);
  set_mesh_figures(first, before);
  st.improve_pass_log.push_back(first);

  // The cuts: K - 1 planes across the axis at the quantiles of the tetrahedra's centroids (equal
  // counts; nth_element on a copy: deterministic).
  std::vector<double> cuts;
  if (prm.improve_pieces == 0) {
    cuts.push_back(improvement_work_cut(prm, points, tets, movable, quality, axis, lo, hi, split, &st.cpu_seconds_other_threads));
  } else {
    std::vector<double> c(tets.size());
    for (std::size_t t = 0; t < tets.size(); ++t) {
      const Tet& x = tets[t];
      c[t] = (points[x[0]][axis] + points[x[1]][axis] + points[x[2]][axis] + points[x[3]][axis]) / 4;
    }
    std::size_t from = 0;
    for (std::size_t j = 1; j < K && !c.empty(); ++j) {
      const std::size_t r = j * c.size() / K;
      std::nth_element(c.begin() + static_cast<std::ptrdiff_t>(from), c.begin() + static_cast<std::ptrdiff_t>(r), c.end());
      cuts.push_back(c[r]);
      from = r;
    }
  }
  // The first cut at or above a tetrahedron's lowest point, and whether the tetrahedron lies
  // strictly between two cuts (then it is in piece `k`, label k + 1).
  auto cut_of = [&](const Tet& x, bool& inside) {
    double lo = 1e300, hi = -1e300;
    for (u32 v : x) {
      lo = std::min(lo, points[v][axis]);
      hi = std::max(hi, points[v][axis]);
    }
    const std::size_t k = static_cast<std::size_t>(std::lower_bound(cuts.begin(), cuts.end(), lo) - cuts.begin());
    inside = k == cuts.size() || hi < cuts[k];
    return k;
  };

  // Phase 1: the pieces (label k + 1) side by side; the tetrahedra across a cut (label 0) wait.
  std::vector<std::uint8_t> label(tets.size(), 0);
  for (std::size_t t = 0; t < tets.size(); ++t) {
    bool inside = false;
    const std::size_t k = cut_of(tets[t], inside);
    label[t] = inside ? static_cast<std::uint8_t>(k + 1) : 0;
  }
  Stopwatch clock;
  st.cpu_seconds_improve_caller = st.cpu_seconds_improve_worker = 0;
  bool pieces_logged = false, slabs_logged = false;
  st.improve_piece_tetrahedra = improve_labelled(prm, st, points, tets, movable, label, K, nullptr, false, pieces_logged);
  st.improve_split_axis = axis;
  st.improve_cut = cuts.size() == 1 ? cuts.front() : 0;
  st.improve_pieces = static_cast<int>(K);
  st.seconds_improve_pieces = clock.seconds();
  clock.restart();

  // Phase 2: the slabs around the cuts, side by side: slab j (label j + 1) = the tetrahedra touching
  // a point of a tetrahedron across cut j (the first cut above its lowest point). A tetrahedron
  // touching the points of two such groups goes to the lower cut's slab: the slabs stay disjoint
  // (a point shared by two slabs is fixed in both). After the merge the tetrahedra across the cuts
  // are the first ones (merge keeps the unlabelled tetrahedra first, in order); their points did
  // not move (each has a tetrahedron outside every piece), so cut_of gives the same cut.
  const std::size_t n_c = static_cast<std::size_t>(std::count(label.begin(), label.end(), std::uint8_t(0)));
  const std::size_t n_slabs = cuts.size();
  std::vector<std::uint8_t> near(points.size(), 0); // 1 + the lowest cut index of a tetrahedron across it
  for (std::size_t t = 0; t < n_c; ++t) {
    bool inside = false;
    const auto j = static_cast<std::uint8_t>(std::min(cut_of(tets[t], inside), n_slabs - 1) + 1);
    for (u32 v : tets[t])
      if (near[v] == 0 || j < near[v]) near[v] = j;
  }
  std::vector<std::uint8_t> slab(tets.size(), 0);
  for (int layer = 0; layer < slab_layers; ++layer) {
    for (std::size_t t = 0; t < tets.size(); ++t)
      for (u32 v : tets[t])
        if (near[v] && (slab[t] == 0 || near[v] < slab[t])) slab[t] = near[v];
    if (layer + 1 < slab_layers)
      for (std::size_t t = 0; t < tets.size(); ++t)
        if (slab[t])
          for (u32 v : tets[t])
            if (near[v] == 0 || slab[t] < near[v]) near[v] = slab[t];
  }
  // The pieces' last record (the merged mesh) and the figures outside the slabs in one pass.
  Figures merged, outside;
  figures_whole_and_unlabelled(prm, st, points, tets, movable, slab, merged, outside);
  if (pieces_logged) set_mesh_figures(st.improve_pass_log.back(), merged);
  st.improve_slab_tetrahedra = improve_labelled(prm, st, points, tets, movable, slab, n_slabs, &outside, true, slabs_logged);
  st.seconds_improve_slabs = clock.seconds();
  return before.min;
}

} // namespace cgal_vasc::aft::internal

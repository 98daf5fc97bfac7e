// The smoothing kernel on flat arrays (section 3.2) and the default instantiation.
#include <cgal_vasc/smooth/smooth_surface.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <utility>

#include <emmintrin.h>

#ifdef CGAL_VASC_HAVE_TBB
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#endif

namespace cgal_vasc::smooth {

void check_parameters(const Smoothing_parameters& p) {
  auto bad = [](const std::string& what) { throw Invalid_input("smoothing parameters: " + what); };
  if (!std::isfinite(p.lambda) || p.lambda <= 0 || p.lambda >= 1)
    bad("lambda must be in (0, 1), got " + std::to_string(p.lambda));
  if (p.scheme == Smoothing_scheme::taubin && (!std::isfinite(p.mu) || p.mu >= -p.lambda || p.mu <= -1))
    bad("mu must satisfy -1 < mu < -lambda (eq. 8), got " + std::to_string(p.mu));
  if (p.iterations < 0 || p.iterations > 100000)
    bad("iterations must be in [0, 100000], got " + std::to_string(p.iterations));
  if (!std::isfinite(p.sphere_scale_lambda) || p.sphere_scale_lambda < 0 || p.sphere_scale_lambda > 10)
    bad("sphere_scale_lambda must be in [0, 10], got " + std::to_string(p.sphere_scale_lambda));
  if (!std::isfinite(p.sphere_scale_mu) || p.sphere_scale_mu < 0 || p.sphere_scale_mu > 10)
    bad("sphere_scale_mu must be in [0, 10], got " + std::to_string(p.sphere_scale_mu));
  if (p.sphere_exclude_rings < 1 || p.sphere_exclude_rings > 8)
    bad("sphere_exclude_rings must be in [1, 8], got " + std::to_string(p.sphere_exclude_rings));
  if (!std::isfinite(p.sphere_skin_rel) || p.sphere_skin_rel <= 0 || p.sphere_skin_rel > 10)
    bad("sphere_skin_rel must be in (0, 10], got " + std::to_string(p.sphere_skin_rel));
  if (p.threads < 0 || p.threads > 1024)
    bad("threads must be in [0, 1024], got " + std::to_string(p.threads));
}

namespace {

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Runs f(chunk, begin, end) for `chunks` contiguous pieces of [0, n) (chunk k: [k n / chunks,
// (k + 1) n / chunks)), in parallel on the arena when there is one. Every caller merges the pieces'
// outputs in chunk order, so the result is the same for any number of chunks or threads.
int default_threads() {
#ifdef CGAL_VASC_HAVE_TBB
  return std::max(1, tbb::this_task_arena::max_concurrency());
#else
  return 1;
#endif
}

class Chunk_runner {
public:
  explicit Chunk_runner(int threads) : m_chunks(std::max(1, threads)) {
#ifdef CGAL_VASC_HAVE_TBB
    if (m_chunks > 1)
      m_arena = std::make_unique<tbb::task_arena>(m_chunks);
#else
    m_chunks = 1;
#endif
  }
  std::size_t chunks() const { return std::size_t(m_chunks); }
  template <class F>
  void run(std::size_t n, F&& f) {
    const std::size_t c = chunks();
    auto piece = [&](std::size_t k) { f(k, k * n / c, (k + 1) * n / c); };
#ifdef CGAL_VASC_HAVE_TBB
    if (m_arena && n >= 2 * c) {
      m_arena->execute([&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, c, 1), [&](const tbb::blocked_range<std::size_t>& r) {
          for (std::size_t k = r.begin(); k != r.end(); ++k)
            piece(k);
        });
      });
      return;
    }
#endif
    for (std::size_t k = 0; k < c; ++k)
      piece(k);
  }

private:
  int m_chunks;
#ifdef CGAL_VASC_HAVE_TBB
  std::unique_ptr<tbb::task_arena> m_arena;
#endif
};

// What one chunk of a step (or of a build) needs for itself: the search's scratch and the
// per-vertex outputs that are merged after the chunk (in chunk order, or by max/sum).
struct Step_scratch {
  std::vector<std::uint32_t> active;          // the active neighbours of the current vertex
  std::vector<std::uint32_t> stamp;           // exclusion stamps (size n when used)
  std::uint32_t generation = 0;
  std::size_t extra_cursor = 0;               // into the finder's reverse-query pairs
  std::vector<std::uint32_t> fast_next;       // vertices that became fast, increasing
  double drift2_next = 0;                     // largest squared drift of a slow vertex
  std::size_t requeries = 0;                  // single-vertex searches
  std::size_t interactions = 0, vertices_with_interactions = 0;
  std::vector<std::uint32_t> items;           // a build's list entries (chunk-local)
  std::vector<std::uint32_t> near;            // a grid scan's points inside (Point_grid::collect)
  std::size_t sweep_tested = 0, sweep_kept = 0; // pairs the list sweep tested / kept (trace)
  void begin_step() { // the per-step outputs (the stamps are kept: stamp_exclusions sizes them)
    fast_next.clear();
    drift2_next = 0;
    requeries = 0;
    interactions = vertices_with_interactions = 0;
  }
};

// Points sorted by grid cell, with their vertex id: a scan reads them contiguously.
struct Sorted_point {
  double x, y, z;
  std::uint32_t id;
};

// Rows of a uniform grid over the y-z plane (cells h x h, infinite along x), the points
// counting-sorted by row and sorted by x (then id) within a row: a query reads, in each row near it,
// the one contiguous run of points whose x lies within the sphere's chord (two binary searches), so
// no dense 3-D cell array (a surface occupies ~1 % of the cells of a box around it) is built or read.
struct Point_grid {
  double lo[3] = {0, 0, 0};
  double inv_h = 1;
  std::size_t dims[3] = {1, 1, 1}; // dims[0] unused (rows along x)
  std::vector<std::uint32_t> row_start, row_of, fill;
  std::vector<Sorted_point> sorted;
  bool prune = true; // false when a dimension was capped (rows then hold points beyond their slab)

  std::size_t coord(double v, int d) const {
    const double c = (v - lo[d]) * inv_h;
    return std::min<std::size_t>(c <= 0 ? 0 : std::size_t(c), dims[d] - 1);
  }
  // h: the wanted row width; enlarged so that there are at most ~4 rows per point.
  void build(const double* x, std::size_t n, double h) { build_subset(x, nullptr, n, h); }
  // The same over the vertices ids[0..n) of x (all of x when ids is null).
  void build_subset(const double* x, const std::uint32_t* ids, std::size_t n, double h) {
    auto id = [&](std::size_t k) -> std::size_t { return ids ? ids[k] : k; };
    double hi[3];
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::numeric_limits<double>::max();
      hi[d] = -std::numeric_limits<double>::max();
    }
    for (std::size_t k = 0; k < n; ++k)
      for (int d = 0; d < 3; ++d) {
        lo[d] = std::min(lo[d], x[3 * id(k) + d]);
        hi[d] = std::max(hi[d], x[3 * id(k) + d]);
      }
    double extent[3];
    for (int d = 0; d < 3; ++d)
      extent[d] = std::max(hi[d] - lo[d], 1e-300);
    const double area_per_row = extent[1] * extent[2] / (4.0 * double(std::max<std::size_t>(n, 1)));
    h = std::max({h, std::sqrt(area_per_row), 1e-300});
    inv_h = 1.0 / h;
    prune = true;
    for (int d = 1; d < 3; ++d) {
      dims[d] = std::min<std::size_t>(std::size_t(extent[d] * inv_h) + 1, 1u << 20);
      prune &= dims[d] < (1u << 20);
    }
    const std::size_t rows = dims[1] * dims[2];
    row_of.resize(n);
    row_start.assign(rows + 1, 0);
    for (std::size_t k = 0; k < n; ++k) {
      const double* p = x + 3 * id(k);
      const std::size_t r = coord(p[2], 2) * dims[1] + coord(p[1], 1);
      row_of[k] = static_cast<std::uint32_t>(r);
      ++row_start[r + 1];
    }
    for (std::size_t r = 0; r < rows; ++r)
      row_start[r + 1] += row_start[r];
    sorted.resize(n);
    fill.assign(row_start.begin(), row_start.end() - 1);
    for (std::size_t k = 0; k < n; ++k) {
      const double* p = x + 3 * id(k);
      sorted[fill[row_of[k]]++] = {p[0], p[1], p[2], static_cast<std::uint32_t>(id(k))};
    }
    for (std::size_t r = 0; r < rows; ++r) {
      Sorted_point* b = sorted.data() + row_start[r];
      Sorted_point* e = sorted.data() + row_start[r + 1];
      if (e - b > 1)
        std::sort(b, e, [](const Sorted_point& u, const Sorted_point& v) { return u.x < v.x || (u.x == v.x && u.id < v.id); });
    }
  }
  // Branch-free binary searches (rows are short, and their outcome is unpredictable): the first
  // point of [b, b + n) with x >= v, resp. x > v.
  static const Sorted_point* first_not_below(const Sorted_point* b, std::size_t n, double v) {
    if (n == 0)
      return b;
    while (n > 1) {
      const std::size_t half = n / 2;
      b = b[half - 1].x < v ? b + half : b;
      n -= half;
    }
    return b + (b->x < v);
  }
  static const Sorted_point* first_above(const Sorted_point* b, std::size_t n, double v) {
    if (n == 0)
      return b;
    while (n > 1) {
      const std::size_t half = n / 2;
      b = b[half - 1].x <= v ? b + half : b;
      n -= half;
    }
    return b + (b->x <= v);
  }
  // Appends to out the ids of the points within sqrt(max_l2) of (px, py, pz), d2 != 0, by the
  // positions stored in the grid (exact when they are the current ones), for which keep(id) holds;
  // branch-free over the scanned points, the stamps read for the points inside only.
  template <class Keep>
  void collect(double px, double py, double pz, double max_l2, Keep&& keep, std::vector<std::uint32_t>& buffer,
               std::vector<std::uint32_t>& out) const {
    std::size_t count = 0;
    scan_runs(px, py, pz, std::sqrt(max_l2) + 1e-300, [&](const Sorted_point* b, const Sorted_point* e) {
      if (buffer.size() < count + std::size_t(e - b))
        buffer.resize(2 * (count + std::size_t(e - b)));
      std::uint32_t* o = buffer.data();
      for (; b != e; ++b) {
        const double dx = px - b->x, dy = py - b->y, dz = pz - b->z;
        const double d2 = dx * dx + dy * dy + dz * dz;
        o[count] = b->id;
        count += std::size_t((d2 < max_l2) & (d2 != 0));
      }
    });
    for (std::size_t q = 0; q < count; ++q)
      if (keep(buffer[q]))
        out.push_back(buffer[q]);
  }
  // Calls f(point) for every grid point whose (grid) position may be within R of (px, py, pz): the
  // rows whose y-z slab is further than R are skipped and each row is cut to the chord of the
  // sphere, with a slack of 1e-7 h for the rounding of the row coordinates. The caller tests the
  // distance.
  template <class F>
  void scan(double px, double py, double pz, double R, F&& f) const {
    scan_runs(px, py, pz, R, [&](const Sorted_point* b, const Sorted_point* e) {
      for (; b != e; ++b)
        f(*b);
    });
  }
  // The same points as scan(), one contiguous run [b, e) of the sorted points per row.
  template <class F>
  void scan_runs(double px, double py, double pz, double R, F&& f) const {
    const std::size_t d0 = coord(py - R, 1), d1 = coord(py + R, 1);
    const std::size_t e0 = coord(pz - R, 2), e1 = coord(pz + R, 2);
    const Sorted_point* sp = sorted.data();
    const double h = 1.0 / inv_h, slack = 1e-7 * h, R2 = R * R * (1 + 1e-12);
    for (std::size_t e = e0; e <= e1; ++e) {
      const double gz = prune ? std::max(0.0, std::abs(pz - (lo[2] + (double(e) + 0.5) * h)) - 0.5 * h - slack) : 0.0;
      for (std::size_t d = d0; d <= d1; ++d) {
        const double gy = prune ? std::max(0.0, std::abs(py - (lo[1] + (double(d) + 0.5) * h)) - 0.5 * h - slack) : 0.0;
        const double g2 = gy * gy + gz * gz;
        if (g2 > R2)
          continue;
        const std::size_t row = e * dims[1] + d;
        const Sorted_point* b = sp + row_start[row];
        const Sorted_point* end = sp + row_start[row + 1];
        if (b == end)
          continue;
        const double c = std::sqrt(R2 - g2) + slack;
        const double x0 = px - c, x1 = px + c;
        b = first_not_below(b, std::size_t(end - b), x0);
        end = first_above(b, std::size_t(end - b), x1);
        if (b != end)
          f(b, end);
      }
    }
  }
};

inline double dist2(const double* x, std::size_t i, std::size_t j) {
  const double dx = x[3 * i] - x[3 * j], dy = x[3 * i + 1] - x[3 * j + 1], dz = x[3 * i + 2] - x[3 * j + 2];
  return dx * dx + dy * dy + dz * dz;
}

// The sphere-neighbour search: for a step at positions x, gather(i) returns exactly the vertices j
// not within `rings` rings of i with 0 < |x_i - x_j| < r_i(x), r_i = longest stencil edge at i,
// sorted by index (so the sum of the term does not depend on how they were found).
//
// Verlet lists with a skin s, built at positions x^b on a uniform grid: L_i = {j : |x^b_i - x^b_j|
// < r^b_i + s}. With drifts delta_v = |x_v - x^b_v| and tau = s/4, a vertex j is *fast* when
// delta_j > tau. For a slow j, |x_i - x_j| < r_i implies |x^b_i - x^b_j| < r_i + delta_i + tau, so L_i
// holds every slow j as long as r_i - r^b_i + delta_i + tau <= s. Fast j (few: slivers of an
// iso-surface that the 1/d weights move far) are added per step by a reverse query around each of
// them; a vertex that breaks the condition (or is fast) is searched afresh on the grid (radius
// r_i + tau: slow points are within tau of their grid position) plus the fast set. The lists are
// rebuilt only when the fast set or the fresh searches exceed a fraction of the vertices. A list is
// not read at all while r_i <= g_i - 2 tau (g_i: the distance to its nearest member at the build).
class Sphere_finder {
public:
  // CGAL_VASC_SMOOTH_TRACE=1: thread CPU seconds of the search's set-up parts on stderr at the end.
  ~Sphere_finder() {
    if (std::getenv("CGAL_VASC_SMOOTH_TRACE"))
      std::fprintf(stderr,
                   "smooth trace: set-up %.3f s (rings %.3f, first-step grid %.3f, builds %zu: prelude %.3f, grid %.3f, "
                   "pair sweep %.3f, large-radius queries %.3f (%zu vertices), CSR %.3f, gaps %.3f); sweep tested %zu "
                   "pairs, kept %zu\n",
                   m_build_seconds + m_t[0], m_t[0], m_t[1], m_builds, m_t[2], m_t[3], m_t[4], m_t[5], m_big.size(),
                   m_t[6], m_t[7], m_scratch[0].sweep_tested, m_scratch[0].sweep_kept);
  }
  Sphere_finder(const Smoothing_arrays& a, int rings, double skin, bool brute_force, Chunk_runner& runner,
                std::vector<Step_scratch>& scratch)
      : m_a(a), m_n(a.size()), m_rings(rings), m_skin(skin), m_tau(0.25 * skin), m_brute(brute_force),
        m_runner(runner), m_scratch(scratch) {
    // 1 or 2 rings on a symmetric 1-ring (every mesh edge seen from both ends): "j within 2 rings
    // of i" is "j = i, j in N(i), or N(i) and N(j) share a vertex", decided per candidate pair on
    // sorted rows; no per-vertex exclusion list. Otherwise (and for all pairs, the tests' oracle)
    // the rings of every vertex are listed by BFS and stamped.
    const double t0 = thread_cpu_seconds();
    m_pred = !brute_force && rings <= 2 && sort_rings_if_symmetric();
    if (!m_pred)
      build_exclusion_lists(rings);
    m_fast_flag.assign(m_n, 0);
    m_t[0] += thread_cpu_seconds() - t0;
  }
  bool feels(std::size_t i) const { return m_a.mode[i] == 0 || m_a.mode[i] == 2; }

  // Before a step at positions x (the previous step's output, whose drifts end_vertex() saw).
  void begin_step(const double* x) {
    if (m_brute)
      return;
    if (!m_built && !m_oneshot_done) {
      begin_oneshot(x);
      return;
    }
    if (!m_built || m_rebuild) {
      build(x);
      return;
    }
    m_drift = std::sqrt(m_drift2_next) * (1 + 1e-9);
    m_drift2_next = 0;
    for (auto j : m_fast)
      m_fast_flag[j] = 0;
    m_fast.swap(m_fast_next);
    m_fast_next.clear();
    for (auto j : m_fast)
      m_fast_flag[j] = 1;
    m_fast_max = std::max(m_fast_max, m_fast.size());
    // Single-vertex searches test every fast vertex: on a grid of them when they are many.
    m_fast_grid_used = m_fast.size() > 64;
    if (m_fast_grid_used)
      m_fast_grid.build_subset(x, m_fast.data(), m_fast.size(), m_rb_max);
    // Reverse queries: slow, conforming i with a fast j within r^b_i + s (a superset of r_i).
    // Pieces of the fast set in parallel; the pairs are unique and sorted, so their order does not
    // depend on the pieces.
    m_extra.clear();
    const double R = m_rb_max + m_skin + m_tau;
    m_extra_parts.resize(m_runner.chunks());
    m_runner.run(m_fast.size(), [&](std::size_t c, std::size_t b, std::size_t e) {
      auto& part = m_extra_parts[c];
      part.clear();
      for (std::size_t k = b; k < e; ++k) {
        const std::uint32_t j = m_fast[k];
        const double xj = x[3 * j], yj = x[3 * j + 1], zj = x[3 * j + 2];
        m_grid.scan(xj, yj, zj, R, [&](const Sorted_point& p) {
          const std::uint32_t i = p.id;
          if (i == j || m_fast_flag[i] || !feels(i))
            return;
          const double q = m_rb[i] + m_skin;
          if (dist2(x, i, j) < q * q && !excluded(i, j))
            part.emplace_back(i, j);
        });
      }
    });
    for (const auto& part : m_extra_parts)
      m_extra.insert(m_extra.end(), part.begin(), part.end());
    std::sort(m_extra.begin(), m_extra.end());
    m_requeries_step = 0;
  }
  // Before a chunk of vertices starting at `first` is visited in increasing order.
  void begin_chunk(std::size_t first, Step_scratch& sc) const {
    sc.extra_cursor = std::size_t(
        std::lower_bound(m_extra.begin(), m_extra.end(), std::pair<std::uint32_t, std::uint32_t>(std::uint32_t(first), 0)) -
        m_extra.begin());
  }
  // After every chunk of a step: their outputs merged in chunk order (fast set), max and sums.
  void merge_chunks() {
    if (m_brute)
      return;
    for (auto& sc : m_scratch) {
      m_fast_next.insert(m_fast_next.end(), sc.fast_next.begin(), sc.fast_next.end());
      m_drift2_next = std::max(m_drift2_next, sc.drift2_next);
      m_requeries += sc.requeries;
      m_requeries_step += sc.requeries;
    }
  }

  // The active neighbours of i at positions x (max_l2: squared longest stencil edge at x), sorted.
  // The common case (a conforming slow vertex: its list and the fast vertices near it) inline.
  void gather(std::size_t i, const double* x, double max_l2, Step_scratch& sc) const {
    auto& out = sc.active;
    out.clear();
    if (m_brute || m_oneshot || m_fast_flag[i] || (max_l2 > m_lim2[i] && breaks_condition(i, x, max_l2))) {
      gather_fresh(i, x, max_l2, sc);
      return;
    }
    const double xi = x[3 * i], yi = x[3 * i + 1], zi = x[3 * i + 2];
    // The gap bound: no slow list member can be inside the sphere (see m_gap2).
    const std::uint32_t last = gap_holds(i, max_l2) ? m_first[i] : m_last[i];
    for (auto k = m_first[i]; k < last; ++k) {
      const std::uint32_t j = m_items[k];
      const double dx = xi - x[3 * j], dy = yi - x[3 * j + 1], dz = zi - x[3 * j + 2];
      const double d2 = dx * dx + dy * dy + dz * dz;
      if (d2 < max_l2 && d2 != 0)
        out.push_back(j);
    }
    if (has_extra(i, sc))
      for (auto k = sc.extra_cursor; k < m_extra.size() && m_extra[k].first == i; ++k) {
        const std::uint32_t j = m_extra[k].second;
        const double d2 = dist2(x, i, j);
        if (d2 < max_l2 && d2 != 0)
          out.push_back(j);
      }
    if (out.size() > 1) {
      std::sort(out.begin(), out.end());
      out.erase(std::unique(out.begin(), out.end()), out.end());
    }
  }
  // The exact list condition r_i - r^b_i + delta_i + tau <= s fails.
  bool breaks_condition(std::size_t i, const double* x, double max_l2) const {
    const double r = std::sqrt(max_l2), delta = std::sqrt(dist2_ref(x, i));
    return r - m_rb[i] + delta + m_drift > m_skin * (1 - 1e-9);
  }
  // All pairs (brute force), or a fresh grid search plus the fast set.
  __attribute__((noinline)) void gather_fresh(std::size_t i, const double* x, double max_l2,
                                              Step_scratch& sc) const {
    auto& out = sc.active;
    auto take = [&](std::uint32_t j) {
      const double d2 = dist2(x, i, j);
      if (d2 < max_l2 && d2 != 0)
        out.push_back(j);
    };
    if (m_pred)
      gather_fresh_with(i, x, max_l2, sc, [&](std::uint32_t j) { return !within_rings(std::uint32_t(i), j); });
    else {
      stamp_exclusions(i, sc);
      const std::uint32_t g = sc.generation;
      const std::uint32_t* stamp = sc.stamp.data();
      if (m_brute) {
        for (std::uint32_t j = 0; j < m_n; ++j)
          if (stamp[j] != g)
            take(j);
        return; // already sorted
      }
      gather_fresh_with(i, x, max_l2, sc, [&](std::uint32_t j) { return stamp[j] != g; });
    }
    if (out.size() > 1) {
      std::sort(out.begin(), out.end());
      out.erase(std::unique(out.begin(), out.end()), out.end());
    }
  }
  // The grid search of gather_fresh, keep(j): j is not within the excluded rings of i.
  template <class Keep>
  void gather_fresh_with(std::size_t i, const double* x, double max_l2, Step_scratch& sc, Keep&& keep) const {
    auto& out = sc.active;
    auto take = [&](std::uint32_t j) {
      const double d2 = dist2(x, i, j);
      if (d2 < max_l2 && d2 != 0 && keep(j))
        out.push_back(j);
    };
    if (!m_oneshot)
      ++sc.requeries;
    const double r = std::sqrt(max_l2);
    if (m_oneshot) // the grid holds the current positions
      m_grid.collect(x[3 * i], x[3 * i + 1], x[3 * i + 2], max_l2, keep, sc.near, out);
    else
      m_grid.scan(x[3 * i], x[3 * i + 1], x[3 * i + 2], r + m_drift + 1e-300, [&](const Sorted_point& p) { take(p.id); });
    if (m_fast_grid_used) // a grid of the fast set at the current positions
      m_fast_grid.collect(x[3 * i], x[3 * i + 1], x[3 * i + 2], max_l2, keep, sc.near, out);
    else
      for (auto j : m_fast)
        take(j);
  }
  // True when gather(i) cannot return anything without looking (no candidate, conforming, slow).
  bool surely_empty(std::size_t i, double max_l2, Step_scratch& sc) const {
    if (m_brute || m_oneshot)
      return false;
    return !m_fast_flag[i] && max_l2 <= m_lim2[i] && (m_first[i] == m_last[i] || gap_holds(i, max_l2)) &&
           !has_extra(i, sc);
  }
  // After vertex i moved to out (its position for the next step).
  void end_vertex(std::size_t i, const double* out, Step_scratch& sc) const {
    if (m_brute || m_oneshot)
      return;
    const double* r = m_ref.data() + 3 * i;
    const double dx = out[3 * i] - r[0], dy = out[3 * i + 1] - r[1], dz = out[3 * i + 2] - r[2];
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (d2 > m_tau2)
      sc.fast_next.push_back(static_cast<std::uint32_t>(i));
    else
      sc.drift2_next = std::max(sc.drift2_next, d2);
  }
  void end_step() {
    if (m_brute || m_oneshot)
      return;
    const std::size_t limit = std::max<std::size_t>(64, m_n / 32);
    m_rebuild = m_fast_next.size() > limit || m_requeries_step > std::max<std::size_t>(64, m_n / 16);
  }
  std::size_t builds() const { return m_builds; }
  std::size_t candidates() const { return m_items.size(); }
  std::size_t requeries() const { return m_requeries; }
  std::size_t fast_max() const { return m_fast_max; }
  double build_seconds() const { return m_build_seconds; }

private:
  bool gap_holds(std::size_t i, double max_l2) const {
    const double h = m_gap[i] - 2 * m_drift;
    return h > 0 && max_l2 <= h * h * (1 - 1e-9);
  }
  bool has_extra(std::size_t i, Step_scratch& sc) const {
    // m_extra is sorted by i and a chunk's vertices are visited in increasing i.
    while (sc.extra_cursor < m_extra.size() && m_extra[sc.extra_cursor].first < i)
      ++sc.extra_cursor;
    return sc.extra_cursor < m_extra.size() && m_extra[sc.extra_cursor].first == i;
  }
  double dist2_ref(const double* x, std::size_t i) const {
    const double* r = m_ref.data() + 3 * i;
    const double dx = x[3 * i] - r[0], dy = x[3 * i + 1] - r[1], dz = x[3 * i + 2] - r[2];
    return dx * dx + dy * dy + dz * dz;
  }
  void stamp_exclusions(std::size_t i, Step_scratch& sc) const {
    if (sc.stamp.size() != m_n) {
      sc.stamp.assign(m_n, 0);
      sc.generation = 0;
    }
    if (++sc.generation == 0) {
      std::fill(sc.stamp.begin(), sc.stamp.end(), 0);
      sc.generation = 1;
    }
    for (auto k = m_ex_offsets[i]; k < m_ex_offsets[i + 1]; ++k)
      sc.stamp[m_ex[k]] = sc.generation;
  }
  bool excluded(std::size_t i, std::uint32_t j) const {
    if (m_pred)
      return within_rings(std::uint32_t(i), j);
    const auto b = m_ex.begin() + m_ex_offsets[i], e = m_ex.begin() + m_ex_offsets[i + 1];
    return std::find(b, e, j) != e;
  }
  // j within m_rings (1 or 2) rings of i, on the sorted symmetric 1-ring rows (m_pred).
  bool within_rings(std::uint32_t i, std::uint32_t j) const {
    if (i == j)
      return true;
    if (m_narrow[i] & m_narrow[j]) { // both rows fit in 8 lanes: branch-free SSE2 comparisons
      const __m128i* pa = reinterpret_cast<const __m128i*>(m_pad.data() + 8 * std::size_t(i));
      const __m128i a0 = _mm_loadu_si128(pa), a1 = _mm_loadu_si128(pa + 1);
      const __m128i sj = _mm_set1_epi32(int(j));
      __m128i hit = _mm_or_si128(_mm_cmpeq_epi32(a0, sj), _mm_cmpeq_epi32(a1, sj));
      if (m_rings == 2) {
        const __m128i* pb = reinterpret_cast<const __m128i*>(m_pad.data() + 8 * std::size_t(j));
        const __m128i pad = _mm_set1_epi32(-1);
        __m128i b0 = _mm_loadu_si128(pb), b1 = _mm_loadu_si128(pb + 1);
        b0 = _mm_add_epi32(b0, _mm_cmpeq_epi32(b0, pad)); // j's padding -> 0xFFFFFFFE: never equal to i's
        b1 = _mm_add_epi32(b1, _mm_cmpeq_epi32(b1, pad));
        for (int r = 0; r < 4; ++r) { // every lane of b against every lane of a: 4 rotations
          hit = _mm_or_si128(hit, _mm_or_si128(_mm_cmpeq_epi32(a0, b0), _mm_cmpeq_epi32(a0, b1)));
          hit = _mm_or_si128(hit, _mm_or_si128(_mm_cmpeq_epi32(a1, b0), _mm_cmpeq_epi32(a1, b1)));
          b0 = _mm_shuffle_epi32(b0, _MM_SHUFFLE(0, 3, 2, 1));
          b1 = _mm_shuffle_epi32(b1, _MM_SHUFFLE(0, 3, 2, 1));
        }
      }
      return _mm_movemask_epi8(hit) != 0;
    }
    const std::uint32_t *a, *ae, *b, *be;
    row(i, a, ae);
    bool hit = false;
    for (const std::uint32_t* p = a; p != ae; ++p)
      hit |= *p == j;
    if (hit || m_rings == 1)
      return hit;
    row(j, b, be);
    while (a != ae && b != be) { // merge of two sorted rows
      const std::uint32_t u = *a, v = *b;
      if (u == v)
        return true;
      a += u < v;
      b += v < u;
    }
    return false;
  }
  // The sorted 1-ring row of i: its 8 lanes (without the padding) or, wider, m_wide.
  void row(std::uint32_t i, const std::uint32_t*& b, const std::uint32_t*& e) const {
    const std::uint32_t deg = m_a.ring_offsets[i + 1] - m_a.ring_offsets[i];
    if (m_narrow[i]) {
      b = m_pad.data() + 8 * std::size_t(i);
    } else {
      b = m_wide.data() + m_wide_at[i];
    }
    e = b + deg;
  }
  // Sorted copies of the 1-ring rows; false (and nothing kept) unless every j in N(i) has i in N(j).
  bool sort_rings_if_symmetric() {
    const auto& a = m_a;
    if (m_n >= 0xFFFFFFFEu) // (the padding values below must not be vertex ids)
      return false;
    // Rows of at most 8 neighbours as 8 lanes padded with 0xFFFFFFFF (larger than any vertex id,
    // so a padded row stays sorted); wider rows (rare) in m_wide.
    m_pad.assign(8 * m_n, 0xFFFFFFFFu);
    m_narrow.assign(m_n, 0);
    m_wide.clear();
    m_wide_at.clear();
    for (std::size_t i = 0; i < m_n; ++i) {
      const auto b = a.ring.begin() + a.ring_offsets[i], e = a.ring.begin() + a.ring_offsets[i + 1];
      std::uint32_t* out;
      if (e - b <= 8) {
        m_narrow[i] = 1;
        out = m_pad.data() + 8 * i;
      } else {
        if (m_wide_at.empty())
          m_wide_at.assign(m_n, 0);
        m_wide_at[i] = static_cast<std::uint32_t>(m_wide.size());
        m_wide.resize(m_wide.size() + std::size_t(e - b));
        out = m_wide.data() + m_wide_at[i];
      }
      std::copy(b, e, out);
      std::sort(out, out + (e - b));
    }
    for (std::size_t i = 0; i < m_n; ++i) {
      const std::uint32_t *b, *e;
      row(std::uint32_t(i), b, e);
      for (const std::uint32_t* p = b; p != e; ++p) {
        const std::uint32_t j = *p;
        const std::uint32_t *jb, *je;
        if (j < m_n)
          row(j, jb, je);
        if (j >= m_n || !std::binary_search(jb, je, std::uint32_t(i))) {
          m_pad.clear();
          m_narrow.clear();
          m_wide.clear();
          return false;
        }
      }
    }
    return true;
  }
  // The `rings`-ring of every vertex that feels the term (BFS over the 1-ring CSR, in BFS order), once.
  void build_exclusion_lists(int rings) {
    const auto& a = m_a;
    m_ex_offsets.assign(m_n + 1, 0);
    m_ex.clear();
    // Chunks of vertices in parallel, each into its own list (items) with chunk-local offsets;
    // concatenated in chunk order.
    m_runner.run(m_n, [&](std::size_t c, std::size_t b, std::size_t e) {
    auto& sc = m_scratch[c];
    sc.items.clear();
    std::vector<std::uint32_t> bfs;
    std::vector<std::uint32_t>& stamp = sc.stamp;
    if (stamp.size() != m_n) {
      stamp.assign(m_n, 0);
      sc.generation = 0;
    }
    std::uint32_t& generation = sc.generation;
    for (std::size_t i = b; i < e; ++i) {
      if (feels(i)) {
        if (++generation == 0) {
          std::fill(stamp.begin(), stamp.end(), 0);
          generation = 1;
        }
        ++generation;
        bfs.clear();
        bfs.push_back(static_cast<std::uint32_t>(i));
        stamp[i] = generation;
        std::size_t begin = 0;
        for (int r = 0; r < rings; ++r) {
          const std::size_t end = bfs.size();
          for (std::size_t b = begin; b < end; ++b) {
            const auto v = bfs[b];
            for (auto k = a.ring_offsets[v]; k < a.ring_offsets[v + 1]; ++k) {
              const auto j = a.ring[k];
              if (stamp[j] != generation) {
                stamp[j] = generation;
                bfs.push_back(j);
              }
            }
          }
          begin = end;
        }
        const std::size_t at = sc.items.size(); // i itself included
        if (sc.items.capacity() < at + bfs.size())
          sc.items.reserve(std::max(2 * sc.items.capacity(), at + bfs.size() + 32 * (e - i)));
        sc.items.resize(at + bfs.size());
        std::copy(bfs.begin(), bfs.end(), sc.items.begin() + std::ptrdiff_t(at));
      }
      m_ex_offsets[i + 1] = static_cast<std::uint32_t>(sc.items.size()); // chunk-local end
    }
    });
    std::size_t total = 0;
    for (std::size_t c = 0; c < m_runner.chunks(); ++c) {
      const std::size_t b = c * m_n / m_runner.chunks(), e = (c + 1) * m_n / m_runner.chunks();
      for (std::size_t i = b; i < e; ++i)
        m_ex_offsets[i + 1] += static_cast<std::uint32_t>(total);
      const std::size_t part = m_scratch[c].items.size();
      if (m_runner.chunks() == 1)
        m_ex.swap(m_scratch[c].items); // (m_ex is empty here)
      else
        m_ex.insert(m_ex.end(), m_scratch[c].items.begin(), m_scratch[c].items.end());
      total += part;
    }
  }
  // The first step searches every vertex afresh on a grid of its positions (radius r_i, no skin,
  // no lists): the first lambda step moves a voxel surface's corners by more than a quarter of the
  // skin (45 % of the vertices of the 1 M-triangle ball), so lists built there would be rebuilt
  // after one step. The lists are built at the positions of the second step.
  void begin_oneshot(const double* x) {
    const double t0 = thread_cpu_seconds();
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < m_n; ++i)
      if (feels(i)) {
        double m = 0;
        for (auto k = m_a.stencil_offsets[i]; k < m_a.stencil_offsets[i + 1]; ++k)
          m = std::max(m, dist2(x, i, m_a.stencil[k]));
        sum += std::sqrt(m);
        ++count;
      }
    m_oneshot = m_oneshot_done = true;
    m_drift = 0;
    m_fast.clear();
    m_extra.clear();
    if (count > 0)
      m_grid.build(x, m_n, sum / double(count)); // cells of the mean sphere radius
    m_build_seconds += thread_cpu_seconds() - t0;
    m_t[1] += thread_cpu_seconds() - t0;
  }
  // Full build at positions x: r^b_i, the grid, the lists (vertices visited in cell order, so that
  // the cells they scan are still in cache), the fast set emptied.
  void build(const double* x) {
    const double t0 = thread_cpu_seconds();
    const auto& a = m_a;
    m_rb.resize(m_n);
    m_lim2.resize(m_n);
    m_rb_max = 0;
    double sum_q = 0;
    std::size_t n_q = 0;
    for (std::size_t i = 0; i < m_n; ++i) {
      double m = 0;
      for (auto k = a.stencil_offsets[i]; k < a.stencil_offsets[i + 1]; ++k)
        m = std::max(m, dist2(x, i, a.stencil[k]));
      m_rb[i] = std::sqrt(m);
      // Cheap sufficient test of the list condition for a slow vertex (delta_i <= tau):
      // r_i <= r^b_i + s - 2 tau, with a relative margin for rounding.
      const double lim = std::max(0.0, m_rb[i] + m_skin - 2 * m_tau) * (1 - 1e-9);
      m_lim2[i] = lim * lim;
      if (feels(i)) {
        m_rb_max = std::max(m_rb_max, m_rb[i]);
        sum_q += m_rb[i] + m_skin;
        ++n_q;
      }
    }
    m_ref.assign(x, x + 3 * m_n);
    m_tau2 = m_tau * m_tau;
    m_first.assign(m_n, 0);
    m_last.assign(m_n, 0);
    m_gap.assign(m_n, std::numeric_limits<double>::infinity());
    m_drift = 0;
    m_drift2_next = 0;
    m_items.clear();
    for (auto j : m_fast)
      m_fast_flag[j] = 0;
    m_fast.clear();
    m_fast_next.clear();
    m_extra.clear();
    m_requeries_step = 0;
    m_rebuild = false;
    m_built = true;
    m_oneshot = false;
    m_fast_grid_used = false;
    ++m_builds;
    m_t[2] += thread_cpu_seconds() - t0;
    if (n_q > 0) {
      if (m_pred)
        build_lists_by_sweep(x, sum_q / double(n_q));
      else
        build_lists_by_queries(x, sum_q / double(n_q));
    }
    m_build_seconds += thread_cpu_seconds() - t0;
  }

  // The lists by a sweep over the grid's rows, which are made at least as wide as the largest
  // search radius R_i = r^b_i + s the sweep serves: each unordered pair of points in a row, or in
  // a row and one of its four "forward" neighbours (+y; -y+z; +z; +y+z), with |x^b_i - x^b_j| in x
  // at most that radius (a sliding window in each row, whose points are sorted by x) is tested
  // once, kept when |x^b_i - x^b_j| < R_i or < R_j, and only the kept pairs are tested for "within
  // the excluded rings" (within_rings: no per-vertex exclusion list). A vertex whose R_i exceeds
  // twice the mean (the slivers of an iso-surface) is not served by the sweep (it would widen every
  // row): its list is one grid query. So L_i = {j not within the rings : |x^b_i - x^b_j| < R_i}, the
  // same sets as the per-vertex queries (same d2, same R_i^2). Lists in CSR by a stable counting
  // sort of the pairs, which are produced in row order (chunks of rows concatenated in order), so
  // they do not depend on the number of threads; g_i from the lists.
  void build_lists_by_sweep(const double* x, double mean_q) {
    const double cap = 2 * mean_q;
    double w = 0;
    m_big.clear();
    for (std::size_t i = 0; i < m_n; ++i)
      if (feels(i)) {
        const double R = m_rb[i] + m_skin;
        if (R <= cap)
          w = std::max(w, R);
        else
          m_big.push_back(static_cast<std::uint32_t>(i));
      }
    if (w == 0)
      w = mean_q;
    const double W = w * (1 + 1e-9); // the window's half-width (>= every R_i it serves)
    double tp = thread_cpu_seconds();
    auto lap = [&](int k) {
      const double t = thread_cpu_seconds();
      m_t[k] += t - tp;
      tp = t;
    };
    m_grid.build(x, m_n, W * (1 + 1e-9));
    if (!m_grid.prune) { // a capped row count: rows are not slabs, the sweep's neighbour rows do not hold
      build_lists_by_queries(x, mean_q);
      return;
    }
    lap(3);
    if (std::getenv("CGAL_VASC_SMOOTH_TRACE"))
      std::fprintf(stderr, "smooth trace: sweep W %.4g, mean R %.4g, row width %.4g, rows %zu x %zu, %zu large\n", W,
                   mean_q, 1.0 / m_grid.inv_h, m_grid.dims[1], m_grid.dims[2], m_big.size());
    const Sorted_point* sp = m_grid.sorted.data();
    const std::size_t np = m_grid.sorted.size();
    m_sweep_r2.resize(np);
    for (std::size_t t = 0; t < np; ++t) {
      const std::uint32_t id = sp[t].id;
      const double R = m_rb[id] + m_skin;
      m_sweep_r2[t] = feels(id) && R <= cap ? R * R : -1.0;
    }
    const double* r2 = m_sweep_r2.data();
    const std::size_t ny = m_grid.dims[1], nz = m_grid.dims[2], rows = ny * nz;
    const double h = 1.0 / m_grid.inv_h, lo_y = m_grid.lo[1], lo_z = m_grid.lo[2];
    const double reach = W + 1e-7 * h, reach2 = reach * reach; // row skip: slack for the row coordinates
    const std::uint32_t* row_start = m_grid.row_start.data();
    m_runner.run(rows, [&](std::size_t c, std::size_t row_b, std::size_t row_e) {
      auto& sc = m_scratch[c];
      auto& items = sc.items; // pairs (i, j): j goes into L_i
      std::size_t used = 0;
      // Sized once from the previous build (or 6 entries per vertex): no repeated regrowth.
      const std::size_t guess = (m_pairs_hint ? m_pairs_hint : 10 * m_n) * 5 / 4 / m_runner.chunks() + 1024;
      if (items.size() < guess)
        items.resize(guess);
      auto& buf = sc.near;
      for (std::size_t row = row_b; row < row_e; ++row) {
        const std::uint32_t b0 = row_start[row], b1 = row_start[row + 1];
        if (b0 == b1)
          continue;
        const std::size_t e = row / ny, d = row % ny;
        // The forward rows that exist: (dy, dz) in (+1, 0), (-1, +1), (0, +1), (+1, +1).
        struct Forward {
          std::uint32_t lo, hi, end;
          int dy, dz;
        } fw[4];
        int nf = 0;
        auto add = [&](int dy, int dz) {
          const std::ptrdiff_t dd = std::ptrdiff_t(d) + dy, ee = std::ptrdiff_t(e) + dz;
          if (dd < 0 || dd >= std::ptrdiff_t(ny) || ee >= std::ptrdiff_t(nz))
            return;
          const std::size_t r = std::size_t(ee) * ny + std::size_t(dd);
          if (row_start[r] != row_start[r + 1])
            fw[nf++] = {row_start[r], row_start[r], row_start[r + 1], dy, dz};
        };
        add(1, 0);
        add(-1, 1);
        add(0, 1);
        add(1, 1);
        const double y0 = lo_y + double(d) * h, y1 = y0 + h, z1 = lo_z + double(e + 1) * h;
        std::uint32_t own_hi = b0;
        for (std::uint32_t a = b0; a < b1; ++a) {
          const double xa = sp[a].x, ya = sp[a].y, za = sp[a].z, r2a = r2[a];
          std::size_t count = 0;
          auto test = [&](std::uint32_t from, std::uint32_t to) {
            if (buf.size() < count + (to - from))
              buf.resize(2 * (count + (to - from)) + 64);
            std::uint32_t* o = buf.data();
            sc.sweep_tested += to - from;
            for (std::uint32_t t = from; t < to; ++t) {
              const double dx = sp[t].x - xa, dy = sp[t].y - ya, dz = sp[t].z - za;
              const double d2 = dx * dx + dy * dy + dz * dz;
              o[count] = t;
              count += std::size_t((d2 < r2a) | (d2 < r2[t]));
            }
          };
          while (own_hi < b1 && sp[own_hi].x <= xa + W)
            ++own_hi;
          test(a + 1, std::max(own_hi, a + 1));
          for (int f = 0; f < nf; ++f) {
            Forward& q = fw[f];
            while (q.lo < q.end && sp[q.lo].x < xa - W)
              ++q.lo;
            if (q.hi < q.lo)
              q.hi = q.lo;
            while (q.hi < q.end && sp[q.hi].x <= xa + W)
              ++q.hi;
            if (q.lo == q.hi)
              continue;
            const double gy = q.dy > 0 ? std::max(0.0, y1 - ya) : q.dy < 0 ? std::max(0.0, ya - y0) : 0.0;
            const double gz = q.dz > 0 ? std::max(0.0, z1 - za) : 0.0;
            if (gy * gy + gz * gz > reach2)
              continue; // this point is further than W from that row's slab
            test(q.lo, q.hi);
          }
          // Branch-free emission (whether a pair is within the rings is unpredictable).
          const std::uint32_t i = sp[a].id;
          if (items.size() < used + 4 * count)
            items.resize(2 * (used + 4 * count) + 1024);
          std::uint32_t* o = items.data();
          sc.sweep_kept += count;
          for (std::size_t k = 0; k < count; ++k) {
            const std::uint32_t t = buf[k], j = sp[t].id;
            const double dx = sp[t].x - xa, dy = sp[t].y - ya, dz = sp[t].z - za;
            const double d2 = dx * dx + dy * dy + dz * dz;
            const std::size_t keep = !within_rings(i, j);
            o[used] = i;
            o[used + 1] = j;
            used += 2 * (keep & std::size_t(d2 < r2a));
            o[used] = j;
            o[used + 1] = i;
            used += 2 * (keep & std::size_t(d2 < r2[t]));
          }
        }
      }
      items.resize(used);
    });
    lap(4);
    // The vertices with a large radius: one query each (chunks of them, concatenated in order).
    m_big_parts.resize(m_runner.chunks());
    m_runner.run(m_big.size(), [&](std::size_t c, std::size_t b, std::size_t e) {
      auto& out = m_big_parts[c];
      out.clear();
      for (std::size_t k = b; k < e; ++k) {
        const std::uint32_t i = m_big[k];
        const double R = m_rb[i] + m_skin, R2 = R * R;
        const double xi = x[3 * i], yi = x[3 * i + 1], zi = x[3 * i + 2];
        m_grid.scan(xi, yi, zi, R, [&](const Sorted_point& p) {
          const double dx = p.x - xi, dy = p.y - yi, dz = p.z - zi;
          const double d2 = dx * dx + dy * dy + dz * dz;
          if (d2 < R2 && !within_rings(i, p.id)) {
            out.push_back(i);
            out.push_back(p.id);
          }
        });
      }
    });
    lap(5);
    // CSR: a stable counting sort of the pairs by i (chunks in order, then the large vertices).
    m_count.assign(m_n + 1, 0);
    auto count_pairs = [&](const std::vector<std::uint32_t>& v) {
      for (std::size_t k = 0; k < v.size(); k += 2)
        ++m_count[v[k] + 1];
    };
    for (std::size_t c = 0; c < m_runner.chunks(); ++c) {
      count_pairs(m_scratch[c].items);
      count_pairs(m_big_parts[c]);
    }
    for (std::size_t i = 0; i < m_n; ++i)
      m_count[i + 1] += m_count[i];
    m_items.resize(m_count[m_n]);
    m_pairs_hint = 2 * m_items.size();
    for (std::size_t i = 0; i < m_n; ++i)
      m_first[i] = m_last[i] = m_count[i];
    auto scatter = [&](const std::vector<std::uint32_t>& v) {
      for (std::size_t k = 0; k < v.size(); k += 2)
        m_items[m_last[v[k]]++] = v[k + 1];
    };
    for (std::size_t c = 0; c < m_runner.chunks(); ++c)
      scatter(m_scratch[c].items);
    for (std::size_t c = 0; c < m_runner.chunks(); ++c)
      scatter(m_big_parts[c]);
    lap(6);
    // The gap bound's g_i: the nearest list member at the build.
    m_runner.run(m_n, [&](std::size_t, std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        double g2 = std::numeric_limits<double>::infinity();
        for (auto k = m_first[i]; k < m_last[i]; ++k)
          g2 = std::min(g2, dist2(x, i, m_items[k]));
        m_gap[i] = std::sqrt(g2);
      }
    });
    lap(7);
  }
  // The lists by one grid query per vertex (exclusions by stamps: rings > 2 or an asymmetric ring).
  void build_lists_by_queries(const double* x, double mean_q) {
      m_grid.build(x, m_n, mean_q); // cells of the mean search radius
      const Sorted_point* sp = m_grid.sorted.data();
      // Pieces of the cell order in parallel, each into its own item list (chunk-local m_first,
      // m_last), concatenated in chunk order: the same lists as one serial pass.
      m_runner.run(m_n, [&](std::size_t c, std::size_t b, std::size_t e) {
      auto& sc = m_scratch[c];
      sc.items.clear();
      for (std::size_t s = b; s < e; ++s) {
        const std::size_t i = sp[s].id;
        if (!feels(i))
          continue; // fixed and rim vertices do not feel the sphere term
        if (!m_pred)
          stamp_exclusions(i, sc);
        const std::uint32_t* stamp = sc.stamp.data();
        const std::uint32_t generation = sc.generation;
        m_first[i] = static_cast<std::uint32_t>(sc.items.size());
        const double R = m_rb[i] + m_skin, R2 = R * R;
        const double xi = sp[s].x, yi = sp[s].y, zi = sp[s].z;
        double g2 = std::numeric_limits<double>::infinity();
        // Branch-free first pass (about a third of the scanned points are inside): the ids inside
        // R, then the exclusion stamps of those only.
        auto& inside = sc.active;
        std::size_t count = 0;
        m_grid.scan_runs(xi, yi, zi, R, [&](const Sorted_point* b, const Sorted_point* e) {
          if (inside.size() < count + std::size_t(e - b))
            inside.resize(2 * (count + std::size_t(e - b)));
          std::uint32_t* out = inside.data();
          for (; b != e; ++b) {
            const double dx = b->x - xi, dy = b->y - yi, dz = b->z - zi;
            const double d2 = dx * dx + dy * dy + dz * dz;
            out[count] = b->id;
            count += d2 < R2;
          }
        });
        for (std::size_t q = 0; q < count; ++q) {
          const std::uint32_t j = inside[q];
          if (m_pred ? !within_rings(std::uint32_t(i), j) : stamp[j] != generation) {
            sc.items.push_back(j);
            g2 = std::min(g2, dist2(x, i, j));
          }
        }
        m_last[i] = static_cast<std::uint32_t>(sc.items.size());
        m_gap[i] = std::sqrt(g2);
      }
      });
      std::size_t total = 0;
      for (std::size_t c = 0; c < m_runner.chunks(); ++c) {
        const std::size_t b = c * m_n / m_runner.chunks(), e = (c + 1) * m_n / m_runner.chunks();
        for (std::size_t s = b; s < e; ++s) {
          const std::size_t i = sp[s].id;
          if (feels(i)) {
            m_first[i] += static_cast<std::uint32_t>(total);
            m_last[i] += static_cast<std::uint32_t>(total);
          }
        }
        const std::size_t part = m_scratch[c].items.size();
        if (m_runner.chunks() == 1)
          m_items.swap(m_scratch[c].items); // (m_items is empty here; the old one becomes the next scratch)
        else
          m_items.insert(m_items.end(), m_scratch[c].items.begin(), m_scratch[c].items.end());
        total += part;
      }
  }

  const Smoothing_arrays& m_a;
  std::size_t m_n;
  int m_rings;
  bool m_pred = false;                        // exclusions by within_rings (no m_ex)
  // The 1-ring, rows sorted (m_pred): rows of <= 8 as 8 lanes padded with 0xFFFFFFFF (m_narrow),
  // the others in m_wide from m_wide_at[i].
  std::vector<std::uint32_t> m_pad, m_wide, m_wide_at;
  std::vector<std::uint8_t> m_narrow;
  std::vector<std::uint32_t> m_count;         // list sizes at a build
  std::vector<double> m_sweep_r2;             // (r^b + s)^2 per sorted grid point; -1: no list from the sweep
  std::size_t m_pairs_hint = 0;               // pair entries of the previous build
  std::vector<std::uint32_t> m_big;           // vertices whose lists are one query each (radius > 2 x mean)
  std::vector<std::vector<std::uint32_t>> m_big_parts;
  double m_skin, m_tau, m_tau2 = 0;
  bool m_brute;
  Chunk_runner& m_runner;
  std::vector<Step_scratch>& m_scratch; // one per chunk
  bool m_built = false, m_rebuild = false;
  bool m_oneshot = false, m_oneshot_done = false; // the first step (begin_oneshot)
  std::vector<std::uint32_t> m_ex_offsets, m_ex;
  Point_grid m_grid;
  Point_grid m_fast_grid;       // the fast set at the step's positions (when it is large)
  bool m_fast_grid_used = false;
  std::vector<double> m_rb, m_lim2, m_ref;
  double m_rb_max = 0;
  std::vector<std::uint32_t> m_first, m_last, m_items;
  // The gap bound (per vertex, set at a build): g_i = the distance from x^b_i to its nearest list
  // member (+infinity for an empty list); for slow i and j, |x_i - x_j| >= g_i - delta_i - delta_j
  // >= g_i - 2 D, so when r_i <= g_i - 2 D no slow member of L_i is inside the sphere and the list
  // need not be read (fast members come through the reverse queries).
  std::vector<double> m_gap;
  // D: the largest drift |x_v - x^b_v| of a slow vertex at the current positions (rounded up),
  // <= tau; the bounds use it instead of tau (they are then tighter early after a build).
  double m_drift = 0, m_drift2_next = 0;
  std::vector<std::uint32_t> m_fast, m_fast_next;
  std::vector<std::uint8_t> m_fast_flag;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> m_extra;
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> m_extra_parts;
  std::size_t m_builds = 0, m_requeries = 0, m_requeries_step = 0, m_fast_max = 0;
  double m_build_seconds = 0;
  double m_t[8] = {0, 0, 0, 0, 0, 0, 0, 0}; // the trace's parts (see the destructor)
};

// One Jacobi step: out = x + c dx(x) (+ |c| s R(x)), with constraints.
struct Step_result {
  std::size_t interactions = 0;
  std::size_t vertices_with_interactions = 0;
};

// The 1/d stencil sums (eq. 7) over the stencil entries [k, k_end) of a vertex at (xi, yi, zi), two
// edges per SSE2 operation, k advanced past the pairs done (the odd one is left to the scalar loop).
// sqrtpd and divpd round correctly, every lane's operations are those of the scalar loop in the same
// order, and a coincident neighbour gets w = 0, which adds +0 to sums that cannot be -0: so the
// result is the scalar loop's, bit for bit, and the divider does half the work.
inline void inverse_distance_pairs(const double* x, const std::uint32_t* stencil, std::uint32_t& k,
                                   std::uint32_t k_end, double xi, double yi, double zi, double& ax, double& ay,
                                   double& az, double& sw, double& max_l2) {
  const __m128d pxy = _mm_set_pd(yi, xi), pz = _mm_set1_pd(zi), one = _mm_set1_pd(1.0), zero = _mm_setzero_pd();
  __m128d axy = _mm_set_pd(ay, ax), mx2 = _mm_set1_pd(max_l2);
  for (; k + 2 <= k_end; k += 2) {
    const double* p0 = x + 3 * std::size_t(stencil[k]);
    const double* p1 = x + 3 * std::size_t(stencil[k + 1]);
    const __m128d d0 = _mm_sub_pd(_mm_loadu_pd(p0), pxy), d1 = _mm_sub_pd(_mm_loadu_pd(p1), pxy);
    const __m128d dz = _mm_sub_pd(_mm_set_pd(p1[2], p0[2]), pz);
    const __m128d s0 = _mm_mul_pd(d0, d0), s1 = _mm_mul_pd(d1, d1);
    const __m128d l2 = _mm_add_pd(_mm_add_pd(_mm_unpacklo_pd(s0, s1), _mm_unpackhi_pd(s0, s1)), _mm_mul_pd(dz, dz));
    mx2 = _mm_max_pd(mx2, l2);
    const __m128d w = _mm_and_pd(_mm_div_pd(one, _mm_sqrt_pd(l2)), _mm_cmpneq_pd(l2, zero));
    axy = _mm_add_pd(axy, _mm_mul_pd(_mm_unpacklo_pd(w, w), d0));
    axy = _mm_add_pd(axy, _mm_mul_pd(_mm_unpackhi_pd(w, w), d1));
    const __m128d wdz = _mm_mul_pd(w, dz);
    az = (az + _mm_cvtsd_f64(wdz)) + _mm_cvtsd_f64(_mm_unpackhi_pd(wdz, wdz));
    sw = (sw + _mm_cvtsd_f64(w)) + _mm_cvtsd_f64(_mm_unpackhi_pd(w, w));
  }
  ax = _mm_cvtsd_f64(axy);
  ay = _mm_cvtsd_f64(_mm_unpackhi_pd(axy, axy));
  max_l2 = std::max(_mm_cvtsd_f64(mx2), _mm_cvtsd_f64(_mm_unpackhi_pd(mx2, mx2)));
}


// The vertices [begin, end) of one Jacobi step: every new position from the old positions x only
// (and the finder's state of this step, read only), so chunks can run in parallel.
template <bool inverse_distance, int sphere_mode>
void step_range(const Smoothing_arrays& a, const double* x, double* out, double c, double s,
                const Sphere_finder* finder, std::size_t begin, std::size_t end, Step_scratch& sc) {
  const double abs_c = std::abs(c);
  const bool sphere = sphere_mode != 0 && finder && s > 0;
  if (sphere)
    finder->begin_chunk(begin, sc);
  std::vector<std::uint32_t>& active = sc.active;
  for (std::size_t i = begin; i < end; ++i) {
    const double xi = x[3 * i], yi = x[3 * i + 1], zi = x[3 * i + 2];
    const auto mode = a.mode[i];
    if (mode == 1) {
      out[3 * i] = xi;
      out[3 * i + 1] = yi;
      out[3 * i + 2] = zi;
      if (sphere)
        finder->end_vertex(i, out, sc);
      continue;
    }
    double ax = 0, ay = 0, az = 0, sw = 0, max_l2 = 0;
    auto k = a.stencil_offsets[i];
    const auto k_end = a.stencil_offsets[i + 1];
    if constexpr (inverse_distance)
      inverse_distance_pairs(x, a.stencil.data(), k, k_end, xi, yi, zi, ax, ay, az, sw, max_l2);
    for (; k < k_end; ++k) {
      const std::size_t j = a.stencil[k];
      const double dx = x[3 * j] - xi, dy = x[3 * j + 1] - yi, dz = x[3 * j + 2] - zi;
      double w = 1.0;
      if constexpr (inverse_distance || sphere_mode != 0) {
        const double l2 = dx * dx + dy * dy + dz * dz;
        max_l2 = std::max(max_l2, l2);
        if constexpr (inverse_distance) {
          if (l2 == 0)
            continue; // a coincident neighbour pulls nowhere
          w = 1.0 / std::sqrt(l2);
        }
      }
      ax += w * dx;
      ay += w * dy;
      az += w * dz;
      sw += w;
    }
    double mx = 0, my = 0, mz = 0;
    if (sw > 0) {
      mx = c * ax / sw;
      my = c * ay / sw;
      mz = c * az / sw;
    }
    if constexpr (sphere_mode != 0) {
      if (sphere && finder->feels(i) && !finder->surely_empty(i, max_l2, sc)) {
        finder->gather(i, x, max_l2, sc);
        if (!active.empty()) {
          const double r = std::sqrt(max_l2);
          double rx = 0, ry = 0, rz = 0, rw = 0;
          for (const std::size_t j : active) { // sorted by j: the sum does not depend on the search
            const double dx = xi - x[3 * j], dy = yi - x[3 * j + 1], dz = zi - x[3 * j + 2];
            const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
            const double w = 1.0 / d;
            rw += w;
            if constexpr (sphere_mode == 1) { // repulsion: (r - d) along (x_i - x_j)/d
              const double f = w * (r - d) / d;
              rx += f * dx;
              ry += f * dy;
              rz += f * dz;
            } else { // attraction: the extra points averaged into dx (literal reading)
              rx -= w * dx;
              ry -= w * dy;
              rz -= w * dz;
            }
          }
          sc.interactions += active.size();
          ++sc.vertices_with_interactions;
          const double f = (sphere_mode == 1 ? abs_c : c) * s / rw;
          mx += f * rx;
          my += f * ry;
          mz += f * rz;
        }
      }
    }
    if (mode == 2) { // within the cap plane
      const double nx = a.axis[3 * i], ny = a.axis[3 * i + 1], nz = a.axis[3 * i + 2];
      const double t = mx * nx + my * ny + mz * nz;
      mx -= t * nx;
      my -= t * ny;
      mz -= t * nz;
    } else if (mode == 3) { // rim: smoothed along the rim polyline, kept in the cap plane
      const double nx = a.axis[3 * i], ny = a.axis[3 * i + 1], nz = a.axis[3 * i + 2];
      if (nx != 0 || ny != 0 || nz != 0) {
        const double t = mx * nx + my * ny + mz * nz;
        mx -= t * nx;
        my -= t * ny;
        mz -= t * nz;
      } else { // no cap plane: along the rim tangent
        const std::size_t p = a.stencil[a.stencil_offsets[i]], q = a.stencil[a.stencil_offsets[i] + 1];
        const double tx = x[3 * q] - x[3 * p], ty = x[3 * q + 1] - x[3 * p + 1], tz = x[3 * q + 2] - x[3 * p + 2];
        const double tt = tx * tx + ty * ty + tz * tz;
        const double proj = tt > 0 ? (mx * tx + my * ty + mz * tz) / tt : 0.0;
        mx = proj * tx;
        my = proj * ty;
        mz = proj * tz;
      }
    }
    out[3 * i] = xi + mx;
    out[3 * i + 1] = yi + my;
    out[3 * i + 2] = zi + mz;
    if (sphere)
      finder->end_vertex(i, out, sc);
  }
}

// One Jacobi step: out = x + c dx(x) (+ |c| s R(x)), with constraints; the vertices in contiguous
// chunks (in parallel with a runner of several threads), the chunks' outputs merged in order.
template <bool inverse_distance, int sphere_mode>
Step_result step(const Smoothing_arrays& a, const double* x, double* out, double c, double s, Sphere_finder* finder,
                 Chunk_runner& runner, std::vector<Step_scratch>& scratch) {
  const std::size_t n = a.size();
  const bool sphere = sphere_mode != 0 && finder && s > 0;
  if (sphere)
    finder->begin_step(x);
  runner.run(n, [&](std::size_t k, std::size_t b, std::size_t e) {
    scratch[k].begin_step();
    step_range<inverse_distance, sphere_mode>(a, x, out, c, s, finder, b, e, scratch[k]);
  });
  Step_result result;
  for (const auto& sc : scratch) {
    result.interactions += sc.interactions;
    result.vertices_with_interactions += sc.vertices_with_interactions;
  }
  if (sphere) {
    finder->merge_chunks();
    finder->end_step();
  }
  return result;
}

Step_result dispatch_step(const Smoothing_arrays& a, const double* x, double* out, double c, double s,
                          const Smoothing_parameters& p, Sphere_finder* finder, Chunk_runner& r,
                          std::vector<Step_scratch>& sc) {
  const bool inv = p.weights == Edge_weights::inverse_distance;
  switch (p.sphere) {
  case Sphere_term::off:
    return inv ? step<true, 0>(a, x, out, c, 0, nullptr, r, sc) : step<false, 0>(a, x, out, c, 0, nullptr, r, sc);
  case Sphere_term::repulsion:
    return inv ? step<true, 1>(a, x, out, c, s, finder, r, sc) : step<false, 1>(a, x, out, c, s, finder, r, sc);
  case Sphere_term::attraction:
    return inv ? step<true, 2>(a, x, out, c, s, finder, r, sc) : step<false, 2>(a, x, out, c, s, finder, r, sc);
  }
  return {};
}

} // namespace

void smooth_arrays(Smoothing_arrays& a, const Smoothing_parameters& p, Smoothing_statistics& st, Logger& logger) {
  check_parameters(p);
  const std::size_t n = a.size();
  if (a.ring_offsets.size() != n + 1 || a.stencil_offsets.size() != n + 1 || a.mode.size() != n ||
      a.axis.size() != 3 * n)
    throw Invalid_input("smooth_arrays: inconsistent array sizes");
  Stopwatch clock;
  const std::vector<double> initial = a.xyz;
  std::vector<double> buffer(a.xyz.size());
  const bool sphere = p.sphere != Sphere_term::off &&
                      (p.sphere_scale_lambda > 0 || (p.scheme == Smoothing_scheme::taubin && p.sphere_scale_mu > 0));
  double skin = 0;
  if (sphere) {
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < n; ++i)
      for (auto k = a.ring_offsets[i]; k < a.ring_offsets[i + 1]; ++k) {
        const std::size_t j = a.ring[k];
        const double dx = a.xyz[3 * j] - a.xyz[3 * i], dy = a.xyz[3 * j + 1] - a.xyz[3 * i + 1],
                     dz = a.xyz[3 * j + 2] - a.xyz[3 * i + 2];
        sum += std::sqrt(dx * dx + dy * dy + dz * dz);
        ++count;
      }
    skin = p.sphere_skin_rel * (count ? sum / double(count) : 1.0);
  }
  Chunk_runner runner(p.threads == 0 ? default_threads() : p.threads);
  std::vector<Step_scratch> scratch(runner.chunks());
  std::unique_ptr<Sphere_finder> finder;
  if (sphere && (skin > 0 || p.sphere_search == Sphere_search::brute_force)) {
    const double t0 = thread_cpu_seconds();
    finder = std::make_unique<Sphere_finder>(a, p.sphere_exclude_rings, skin > 0 ? skin : 1.0,
                                             p.sphere_search == Sphere_search::brute_force, runner, scratch);
    st.sphere_seconds += thread_cpu_seconds() - t0;
  }
  st.threads = int(runner.chunks());
  const int steps_per_iteration = p.scheme == Smoothing_scheme::taubin ? 2 : 1;
  for (int it = 0; it < p.iterations; ++it) {
    for (int s = 0; s < steps_per_iteration; ++s) {
      const double c = s == 0 ? p.lambda : p.mu;
      const double scale = s == 0 ? p.sphere_scale_lambda : p.sphere_scale_mu;
      const auto r = dispatch_step(a, a.xyz.data(), buffer.data(), c, scale, p, finder.get(), runner, scratch);
      a.xyz.swap(buffer);
      ++st.steps;
      st.sphere_interactions += r.interactions;
      st.sphere_vertices_last = r.vertices_with_interactions;
    }
    ++st.iterations;
    logger.progress("smoothing", std::uint64_t(it + 1), std::uint64_t(p.iterations));
  }
  logger.progress_end();
  if (finder) {
    st.sphere_rebuilds = finder->builds();
    st.sphere_candidates = finder->candidates();
    st.sphere_requeries = finder->requeries();
    st.sphere_fast_max = finder->fast_max();
    st.sphere_seconds += finder->build_seconds();
  }
  double sum = 0, mx = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = a.xyz[3 * i] - initial[3 * i], dy = a.xyz[3 * i + 1] - initial[3 * i + 1],
                 dz = a.xyz[3 * i + 2] - initial[3 * i + 2];
    const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
    sum += d;
    mx = std::max(mx, d);
  }
  st.max_displacement = mx;
  st.mean_displacement = n ? sum / double(n) : 0.0;
  st.seconds = clock.seconds();
}

void reference_taubin_uniform(std::vector<double>& xyz, const std::vector<std::uint32_t>& offsets,
                              const std::vector<std::uint32_t>& neighbours, double lambda, double mu,
                              int iterations) {
  const std::size_t n = xyz.size() / 3;
  std::vector<double> out(xyz.size());
  for (int it = 0; it < iterations; ++it)
    for (int s = 0; s < 2; ++s) {
      const double c = s == 0 ? lambda : mu;
      const double* x = xyz.data();
      for (std::size_t i = 0; i < n; ++i) {
        double ax = 0, ay = 0, az = 0;
        const auto b = offsets[i], e = offsets[i + 1];
        for (auto k = b; k < e; ++k) {
          const std::size_t j = neighbours[k];
          ax += x[3 * j];
          ay += x[3 * j + 1];
          az += x[3 * j + 2];
        }
        const double inv = e > b ? 1.0 / double(e - b) : 0.0;
        out[3 * i] = x[3 * i] + (e > b ? c * (ax * inv - x[3 * i]) : 0.0);
        out[3 * i + 1] = x[3 * i + 1] + (e > b ? c * (ay * inv - x[3 * i + 1]) : 0.0);
        out[3 * i + 2] = x[3 * i + 2] + (e > b ? c * (az * inv - x[3 * i + 2]) : 0.0);
      }
      xyz.swap(out);
    }
}

std::string to_string(const Smoothing_statistics& s) {
  std::ostringstream o;
  o << "smoothing: " << s.vertices << " vertices (free " << s.free << ", cap plane " << s.cap_interior
    << ", rim sliding " << s.rim_sliding << ", rim fixed " << s.rim_fixed << ", junction " << s.junction
    << ", border " << s.border << "), " << s.iterations << " iterations, " << s.steps << " steps; sphere term: "
    << s.sphere_rebuilds << " list builds, " << s.sphere_requeries << " single-vertex searches (fast set up to "
    << s.sphere_fast_max << "), " << s.sphere_candidates << " candidate pairs, " << s.sphere_interactions
    << " active pair-steps, " << s.sphere_vertices_last << " vertices active in the last step; displacement max "
    << s.max_displacement << " mean " << s.mean_displacement << "; " << s.seconds << " s (sphere lists "
    << s.sphere_seconds << " s)";
  if (s.guarded)
    o << "; validity guard: " << s.guard.new_pairs << " new self-intersecting pairs, " << s.guard.new_degenerate
      << " new degenerate faces, " << s.guard.moved_vertices << " vertices moved back in " << s.guard.rounds
      << " rounds" << (s.guard.reverted_all ? " (whole input given back)" : "") << " (input's own: "
      << s.guard.input_pairs << " pairs, " << s.guard.input_degenerate << " degenerate), " << s.guard.seconds << " s";
  return o.str();
}

template Smoothing_statistics smooth_surface<Surface_mesh>(Surface_mesh&, const Smoothing_parameters&, Logger&);

} // namespace cgal_vasc::smooth

// Quality improvement of a tetrahedral mesh: edge removal (3-2, 4-4, 5-6), face swap (2-3) and
// smoothing of interior points, each guarded by exact orientation tests. Boundary faces never change:
// a swap replaces a set of tetrahedra by another with the same outer faces, and only interior
// (movable) points move.
#include <cgal_vasc/aft/internal/aft_internal.h>
#include <cgal_vasc/core/cpu_time.h>

#include <algorithm>
#include <cmath>
#include <map>

namespace cgal_vasc::aft::internal {

namespace {
constexpr u32 none = 0xffffffffu;
// The repair's star may have at most this many more slivers (below 10 degrees) than the cavity it
// replaces (session 14, doc/aft-log.md: with no bound the tests' capped aorta ends with 930 slivers
// instead of 822 without the repair; with 0-2 the two-region aorta keeps its 0.0116-0.0145 degree
// tetrahedron; 4: 805, and 1.10 degrees).
constexpr long repair_sliver_allowance = 4;
// The face of a tetrahedron opposite vertex k, oriented with the tetrahedron on its positive side.
constexpr int inward[4][3] = {{1, 3, 2}, {0, 2, 3}, {0, 3, 1}, {0, 1, 2}};
inline std::uint64_t undirected_edge_key(u32 u, u32 v) {
  return u < v ? (static_cast<std::uint64_t>(u) << 32 | v) : (static_cast<std::uint64_t>(v) << 32 | u);
}


struct Csr {
  std::vector<u32> start, items, fill;
  // Set by a pass that changed neither the tetrahedra nor the number of points since the last build
  // (smoothing moves points only): the next build keeps the arrays, which are what it would make
  // (session 14, speed: the insertion's build after smoothing was a copy of smoothing's).
  bool current = false;
  void build(std::size_t n_points, const std::vector<Tet>& tets) {
    const bool keep = current && start.size() == n_points + 1;
    current = false;
    if (keep) return;
    start.assign(n_points + 1, 0);
    for (const Tet& t : tets)
      for (u32 v : t) ++start[v + 1];
    for (std::size_t i = 0; i < n_points; ++i) start[i + 1] += start[i];
    items.resize(start[n_points]);
    fill.assign(start.begin(), start.end() - 1);
    for (u32 t = 0; t < tets.size(); ++t)
      for (u32 v : tets[t]) items[fill[v]++] = t;
  }
  const u32* begin(u32 v) const { return items.data() + start[v]; }
  const u32* end(u32 v) const { return items.data() + start[v + 1]; }
};

class Improver {
public:
  Improver(std::vector<Point_3>& P, std::vector<Tet>& T, std::vector<std::uint8_t> movable,
           const Aft_parameters& prm, Aft_statistics& st)
      : m_P(P), m_T(T), m_movable(std::move(movable)), m_prm(prm), m_st(st) {}

  // Returns the smallest min dihedral angle (degrees, atan2-accurate below 1) before improvement.
  double run() {
    // Per-tetrahedron quality, computed once and kept in step with m_T (every operation computes
    // the qualities of the tetrahedra it creates, every accepted move those around the point).
    m_q.resize(m_T.size());
    double before = 180;
    for (std::size_t t = 0; t < m_T.size(); ++t) before = std::min(before, m_q[t] = quality(m_T[t]));
    m_vstamp.assign(m_P.size(), 1);
    m_st.improve_pass_log.clear();
    m_st.improve_pass_log.push_back(mesh_record());
    for (int pass = 0; pass < m_prm.improve_passes; ++pass) {
      m_pass = pass;
      std::size_t swap_tries = 0, smooth_tries = 0, insert_tries = 0;
      Cpu_stopwatch clock;
      const std::size_t swaps = swap_pass(swap_tries);
      const double cpu_swap = clock.seconds();
      clock.restart();
      const std::size_t moves = smooth_pass(smooth_tries);
      const double cpu_smooth = clock.seconds();
      clock.restart();
      const std::size_t inserted = m_prm.improve_insert_below_deg > 0 ? insert_pass(insert_tries) : 0;
      const double cpu_insert = clock.seconds();
      // The mesh after the pass, then what the pass did.
      Improve_pass_record rec = mesh_record();
      rec.swaps = swaps;
      rec.swap_tries = swap_tries;
      rec.cpu_swap = cpu_swap;
      rec.moves = moves;
      rec.smooth_tries = smooth_tries;
      rec.cpu_smooth = cpu_smooth;
      rec.inserted = inserted;
      rec.insert_tries = insert_tries;
      rec.cpu_insert = cpu_insert;
      m_st.improve_pass_log.push_back(rec);
      if (rec.swaps == 0 && rec.moves == 0 && rec.inserted == 0) break;
    }
    // A cavity replaced by a star may have swallowed every tetrahedron of an interior point:
    // drop such points (boundary points, the first ones and never movable, always stay in order).
    std::vector<u32> remap(m_P.size(), none);
    for (const Tet& t : m_T)
      for (u32 v : t) remap[v] = 0;
    u32 next = 0;
    for (u32 v = 0; v < m_P.size(); ++v)
      if (remap[v] == 0 || !m_movable[v]) {
        remap[v] = next;
        m_P[next] = m_P[v];
        m_movable[next] = m_movable[v];
        ++next;
      }
    m_P.resize(next);
    m_movable.resize(next);
    for (Tet& t : m_T)
      for (u32& v : t) v = remap[v];
    return before;
  }

private:
  std::vector<Point_3>& m_P;
  std::vector<Tet>& m_T;
  std::vector<std::uint8_t> m_movable; // grows with inserted points
  const Aft_parameters& m_prm;
  Aft_statistics& m_st;
  Csr m_csr;
  std::vector<std::uint8_t> m_touched;
  std::vector<double> m_q, m_trial, m_best_trial;
  // Change clock (speed, same result): m_vstamp[v] is the clock of the last change around v (v or
  // a point of a tetrahedron around it moved, a tetrahedron around it was created or removed). A
  // pass re-examines a tetrahedron (swaps, insertion) or a point (smoothing) only when one of its
  // points changed since the start of the previous pass of the same kind: otherwise every input
  // of its evaluation (the tetrahedra around its points and their coordinates) is the same as
  // then, so is the outcome (nothing to do), and skipping it gives the identical mesh.
  std::vector<std::uint64_t> m_vstamp;
  std::uint64_t m_clock = 1, m_swap_since = 0, m_smooth_since = 0, m_insert_since = 0;
  int m_pass = 0; // the pass run() is in (the insertion's threshold depends on it)
  // The fast apex search per oriented face, with the coordinates it was run for (boundary faces of
  // slivers come back every pass unchanged): its first step always, the apex once refined.
  struct Apex_entry {
    std::array<double, 9> xyz;
    Apex_search_state search;
    Point_3 apex;
    bool set = false;
  };
  std::map<std::array<u32, 3>, Apex_entry> m_apex_cache;
  // Scratch storage reused across calls (no allocation per trial).
  std::vector<u32> m_ring_tets, m_two;
  std::vector<Tet> m_fan;
  // Edges whose removal was tried in this swap pass and cannot improve (speed, same result): within
  // a pass the CSR is the pass start's and a ring with a replaced (touched) tetrahedron is skipped,
  // so trying such an edge again from another of its tetrahedra gives the same nothing. Unordered:
  // try_edge(u, v) and try_edge(v, u) build the same candidate tetrahedra, vertex for vertex.
  // Open addressing over (min << 32 | max); all-ones is the empty slot.
  std::vector<std::uint64_t> m_failed_edges;
  std::size_t m_failed_mask = 0;
  static std::uint64_t edge_key(u32 u, u32 v) { return undirected_edge_key(u, v); }
  static std::size_t edge_hash(std::uint64_t k) { return static_cast<std::size_t>((k * 0x9E3779B97F4A7C15ull) >> 20); }
  void reset_failed_edges(std::size_t expected) {
    std::size_t n = 1024;
    while (n < 2 * expected) n *= 2;
    m_failed_edges.assign(n, ~std::uint64_t(0));
    m_failed_mask = n - 1;
  }
  bool edge_failed(std::uint64_t k) const {
    for (std::size_t i = edge_hash(k) & m_failed_mask;; i = (i + 1) & m_failed_mask) {
      if (m_failed_edges[i] == k) return true;
      if (m_failed_edges[i] == ~std::uint64_t(0)) return false;
    }
  }
  void mark_edge_failed(std::uint64_t k) {
    std::size_t i = edge_hash(k) & m_failed_mask;
    while (m_failed_edges[i] != ~std::uint64_t(0)) {
      if (m_failed_edges[i] == k) return;
      i = (i + 1) & m_failed_mask;
    }
    m_failed_edges[i] = k;
  }

  // The mesh's figures from the kept qualities (per-tetrahedron min dihedral, degrees).
  Improve_pass_record mesh_record() const {
    Improve_pass_record r;
    r.min_dihedral_deg = 180;
    double sum = 0;
    for (std::size_t t = 0; t < m_T.size(); ++t) {
      const double q = m_q[t];
      r.min_dihedral_deg = std::min(r.min_dihedral_deg, q);
      sum += q;
      if (q < 10) {
        ++r.slivers;
        const Tet& T = m_T[t];
        if (!m_movable[T[0]] || !m_movable[T[1]] || !m_movable[T[2]] || !m_movable[T[3]]) ++r.slivers_at_boundary;
      }
    }
    r.mean_min_dihedral_deg = m_T.empty() ? 0 : sum / m_T.size();
    return r;
  }

  bool tet_dirty(const Tet& t, std::uint64_t since) const {
    return m_vstamp[t[0]] > since || m_vstamp[t[1]] > since || m_vstamp[t[2]] > since || m_vstamp[t[3]] > since;
  }
  void stamp_tets(const std::vector<u32>& ts) {
    const std::uint64_t now = ++m_clock;
    for (u32 t : ts)
      for (u32 v : m_T[t]) m_vstamp[v] = now;
  }
  void stamp_point_and(u32 v, const std::vector<u32>& nbrs) {
    const std::uint64_t now = ++m_clock;
    m_vstamp[v] = now;
    for (u32 w : nbrs) m_vstamp[w] = now;
  }
  // The entry of face (a, b, c) with the search's first step done for its current coordinates.
  Apex_entry& apex_entry(u32 a, u32 b, u32 c) {
    const std::array<double, 9> xyz{m_P[a].x(), m_P[a].y(), m_P[a].z(), m_P[b].x(), m_P[b].y(),
                                    m_P[b].z(), m_P[c].x(), m_P[c].y(), m_P[c].z()};
    Apex_entry& e = m_apex_cache[{a, b, c}];
    if (!e.set || e.xyz != xyz) {
      e.set = true;
      e.xyz = xyz;
      apex_search_coarse(m_P[a], m_P[b], m_P[c], e.search);
    }
    return e;
  }
  // best_apex(a, b, c, fast), refined from the entry's first step when not done yet.
  const Point_3& refined_apex(u32 a, u32 b, u32 c, Apex_entry& e) {
    if (!e.search.refined) apex_search_refine(m_P[a], m_P[b], m_P[c], e.search, &e.apex);
    return e.apex;
  }

  // quality() from the largest dihedral cosine mc = dihedral_max_cos(a, b, c, d).
  static double quality_from(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d, double mc) {
    // acos loses precision near 0 (1 - cos ~ eps at 1e-6 degrees): slivers are ranked by atan2.
    const double q = std::acos(mc) * 57.29577951308232; // = min_dihedral(a, b, c, d)
    return q < 1.0 ? min_dihedral_deg(a, b, c, d) : q;
  }
  static double quality(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d) {
    return quality_from(a, b, c, d, dihedral_max_cos(a, b, c, d));
  }
  double quality(const Tet& t) const { return quality(m_P[t[0]], m_P[t[1]], m_P[t[2]], m_P[t[3]]); }

  // "Is the quality at most `deg`?" without the acos where the cosine decides (speed, the same
  // decisions): every test below is "refuse when a quality q <= floor". acos is decreasing with
  // slope at most -1, so a largest cosine above cos(floor) + 1e-12 puts the angle at least 1e-12
  // rad below the floor, far beyond the rounding of acos, of the degree conversion and of the
  // atan2 value used below 1 degree (from the same normals: same expressions, no FMA): q <= floor
  // for sure. Otherwise q is computed as before and compared. A floor <= 0 never refuses early.
  struct Floor {
    double deg, cos_hi;
    explicit Floor(double d) : deg(d), cos_hi(d > 0 ? std::cos(d / 57.29577951308232) + 1e-12 : 2.0) {}
  };
  // True when quality(a, b, c, d) <= f.deg; otherwise q is set to it.
  static bool at_most(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d, const Floor& f,
                      double& q) {
    const double mc = dihedral_max_cos(a, b, c, d);
    if (mc > f.cos_hi) return true;
    q = quality_from(a, b, c, d, mc);
    return q <= f.deg;
  }
  bool at_most(const Tet& t, const Floor& f, double& q) const {
    return at_most(m_P[t[0]], m_P[t[1]], m_P[t[2]], m_P[t[3]], f, q);
  }
  bool positive(const Tet& t) const {
    return CGAL::orientation(m_P[t[0]], m_P[t[1]], m_P[t[2]], m_P[t[3]]) == CGAL::POSITIVE;
  }

  // Alive tetrahedra of the CSR containing all of `vs` (n of them).
  void tets_with(const u32* vs, int n, std::vector<u32>& out) const {
    out.clear();
    for (const u32* it = m_csr.begin(vs[0]); it != m_csr.end(vs[0]); ++it) {
      const Tet& t = m_T[*it];
      bool all = true;
      for (int k = 1; k < n && all; ++k) all = (t[0] == vs[k] || t[1] == vs[k] || t[2] == vs[k] || t[3] == vs[k]);
      if (all) out.push_back(*it);
    }
  }

  struct Op {
    double gain = 0;
    std::vector<u32> old_tets;
    std::vector<Tet> new_tets;
    int kind = 0; // 23, 32, 44, 56, 106 (6-8), 107 (7-10)
  };

  // The six dihedral cosines of a tetrahedron (internal::dihedral_cosines); a degenerate face
  // gives -1 (no bound from it).
  void dihedral_cosines(const Tet& t, double cs[4][4]) const {
    internal::dihedral_cosines(m_P[t[0]], m_P[t[1]], m_P[t[2]], m_P[t[3]], cs, -1.0);
  }
  // Cheap refusal of a swap (speed; the same decisions up to rounding, see below). Every swap that
  // replaces a set containing the target t keeps t's faces at an edge of t that stays (on the
  // cavity's boundary): there the new tetrahedra that share the edge fill exactly t's wedge, so
  // their dihedral angles at it add up to t's angle D there, and two of them share it (edge
  // removal: the one triangle of the ring's triangulation on that ring edge, one tetrahedron on
  // each side; 2-3: the two new tetrahedra on an edge from the apex d). So the new minimum is at
  // most D / 2, and nothing beats old_min when D < 2 old_min: cos D > cos(2 old_min). The margin
  // (1e-7 in the cosine, at least 1e-7 rad in the angle) is far above the rounding of the
  // qualities that would otherwise be computed and found not above old_min.
  static bool swap_bound_refuses(double max_cos_at_kept_edges, double old_min) {
    return old_min > 0 && max_cos_at_kept_edges > std::cos(2 * old_min / 57.29577951308232) + 1e-7;
  }

  // bound_cos: the cosine of t's dihedral angle at the edge opposite (u, v) (t: the target).
  void try_edge(u32 u, u32 v, double bound_cos, Op& best) {
    const std::uint64_t key = edge_key(u, v);
    if (edge_failed(key)) return;
    std::vector<u32>& ring_tets = m_ring_tets;
    const u32 e[2] = {u, v};
    tets_with(e, 2, ring_tets);
    const std::size_t k = ring_tets.size();
    if (k < 3 || k > 7) return mark_edge_failed(key);
    double old_min = 180;
    u32 from[7], to[7];
    for (std::size_t i = 0; i < k; ++i) {
      const u32 t = ring_tets[i];
      if (m_touched[t]) return;
      old_min = std::min(old_min, m_q[t]);
      const Tet& T = m_T[t];
      u32 x = none, y = none;
      for (u32 w : T)
        if (w != u && w != v) (x == none ? x : y) = w;
      // Orient so that (u, v, x, y) is an even permutation of T (positive).
      int pos[4];
      const u32 order[4] = {u, v, x, y};
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b)
          if (T[b] == order[a]) pos[a] = b;
      int inversions = 0;
      for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b)
          if (pos[a] > pos[b]) ++inversions;
      if (inversions % 2) std::swap(x, y);
      from[i] = x;
      to[i] = y;
    }
    // The ring edge of the target is kept: no fan can beat old_min (every fan would be refused).
    if (swap_bound_refuses(bound_cos, old_min)) return mark_edge_failed(key);
    // Chain the ring x -> y; it must be one closed cycle through all k tetrahedra (interior edge).
    u32 ring[7];
    ring[0] = from[0];
    for (std::size_t i = 1; i <= k; ++i) {
      const u32 cur = ring[i - 1];
      std::size_t j = 0;
      while (j < k && from[j] != cur) ++j;
      if (j == k) return mark_edge_failed(key);
      if (i == k) {
        if (to[j] != ring[0]) return mark_edge_failed(key);
      } else {
        ring[i] = to[j];
      }
    }
    for (std::size_t i = 0; i < k; ++i)
      for (std::size_t j = i + 1; j < k; ++j)
        if (ring[i] == ring[j]) return mark_edge_failed(key);
    // Fans from each ring vertex; for each triangle (r_i, r_j, r_k) in ring order:
    // (r_i, r_j, r_k, v) and (r_i, r_k, r_j, u) positive.
    bool any_ok = false;
    const Floor floor(old_min);
    for (std::size_t apex = 0; apex < (k == 3 ? 1 : k); ++apex) {
      std::vector<Tet>& nt = m_fan;
      nt.clear();
      double new_min = 180;
      bool ok = true;
      for (std::size_t s = 1; s + 1 < k && ok; ++s) {
        const u32 a = ring[apex], b = ring[(apex + s) % k], c = ring[(apex + s + 1) % k];
        const Tet t1{a, b, c, v}, t2{a, c, b, u};
        if (!positive(t1) || !positive(t2)) { ok = false; break; }
        double q1, q2; // a fan with a tetrahedron not above old_min is refused
        if (at_most(t1, floor, q1) || at_most(t2, floor, q2)) { ok = false; break; }
        new_min = std::min({new_min, q1, q2});
        nt.push_back(t1);
        nt.push_back(t2);
      }
      if (!ok) continue;
      any_ok = true;
      const double gain = new_min - old_min;
      if (gain > best.gain) {
        best.gain = gain;
        best.old_tets = ring_tets;
        best.new_tets = nt;
        best.kind = k == 3 ? 32 : (k == 4 ? 44 : (k == 5 ? 56 : 100 + static_cast<int>(k)));
      }
    }
    if (!any_ok) mark_edge_failed(key);
  }

  // bound_cos: the largest cosine of t's dihedral angles at its edges from T[opposite].
  void try_face(u32 t, int opposite, double bound_cos, Op& best) {
    const Tet& T = m_T[t];
    const u32 a = T[inward[opposite][0]], b = T[inward[opposite][1]], c = T[inward[opposite][2]];
    const u32 d = T[opposite];
    std::vector<u32>& two = m_two;
    const u32 f[3] = {a, b, c};
    tets_with(f, 3, two);
    if (two.size() != 2) return;
    const u32 t2 = two[0] == t ? two[1] : two[0];
    if (m_touched[t2]) return;
    u32 e = none;
    for (u32 w : m_T[t2])
      if (w != a && w != b && w != c) e = w;
    const double old_min = std::min(m_q[t], m_q[t2]);
    if (swap_bound_refuses(bound_cos, old_min)) return; // gain <= 0: refused either way
    const Tet n1{e, d, a, b}, n2{e, d, b, c}, n3{e, d, c, a};
    if (!positive(n1) || !positive(n2) || !positive(n3)) return;
    // new_min <= old_min gives gain <= 0 < best.gain (at least 1e-9): refused either way.
    const Floor floor(old_min);
    double q1, q2, q3;
    if (at_most(n1, floor, q1) || at_most(n2, floor, q2) || at_most(n3, floor, q3)) return;
    const double new_min = std::min({q1, q2, q3});
    const double gain = new_min - old_min;
    if (gain > best.gain) {
      best.gain = gain;
      best.old_tets = {t, t2};
      best.new_tets = {n1, n2, n3};
      best.kind = 23;
    }
  }

  std::size_t swap_pass(std::size_t& tries) {
    m_csr.build(m_P.size(), m_T);
    m_touched.assign(m_T.size(), 0);
    const std::uint64_t since = m_swap_since;
    m_swap_since = m_clock;
    std::vector<std::pair<double, u32>> order;
    for (u32 t = 0; t < m_T.size(); ++t)
      if (m_q[t] < m_prm.improve_target_dihedral_deg && tet_dirty(m_T[t], since)) order.push_back({m_q[t], t});
    std::sort(order.begin(), order.end());
    tries = order.size();
    reset_failed_edges(6 * order.size());
    std::size_t done = 0;
    static constexpr int edges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    Op best;
    for (const auto& [q, t] : order) {
      if (m_touched[t]) continue;
      best.gain = 1e-9;
      best.kind = 0;
      best.old_tets.clear();
      best.new_tets.clear();
      double cs[4][4];
      dihedral_cosines(m_T[t], cs);
      // Edge (e0, e1): t's angle at the opposite edge is between the faces opposite e0 and e1.
      for (const auto& e : edges) try_edge(m_T[t][e[0]], m_T[t][e[1]], cs[e[0]][e[1]], best);
      // Face opposite i: the edges from T[i] are (i, j); their angles are between the faces opposite
      // the other two, i.e. the pairs without i.
      for (int i = 0; i < 4; ++i) {
        double mx = -1;
        for (const auto& e : edges)
          if (e[0] != i && e[1] != i) mx = std::max(mx, cs[e[0]][e[1]]);
        try_face(t, i, mx, best);
      }
      if (best.kind == 0) continue;
      for (u32 o : best.old_tets) m_touched[o] = 1;
      stamp_tets(best.old_tets); // the new tetrahedra have the same points
      for (const Tet& n : best.new_tets) {
        m_T.push_back(n);
        m_touched.push_back(1);
        m_q.push_back(quality(n));
      }
      switch (best.kind) {
      case 23: ++m_st.swaps_2_3; break;
      case 32: ++m_st.swaps_3_2; break;
      case 44: ++m_st.swaps_4_4; break;
      case 56: ++m_st.swaps_5_6; break;
      default: ++m_st.swaps_6_8_7_10; break;
      }
      ++done;
    }
    // Compact: drop the replaced tetrahedra (old ones), keep the new ones.
    std::size_t w = 0;
    const std::size_t first_new = m_csr.items.size() / 4;
    for (std::size_t t = 0; t < m_T.size(); ++t) {
      const bool replaced = t < first_new && m_touched[t];
      if (!replaced) {
        m_q[w] = m_q[t];
        m_T[w++] = m_T[t];
      }
    }
    m_T.resize(w);
    m_q.resize(w);
    return done;
  }

  struct Cavity {
    std::vector<u32> tets;
    std::vector<std::array<u32, 3>> once; // its faces seen once, the cavity on their positive side
    double old_min = 180;
    bool usable = false;
    // The unit normals of `once` for apex_refinement_refused, made on its first use (planes_made).
    std::vector<Vector_3> normals;
    bool planes_made = false;
  };
  std::vector<std::pair<std::uint64_t, double>> m_edge_angles;
  std::vector<std::uint64_t> m_small_edges;
  std::vector<std::array<u32, 3>> m_shell;
  std::vector<std::pair<std::array<u32, 3>, std::size_t>> m_shell_keys;
  bool wedge_refuses(const std::vector<u32>& cavity, double old_min_deg) {
    return cavity_wedge_refuses(m_P, m_T, cavity, old_min_deg, m_edge_angles, m_small_edges);
  }
  // The cavity's worst quality and whether it can be used (none of its tetrahedra replaced in this
  // pass, not refused for certain when `certain` says so); then its faces seen once.
  void prepare_cavity(Cavity& c, bool certain) {
    c.usable = false;
    c.planes_made = false;
    c.old_min = 180;
    for (u32 o : c.tets) {
      if (m_touched[o]) return;
      c.old_min = std::min(c.old_min, m_q[o]);
    }
    if (certain && m_prm.improve_insert_wedge_refusal && wedge_refuses(c.tets, c.old_min)) {
      ++m_st.insert_cavities_refused_by_wedge;
      return;
    }
    m_shell.clear();
    for (u32 o : c.tets)
      for (int g = 0; g < 4; ++g) m_shell.push_back({m_T[o][inward[g][0]], m_T[o][inward[g][1]], m_T[o][inward[g][2]]});
    m_shell_keys.clear();
    for (std::size_t i = 0; i < m_shell.size(); ++i) {
      std::array<u32, 3> k = m_shell[i];
      std::sort(k.begin(), k.end());
      m_shell_keys.push_back({k, i});
    }
    std::sort(m_shell_keys.begin(), m_shell_keys.end());
    c.once.clear();
    for (std::size_t i = 0; i < m_shell_keys.size();) {
      std::size_t j = i + 1;
      while (j < m_shell_keys.size() && m_shell_keys[j].first == m_shell_keys[i].first) ++j;
      if (j - i == 1) c.once.push_back(m_shell[m_shell_keys[i].second]);
      i = j;
    }
    c.usable = true;
  }

  // The refinement can return a point usable for cavity c (internal::apex_refinement_refused).
  bool may_hold(Cavity& c, const Apex_search_state& s) {
    return !apex_refinement_refused(m_P, c.once, s, c.normals, c.planes_made);
  }

  // Sliver removal by point insertion: for a tetrahedron whose min dihedral is below
  // improve_insert_below_deg, the best apex of each of its faces (the point that maximises the min
  // dihedral of a tetrahedron on that face, on the tetrahedron's side) is tried as a new interior
  // point; the cavity (the tetrahedron and its face neighbours, or every tetrahedron around the
  // face's vertices) is replaced by the star of the point when every cavity face sees it strictly
  // positive (exact) and the star's worst tetrahedron is better than the cavity's. Positive
  // tetrahedra with the cavity's boundary tile the cavity exactly (doc/aft.md): the boundary
  // faces are cavity faces and stay as they are.
  std::size_t insert_pass(std::size_t& tries) {
    m_csr.build(m_P.size(), m_T);
    const std::size_t n_old = m_T.size();
    m_touched.assign(n_old, 0);
    const std::uint64_t since = m_insert_since;
    m_insert_since = m_clock;
    // The first pass's targets are below improve_insert_below_deg, the later passes' below the lower
    // improve_insert_later_below_deg as well: most targets between the two failed in the first pass
    // and keep failing (doc/aft.md, session 12).
    const double below = m_pass == 0 ? m_prm.improve_insert_below_deg
                                     : std::min(m_prm.improve_insert_below_deg, m_prm.improve_insert_later_below_deg);
    std::vector<std::pair<double, u32>> order;
    for (u32 t = 0; t < n_old; ++t)
      if (m_q[t] < below && tet_dirty(m_T[t], since)) order.push_back({m_q[t], t});
    std::sort(order.begin(), order.end());
    tries = order.size();
    // The two cavities of a try: [0] the target and its face neighbours (the same for every face of
    // the target), [1] every tetrahedron around the face's vertices (at most 64).
    Cavity cav[3]; // [2]: the repair's cavities (below)
    std::vector<u32> best_cavity;
    std::vector<std::array<u32, 3>> best_shell;
    std::size_t done = 0;
    for (const auto& [q0, t] : order) {
      if (m_touched[t]) continue;
      double best_min = m_q[t] + 1e-9;
      Point_3 best_p;
      bool found = false;
      const Tet T = m_T[t];
      cav[0].tets.clear();
      cav[0].tets.push_back(t);
      for (int g = 0; g < 4; ++g) {
        const u32 fv[3] = {T[inward[g][0]], T[inward[g][1]], T[inward[g][2]]};
        tets_with(fv, 3, m_two);
        for (u32 o : m_two)
          if (o != t) cav[0].tets.push_back(o);
      }
      prepare_cavity(cav[0], true);
      for (int f = 0; f < 4; ++f) {
        const u32 a = T[inward[f][0]], b = T[inward[f][1]], c = T[inward[f][2]];
        Cavity& c1 = cav[1];
        c1.tets.clear();
        for (u32 w : {a, b, c})
          for (const u32* it = m_csr.begin(w); it != m_csr.end(w); ++it) c1.tets.push_back(*it);
        std::sort(c1.tets.begin(), c1.tets.end());
        c1.tets.erase(std::unique(c1.tets.begin(), c1.tets.end()), c1.tets.end());
        // The certain refusal only where it can spare the apex search (the first cavity refused).
        if (c1.tets.size() > 64) c1.usable = false;
        else prepare_cavity(c1, !cav[0].usable);
        if (!cav[0].usable && !cav[1].usable) continue; // refused whatever the apex: no search

        Apex_entry& entry = apex_entry(a, b, c);
        if (m_prm.improve_insert_refine_refusal && !entry.search.refined && !entry.search.degenerate &&
            !(cav[0].usable && may_hold(cav[0], entry.search)) && !(cav[1].usable && may_hold(cav[1], entry.search))) {
          ++m_st.insert_refinements_refused;
          continue; // no apex the refinement can return makes a star of a usable cavity
        }
        const Point_3 p = refined_apex(a, b, c, entry);
        for (int variant = 0; variant < 2; ++variant) {
          const Cavity& cv = cav[variant];
          if (!cv.usable) continue;
          double new_min = 180;
          bool ok = true;
          const Floor floor(std::max(best_min, cv.old_min + 1e-9));
          for (const auto& fc : cv.once) {
            if (CGAL::orientation(m_P[fc[0]], m_P[fc[1]], m_P[fc[2]], p) != CGAL::POSITIVE) { ok = false; break; }
            double q;
            if (at_most(m_P[fc[0]], m_P[fc[1]], m_P[fc[2]], p, floor, q)) { ok = false; break; }
            new_min = std::min(new_min, q);
          }
          if (!ok) continue;
          best_min = new_min;
          best_p = p;
          best_cavity = cv.tets;
          best_shell = cv.once;
          found = true;
        }
      }
      if (q0 < m_prm.improve_repair_below_deg && repair(T, cav[0].tets, cav[2], best_min, best_p, best_cavity, best_shell)) {
        found = true;
        ++m_st.repaired_points;
      }
      if (!found) continue;
      const u32 np = static_cast<u32>(m_P.size());
      m_P.push_back(best_p);
      m_movable.push_back(1);
      m_vstamp.push_back(0);
      for (u32 o : best_cavity) m_touched[o] = 1;
      stamp_tets(best_cavity);
      m_vstamp[np] = m_clock;
      for (const auto& fc : best_shell) {
        const Tet n{fc[0], fc[1], fc[2], np};
        m_T.push_back(n);
        m_touched.push_back(1);
        m_q.push_back(quality(n));
      }
      ++done;
    }
    std::size_t w = 0;
    for (std::size_t t = 0; t < m_T.size(); ++t)
      if (!(t < n_old && m_touched[t])) {
        m_q[w] = m_q[t];
        m_T[w++] = m_T[t];
      }
    m_T.resize(w);
    m_q.resize(w);
    m_st.inserted_points += done;
    return done;
  }
  // True when every face of `once` sees p strictly positive (exact) with a tetrahedron above the
  // floor; q is then the smallest of their qualities.
  bool star_above(const std::vector<std::array<u32, 3>>& once, const Point_3& p, const Floor& floor, double& q) const {
    q = 180;
    for (const auto& fc : once) {
      if (CGAL::orientation(m_P[fc[0]], m_P[fc[1]], m_P[fc[2]], p) != CGAL::POSITIVE) return false;
      double x;
      if (at_most(m_P[fc[0]], m_P[fc[1]], m_P[fc[2]], p, floor, x)) return false;
      q = std::min(q, x);
    }
    return true;
  }
  // How many more tetrahedra below 10 degrees (slivers) the star of p over the cavity's faces seen
  // once has than the cavity.
  long sliver_gain(const Cavity& c, const Point_3& p) const {
    long n = 0;
    for (u32 o : c.tets) n -= m_q[o] < 10;
    for (const auto& fc : c.once) n += quality(m_P[fc[0]], m_P[fc[1]], m_P[fc[2]], p) < 10;
    return n;
  }
  // The max-min search of the repair: from pos (a star of `once` above zero, of quality cur), a
  // pattern search over 14 directions (the axes and the cube's diagonals) maximising the star's
  // smallest dihedral angle, steps from `step` halved 10 times, at most 200 moves; every accepted
  // position makes a star of positive tetrahedra (exact).
  void star_search(const std::vector<std::array<u32, 3>>& once, Point_3& pos, double step, double& cur) const {
    double x[3] = {pos.x(), pos.y(), pos.z()};
    Floor floor(cur + 1e-12);
    pattern_search_14(x, step, 10, [&](const double* y) {
      double q;
      if (!star_above(once, Point_3(y[0], y[1], y[2]), floor, q)) return false;
      cur = q;
      floor = Floor(cur + 1e-12);
      return true;
    });
    pos = Point_3(x[0], x[1], x[2]);
  }
  // The repair of a sliver the apexes of its faces could not remove (session 14; doc/aft.md): a
  // cavity around T is replaced by the star of one new point when that beats both the cavity's
  // worst tetrahedron and `best_min` (what the face apexes reached) and has at most
  // repair_sliver_allowance more slivers than the cavity. The cavities, at most 64
  // tetrahedra each: for each edge (u, w) of T, shortest first, every tetrahedron around u or w (the
  // edge collapsed to the point: where a front point sits micrometres from a wall point, or on a
  // needle wall face whose best apex, a far spike, lies outside every cavity); every tetrahedron
  // around each vertex of T; T and its face neighbours (`around`). The point: the centre of the
  // largest ball in the kernel of the cavity's faces seen once (kernel_centre, an exact linear
  // program), then star_search from there with the ball's radius as the first step. Boundary points
  // stay (their boundary faces are faces seen once); an interior point left with no tetrahedron is
  // dropped after the passes.
  bool repair(const Tet& T, const std::vector<u32>& around, Cavity& c, double& best_min, Point_3& best_p,
              std::vector<u32>& best_cavity, std::vector<std::array<u32, 3>>& best_shell) {
    static constexpr int edge_ends[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    std::array<std::pair<double, int>, 6> order;
    for (int e = 0; e < 6; ++e)
      order[e] = {CGAL::squared_distance(m_P[T[edge_ends[e][0]]], m_P[T[edge_ends[e][1]]]), e};
    std::sort(order.begin(), order.end());
    bool found = false;
    for (int kind = 0; kind < 11; ++kind) {
      c.tets.clear();
      if (kind < 10) {
        const u32 ends[2] = {T[edge_ends[order[kind < 6 ? kind : 0].second][0]],
                             T[edge_ends[order[kind < 6 ? kind : 0].second][1]]};
        const int n = kind < 6 ? 2 : 1;
        const u32* vs = kind < 6 ? ends : &T[kind - 6];
        for (int i = 0; i < n; ++i)
          for (const u32* it = m_csr.begin(vs[i]); it != m_csr.end(vs[i]); ++it) c.tets.push_back(*it);
        std::sort(c.tets.begin(), c.tets.end());
        c.tets.erase(std::unique(c.tets.begin(), c.tets.end()), c.tets.end());
      } else {
        c.tets = around;
      }
      if (c.tets.size() > 64) continue;
      prepare_cavity(c, true);
      if (!c.usable) continue;
      ++m_st.repair_cavities;
      Point_3 pos;
      double radius, cur;
      if (!kernel_point(m_P, c.once, pos, radius) || !star_above(c.once, pos, Floor(0), cur)) continue;
      star_search(c.once, pos, radius, cur);
      if (cur > std::max(best_min, c.old_min + 1e-9) && sliver_gain(c, pos) <= repair_sliver_allowance) {
        best_min = cur;
        best_p = pos;
        best_cavity = c.tets;
        best_shell = c.once;
        found = true;
      }
    }
    return found;
  }
  std::size_t smooth_pass(std::size_t& tries) {
    m_csr.build(m_P.size(), m_T);
    const std::uint64_t since = m_smooth_since;
    m_smooth_since = m_clock;
    std::size_t moves = 0;
    std::vector<u32> nbrs;
    const double smooth_below = m_prm.improve_smooth_below_deg > 0 ? m_prm.improve_smooth_below_deg
                                                                   : m_prm.improve_target_dihedral_deg + 10;
    for (u32 v = 0; v < m_P.size(); ++v) {
      if (!m_movable[v] || m_csr.begin(v) == m_csr.end(v) || m_vstamp[v] <= since) continue;
      double old_min = 180;
      std::size_t worst = 0; // its position in v's list: tried first (most refusals come from it)
      for (const u32* it = m_csr.begin(v); it != m_csr.end(v); ++it)
        if (m_q[*it] < old_min) old_min = m_q[*it], worst = static_cast<std::size_t>(it - m_csr.begin(v));
      if (old_min >= smooth_below) continue;
      ++tries;
      nbrs.clear();
      for (const u32* it = m_csr.begin(v); it != m_csr.end(v); ++it)
        for (u32 w : m_T[*it])
          if (w != v) nbrs.push_back(w);
      std::sort(nbrs.begin(), nbrs.end());
      nbrs.erase(std::unique(nbrs.begin(), nbrs.end()), nbrs.end());
      double c[3] = {0, 0, 0};
      for (u32 w : nbrs)
        for (int k = 0; k < 3; ++k) c[k] += m_P[w][k];
      const Point_3 target(c[0] / nbrs.size(), c[1] / nbrs.size(), c[2] / nbrs.size());
      const Point_3 old = m_P[v];
      bool moved = false;
      const Floor floor(old_min + 1e-9);
      for (double step : {1.0, 0.5, 0.25}) {
        const Point_3 trial = old + step * (target - old);
        m_P[v] = trial;
        // Quality first (cheap, and a refusal usually comes from it; the worst tetrahedron first,
        // session 13), then exact positivity. Every quality is above the floor exactly when
        // incident_min is (it returns the floor on a refusal).
        if (incident_min(v, floor, worst) > floor.deg && all_positive(v)) {
          moved = true;
          std::size_t k = 0;
          for (const u32* it = m_csr.begin(v); it != m_csr.end(v); ++it) m_q[*it] = m_trial[k++];
          break;
        }
      }
      if (!moved) m_P[v] = old;
      else {
        ++moves;
        stamp_point_and(v, nbrs);
      }
      if (optimise_vertex(v, nbrs)) {
        ++moves;
        stamp_point_and(v, nbrs);
      }
    }
    m_st.smoothing_moves += moves;
    m_csr.current = true; // the tetrahedra and the points' number are the build's
    return moves;
  }

  // Smallest min dihedral over the tetrahedra around v with v at its current position; -1 when one
  // of them is not positive (exact). Fills trial qualities in m_trial.
  // (Stops at the first tetrahedron not better than `floor`: the trial cannot be accepted.)
  // (A refused trial returns a value <= the floor, not necessarily the minimum.)
  // `first`: the position in v's CSR list of the tetrahedron tried first (session 13: the worst one
  // at the current position, which refuses most trials; the decision, "some tetrahedron <= floor",
  // and the minimum do not depend on the order: the same results). m_trial is in CSR order.
  double incident_min(u32 v, const Floor& floor, std::size_t first = 0) {
    const u32* const b = m_csr.begin(v);
    const std::size_t n = static_cast<std::size_t>(m_csr.end(v) - b);
    m_trial.resize(n);
    double q;
    if (first < n) {
      if (at_most(m_T[b[first]], floor, q)) return floor.deg;
      m_trial[first] = q;
    }
    double mn = first < n ? q : 180;
    for (std::size_t i = 0; i < n; ++i) {
      if (i == first) continue;
      if (at_most(m_T[b[i]], floor, q)) return floor.deg;
      m_trial[i] = q;
      mn = std::min(mn, q);
    }
    return mn;
  }
  // The position in v's CSR list of its worst tetrahedron by the kept qualities (the first of equals).
  std::size_t worst_incident(u32 v) const {
    const u32* const b = m_csr.begin(v);
    const std::size_t n = static_cast<std::size_t>(m_csr.end(v) - b);
    std::size_t w = 0;
    for (std::size_t i = 1; i < n; ++i)
      if (m_q[b[i]] < m_q[b[w]]) w = i;
    return w;
  }
  bool all_positive(u32 v) const {
    for (const u32* it = m_csr.begin(v); it != m_csr.end(v); ++it)
      if (!positive(m_T[*it])) return false;
    return true;
  }

  // Max-min smoothing: a pattern search over v's position maximising the smallest dihedral angle of
  // the tetrahedra around it (steps from a tenth of the shortest incident edge, halved 6 times),
  // every accepted position checked for exact positivity. Only for points whose worst incident
  // tetrahedron is below improve_optimise_below_deg.
  bool optimise_vertex(u32 v, const std::vector<u32>& nbrs) {
    double cur = 180;
    for (const u32* it = m_csr.begin(v); it != m_csr.end(v); ++it) cur = std::min(cur, m_q[*it]);
    if (cur >= m_prm.improve_optimise_below_deg) return false;
    double shortest = 1e300;
    for (u32 w : nbrs) shortest = std::min(shortest, std::sqrt(CGAL::squared_distance(m_P[w], m_P[v])));
    if (!(shortest > 0)) return false;
    const Point_3 start = m_P[v];
    Point_3 pos = start;
    double step = 0.1 * shortest;
    bool improved = false;
    Floor floor(cur + 1e-12);
    std::size_t worst = worst_incident(v); // tried first by every trial
    for (int halvings = 0, iter = 0; halvings < 6 && iter < 40; ++iter) {
      bool moved = false;
      for (int axis = 0; axis < 3 && !moved; ++axis)
        for (double sign : {1.0, -1.0}) {
          double c[3] = {pos.x(), pos.y(), pos.z()};
          c[axis] += sign * step;
          m_P[v] = Point_3(c[0], c[1], c[2]);
          const double q = incident_min(v, floor, worst);
          if (q > cur + 1e-12 && all_positive(v)) {
            cur = q;
            floor = Floor(cur + 1e-12);
            pos = m_P[v];
            std::swap(m_trial, m_best_trial); // the qualities at pos (complete: not refused)
            worst = static_cast<std::size_t>(std::min_element(m_best_trial.begin(), m_best_trial.end()) - m_best_trial.begin());
            moved = improved = true;
            break;
          }
        }
      if (!moved) {
        step *= 0.5;
        ++halvings;
      }
    }
    m_P[v] = pos;
    if (!improved) return false;
    std::size_t k = 0; // the qualities at pos, kept when it was accepted (the same values as recomputed)
    for (const u32* it = m_csr.begin(v); it != m_csr.end(v); ++it) m_q[*it] = m_best_trial[k++];
    ++m_st.optimised_points;
    return true;
  }
};
} // namespace

// Certain refusal of a cavity, whatever the point (speed, the same decisions; aft_internal.h). At
// an edge e of the cavity's tetrahedra whose ring the cavity does not hold whole, the cavity's
// tetrahedra around e make sectors, each between two faces seen once (shared with a tetrahedron outside the cavity,
// or on the boundary). The star tetrahedra on those two faces, both positive, put the point inside
// the sector (its angle is below pi here) and split it at the plane through e and the point: their
// dihedral angles at e add up to the sector's, so the smaller is at most half of it. When the sum
// of the cavity's dihedral angles at e (at least any one sector's) is below 2 old_min, no star
// beats old_min. The margin (1e-7 rad) is far above the rounding of these angles and of the
// qualities that would otherwise be computed and found not above old_min.
bool cavity_wedge_refuses(const std::vector<Point_3>& points, const std::vector<Tet>& tets,
                          const std::vector<u32>& cavity, double old_min_deg,
                          std::vector<std::pair<std::uint64_t, double>>& angles, std::vector<std::uint64_t>& small) {
  const double limit = 2 * old_min_deg / 57.29577951308232 - 1e-7;
  if (!(limit > 0)) return false;
  // Angles certainly at or above the limit only block their edge (no atan2); the others are summed.
  const double cos_limit = std::cos(limit) - 1e-9;
  static constexpr double big = 1e300;
  static constexpr int other[4][4][2] = {{{-1, -1}, {2, 3}, {1, 3}, {1, 2}}, {{2, 3}, {-1, -1}, {0, 3}, {0, 2}},
                                         {{1, 3}, {0, 3}, {-1, -1}, {0, 1}}, {{1, 2}, {0, 2}, {0, 1}, {-1, -1}}};
  angles.clear();
  small.clear();
  for (u32 o : cavity) {
    const Tet& T = tets[o];
    const Point_3 &a = points[T[0]], &b = points[T[1]], &c = points[T[2]], &d = points[T[3]];
    const Vector_3 n[4] = {CGAL::cross_product(c - b, d - b), CGAL::cross_product(d - a, c - a),
                           CGAL::cross_product(b - a, d - a), CGAL::cross_product(c - a, b - a)};
    double len[4];
    for (int k = 0; k < 4; ++k) {
      len[k] = std::sqrt(n[k].squared_length());
      if (!(len[k] > 0)) return false;
    }
    for (int k = 0; k < 4; ++k)
      for (int l = k + 1; l < 4; ++l) {
        const std::uint64_t key = undirected_edge_key(T[other[k][l][0]], T[other[k][l][1]]);
        const double co = -(n[k] * n[l]);
        if (co / (len[k] * len[l]) <= cos_limit) angles.push_back({key, big});
        else {
          angles.push_back({key, std::atan2(std::sqrt(CGAL::cross_product(n[k], n[l]).squared_length()), co)});
          small.push_back(key);
        }
      }
  }
  for (std::size_t i = 0; i < small.size(); ++i) {
    const std::uint64_t key = small[i];
    if (std::find(small.begin(), small.begin() + static_cast<std::ptrdiff_t>(i), key) !=
        small.begin() + static_cast<std::ptrdiff_t>(i))
      continue; // summed already
    double sum = 0;
    for (const auto& [k, angle] : angles)
      if (k == key) sum += angle;
    if (sum < limit) return true;
  }
  return false;
}

// Refusal before the apex search's refinement (session 13; speed, the same decisions): the apex
// lies within `reach` of one of the refined runs' starts (Apex_search_state). A star needs the apex
// strictly on the positive side of every face of `once`, so when each start's ball of that radius
// lies on the negative side of one of them, no apex the refinement can return is usable. The ball is
// on the negative side when its point farthest along the face's unit normal is (exact orientation).
// The normal (cross product of two edges) is certain in direction to ~1e-9 rad for a face whose
// |u x v| is above 1e-6 |u| |v| (the others are not used), which the radius' margin (1e-6
// relative) covers; the rounding of the far point (a few ulps of its coordinates) is covered by the
// absolute term.
bool apex_refinement_refused(const std::vector<Point_3>& points, const std::vector<std::array<u32, 3>>& once,
                             const Apex_search_state& s, std::vector<Vector_3>& normals, bool& made) {
  if (s.degenerate || s.refined) return false;
  if (!made) {
    made = true;
    normals.clear();
    for (const auto& fc : once) {
      const Vector_3 u = points[fc[1]] - points[fc[0]], v = points[fc[2]] - points[fc[0]];
      const Vector_3 n = CGAL::cross_product(u, v);
      const double n2 = n.squared_length(), uv2 = u.squared_length() * v.squared_length();
      normals.push_back(n2 > 1e-12 * uv2 && n2 > 0 ? n / std::sqrt(n2) : Vector_3(0, 0, 0));
    }
  }
  for (const Point_3& centre : s.start) {
    const double r =
        s.reach * (1 + 1e-6) + 1e-12 * (1 + std::max({std::abs(centre.x()), std::abs(centre.y()), std::abs(centre.z())}));
    bool outside = false;
    for (std::size_t i = 0; i < once.size() && !outside; ++i) {
      const Vector_3& n = normals[i];
      if (n == Vector_3(0, 0, 0)) continue;
      const auto& fc = once[i];
      const Point_3 far = centre + r * n; // the ball's point farthest on the positive side
      outside = CGAL::orientation(points[fc[0]], points[fc[1]], points[fc[2]], far) == CGAL::NEGATIVE;
    }
    if (!outside) return false;
  }
  return true;
}

double improve_tetrahedra(std::vector<Point_3>& points, std::vector<Tet>& tets, const std::vector<std::uint8_t>& movable,
                          const Aft_parameters& parameters, Aft_statistics& statistics) {
  return Improver(points, tets, movable, parameters, statistics).run();
}

} // namespace cgal_vasc::aft::internal

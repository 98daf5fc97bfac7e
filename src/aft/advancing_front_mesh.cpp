// The advancing-front tetrahedral mesher (see include/cgal_vasc/aft/advancing_front_mesh.h, doc/aft.md).
#include <cgal_vasc/aft/advancing_front_mesh.h>
#include <cgal_vasc/aft/internal/aft_internal.h>
#include <cgal_vasc/aft/internal/huge_pages.h>
#include <cgal_vasc/core/cpu_time.h>
#include <cgal_vasc/core/exceptions.h>

#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/bounding_box.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>

#include <algorithm>
#include <cstdio>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cmath>
#include <iomanip>
#include <limits>
#include <memory>
#include <sstream>
#include <exception>
#include <thread>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace cgal_vasc::aft {

const char* to_string(Candidate_refusal reason) {
  switch (reason) {
  case Candidate_refusal::accepted: return "accepted";
  case Candidate_refusal::not_positive: return "not_positive";
  case Candidate_refusal::low_quality: return "low_quality";
  case Candidate_refusal::wrong_closure: return "wrong_closure";
  case Candidate_refusal::face_intersection: return "face_intersection";
  case Candidate_refusal::point_inside: return "point_inside";
  case Candidate_refusal::too_close: return "too_close";
  case Candidate_refusal::beyond_neighbour: return "beyond_neighbour";
  case Candidate_refusal::thin_wedge: return "thin_wedge";
  default: return "?";
  }
}

std::string Aft_statistics::summary() const {
  std::ostringstream s;
  s << "tetrahedra " << tetrahedra << " (front " << tetrahedra_by_front << ", star fill " << tetrahedra_by_star_fill
    << ", cavity filler " << tetrahedra_by_cavity_filler << "), points " << points << " (interior "
    << interior_points << "), boundary faces " << boundary_faces << "\n";
  s << "retreats " << retreats << " (tetrahedra removed " << tetrahedra_removed_by_retreat << "), star fills "
    << star_fills << ", cavity fills " << cavity_fills << ", postponed faces " << postponed_faces
    << ", deferred faces " << deferred_faces << "\n";
  if (cavity_fills > 0) {
    char line[120];
    std::snprintf(line, sizeof line, "cavity filler %.3f s wall in %zu calls\n", seconds_cavity_filler, cavity_filler_calls);
    s << line;
  }
  s << "refusals:";
  for (int r = 1; r < static_cast<int>(Candidate_refusal::count); ++r)
    s << " " << to_string(static_cast<Candidate_refusal>(r)) << "=" << refusals[r];
  s << "\n";
  s << "swaps 2-3 " << swaps_2_3 << ", 3-2 " << swaps_3_2 << ", 4-4 " << swaps_4_4 << ", 5-6 " << swaps_5_6
    << ", 6-8/7-10 " << swaps_6_8_7_10 << ", smoothing moves " << smoothing_moves << ", max-min optimised points "
    << optimised_points << ", inserted points " << inserted_points << " (cavities refused by the wedge bound "
    << insert_cavities_refused_by_wedge << ", apex refinements refused " << insert_refinements_refused
    << ", by the repair " << repaired_points << " of " << repair_cavities << " cavities)\n";
  for (std::size_t i = 0; i < improve_pass_log.size(); ++i) {
    const Improve_pass_record& r = improve_pass_log[i];
    char line[400];
    std::snprintf(line, sizeof line,
                  "improve pass %zu: swaps %zu/%zu tried (%.3f s), moves %zu/%zu (%.3f s), inserted %zu/%zu (%.3f s); "
                  "min dihedral %.4g, mean %.4g deg, slivers %zu (%zu with a boundary point)\n",
                  i, r.swaps, r.swap_tries, r.cpu_swap, r.moves, r.smooth_tries, r.cpu_smooth, r.inserted, r.insert_tries,
                  r.cpu_insert, r.min_dihedral_deg, r.mean_min_dihedral_deg, r.slivers, r.slivers_at_boundary);
    s << line;
  }
  s << std::setprecision(4) << "min dihedral " << min_dihedral_before_improve_deg << " -> "
    << min_dihedral_deg << " deg, max dihedral " << max_dihedral_deg << " deg\n";
  if (region_tetrahedra + seam_tetrahedra > 0) {
    char line[300];
    std::snprintf(line, sizeof line,
                  "two regions (%d thread%s): %zu tetrahedra by the regions, %zu by the seam (%.1f %%), seam front %zu faces; "
                  "regions %.3f s wall, seam %.3f s wall, other threads' cpu %.3f s\n",
                  threads_used, threads_used == 1 ? "" : "s", region_tetrahedra, seam_tetrahedra,
                  100.0 * static_cast<double>(seam_tetrahedra) / static_cast<double>(region_tetrahedra + seam_tetrahedra),
                  seam_front_faces, seconds_regions, seconds_seam, cpu_seconds_other_threads);
    s << line;
  }
  if (improve_split_axis >= 0) {
    char line[360], cut[64] = "";
    if (improve_pieces == 2) std::snprintf(cut, sizeof cut, " cut %c = %.3f,", "xyz"[improve_split_axis], improve_cut);
    std::snprintf(line, sizeof line,
                  "improve by regions: axis %c,%s %d pieces %zu tetrahedra (%.3f s wall), %d slabs %zu tetrahedra (%.3f s wall); "
                  "cpu this thread / worker %.3f / %.3f s\n",
                  "xyz"[improve_split_axis], cut, improve_pieces, improve_piece_tetrahedra, seconds_improve_pieces,
                  improve_pieces - 1, improve_slab_tetrahedra, seconds_improve_slabs, cpu_seconds_improve_caller,
                  cpu_seconds_improve_worker);
    s << line;
  }
  if (region_tetrahedra + seam_tetrahedra > 0) {
    char line[300];
    std::snprintf(line, sizeof line, "two regions: plane %c = %.3f (%.1f %% of the volume below, placed in %.4f s), cpu of the fronts below / above %.3f / %.3f s, merge %.3f s wall, serial seam cpu %.3f s\n",
                  "xyz"[std::max(0, region_split_axis)], region_split, 100 * region_volume_below, seconds_region_plane,
                  cpu_seconds_region_below, cpu_seconds_region_above, seconds_merge, cpu_seconds_seam_rest);
    s << line;
    std::snprintf(line, sizeof line,
                  "two regions: faces left to the seam: %zu with a point outside, %zu best candidate outside, %zu margin, "
                  "%zu stalled; the regions' retreats %zu, star fills %zu; the seam's retreats %zu, star fills %zu\n",
                  region_left_outside, region_left_candidate, region_left_margin, region_left_stalled, region_retreats,
                  region_star_fills, retreats - region_retreats, star_fills - region_star_fills);
    s << line;
  }
  s << std::fixed << std::setprecision(3) << "time: input check " << seconds_input_check << " s, front " << seconds_front
    << " s, compact " << seconds_compact << " s, improve " << seconds_improve << " s, verify " << seconds_verify
    << " s, output " << seconds_output << " s, total " << seconds_total << " s";
  return s.str();
}

namespace {

using internal::Arena_cell;
using internal::Huge_arena;
using internal::Huge_vector;
using internal::Tet;
using internal::u32;
using u64 = std::uint64_t;
constexpr u32 none = 0xffffffffu;
constexpr int max_level = 3;

// Same cyclic orientation of two triangles over the same vertex set?
inline bool same_orientation(const u32* x, const u32* y) {
  for (int s = 0; s < 3; ++s)
    if (x[0] == y[s])
      return x[1] == y[(s + 1) % 3];
  return false;
}

// Conservative float bounds of a double (the float box always contains the double box).
inline float float_down(double x) {
  float f = static_cast<float>(x);
  if (static_cast<double>(f) > x) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}
inline float float_up(double x) {
  float f = static_cast<float>(x);
  if (static_cast<double>(f) < x) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

// A front face's conservative float box (rounded outward from its double box).
struct Face_box {
  float lo[3], hi[3];
};
// A front face as a cell of the face grid holds it (24 bytes): its box quantised to the cell,
// rounded outward (bins of 1/256 of the cell per axis, clamped to the cell: the filter is a
// superset of the float test, and the exact tests decide the same), whether the face starts in an
// earlier cell per axis (any_once's deduplication), and its id and vertices, so that a scan
// filters without touching the face array or the points (streaming, no pointer chasing).
struct Face_entry {
  std::uint8_t q[8]; // lo bins (x, y, z), hi bins (x, y, z), bit k: starts before this cell on axis k, 0
  u32 id, v[3];
};
static_assert(sizeof(Face_entry) == 24, "Face_entry layout (8-byte SSE2 load)");

// The float query box of a face scan (rounded outward from the double box: a superset of the
// faces overlapping the double box, so a scan that tests every face it sees decides the same).
struct Float_box {
  float lo[3], hi[3];
};
// An active front point as stored in the grid cells (a copy of its coordinates).
struct Point_entry {
  u32 id;
  double p[3];
  bool inside(const double* qlo, const double* qhi) const {
    return !(p[0] < qlo[0] || p[0] > qhi[0] || p[1] < qlo[1] || p[1] > qhi[1] || p[2] < qlo[2] || p[2] > qhi[2]);
  }
  // The same, without branches (a scan keeps or drops an entry by arithmetic).
  bool inside_nb(const double* qlo, const double* qhi) const {
    return !(p[0] < qlo[0]) & !(p[0] > qhi[0]) & !(p[1] < qlo[1]) & !(p[1] > qhi[1]) & !(p[2] < qlo[2]) &
           !(p[2] > qhi[2]);
  }
};

// The cells of a uniform grid over a box: the index of a point's cell per axis, clamped.
class Grid_index {
protected:
  // Sets the cell size (cell, grown until there are at most max_cells) and returns the number of cells.
  std::size_t init_index(const Point_3& lo, const Point_3& hi, double cell, std::size_t max_cells) {
    const double ext[3] = {hi.x() - lo.x(), hi.y() - lo.y(), hi.z() - lo.z()};
    double c = cell;
    std::size_t total;
    while (true) {
      total = 1;
      for (int k = 0; k < 3; ++k) {
        m_n[k] = std::max(1, static_cast<int>(std::ceil(ext[k] / c)));
        total *= static_cast<std::size_t>(m_n[k]);
      }
      if (total <= max_cells) break;
      c *= 1.26;
    }
    m_lo[0] = lo.x(); m_lo[1] = lo.y(); m_lo[2] = lo.z();
    m_inv = 1.0 / c;
    return total;
  }
  int first(float lo, int k) const {
    return clampi(static_cast<int>(std::floor((static_cast<double>(lo) - m_lo[k]) * m_inv)), k);
  }
  void range(const double* lo, const double* hi, int* a, int* b) const {
    for (int k = 0; k < 3; ++k) {
      a[k] = clampi(static_cast<int>(std::floor((lo[k] - m_lo[k]) * m_inv)), k);
      b[k] = clampi(static_cast<int>(std::floor((hi[k] - m_lo[k]) * m_inv)), k);
    }
  }
  int clampi(int i, int k) const { return i < 0 ? 0 : (i >= m_n[k] ? m_n[k] - 1 : i); }
  // Prefetches the lines of a cell's array (at most 16: a scan's first loads of every cell then
  // overlap instead of one cell's misses after the other's).
  static void prefetch_lines(const void* data, std::size_t bytes) {
#if defined(__GNUC__)
    const char* p = static_cast<const char*>(data);
    const std::size_t n = std::min<std::size_t>(bytes, 16 * 64);
    for (std::size_t o = 0; o < n; o += 64) __builtin_prefetch(p + o);
#else
    (void)data, (void)bytes;
#endif
  }
  // Prefetches the lines of every cell of the range [a, b] (the cells' arrays then load side by
  // side instead of one after the other); returns how many entries the cells hold.
  template <class Cells>
  std::size_t prefetch_cells(const Cells& cells, const int* a, const int* b) const {
    std::size_t total = 0;
    for (int z = a[2]; z <= b[2]; ++z)
      for (int y = a[1]; y <= b[1]; ++y)
        for (int x = a[0]; x <= b[0]; ++x) {
          const auto& c = cells[index(x, y, z)];
          total += c.size();
          prefetch_lines(c.data(), c.size() * sizeof(c[0]));
        }
    return total;
  }
  // Removes the entry `id` from every cell of the range [a, b] (each cell holds it once): the last
  // entry takes its place. From the back: the entry leaving is most often a recent one (ids are
  // unique in a cell, so the cell ends the same whichever end the search starts from).
  template <class Cells>
  void erase_in_cells(Cells& cells, const int* a, const int* b, u32 id) const {
    for (int z = a[2]; z <= b[2]; ++z)
      for (int y = a[1]; y <= b[1]; ++y)
        for (int x = a[0]; x <= b[0]; ++x) {
          auto& c = cells[index(x, y, z)];
          for (std::size_t k = c.size(); k-- > 0;)
            if (c[k].id == id) {
              c[k] = c.back();
              c.pop_back();
              break;
            }
        }
  }
  std::size_t index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * m_n[1] + y) * m_n[0] + x;
  }
  double m_lo[3] = {0, 0, 0};
  double m_inv = 1;
  int m_n[3] = {1, 1, 1};
};

// Uniform grid whose cells are contiguous arrays of entries, updated eagerly (an entry is removed
// from the cells it was inserted in, with the same box), so scans see live entries only.
template <class Entry>
class Grid : public Grid_index {
public:
  void init(const Point_3& lo, const Point_3& hi, double cell, std::size_t max_cells) {
    m_cells.assign(init_index(lo, hi, cell, max_cells), Cell());
  }
  void insert(const double* lo, const double* hi, const Entry& e) {
    int a[3], b[3];
    range(lo, hi, a, b);
    for (int z = a[2]; z <= b[2]; ++z)
      for (int y = a[1]; y <= b[1]; ++y)
        for (int x = a[0]; x <= b[0]; ++x) m_cells[index(x, y, z)].push_back(e, m_arena);
  }
  // `lo`, `hi` must be the box the entry was inserted with.
  void erase(const double* lo, const double* hi, u32 id) {
    int a[3], b[3];
    range(lo, hi, a, b);
    erase_in_cells(m_cells, a, b, id);
  }
  // The entries inside the closed box [lo, hi] (Point_entry::inside), in scan order, into
  // buf[0, n) (buf only grows). Branch-free: every entry is copied, the count advances when inside.
  void collect_inside(const double* lo, const double* hi, std::vector<Entry>& buf, std::size_t& n) const {
    int a[3], b[3];
    range(lo, hi, a, b);
    const std::size_t total = prefetch(a, b);
    if (buf.size() < total) buf.resize(total);
    n = 0;
    for (int z = a[2]; z <= b[2]; ++z)
      for (int y = a[1]; y <= b[1]; ++y)
        for (int x = a[0]; x <= b[0]; ++x)
          for (const Entry& e : m_cells[index(x, y, z)]) {
            buf[n] = e;
            n += e.inside_nb(lo, hi);
          }
  }

private:
  std::size_t prefetch(const int* a, const int* b) const { return prefetch_cells(m_cells, a, b); }
  using Cell = Arena_cell<Entry>;
  Huge_arena m_arena; // the cells' arrays (before m_cells: destroyed after them)
  Huge_vector<Cell> m_cells;
};

// The grid of the front faces: a face is in every cell its float box overlaps, with its box
// quantised to that cell (Face_entry).
class Face_grid : public Grid_index {
public:
  void init(const Point_3& lo, const Point_3& hi, double cell, std::size_t max_cells) {
    m_cells.assign(init_index(lo, hi, cell, max_cells), Cell());
  }
  void insert(const Face_box& e, u32 id, const u32* v) {
    int a[3], b[3];
    range(e, a, b);
    Face_entry f{{}, id, {v[0], v[1], v[2]}};
    for (int z = a[2]; z <= b[2]; ++z) {
      f.q[2] = bin(e.lo[2], 2, z), f.q[5] = bin(e.hi[2], 2, z);
      for (int y = a[1]; y <= b[1]; ++y) {
        f.q[1] = bin(e.lo[1], 1, y), f.q[4] = bin(e.hi[1], 1, y);
        for (int x = a[0]; x <= b[0]; ++x) {
          f.q[0] = bin(e.lo[0], 0, x), f.q[3] = bin(e.hi[0], 0, x);
          f.q[6] = static_cast<std::uint8_t>((x > a[0]) | (y > a[1]) << 1 | (z > a[2]) << 2);
          m_cells[index(x, y, z)].push_back(f, m_arena);
        }
      }
    }
  }
  // `e` must be the box the face was inserted with.
  void erase(const Face_box& e, u32 id) {
    int a[3], b[3];
    range(e, a, b);
    erase_in_cells(m_cells, a, b, id);
  }
  // f sees each face whose quantised box overlaps the float query box q quantised the same way
  // once, in the first cell of the scan that holds it (the corner max(a, the face's first cell) of
  // the two cell ranges), in the order a scan of every cell with a deduplication stamp would see
  // it, without touching memory outside the cells; stops (and returns true) as soon as f returns
  // true. (Every face whose float box overlaps q is seen: the quantisation is monotone.) Per cell,
  // the entries overlapping q are listed first without branches, then visited in cell order.
  // Before f runs on a cell's kept entries, their vertices' points (pts) are prefetched (f reads
  // them: the plane certificate), so their loads overlap instead of one miss after the other.
  // Prefetches the cells of the box (a scan of about that box will follow).
  void prefetch_box(const double* lo, const double* hi) const {
    int a[3], b[3];
    range(lo, hi, a, b);
    prefetch(a, b);
  }
  template <class F>
  bool any_once(const double* lo, const double* hi, const Float_box& q, const Point_3* pts, F&& f) const {
    int a[3], b[3];
    range(lo, hi, a, b);
    prefetch(a, b);
    for (int z = a[2]; z <= b[2]; ++z) {
      const std::uint8_t zlo = bin(q.lo[2], 2, z), zhi = bin(q.hi[2], 2, z);
      for (int y = a[1]; y <= b[1]; ++y) {
        const std::uint8_t ylo = bin(q.lo[1], 1, y), yhi = bin(q.hi[1], 1, y);
        for (int x = a[0]; x <= b[0]; ++x) {
          const std::uint8_t xlo = bin(q.lo[0], 0, x), xhi = bin(q.hi[0], 0, x);
          const Cell& c = m_cells[index(x, y, z)];
          const u32 size = static_cast<u32>(c.size());
          if (m_hits.size() < size) m_hits.resize(size);
          u32 n = 0;
#if defined(__SSE2__)
          // Entry bytes (lo, hi, flags, 0): lo - (q's hi) and (q's lo) - hi, saturated, all zero.
          const __m128i qh = _mm_setr_epi8(static_cast<char>(xhi), static_cast<char>(yhi), static_cast<char>(zhi), -1, -1, -1,
                                           -1, -1, 0, 0, 0, 0, 0, 0, 0, 0);
          const __m128i ql = _mm_setr_epi8(0, 0, 0, static_cast<char>(xlo), static_cast<char>(ylo), static_cast<char>(zlo), 0,
                                           0, 0, 0, 0, 0, 0, 0, 0, 0);
          const __m128i zero = _mm_setzero_si128();
          for (u32 k = 0; k < size; ++k) {
            const __m128i e = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(c[k].q));
            const __m128i d = _mm_or_si128(_mm_subs_epu8(e, qh), _mm_subs_epu8(ql, e));
            m_hits[n] = k;
            n += _mm_movemask_epi8(_mm_cmpeq_epi8(d, zero)) == 0xffff;
          }
#else
          for (u32 k = 0; k < size; ++k) {
            const std::uint8_t* e = c[k].q;
            m_hits[n] = k;
            n += (e[0] <= xhi) & (e[1] <= yhi) & (e[2] <= zhi) & (e[3] >= xlo) & (e[4] >= ylo) & (e[5] >= zlo);
          }
#endif
          // The entries not seen in an earlier cell of this scan (the face starts before this
          // cell on an axis where the scan does too), in cell order; their points prefetched.
          const int skip = (x != a[0]) | (y != a[1]) << 1 | (z != a[2]) << 2;
          u32 m = 0;
          for (u32 j = 0; j < n; ++j) {
            const Face_entry& e = c[m_hits[j]];
            m_hits[m] = m_hits[j];
            const bool keep = (e.q[6] & skip) == 0;
            m += keep;
#if defined(__GNUC__)
            if (keep) {
              __builtin_prefetch(&pts[e.v[0]]);
              __builtin_prefetch(&pts[e.v[1]]);
              __builtin_prefetch(&pts[e.v[2]]);
            }
#endif
          }
          for (u32 j = 0; j < m; ++j)
            if (f(c[m_hits[j]])) return true;
        }
      }
    }
    return false;
  }

private:
  // The bin of coordinate t along axis k in cell i (0..255, clamped): monotone in t.
  std::uint8_t bin(float t, int k, int i) const {
    const double u = ((static_cast<double>(t) - m_lo[k]) * m_inv - i) * 256.0;
    return static_cast<std::uint8_t>(u < 0 ? 0 : (u >= 255 ? 255 : static_cast<int>(u)));
  }
  void range(const Face_box& e, int* a, int* b) const {
    const double lo[3] = {e.lo[0], e.lo[1], e.lo[2]}, hi[3] = {e.hi[0], e.hi[1], e.hi[2]};
    Grid_index::range(lo, hi, a, b);
  }
  using Grid_index::range;
  void prefetch(const int* a, const int* b) const { prefetch_cells(m_cells, a, b); }
  using Cell = Arena_cell<Face_entry>;
  Huge_arena m_arena; // the cells' arrays (before m_cells: destroyed after them)
  Huge_vector<Cell> m_cells;
  mutable std::vector<u32> m_hits; // any_once: the overlapping entries of one cell
};

struct Front_face {
  u32 v[3];
  u32 gen = 0;
  float key = 0;
  std::uint8_t alive = 0, level = 0;
};

// A front face as one of its points sees it: the face and the point's successor and predecessor in
// it (v[k + 1], v[k - 1]), so the faces on an edge are found without touching the face array.
struct Vface {
  u32 face, succ, pred;
};

// The per-point lists of front faces, oldest first (the latest added is last). A point on the front
// holds a slot of a pool, reused once the point leaves the front (the slots of the points being
// worked on stay in cache: one or two lines per point, no chain of dependent loads as in a linked
// list); a list longer than a slot moves to a vector of its own until it empties.
class Vface_lists {
public:
  void add_point() { m_slot.push_back(none_slot); }
  void reserve_points(std::size_t n) { m_slot.reserve(n); }
  std::size_t size(u32 v) const {
    const u32 s = m_slot[v];
    return s == none_slot ? 0 : m_slots[s].n;
  }
  // Prefetches v's slot (its two lines): a list about to be read or changed.
  void prefetch(u32 v) const {
#if defined(__GNUC__)
    const u32 s = m_slot[v];
    if (s == none_slot) return;
    const char* line = reinterpret_cast<const char*>(&m_slots[s]);
    __builtin_prefetch(line);
    __builtin_prefetch(line + 64);
#else
    (void)v;
#endif
  }
  // The entries of v's list, oldest first (size(v) of them).
  const Vface* data(u32 v) const {
    const u32 s = m_slot[v];
    if (s == none_slot) return nullptr;
    const Slot& sl = m_slots[s];
    return sl.over == none_slot ? sl.e : m_over[sl.over].data();
  }
  void push(u32 v, const Vface& f) {
    u32& s = m_slot[v];
    if (s == none_slot) s = alloc();
    Slot& sl = m_slots[s];
    if (sl.over == none_slot) {
      if (sl.n < K) {
        sl.e[sl.n++] = f;
        return;
      }
      if (m_over_free.empty()) {
        sl.over = static_cast<u32>(m_over.size());
        m_over.emplace_back();
      } else {
        sl.over = m_over_free.back();
        m_over_free.pop_back();
      }
      m_over[sl.over].assign(sl.e, sl.e + K);
    }
    m_over[sl.over].push_back(f);
    ++sl.n;
  }
  // Removes `face` from v's list (it must be there), keeping the order of the others.
  void erase(u32 v, u32 face) {
    u32& s = m_slot[v];
    Slot& sl = m_slots[s];
    Vface* e = sl.over == none_slot ? sl.e : m_over[sl.over].data();
    u32 i = sl.n;
    while (e[--i].face != face) CGAL_assertion(i > 0); // from the latest: most often the one leaving
    std::copy(e + i + 1, e + sl.n, e + i);
    --sl.n;
    if (sl.over != none_slot) m_over[sl.over].pop_back();
    if (sl.n == 0) {
      if (sl.over != none_slot) m_over_free.push_back(sl.over);
      sl.over = none_slot;
      m_free.push_back(s);
      s = none_slot;
    }
  }

private:
  static constexpr u32 none_slot = 0xffffffffu;
  static constexpr u32 K = 9; // entries in a slot: 8 + 9 x 12 bytes, two cache lines
  struct alignas(64) Slot {
    u32 n = 0, over = none_slot; // count; the vector holding the list when longer than K
    Vface e[K];
  };
  u32 alloc() {
    if (!m_free.empty()) {
      const u32 s = m_free.back();
      m_free.pop_back();
      return s;
    }
    m_slots.emplace_back();
    return static_cast<u32>(m_slots.size() - 1);
  }
  Huge_vector<u32> m_slot; // per point: its slot, none_slot when it has no front face
  Huge_vector<Slot> m_slots;
  std::vector<u32> m_free;
  std::vector<std::vector<Vface>> m_over;
  std::vector<u32> m_over_free;
};

struct Heap_entry {
  float key;
  u32 face, gen;
};

// The front's queue: smallest key first, ties by face id. A 4-ary min-heap (half the levels of a
// binary heap, so half the cache misses per pop on a heap of a million entries). Its order is
// strict except between entries equal in key and face: of those at most one is live (the others
// carry an older generation and are skipped) or they are identical, so every heap with this order
// pops the same sequence of live entries (the same sequence as std::priority_queue before).
class Face_heap {
public:
  bool empty() const { return m_h.empty(); }
  const Heap_entry& top() const { return m_h.front(); }
  void push(const Heap_entry& e) {
    std::size_t i = m_h.size();
    m_h.push_back(e);
    while (i > 0) {
      const std::size_t parent = (i - 1) / 4;
      if (!before(e, m_h[parent])) break;
      m_h[i] = m_h[parent];
      i = parent;
    }
    m_h[i] = e;
  }
  void pop() {
    const Heap_entry last = m_h.back();
    m_h.pop_back();
    const std::size_t n = m_h.size();
    if (n == 0) return;
    std::size_t i = 0;
    while (true) {
      const std::size_t c = 4 * i + 1;
      if (c >= n) break;
      std::size_t best = c;
      const std::size_t end = std::min(c + 4, n);
      for (std::size_t k = c + 1; k < end; ++k)
        if (before(m_h[k], m_h[best])) best = k;
      if (!before(m_h[best], last)) break;
      m_h[i] = m_h[best];
      i = best;
    }
    m_h[i] = last;
  }

private:
  static bool before(const Heap_entry& x, const Heap_entry& y) {
    return x.key != y.key ? x.key < y.key : x.face < y.face;
  }
  Huge_vector<Heap_entry> m_h;
};

struct Candidate {
  double score, quality;
  u32 point; // existing point, or none for a new one
  Point_3 position;
};

// Sign of orientation(a, b, c, d) when a double evaluation certifies it (Shewchuk's orient3d
// error bound), 0 when uncertain (then only the exact predicates decide).
inline int fast_orientation(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d) {
  const double adx = a.x() - d.x(), ady = a.y() - d.y(), adz = a.z() - d.z();
  const double bdx = b.x() - d.x(), bdy = b.y() - d.y(), bdz = b.z() - d.z();
  const double cdx = c.x() - d.x(), cdy = c.y() - d.y(), cdz = c.z() - d.z();
  const double bc = bdx * cdy - bdy * cdx, ca = cdx * ady - cdy * adx, ab = adx * bdy - ady * bdx;
  const double det = adz * bc + bdz * ca + cdz * ab;
  const double permanent = (std::abs(bdx * cdy) + std::abs(bdy * cdx)) * std::abs(adz) +
                           (std::abs(cdx * ady) + std::abs(cdy * adx)) * std::abs(bdz) +
                           (std::abs(adx * bdy) + std::abs(ady * bdx)) * std::abs(cdz);
  const double bound = 7.7715611723761027e-16 * permanent; // (7 + 56 eps) eps
  // orient3d(a,b,c,d) of Shewchuk is positive when d is below abc: the opposite of CGAL's sign.
  if (det > bound) return -1;
  if (det < -bound) return 1;
  return 0;
}

// The plane through p0, p1, p2 with a semi-static filter: side(q) is the sign of
// CGAL::orientation(p0, p1, p2, q) when the double evaluation of det[p1-p0, p2-p0, q-p0] =
// (q-p0).((p1-p0)x(p2-p0)) certifies it (Shewchuk's orient3d bound on the same expansion:
// three rounded differences times the 2x2 minors of the other two rows), 0 when uncertain.
// The cross product and the bound's weights are computed once per plane.
struct Plane {
  double o[3], n[3], w[3];
  u32 v[3];
  void set(const Point_3& p0, const Point_3& p1, const Point_3& p2, u32 i0, u32 i1, u32 i2) {
    const double b[3] = {p1.x() - p0.x(), p1.y() - p0.y(), p1.z() - p0.z()};
    const double c[3] = {p2.x() - p0.x(), p2.y() - p0.y(), p2.z() - p0.z()};
    o[0] = p0.x(); o[1] = p0.y(); o[2] = p0.z();
    n[0] = b[1] * c[2] - b[2] * c[1];
    n[1] = b[2] * c[0] - b[0] * c[2];
    n[2] = b[0] * c[1] - b[1] * c[0];
    w[0] = std::abs(b[1] * c[2]) + std::abs(b[2] * c[1]);
    w[1] = std::abs(b[2] * c[0]) + std::abs(b[0] * c[2]);
    w[2] = std::abs(b[0] * c[1]) + std::abs(b[1] * c[0]);
    v[0] = i0; v[1] = i1; v[2] = i2;
  }
  int side(const Point_3& q) const {
    const double a0 = q.x() - o[0], a1 = q.y() - o[1], a2 = q.z() - o[2];
    const double det = a0 * n[0] + a1 * n[1] + a2 * n[2];
    const double bound = 7.7715611723761027e-16 * (std::abs(a0) * w[0] + std::abs(a1) * w[1] + std::abs(a2) * w[2]);
    return det > bound ? 1 : (det < -bound ? -1 : 0);
  }
  bool has(u32 i) const { return i == v[0] || i == v[1] || i == v[2]; }
};

// Cheap certificate that triangles t1 and t2 (index triples) cannot conflict: the vertices of one
// that are not shared with the other lie strictly on one side of the other's plane (certified).
inline bool certainly_separated(const std::vector<Point_3>& P, const u32* t1, const u32* t2) {
  for (int pass = 0; pass < 2; ++pass) {
    const u32* x = pass == 0 ? t1 : t2;
    const u32* y = pass == 0 ? t2 : t1;
    int side = 0;
    bool ok = true;
    for (int i = 0; i < 3 && ok; ++i) {
      const u32 v = y[i];
      if (v == x[0] || v == x[1] || v == x[2]) continue;
      const int o = fast_orientation(P[x[0]], P[x[1]], P[x[2]], P[v]);
      if (o == 0 || (side != 0 && o != side)) ok = false;
      side = o;
    }
    if (ok && side != 0) return true;
  }
  return false;
}

double point_triangle_distance2(const Point_3& p, const Point_3& a, const Point_3& b, const Point_3& c) {
  // Ericson, Real-Time Collision Detection, 5.1.5.
  const Vector_3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab * ap, d2 = ac * ap;
  if (d1 <= 0 && d2 <= 0) return ap.squared_length();
  const Vector_3 bp = p - b;
  const double d3 = ab * bp, d4 = ac * bp;
  if (d3 >= 0 && d4 <= d3) return bp.squared_length();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return (ap - v * ab).squared_length();
  }
  const Vector_3 cp = p - c;
  const double d5 = ab * cp, d6 = ac * cp;
  if (d6 >= 0 && d5 <= d6) return cp.squared_length();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return (ap - w * ac).squared_length();
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return (bp - w * (c - b)).squared_length();
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return (ap - v * ab - w * ac).squared_length();
}

class Mesher {
public:
  Mesher(const Aft_parameters& prm, Aft_statistics& st) : m_prm(prm), m_st(st) {}

  std::vector<Point_3> pts;
  std::vector<Tet> tets;
  std::vector<std::uint8_t> talive;
  std::size_t n_boundary_points = 0;


private:
  const Aft_parameters& m_prm;
  Aft_statistics& m_st;
  double m_h0 = 1;

  Huge_vector<u32> m_vhead;   // first tet of each point (linked through m_tnext)
  Huge_vector<std::array<u32, 4>> m_tnext;
  std::vector<std::uint8_t> m_pretreat;

  Huge_vector<Front_face> m_faces;
  std::vector<u32> m_free_faces;
  std::size_t m_front_size = 0;
  // Per-point lists of the front faces containing the point (Vface_lists): they find a face by
  // its vertices and the faces on an edge (session 9 replaced two hash tables over the whole front
  // by linked lists through the faces, session 11 the links by per-point arrays).
  Vface_lists m_vfaces;
  Face_heap m_heap;
  Grid<Point_entry> m_point_grid; // active front points (with a front face), one cell each
  Face_grid m_face_grid;          // front faces, in every cell their box overlaps

  Huge_vector<u32> m_face_stamp;
  std::vector<u32> m_point_stamp; // component(): points visited (same clock as m_face_stamp)
  u32 m_stamp = 0;
  // The active front points of the last gather: m_near_buf[0, m_n_near) (the buffer only grows).
  std::vector<Point_entry> m_near_buf;
  std::size_t m_n_near = 0;
  struct Near_points {
    const Point_entry *b, *e;
    const Point_entry* begin() const { return b; }
    const Point_entry* end() const { return e; }
  };
  Near_points near_points() const { return {m_near_buf.data(), m_near_buf.data() + m_n_near}; }
  std::vector<Candidate> m_candidates;
  // validate's face scan: the memo of vertex_mask (per candidate, by m_vmask_clock; 0 = never).
  struct Vmask_slot {
    u32 v = 0, clock = 0;
    unsigned mask = 0;
  };
  static constexpr u32 vmask_slots = 256;
  std::array<Vmask_slot, vmask_slots> m_vmask{};
  u32 m_vmask_clock = 0;
  // The front faces on each edge i = (v[i], v[i+1]) of the face try_face advances, from the
  // per-point lists (latest added first, as the lists hold them): its far vertex, and whether it
  // holds the edge in the opposite direction (the neighbour across the edge). One walk of two
  // lists per try_face gives the neighbour apexes, the neighbour planes and validate's closures.
  struct Edge_face {
    u32 face, apex;
    bool across;
  };
  std::vector<Edge_face> m_edge_faces[3];
  std::size_t m_retreats_allowed = 0;
  bool m_trace = std::getenv("CGAL_VASC_AFT_TRACE") != nullptr;
  double m_cos2_min_wedge = 1; // cos^2 of min_wedge_deg
  bool m_final = false;        // filling the cavities left around deferred faces (no more deferral)
  // Phase 1 of the two-region path (regions = 2; doc/aft.md, session 9): this copy commits only
  // tetrahedra whose four vertices lie strictly on its side of the slab: coordinate m_region_axis
  // below (side -1) or above (side +1) m_region_limit. side 0: no restriction (the serial path).
  int m_region_axis = 0, m_region_side = 0;
  double m_region_limit = 0, m_region_margin = 0; // the slab's half-width (m)
  // Set by try_face: the face is left to the seam phase (1: its best candidate leaves the region,
  // 2: its distance margin is not below 2m).
  int m_region_deferred = 0;
  // Session 12: a region handles its own stalls (Aft_parameters::region_stalls; region_advance()
  // below): retreats (every tetrahedron of a region has its four vertices in it, so the removed
  // tetrahedra, their points and the faces they return lie in it, beyond the slab) and star fills
  // of cavities whose points and centre lie in it; never the cavity filler (a fork from a thread).
  // What it cannot solve is left to the seam.
  bool m_region_stalls = false;
  int m_region_round = 0; // region_advance(): 0 the first advance, 1 the second (stalls handled)
  std::vector<std::pair<u32, u32>> m_region_stalled; // (face, generation) left after a stall
  bool in_region(const Point_3& p) const {
    return m_region_side < 0 ? p[m_region_axis] < m_region_limit : p[m_region_axis] > m_region_limit;
  }

  double size_at(const Point_3& p) const {
    if (m_prm.size_field) {
      const double h = m_prm.size_field(p);
      if (!(h > 0) || !std::isfinite(h)) {
        std::ostringstream s;
        s << "advancing_front_mesh: the size field returned " << h << " mm at " << p;
        throw Invalid_input(s.str());
      }
      return h;
    }
    return m_h0;
  }

  float face_key(const u32* v) const {
    const Point_3 &a = pts[v[0]], &b = pts[v[1]], &c = pts[v[2]];
    return static_cast<float>(CGAL::squared_distance(a, b) + CGAL::squared_distance(b, c) +
                              CGAL::squared_distance(c, a));
  }

  u32 add_point(const Point_3& p) {
    const u32 id = static_cast<u32>(pts.size());
    pts.push_back(p);
    m_vfaces.add_point();
    m_vhead.push_back(none);
    m_pretreat.push_back(0);
    return id;
  }
  // A point joins the point grid with its first front face and leaves it with its last (called
  // after the face lists were updated).
  void front_point_added(u32 id) {
    if (m_vfaces.size(id) != 1) return;
    const Point_3& p = pts[id];
    const double c[3] = {p.x(), p.y(), p.z()};
    m_point_grid.insert(c, c, Point_entry{id, {c[0], c[1], c[2]}});
  }
  void front_point_removed(u32 id) {
    if (m_vfaces.size(id) != 0) return;
    const Point_3& p = pts[id];
    const double c[3] = {p.x(), p.y(), p.z()};
    m_point_grid.erase(c, c, id);
  }
  void face_box(const u32* v, double* lo, double* hi) const {
    const Point_3 &a = pts[v[0]], &b = pts[v[1]], &c = pts[v[2]];
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min({a[k], b[k], c[k]});
      hi[k] = std::max({a[k], b[k], c[k]});
    }
  }

  // The front face over the vertex set {a, b, c} (any orientation), none if there is none.
  // (The latest added, if there are several.)
  u32 find_face(u32 a, u32 b, u32 c) const {
    const Vface* l = m_vfaces.data(a);
    for (std::size_t i = m_vfaces.size(a); i-- > 0;) {
      const u32 x = l[i].succ, y = l[i].pred;
      if ((x == b && y == c) || (x == c && y == b)) return l[i].face;
    }
    return none;
  }
  // m_edge_faces for the face (a, b, c): a's list gives the faces on (a, b) and (c, a), b's list
  // those on (b, c). Each list is in decreasing order of addition, so the faces of one edge come
  // in the order the list of either endpoint holds them (what find_face on either would meet).
  void collect_edge_faces(u32 a, u32 b, u32 c) {
    for (std::vector<Edge_face>& l : m_edge_faces) l.clear();
    const Vface* la = m_vfaces.data(a);
    for (std::size_t i = m_vfaces.size(a); i-- > 0;) {
      const u32 x = la[i].succ, y = la[i].pred; // a's successor, predecessor
      if (x == b || y == b) m_edge_faces[0].push_back({la[i].face, x == b ? y : x, y == b}); // (b, a) across
      if (x == c || y == c) m_edge_faces[2].push_back({la[i].face, x == c ? y : x, x == c}); // (a, c) across
    }
    const Vface* lb = m_vfaces.data(b);
    for (std::size_t i = m_vfaces.size(b); i-- > 0;) {
      const u32 x = lb[i].succ, y = lb[i].pred;
      if (x == c || y == c) m_edge_faces[1].push_back({lb[i].face, x == c ? y : x, y == c}); // (c, b) across
    }
  }

  u32 add_face(u32 a, u32 b, u32 c, int level) {
    u32 id;
    if (!m_free_faces.empty()) {
      id = m_free_faces.back();
      m_free_faces.pop_back();
    } else {
      id = static_cast<u32>(m_faces.size());
      m_faces.push_back({});
      m_face_stamp.push_back(0);
    }
    Front_face& f = m_faces[id];
    f.v[0] = a; f.v[1] = b; f.v[2] = c;
    f.alive = 1;
    f.level = static_cast<std::uint8_t>(level);
    f.gen++;
    f.key = face_key(f.v);
    m_vfaces.push(a, {id, b, c});
    m_vfaces.push(b, {id, c, a});
    m_vfaces.push(c, {id, a, b});
    front_point_added(a); front_point_added(b); front_point_added(c);
    ++m_front_size;
    double lo[3], hi[3];
    face_box(f.v, lo, hi);
    Face_box e;
    for (int k = 0; k < 3; ++k) e.lo[k] = float_down(lo[k]), e.hi[k] = float_up(hi[k]);
    // In the cells of its float box (what Face_grid::any_once reads back from the box).
    m_face_grid.insert(e, id, f.v);
    m_heap.push({f.key * (level > 0 ? 4.0f : 1.0f), id, f.gen});
    return id;
  }

  void remove_face(u32 id) {
    Front_face& f = m_faces[id];
    CGAL_assertion(f.alive);
    f.alive = 0;
    f.gen++;
    for (int k = 0; k < 3; ++k) m_vfaces.erase(f.v[k], id);
    double lo[3], hi[3];
    face_box(f.v, lo, hi);
    Face_box e;
    for (int k = 0; k < 3; ++k) e.lo[k] = float_down(lo[k]), e.hi[k] = float_up(hi[k]);
    m_face_grid.erase(e, id);
    for (int k = 0; k < 3; ++k) front_point_removed(f.v[k]);
    --m_front_size;
    m_free_faces.push_back(id);
  }

  void add_tet(u32 a, u32 b, u32 c, u32 d) {
    const u32 t = static_cast<u32>(tets.size());
    tets.push_back({a, b, c, d});
    talive.push_back(1);
    m_tnext.push_back({});
    const u32 v[4] = {a, b, c, d};
    for (int k = 0; k < 4; ++k) {
      m_tnext[t][k] = m_vhead[v[k]];
      m_vhead[v[k]] = t;
    }
  }

  // Adds tet (f0,f1,f2,p) on front face `fid` and updates the front.
  void commit(u32 fid, u32 p, const u32* closes) {
    const u32 a = m_faces[fid].v[0], b = m_faces[fid].v[1], c = m_faces[fid].v[2];
    add_tet(a, b, c, p);
    remove_face(fid);
    const u32 nf[3][3] = {{a, b, p}, {b, c, p}, {c, a, p}};
    for (int i = 0; i < 3; ++i) {
      if (closes[i] != none)
        remove_face(closes[i]);
      else
        add_face(nf[i][0], nf[i][1], nf[i][2], 0);
    }
  }

  void next_stamp() {
    ++m_stamp;
    if (m_stamp == 0) {
      std::fill(m_face_stamp.begin(), m_face_stamp.end(), 0);
      std::fill(m_point_stamp.begin(), m_point_stamp.end(), 0);
      m_stamp = 1;
    }
  }
  // Active front points in the box.
  void gather(const double* lo, const double* hi) {
    m_point_grid.collect_inside(lo, hi, m_near_buf, m_n_near);
  }

  // Do triangles t1 and t2, sharing exactly one edge, make a wedge thinner than the minimum angle there?
  bool thin_wedge(const u32* t1, const u32* t2) const {
    int shared = 0, i1 = -1, i2 = -1;
    for (int i = 0; i < 3; ++i) {
      const bool s1 = t1[i] == t2[0] || t1[i] == t2[1] || t1[i] == t2[2];
      const bool s2 = t2[i] == t1[0] || t2[i] == t1[1] || t2[i] == t1[2];
      shared += s1;
      if (!s1) i1 = i;
      if (!s2) i2 = i;
    }
    if (shared != 2) return false;
    const Point_3& u = pts[t1[(i1 + 1) % 3]];
    const Vector_3 e = pts[t1[(i1 + 2) % 3]] - u;
    const double ee = e.squared_length();
    const Vector_3 a = pts[t1[i1]] - u, b = pts[t2[i2]] - u;
    const Vector_3 va = a - ((a * e) / ee) * e, vb = b - ((b * e) / ee) * e;
    const double dot = va * vb;
    return dot > 0 && dot * dot > m_cos2_min_wedge * va.squared_length() * vb.squared_length();
  }

  static int popcount4(unsigned x) { return (x & 1) + (x >> 1 & 1) + (x >> 2 & 1) + (x >> 3 & 1); }
  // The face scan's per-vertex facts for one candidate (validate), memoised for the scan (a front
  // point is a vertex of several faces the scan keeps): bit k (0..3) when v is a vertex of
  // planes[k] or certainly outside it (Plane::side < 0), bits 4..7 when v is a, b, c, p. A small
  // direct-mapped table stamped per candidate (m_vmask_clock); a collision recomputes.
  unsigned vertex_mask(u32 v, const Point_3& X, const Plane* planes, u32 a, u32 b, u32 c, u32 p) {
    Vmask_slot& s = m_vmask[v & (vmask_slots - 1)];
    if (s.v == v && s.clock == m_vmask_clock) return s.mask;
    unsigned m = 0;
    for (int k = 0; k < 4; ++k) m |= static_cast<unsigned>(planes[k].has(v) || planes[k].side(X) < 0) << k;
    m |= static_cast<unsigned>(v == a) << 4 | static_cast<unsigned>(v == b) << 5 | static_cast<unsigned>(v == c) << 6 |
         static_cast<unsigned>(v == p) << 7;
    s.v = v;
    s.clock = m_vmask_clock;
    s.mask = m;
    return m;
  }

  Candidate_refusal validate(u32 fid, u32 p, bool is_new, int level, double h, u32* closes) {
    const u32 a = m_faces[fid].v[0], b = m_faces[fid].v[1], c = m_faces[fid].v[2];
    const Point_3& P = pts[p];
    const u32 nf[3][3] = {{a, b, p}, {b, c, p}, {c, a, p}};
    closes[0] = closes[1] = closes[2] = none;
    if (!is_new) {
      // find_face(nf[i]): the first front face on edge i whose far vertex is p (m_edge_faces,
      // collected by try_face for this face; the front has not changed since).
      for (int i = 0; i < 3; ++i) {
        // (It has the orientation of nf[i] unless it holds edge i in the opposite direction.)
        for (const Edge_face& ef : m_edge_faces[i])
          if (ef.apex == p) {
            if (!ef.across) return Candidate_refusal::wrong_closure;
            closes[i] = ef.face;
#if defined(__GNUC__)
            __builtin_prefetch(&m_faces[ef.face]); // commit removes it if the candidate is taken
#endif
            break;
          }
      }
    }
    const double margin = m_prm.margin_rel[level] * h;
    const double margin2 = margin * margin;
    // Boxes: the tetrahedron's (face intersections), with the margin (front points), and the
    // face query box: the tetrahedron's, grown by the margin around a new point.
    double tlo[3], thi[3], lo[3], hi[3], flo[3], fhi[3];
    for (int k = 0; k < 3; ++k) {
      tlo[k] = std::min({pts[a][k], pts[b][k], pts[c][k], P[k]});
      thi[k] = std::max({pts[a][k], pts[b][k], pts[c][k], P[k]});
      lo[k] = tlo[k] - margin;
      hi[k] = thi[k] + margin;
      flo[k] = is_new ? std::min(tlo[k], P[k] - margin) : tlo[k];
      fhi[k] = is_new ? std::max(thi[k], P[k] + margin) : thi[k];
    }
    // The tetrahedron's face planes, interior on the positive side: (a,b,c), (a,p,b), (b,p,c), (c,p,a).
    Plane planes[4];
    planes[0].set(pts[a], pts[b], pts[c], a, b, c);
    planes[1].set(pts[a], P, pts[b], a, p, b);
    planes[2].set(pts[b], P, pts[c], b, p, c);
    planes[3].set(pts[c], P, pts[a], c, p, a);
    // Front points (first: a few, cheap): not inside the closed tetrahedron; margins.
    const Point_3 &A = pts[a], &B = pts[b], &C = pts[c];
    const double face_margin2 = 0.25 * margin2;
    for (const Point_entry& qe : near_points()) {
      if (!qe.inside(lo, hi)) continue;
      const u32 q = qe.id;
      if (q == a || q == b || q == c || q == p) continue;
      const Point_3 Q(qe.p[0], qe.p[1], qe.p[2]); // the entry's copy of pts[q] (no load of pts)
      if (is_new && CGAL::squared_distance(Q, P) < margin2) return Candidate_refusal::too_close;
      const bool outside = planes[0].side(Q) < 0 || planes[1].side(Q) < 0 || planes[2].side(Q) < 0 ||
                           planes[3].side(Q) < 0;
      if (!outside && CGAL::orientation(A, B, C, Q) != CGAL::NEGATIVE && CGAL::orientation(Q, B, C, P) != CGAL::NEGATIVE &&
          CGAL::orientation(A, Q, C, P) != CGAL::NEGATIVE && CGAL::orientation(A, B, Q, P) != CGAL::NEGATIVE)
        return Candidate_refusal::point_inside;
      for (int i = 0; i < 3; ++i)
        if (closes[i] == none && point_triangle_distance2(Q, pts[nf[i][0]], pts[nf[i][1]], pts[nf[i][2]]) < face_margin2) {
          // A front point closer to a vertex of the new face than the margin (a cluster of nearly
          // coincident input points) could never satisfy it: its margin is half that distance.
          const double dv2 = std::min({CGAL::squared_distance(Q, pts[nf[i][0]]), CGAL::squared_distance(Q, pts[nf[i][1]]),
                                       CGAL::squared_distance(Q, pts[nf[i][2]])});
          if (dv2 >= 4 * face_margin2 ||
              point_triangle_distance2(Q, pts[nf[i][0]], pts[nf[i][1]], pts[nf[i][2]]) < 0.0625 * dv2)
            return Candidate_refusal::too_close;
        }
    }
    // Front faces: exact intersection with the new faces; distance margin of a new point.
    // (A query of the face grid per candidate: the candidate's box is much smaller than the
    // search box of the face, and most faces take their first valid candidate.)
    Candidate_refusal refusal = Candidate_refusal::accepted;
    if (++m_vmask_clock == 0) { // wrapped: no slot may match a stale stamp
      for (Vmask_slot& s : m_vmask) s.clock = 0;
      m_vmask_clock = 1;
    }
    Float_box q;
    for (int k = 0; k < 3; ++k) q.lo[k] = float_down(flo[k]), q.hi[k] = float_up(fhi[k]);
    m_face_grid.any_once(flo, fhi, q, pts.data(), [&](const Face_entry& F) {
      const u32 e = F.id;
      if (e == fid || e == closes[0] || e == closes[1] || e == closes[2]) return false;
      const Point_3 &x = pts[F.v[0]], &y = pts[F.v[1]], &z = pts[F.v[2]];
      const unsigned m0 = vertex_mask(F.v[0], x, planes, a, b, c, p), m1 = vertex_mask(F.v[1], y, planes, a, b, c, p),
                     m2 = vertex_mask(F.v[2], z, planes, a, b, c, p);
      // F's vertices among a, b, c, p (bits 4-7; F's vertices are distinct, so each bit is one of them).
      const unsigned shared = (m0 | m1 | m2) >> 4;
      // A new face folded onto a front face across a shared edge (wedge angle below
      // min_wedge_deg): the gap between them could only be filled by a flat tetrahedron (planar
      // caps: faces of cap points at 1e-9 degrees from a cap face). Exact tests allow it; refuse it.
      // (thin_wedge needs exactly two shared vertices: the faces with fewer are not asked.)
      static constexpr unsigned nf_bits[3] = {1u | 2u | 8u, 2u | 4u | 8u, 4u | 1u | 8u}; // {a,b,p}, {b,c,p}, {c,a,p}
      for (int i = 0; i < 3; ++i)
        if (closes[i] == none && popcount4(shared & nf_bits[i]) == 2 && thin_wedge(nf[i], F.v)) {
          refusal = Candidate_refusal::thin_wedge;
          return true;
        }
      if (is_new && point_triangle_distance2(P, x, y, z) < margin2) {
        refusal = Candidate_refusal::too_close;
        return true;
      }
      // Certificate of no conflict: for one face plane of the tetrahedron, every vertex of F is a
      // vertex of that face or certainly outside. Then F meets the closed tetrahedron only in
      // the hull of the vertices it shares with it (by index), which the conflict rules allow.
      // (Bit k of a vertex's mask: a vertex of plane k or certainly outside it.)
      if (m0 & m1 & m2 & 15u) return false;
      for (int i = 0; i < 3; ++i)
        if (closes[i] == none && !certainly_separated(pts, nf[i], F.v) && internal::triangles_conflict(pts, nf[i], F.v)) {
          if (m_trace && level == max_level)
            std::fprintf(stderr, "trace   new face (%u %u %u) meets front face %u (%u %u %u)\n", nf[i][0], nf[i][1], nf[i][2],
                         F.id, F.v[0], F.v[1], F.v[2]);
          refusal = Candidate_refusal::face_intersection;
          return true;
        }
      return false;
    });
    if (refusal != Candidate_refusal::accepted) return refusal;
    return Candidate_refusal::accepted;
  }

  bool try_face(u32 fid, int level) {
    const u32 a = m_faces[fid].v[0], b = m_faces[fid].v[1], c = m_faces[fid].v[2];
    // The lists of a and b are read below (collect_edge_faces), c's by commit: their loads start
    // now, under the geometry and the point scan.
    m_vfaces.prefetch(a);
    m_vfaces.prefetch(b);
    m_vfaces.prefetch(c);
    const Point_3 A = pts[a], B = pts[b], C = pts[c]; // copies: pts grows below
    Vector_3 n = CGAL::cross_product(B - A, C - A);
    const double nl = std::sqrt(n.squared_length());
    if (!(nl > 0)) return false;
    n = n / nl;
    const Point_3 g = CGAL::centroid(A, B, C);
    const double s = (std::sqrt(CGAL::squared_distance(A, B)) + std::sqrt(CGAL::squared_distance(B, C)) +
                      std::sqrt(CGAL::squared_distance(C, A))) / 3.0;
    const double target = size_at(g);
    const double h = std::min(m_prm.max_size_rel * s, std::max(m_prm.min_size_rel * s, target));
    const double r2 =
        (CGAL::squared_distance(g, A) + CGAL::squared_distance(g, B) + CGAL::squared_distance(g, C)) / 3.0;
    // A degenerate face (an altitude much shorter than the local size: a needle, a cap or a tiny triangle of
    // the input) makes no new point: a point above it would be as small as its short edge and start
    // a bubble of tiny tetrahedra squeezed between needles. It connects to an existing point near the
    // point the size field asks for, accepting any positive quality (the input forces slivers there).
    // Shortest altitude = 2 area / longest edge (small for needles, caps and tiny triangles).
    const double shortest = nl / std::sqrt(std::max({CGAL::squared_distance(A, B), CGAL::squared_distance(B, C),
                                                     CGAL::squared_distance(C, A)}));
    const bool degenerate = shortest < m_prm.degenerate_altitude_rel * target;
    const double d = degenerate ? 0.8165 * target : std::sqrt(std::max(h * h - r2, 0.09 * s * s));
    const Point_3 ideal = g + d * n;
    const double R = m_prm.search_radius_rel[level] * (degenerate ? target : h);
    // Margins (heuristic) of a degenerate face: relative to its altitude (its own vertices are that close).
    const double h_margin = degenerate ? 0.1 * shortest : h;
    const double margin = m_prm.margin_rel[level] * h_margin;
    // In a region, validate's distance margin must stay below the slab's width 2m (so the other
    // region's points and faces, all farther than 2m, could not have changed its verdict).
    if (m_region_side != 0 && !(margin < 2 * m_region_margin)) {
      m_region_deferred = 2;
      return false;
    }
    double lo[3], hi[3], tlo[3], thi[3];
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min({A[k], B[k], C[k], ideal[k] - R}) - margin;
      hi[k] = std::max({A[k], B[k], C[k], ideal[k] + R}) + margin;
      tlo[k] = std::min({A[k], B[k], C[k], ideal[k]}) - margin;
      thi[k] = std::max({A[k], B[k], C[k], ideal[k]}) + margin;
    }
    // The face grid's cells around the tetrahedron of the ideal point (about what the first
    // candidate's scan in validate reads): their loads start under the point scan and the
    // candidates' sorting.
    m_face_grid.prefetch_box(tlo, thi);
    gather(lo, hi);
    m_candidates.clear();
    const double R2 = R * R;
    for (const Point_entry& qe : near_points()) {
      const u32 q = qe.id;
      if (q == a || q == b || q == c) continue;
      const Point_3 Q(qe.p[0], qe.p[1], qe.p[2]); // the entry's copy of pts[q] (no load of pts)
      if (CGAL::squared_distance(Q, ideal) > R2) continue;
      const double quality = internal::mean_ratio(A, B, C, Q);
      if (quality <= 0) continue;
      // Existing points that close front faces are preferred (they shrink the front).
      m_candidates.push_back({quality, quality, q, Q});
    }
    // The far vertices of the front faces across the three edges, however far from the ideal point:
    // where the boundary has needles (an edge much shorter than the other two, e.g. VMTK's aorta,
    // angles down to 0.02 degrees) the only tetrahedron that fits between a small face and a needle
    // neighbour is the one closing that neighbour, whose apex lies far outside the search radius.
    // (Every front face on the edge, from w's list of front faces: where the front is non-manifold
    // an edge can be in more than one. The candidates are sorted below, so their order here does
    // not matter.)
    collect_edge_faces(a, b, c);
    for (int i = 0; i < 3; ++i) {
      for (const Edge_face& ef : m_edge_faces[i]) {
        if (!ef.across) continue; // not containing the directed edge (v[i + 1], v[i])
        const u32 x = ef.apex;
        if (x == a || x == b || x == c || CGAL::squared_distance(pts[x], ideal) <= R2) continue;
        bool seen = false;
        for (const Candidate& q : m_candidates) seen = seen || q.point == x;
        if (seen) continue;
        const double quality = internal::mean_ratio(A, B, C, pts[x]);
        if (quality > 0) m_candidates.push_back({quality, quality, x, pts[x]});
      }
    }
    const int n_heights = degenerate ? 0 : (level == 0 ? 1 : (level == 1 ? 2 : 3));
    const double heights[3] = {1.0, 0.6, 0.35};
    for (int k = 0; k < n_heights; ++k) {
      const Point_3 P = g + (heights[k] * d) * n;
      const double quality = internal::mean_ratio(A, B, C, P);
      if (quality > 0) m_candidates.push_back({quality * m_prm.new_point_factor, quality, none, P});
    }
    std::sort(m_candidates.begin(), m_candidates.end(), [](const Candidate& x, const Candidate& y) {
      if (x.score != y.score) return x.score > y.score;
      return x.point < y.point;
    });
    // Front faces across the three edges where the front is convex (the neighbour's far vertex x
    // certainly on the unmeshed side of this face): a candidate certainly beyond the neighbour's
    // plane (and not x itself) would make a tetrahedron containing part of the neighbour face, which
    // validate() would refuse after a grid query; refuse it from the plane alone.
    Plane neighbour[3];
    u32 neighbour_apex[3];
    int n_neighbours = 0;
    {
      Plane base;
      base.set(A, B, C, a, b, c);
      const u32 v[3] = {a, b, c};
      for (int i = 0; i < 3; ++i) {
        const u32 u = v[i], w = v[(i + 1) % 3];
        // The latest added front face containing the directed edge (w, u).
        u32 x = none;
        for (const Edge_face& ef : m_edge_faces[i])
          if (ef.across) {
            x = ef.apex;
            break;
          }
        if (x == none) continue;
        if (x == a || x == b || x == c || base.side(pts[x]) <= 0) continue;
        neighbour[n_neighbours].set(pts[w], pts[u], pts[x], w, u, x);
        neighbour_apex[n_neighbours++] = x;
      }
    }
    const double qmin = degenerate ? m_prm.min_quality[max_level] : m_prm.min_quality[level];
    u32 closes[3];
    for (const Candidate& cand : m_candidates) {
      // A degenerate face accepts any quality, but not a point (nearly) in its own plane: on a
      // planar cap four cap points make a positive but flat tetrahedron whose new faces would lie
      // in the cap and leave the front there with nothing but flat candidates.
      if (cand.quality < qmin ||
          ((cand.position - g) * n < m_prm.degenerate_min_elevation * std::sqrt((cand.position - g).squared_length()))) {
        ++m_st.refusals[static_cast<int>(Candidate_refusal::low_quality)];
        if (m_trace && level == max_level) std::fprintf(stderr, "trace face %u cand %u q %.3g: low_quality\n", fid, cand.point, cand.quality);
        continue;
      }
      bool beyond = false;
      for (int i = 0; i < n_neighbours && !beyond; ++i)
        beyond = cand.point != neighbour_apex[i] && neighbour[i].side(cand.position) < 0;
      if (beyond) {
        ++m_st.refusals[static_cast<int>(Candidate_refusal::beyond_neighbour)];
        if (m_trace && level == max_level) std::fprintf(stderr, "trace face %u cand %u q %.3g: beyond_neighbour\n", fid, cand.point, cand.quality);
        continue;
      }
      // In a region: the best remaining candidate leaves the half-space: the face is left to the
      // seam (taking a worse candidate inside would bend the mesh towards the slab).
      if (m_region_side != 0 && !in_region(cand.position)) {
        m_region_deferred = 1;
        return false;
      }
      u32 p = cand.point;
      const bool is_new = p == none;
      if (is_new) {
        p = static_cast<u32>(pts.size());
        pts.push_back(cand.position);
      }
      // An existing point's list changes if the candidate is taken (commit): its load starts
      // under validate.
      if (!is_new) m_vfaces.prefetch(p);
      if (CGAL::orientation(A, B, C, pts[p]) != CGAL::POSITIVE) {
        ++m_st.refusals[static_cast<int>(Candidate_refusal::not_positive)];
        if (m_trace && level == max_level) std::fprintf(stderr, "trace face %u cand %u q %.3g: not_positive\n", fid, cand.point, cand.quality);
        if (is_new) pts.pop_back();
        continue;
      }
      const Candidate_refusal r = validate(fid, p, is_new, level, h_margin, closes);
      if (m_trace && level == max_level)
        std::fprintf(stderr, "trace face %u (%u %u %u) h %.3g cand %s %u at (%.6f %.6f %.6f) q %.3g: %s\n", fid, a, b, c, h,
                     is_new ? "new" : "old", p, cand.position.x(), cand.position.y(), cand.position.z(), cand.quality,
                     to_string(r));
      if (is_new) pts.pop_back();
      if (r != Candidate_refusal::accepted) {
        ++m_st.refusals[static_cast<int>(r)];
        continue;
      }
      if (is_new) p = add_point(cand.position);
      commit(fid, p, closes);
      ++m_st.tetrahedra_by_front;
      return true;
    }
    return false;
  }

  // Faces of the front component (vertex-connected) containing face `fid`, in increasing id order:
  // a breadth-first walk over the per-point face lists (work in the size of the component, not of
  // the front). With `limit`, stops once more than `limit` faces are found and returns limit + 1
  // of them (unsorted): the caller only needs to know that the component is larger.
  std::vector<u32> component(u32 fid, std::size_t limit = std::numeric_limits<std::size_t>::max()) {
    next_stamp();
    if (m_point_stamp.size() < pts.size()) m_point_stamp.resize(pts.size(), 0);
    std::vector<u32> out{fid};
    m_face_stamp[fid] = m_stamp;
    for (std::size_t i = 0; i < out.size(); ++i) {
      const u32 f = out[i];
      for (int k = 0; k < 3; ++k) {
        const u32 v = m_faces[f].v[k];
        if (m_point_stamp[v] == m_stamp) continue;
        m_point_stamp[v] = m_stamp;
        const Vface* l = m_vfaces.data(v);
        for (std::size_t j = m_vfaces.size(v); j-- > 0;) {
          const u32 g = l[j].face;
          if (m_face_stamp[g] == m_stamp) continue;
          m_face_stamp[g] = m_stamp;
          out.push_back(g);
          if (out.size() > limit) return out;
        }
      }
    }
    std::sort(out.begin(), out.end());
    return out;
  }

  // Fills the cavity bounded by the front faces `comp` as a star from one point (exact visibility).
  bool star_fill(const std::vector<u32>& comp) {
    std::vector<u32> verts;
    Vector_3 sum(0, 0, 0);
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (u32 f : comp)
      for (int k = 0; k < 3; ++k) verts.push_back(m_faces[f].v[k]);
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    // In a region: only a cavity of the region's points (then its star lies in the region, with a
    // centre in it, checked below: the other region's items are farther than 2m).
    if (m_region_side != 0)
      for (u32 v : verts)
        if (!in_region(pts[v])) return false;
    for (u32 v : verts) {
      sum = sum + (pts[v] - CGAL::ORIGIN);
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], pts[v][k]), hi[k] = std::max(hi[k], pts[v][k]);
    }
    gather(lo, hi);
    std::vector<u32> others; // active points not on this cavity
    for (const Point_entry& qe : near_points())
      if (!std::binary_search(verts.begin(), verts.end(), qe.id)) others.push_back(qe.id);
    // Candidate centres: the centroid first (a new point), then the cavity's own vertices.
    std::vector<std::pair<u32, Point_3>> centres;
    const Point_3 centroid = CGAL::ORIGIN + sum / static_cast<double>(verts.size());
    centres.push_back({none, centroid});
    // A point of the cavity's kernel (the intersection of the faces' inner half-spaces) by cyclic
    // relaxation (Agmon-Motzkin): project onto the most violated half-space, shifted by a margin.
    {
      std::vector<Vector_3> normals;
      std::vector<double> offsets;
      double size = 0;
      for (u32 f : comp) {
        const u32* v = m_faces[f].v;
        Vector_3 n = CGAL::cross_product(pts[v[1]] - pts[v[0]], pts[v[2]] - pts[v[0]]);
        const double l = std::sqrt(n.squared_length());
        if (!(l > 0)) continue;
        n = n / l;
        normals.push_back(n);
        offsets.push_back(n * (pts[v[0]] - CGAL::ORIGIN));
        size += std::sqrt(l);
      }
      size /= std::max<std::size_t>(1, normals.size());
      for (double margin_rel : {0.05, 0.01, 1e-3, 1e-5}) {
        const double margin = margin_rel * size;
        Point_3 x = centroid;
        bool feasible = false;
        for (int it = 0; it < 1000; ++it) {
          std::size_t worst = normals.size();
          double worst_d = margin;
          for (std::size_t i = 0; i < normals.size(); ++i) {
            const double d = normals[i] * (x - CGAL::ORIGIN) - offsets[i];
            if (d < worst_d) worst_d = d, worst = i;
          }
          if (worst == normals.size()) { feasible = true; break; }
          x = x + (1.5 * (margin - worst_d)) * normals[worst];
        }
        if (feasible) {
          centres.push_back({none, x});
          break;
        }
      }
    }
    for (u32 v : verts) centres.push_back({v, pts[v]});
    // Every valid centre is scored by the worst mean ratio of its tetrahedra; the best one is used.
    double best_q = -1;
    std::size_t best = centres.size();
    for (std::size_t ci = 0; ci < centres.size(); ++ci) {
      const u32 cv = centres[ci].first;
      const Point_3 cp = centres[ci].second;
      if (m_region_side != 0 && !in_region(cp)) continue;
      bool ok = true;
      double worst = 1;
      for (u32 f : comp) {
        const u32* v = m_faces[f].v;
        if (v[0] == cv || v[1] == cv || v[2] == cv) continue;
        if (CGAL::orientation(pts[v[0]], pts[v[1]], pts[v[2]], cp) != CGAL::POSITIVE) { ok = false; break; }
        worst = std::min(worst, internal::mean_ratio(pts[v[0]], pts[v[1]], pts[v[2]], cp));
      }
      if (!ok || worst <= best_q) continue;
      for (u32 q : others) {
        for (u32 f : comp) {
          const u32* v = m_faces[f].v;
          if (v[0] == cv || v[1] == cv || v[2] == cv) continue;
          const Point_3 &A = pts[v[0]], &B = pts[v[1]], &C = pts[v[2]], &Q = pts[q];
          if (CGAL::orientation(A, B, C, Q) != CGAL::NEGATIVE && CGAL::orientation(Q, B, C, cp) != CGAL::NEGATIVE &&
              CGAL::orientation(A, Q, C, cp) != CGAL::NEGATIVE && CGAL::orientation(A, B, Q, cp) != CGAL::NEGATIVE) {
            ok = false;
            break;
          }
        }
        if (!ok) break;
      }
      if (!ok) continue;
      best_q = worst;
      best = ci;
    }
    if (best < centres.size()) {
      const u32 cv = centres[best].first;
      const Point_3 cp = centres[best].second;
      const u32 centre = cv == none ? add_point(cp) : cv;
      std::size_t made = 0;
      for (u32 f : comp) {
        if (!m_faces[f].alive) continue; // closed meanwhile by a neighbour's tetrahedron
        const u32* v = m_faces[f].v;
        if (v[0] == centre || v[1] == centre || v[2] == centre) continue;
        u32 closes[3];
        const u32 nf[3][3] = {{v[0], v[1], centre}, {v[1], v[2], centre}, {v[2], v[0], centre}};
        for (int i = 0; i < 3; ++i) {
          const u32 e = find_face(nf[i][0], nf[i][1], nf[i][2]);
          closes[i] = (e != none && !same_orientation(m_faces[e].v, nf[i])) ? e : none;
        }
        commit(f, centre, closes);
        ++made;
      }
      ++m_st.star_fills;
      m_st.tetrahedra_by_star_fill += made;
      return true;
    }
    return false;
  }

  bool filler_fill(const std::vector<u32>& comp) {
    if (!m_prm.cavity_filler || m_region_side != 0) return false; // never from a region's thread
    ++m_st.cavity_filler_calls;
    const Stopwatch filler_clock;
    struct Add_seconds {
      const Stopwatch& c;
      double& s;
      ~Add_seconds() { s += c.seconds(); }
    } add_seconds{filler_clock, m_st.seconds_cavity_filler};
    Cavity cav;
    std::vector<u32> verts;
    for (u32 f : comp)
      for (int k = 0; k < 3; ++k) verts.push_back(m_faces[f].v[k]);
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    for (u32 v : verts) cav.points.push_back({pts[v].x(), pts[v].y(), pts[v].z()});
    auto local = [&](u32 v) {
      return static_cast<u32>(std::lower_bound(verts.begin(), verts.end(), v) - verts.begin());
    };
    for (u32 f : comp) cav.faces.push_back({local(m_faces[f].v[0]), local(m_faces[f].v[1]), local(m_faces[f].v[2])});
    Cavity_fill fill;
    if (!m_prm.cavity_filler(cav, fill)) return false;
    // Verify: positive tetrahedra whose faces pair up, closing exactly the cavity (reversed).
    std::vector<Point_3> lp;
    for (const auto& p : cav.points) lp.emplace_back(p[0], p[1], p[2]);
    for (const auto& p : fill.new_points) lp.emplace_back(p[0], p[1], p[2]);
    std::vector<std::array<u32, 3>> outward;
    for (const auto& f : cav.faces) outward.push_back({f[0], f[2], f[1]});
    std::vector<Tet> lt(fill.tetrahedra.begin(), fill.tetrahedra.end());
    if (!internal::verify_tiling(lp, lt, outward).empty()) return false;
    // No other active front point inside the filled cavity.
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (const auto& p : lp)
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
    gather(lo, hi);
    for (const Point_entry& qe : near_points()) {
      const u32 q = qe.id;
      if (std::binary_search(verts.begin(), verts.end(), q)) continue;
      for (const Tet& t : lt) {
        const Point_3& Q = pts[q];
        if (CGAL::orientation(lp[t[0]], lp[t[1]], lp[t[2]], Q) != CGAL::NEGATIVE &&
            CGAL::orientation(Q, lp[t[1]], lp[t[2]], lp[t[3]]) != CGAL::NEGATIVE &&
            CGAL::orientation(lp[t[0]], Q, lp[t[2]], lp[t[3]]) != CGAL::NEGATIVE &&
            CGAL::orientation(lp[t[0]], lp[t[1]], Q, lp[t[3]]) != CGAL::NEGATIVE)
          return false;
      }
    }
    std::vector<u32> global = verts;
    for (const auto& p : fill.new_points) global.push_back(add_point(Point_3(p[0], p[1], p[2])));
    for (u32 f : comp) remove_face(f);
    for (const Tet& t : lt) add_tet(global[t[0]], global[t[1]], global[t[2]], global[t[3]]);
    ++m_st.cavity_fills;
    m_st.tetrahedra_by_cavity_filler += lt.size();
    return true;
  }

  // Removes the tetrahedra around the vertices of face `fid` (`layers` rings); their faces return
  // to the front at a relaxed level. Returns the number removed.
  std::size_t retreat(u32 fid, int layers) { return retreat_from(std::vector<u32>(m_faces[fid].v, m_faces[fid].v + 3), layers); }
  std::size_t retreat_from(std::vector<u32> verts, int layers) {
    std::vector<u32> removed;
    for (int layer = 0; layer < layers; ++layer) {
      std::vector<u32> ring;
      for (u32 v : verts)
        for (u32 t = m_vhead[v]; t != none;) {
          const Tet& T = tets[t];
          int k = 0;
          while (T[k] != v) ++k;
          if (talive[t]) ring.push_back(t);
          t = m_tnext[t][k];
        }
      std::sort(ring.begin(), ring.end());
      ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
      std::vector<u32> next_verts;
      for (u32 t : ring) {
        if (!talive[t]) continue;
        talive[t] = 0;
        removed.push_back(t);
        const Tet& T = tets[t];
        const u32 of[4][3] = {{T[0], T[2], T[1]}, {T[0], T[1], T[3]}, {T[1], T[2], T[3]}, {T[0], T[3], T[2]}};
        for (int i = 0; i < 4; ++i) {
          const u32 e = find_face(of[i][0], of[i][1], of[i][2]);
          if (e != none && same_orientation(m_faces[e].v, of[i]))
            remove_face(e); // the unmeshed region beyond merges with this tetrahedron
          else
            add_face(of[i][0], of[i][2], of[i][1], 2); // points into the emptied tetrahedron
        }
        for (int k = 0; k < 4; ++k) next_verts.push_back(T[k]);
      }
      verts.swap(next_verts);
      std::sort(verts.begin(), verts.end());
      verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    }
    // Escalate the region once per retreat: a region that stalls again retreats one layer deeper.
    std::vector<u32> region;
    for (u32 t : removed)
      for (u32 v : tets[t]) region.push_back(v);
    std::sort(region.begin(), region.end());
    region.erase(std::unique(region.begin(), region.end()), region.end());
    for (u32 v : region) m_pretreat[v] = static_cast<std::uint8_t>(std::min(250, m_pretreat[v] + 1));
    m_st.tetrahedra_removed_by_retreat += removed.size();
    return removed.size();
  }

  [[noreturn]] void stalled(u32 fid, const char* why) {
    const Front_face& f = m_faces[fid];
    const Point_3 g = CGAL::centroid(pts[f.v[0]], pts[f.v[1]], pts[f.v[2]]);
    std::ostringstream s;
    s << "advancing_front_mesh: the front stalled at (" << g.x() << ", " << g.y() << ", " << g.z()
      << ") mm with " << m_front_size << " front faces after " << m_st.retreats << " retreats (" << why << ")";
    if (std::getenv("CGAL_VASC_AFT_DEBUG") && m_front_size <= 16) {
      s.precision(17);
      for (const Front_face& ff : m_faces)
        if (ff.alive) s << "\n  face " << ff.v[0] << " " << ff.v[1] << " " << ff.v[2] << ": " << pts[ff.v[0]] << " | " << pts[ff.v[1]] << " | " << pts[ff.v[2]];
    }
    throw Algorithm_failure(s.str());
  }

  void handle_stall(u32 fid) {
    if (m_trace) {
      const Front_face& f = m_faces[fid];
      std::fprintf(stderr, "trace stall face %u (%u %u %u) retreat levels %d %d %d, tets %zu front %zu\n", fid, f.v[0], f.v[1],
                   f.v[2], m_pretreat[f.v[0]], m_pretreat[f.v[1]], m_pretreat[f.v[2]], tets.size(), m_front_size);
      for (u32 i = 0; i < m_faces.size(); ++i) {
        const Front_face& o = m_faces[i];
        if (!o.alive) continue;
        int shared = 0;
        for (int k = 0; k < 3; ++k) shared += (o.v[k] == f.v[0] || o.v[k] == f.v[1] || o.v[k] == f.v[2]);
        if (shared == 0) continue;
        std::fprintf(stderr, "trace   front face %u (%u %u %u) level %d shared %d\n", i, o.v[0], o.v[1], o.v[2], o.level, shared);
      }
      for (u32 v : {f.v[0], f.v[1], f.v[2]})
        std::fprintf(stderr, "trace   point %u %.17g %.17g %.17g\n", v, pts[v].x(), pts[v].y(), pts[v].z());
    }
    // (Only a component of at most 8 x star_fill_max_faces faces is used below.)
    std::vector<u32> comp = component(fid, 8 * static_cast<std::size_t>(m_prm.star_fill_max_faces));
    if (comp.size() <= static_cast<std::size_t>(m_prm.star_fill_max_faces)) {
      if (star_fill(comp)) return;
      if (filler_fill(comp)) return;
    }
    // (In a region the retreat stays in it: the face's vertices are in the region, so is every
    // tetrahedron around them and every vertex of those, ring after ring.)
    if (m_st.retreats < m_retreats_allowed) {
      const Front_face& f = m_faces[fid];
      // Depth from the retreat counters of the face's vertices and of every vertex of the
      // tetrahedra around them: a face of new points (re-created by the last retreat) inherits the
      // count of the older points around it, so a region that stalls again goes one ring deeper.
      int layers = 1;
      for (int k = 0; k < 3; ++k) {
        layers = std::max(layers, 1 + static_cast<int>(m_pretreat[f.v[k]]));
        for (u32 t = m_vhead[f.v[k]]; t != none;) {
          const Tet& T = tets[t];
          int j = 0;
          while (T[j] != f.v[k]) ++j;
          if (talive[t])
            for (u32 w : T) layers = std::max(layers, 1 + static_cast<int>(m_pretreat[w]));
          t = m_tnext[t][j];
        }
      }
      const u32 v0 = f.v[0], v1 = f.v[1], v2 = f.v[2];
      if (layers <= m_prm.max_retreat_layers) {
        const std::size_t removed = retreat(fid, layers);
        ++m_st.retreats;
        if (m_trace)
          std::fprintf(stderr, "trace retreat layers %d removed %zu at %.6g %.6g %.6g level-3 faces tried %zu\n", layers, removed,
                       pts[v0].x(), pts[v0].y(), pts[v0].z(), m_st.postponed_faces);
        if (removed == 0) // nothing to remove here: escalate this spot anyway
          for (u32 v : {v0, v1, v2}) m_pretreat[v] = static_cast<std::uint8_t>(std::min(250, m_pretreat[v] + 1));
        if (removed > 0) {
          if (m_faces[fid].alive) {
            m_faces[fid].level = 2;
            m_heap.push({m_faces[fid].key, fid, m_faces[fid].gen});
          }
          return;
        }
      }
    }
    if (comp.size() <= 8 * static_cast<std::size_t>(m_prm.star_fill_max_faces)) {
      if (star_fill(comp)) return; // our own fill first, the optional filler last
      if (filler_fill(comp)) return;
    }
    if (m_region_side != 0) { // left to the seam (like a deferred face, without the final rounds)
      m_region_stalled.push_back({fid, m_faces[fid].gen});
      return;
    }
    if (!m_final) {
      // Defer: the face stays in the front (an obstacle the others respect) but leaves the heap;
      // the front closes around it and leaves a small cavity, filled at the end.
      ++m_st.deferred_faces;
      return;
    }
    stalled(fid, "every relaxation level, retreat, star fill and cavity filler refused");
  }

  // After the heap ran empty: the deferred faces and the front closed around them form small
  // closed cavities; each is filled as a star or by the cavity filler, else the mesher fails.
  // Returns true when the front is empty.
  bool fill_remaining(bool final_round) {
    m_final = final_round;
    if (!final_round) {
      // Non-final round: a cavity that is not a star is enlarged by 2 rings of tetrahedra and
      // given back to the advancing front (a different starting front, so a different outcome).
      std::vector<std::vector<u32>> comps;
      std::vector<std::uint8_t> seen(m_faces.size(), 0);
      for (u32 f = 0; f < m_faces.size(); ++f)
        if (m_faces[f].alive && !seen[f]) {
          comps.push_back(component(f));
          for (u32 g : comps.back()) seen[g] = 1;
        }
      std::vector<u32> verts;
      for (const auto& comp : comps) {
        if (m_trace) std::fprintf(stderr, "trace round cavity of %zu faces (front %zu)\n", comp.size(), m_front_size);
        if (star_fill(comp) || filler_fill(comp)) continue;
        for (u32 f : comp) {
          if (!m_faces[f].alive) continue;
          for (int k = 0; k < 3; ++k) verts.push_back(m_faces[f].v[k]);
          m_faces[f].level = 2; // deferred faces go back to the heap
          m_heap.push({m_faces[f].key, f, m_faces[f].gen});
        }
      }
      std::sort(verts.begin(), verts.end());
      verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
      if (!verts.empty() && retreat_from(verts, 2) > 0) ++m_st.retreats;
      return m_front_size == 0;
    }
    while (m_front_size != 0) {

      u32 fid = 0;
      while (!m_faces[fid].alive) ++fid;
      std::vector<u32> comp = component(fid);
      if (m_trace) std::fprintf(stderr, "trace remaining cavity of %zu faces (front %zu)\n", comp.size(), m_front_size);
      if (star_fill(comp)) continue;
      if (filler_fill(comp)) continue;
      // Not star-shaped: enlarge it by rings of tetrahedra around its vertices (the enlarged
      // cavity often is), up to 4 rings.
      bool filled = false;
      for (int layers = 1; layers <= 4 && !filled; ++layers) {
        std::vector<u32> verts;
        for (u32 f : comp)
          for (int k = 0; k < 3; ++k) verts.push_back(m_faces[f].v[k]);
        std::sort(verts.begin(), verts.end());
        verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
        if (retreat_from(verts, 1) == 0) break;
        ++m_st.retreats;
        u32 g = 0;
        while (!m_faces[g].alive) ++g;
        const std::vector<u32> bigger = component(g);
        if (m_trace) std::fprintf(stderr, "trace   enlarged to %zu faces\n", bigger.size());
        filled = star_fill(bigger) || filler_fill(bigger);
        if (!filled) comp = bigger;
      }
      if (filled) continue;
      ++m_st.unfilled_cavities;
      std::ostringstream why;
      why << "a cavity of " << comp.size() << " faces left around deferred faces is neither star-shaped nor filled by the cavity filler";
      stalled(fid, why.str().c_str());
    }
    return true;
  }

public:
  void mesh_front() {
    for (int round = 0; round < 4; ++round) {
      advance();
      if (m_front_size == 0) return;
      if (fill_remaining(false) && m_front_size == 0) return;
    }
    advance();
    if (m_front_size != 0) fill_remaining(true);
    if (m_front_size != 0) throw Algorithm_failure("advancing_front_mesh: internal error, front not empty");
  }

  void advance() {
    std::size_t steps = 0;
    while (!m_heap.empty()) {
      const Heap_entry e = m_heap.top();
      m_heap.pop();
      Front_face& f = m_faces[e.face];
      if (!f.alive || f.gen != e.gen) continue;
      if (++steps > 1000000 + 20 * (tets.size() + m_faces.size())) stalled(e.face, "step limit");
      // In a region, a face with a vertex outside the half-space is left to the seam (it stays in
      // the front, an obstacle like any other, but leaves the heap).
      if (m_region_side != 0 && !(in_region(pts[f.v[0]]) && in_region(pts[f.v[1]]) && in_region(pts[f.v[2]]))) {
        ++m_st.region_left_outside;
        continue;
      }
      const int level = f.level;
      m_region_deferred = 0;
      if (try_face(e.face, level)) continue;
      if (m_region_deferred) {
        ++(m_region_deferred == 1 ? m_st.region_left_candidate : m_st.region_left_margin);
        continue;
      }
      if (level < max_level) {
        Front_face& f = m_faces[e.face]; // try_face may have grown m_faces
        f.level = static_cast<std::uint8_t>(level + 1);
        ++m_st.postponed_faces;
        m_heap.push({f.key * static_cast<float>(std::pow(4.0, level + 1)), e.face, f.gen});
        continue;
      }
      if (m_region_side != 0 && m_region_round == 0) { // a stall in a region, first round: no retreat, no fill
        m_region_stalled.push_back({e.face, m_faces[e.face].gen});
        continue;
      }
      handle_stall(e.face);
    }
  }

  // Phase 1 of a region: advance; the faces that stalled (failed every level) are left in the
  // front, out of the heap. With Aft_parameters::region_stalls, once the heap is empty, they go back
  // to it at level 0 and the region advances again, now handling a stall as the serial path does
  // (handle_stall: star fill, retreat; restricted to the region, no cavity filler). Measured at
  // 1.36 M (session 12): handling a stall as it happens cost the regions 246 retreats (77 K
  // tetrahedra removed) against the seam's 55; at the end most stalled faces bound small closed
  // cavities, filled as stars (378 star fills, 83 retreats), and the seam's CPU fell 1.17 -> 0.32 s.
  // The faces still stalled after that are left to the seam.
  void region_advance() {
    m_region_round = 0;
    advance();
    if (m_region_stalls) {
      std::vector<std::pair<u32, u32>> again;
      again.swap(m_region_stalled);
      for (const auto& [f, gen] : again)
        if (m_faces[f].alive && m_faces[f].gen == gen && m_faces[f].level == max_level) {
          m_faces[f].level = 0;
          m_heap.push({m_faces[f].key, f, gen});
        }
      m_region_round = 1;
      advance();
    }
    std::sort(m_region_stalled.begin(), m_region_stalled.end());
    m_region_stalled.erase(std::unique(m_region_stalled.begin(), m_region_stalled.end()), m_region_stalled.end());
    for (const auto& [f, gen] : m_region_stalled) m_st.region_left_stalled += m_faces[f].alive && m_faces[f].gen == gen;
  }
  // Phase 1 restriction (see m_region_side).
  void set_region(int axis, int side, double limit, double margin) {
    m_region_stalls = m_prm.region_stalls;
    m_region_axis = axis;
    m_region_side = side;
    m_region_limit = limit;
    m_region_margin = margin;
  }
  std::size_t front_size() const { return m_front_size; }

  // The merge of the two-region path: this (fresh) mesher takes the boundary points, then A's new
  // points, then B's (renumbered after A's), A's tetrahedra then B's, and as its front the faces
  // bounding the unmeshed part of the union:
  //  - A's or B's own faces (a face with a new point, or a new face on boundary points);
  //  - an input face only when both left it in their front (one that A consumed has every vertex on
  //    A's side, and B still holds it as an untouched input face: dropped, and vice versa).
  // Everything in id order of A, then of B: deterministic.
  void init_merged(const Mesher& A, const Mesher& B, const std::vector<Point_3>& boundary_points, std::size_t n_boundary_faces,
                   double mean_edge) {
    init_grids(boundary_points, mean_edge);
    // Session 13: the union's arrays reserved at once, with room for the seam's work (an eighth
    // more: the seam makes 2-6 % of the tetrahedra); at 1.36 M the merge's pushes with their regrowth
    // were most of its 0.24 s serial wall, and an exact reserve made the seam's first push copy it all.
    std::size_t n_points = A.pts.size() + B.pts.size() - boundary_points.size();
    n_points += n_points / 8 + 1024;
    pts.reserve(n_points);
    m_vfaces.reserve_points(n_points);
    m_vhead.reserve(n_points);
    m_pretreat.reserve(n_points);
    for (const Point_3& p : boundary_points) add_point(p);
    n_boundary_points = boundary_points.size();
    const u32 nb = static_cast<u32>(n_boundary_points);
    for (std::size_t i = nb; i < A.pts.size(); ++i) add_point(A.pts[i]);
    const u32 b_offset = static_cast<u32>(A.pts.size()) - nb;
    for (std::size_t i = nb; i < B.pts.size(); ++i) add_point(B.pts[i]);
    auto b_index = [&](u32 v) { return v < nb ? v : v + b_offset; };
    {
      std::size_t alive = 0; // the union's tetrahedra
      for (const Mesher* M : {&A, &B}) alive += static_cast<std::size_t>(std::count(M->talive.begin(), M->talive.end(), std::uint8_t(1)));
      alive += alive / 8 + 1024;
      tets.reserve(tets.size() + alive);
      talive.reserve(talive.size() + alive);
      m_tnext.reserve(m_tnext.size() + alive);
    }
    for (std::size_t t = 0; t < A.tets.size(); ++t)
      if (A.talive[t]) add_tet(A.tets[t][0], A.tets[t][1], A.tets[t][2], A.tets[t][3]);
    for (std::size_t t = 0; t < B.tets.size(); ++t)
      if (B.talive[t])
        add_tet(b_index(B.tets[t][0]), b_index(B.tets[t][1]), b_index(B.tets[t][2]), b_index(B.tets[t][3]));
    auto all_in = [](const Mesher& M, const u32* v) {
      return M.in_region(M.pts[v[0]]) && M.in_region(M.pts[v[1]]) && M.in_region(M.pts[v[2]]);
    };
    for (const Front_face& f : A.m_faces) {
      if (!f.alive) continue;
      const bool on_boundary_points = f.v[0] < nb && f.v[1] < nb && f.v[2] < nb;
      if (on_boundary_points && B.find_face(f.v[0], f.v[1], f.v[2]) == none && all_in(B, f.v))
        continue; // an input face B consumed
      add_face(f.v[0], f.v[1], f.v[2], 0);
    }
    for (const Front_face& f : B.m_faces) {
      if (!f.alive) continue;
      const bool on_boundary_points = f.v[0] < nb && f.v[1] < nb && f.v[2] < nb;
      if (on_boundary_points && A.find_face(f.v[0], f.v[1], f.v[2]) != none) continue; // added from A
      if (on_boundary_points && all_in(A, f.v)) continue;                                    // an input face A consumed
      add_face(b_index(f.v[0]), b_index(f.v[1]), b_index(f.v[2]), 0);
    }
    m_retreats_allowed = m_prm.max_retreats > 0 ? static_cast<std::size_t>(m_prm.max_retreats) : 100 + n_boundary_faces / 4;
  }

  void init_grids(const std::vector<Point_3>& boundary_points, double mean_edge) {
    m_h0 = m_prm.size_mm > 0 ? m_prm.size_mm : mean_edge;
    const double cw = std::cos(m_prm.min_wedge_deg * 0.017453292519943295);
    m_cos2_min_wedge = cw * cw;
    Kernel::Iso_cuboid_3 box = CGAL::bounding_box(boundary_points.begin(), boundary_points.end());
    const double pad = 0.01 * std::sqrt(CGAL::squared_distance(box.min(), box.max())) + 1e-9;
    const Point_3 lo(box.xmin() - pad, box.ymin() - pad, box.zmin() - pad);
    const Point_3 hi(box.xmax() + pad, box.ymax() + pad, box.zmax() + pad);
    // Cells relative to the mean boundary edge (Aft_parameters::grid_cell_rel). Session 10 measured
    // cells relative to a finer uniform size instead (at --size 0.37 on the aorta 0.56 mm instead of
    // 1.07 mm): the same mesh, 7 % more CPU; at ~100 K, 1.5 / 2.5 / 3.5 x the edge are within the
    // noise (doc/aft-log.md). The scans' verdicts do not depend on the cells (every entry overlapping
    // a query box is seen, in some order; no verdict depends on the order), so neither does the mesh.
    const std::size_t max_cells = std::max<std::size_t>(4096, 4 * boundary_points.size());
    const double cell = std::max(m_prm.grid_cell_rel * mean_edge, 1e-12);
    m_point_grid.init(lo, hi, cell, 4 * max_cells);
    m_face_grid.init(lo, hi, cell, 4 * max_cells);
  }
  void init(const std::vector<Point_3>& boundary_points, const std::vector<std::array<u32, 3>>& boundary,
            double mean_edge) {
    init_grids(boundary_points, mean_edge);
    for (const Point_3& p : boundary_points) add_point(p);
    n_boundary_points = boundary_points.size();
    // Front = boundary triangles reversed (normals into the domain).
    for (const auto& f : boundary) add_face(f[0], f[2], f[1], 0);
    m_retreats_allowed = m_prm.max_retreats > 0 ? static_cast<std::size_t>(m_prm.max_retreats)
                                                : 100 + boundary.size() / 4;
  }
};

// The two-region path (Aft_parameters::regions = 2; doc/aft.md, session 9).
//
// Split: the plane perpendicular to the longest axis of the boundary's bounding box through the
// median of the boundary points along it (nth_element on a copy: deterministic); the slab around
// it has half-width m = region_margin_rel x the size. Copy A of the mesher may commit only
// tetrahedra with all four vertices at x < split - m, copy B only at x > split + m (x = the axis).
//
// Why A's tetrahedra stay valid beside B's (and vice versa), though A never sees B's work: B's
// tetrahedra, new points and new faces lie at x > split + m, A's at x < split - m, so they are
// disjoint from A's (a closed tetrahedron is the hull of its vertices), and every B item is more
// than 2m from every A item. A's exact tests (face intersection, point inside, wrong closure)
// concern only items that meet A's tetrahedron, which no B item does; the faces B consumed are
// input faces still in A's front, at x > split + m: obstacles A respects and cannot meet. A's
// distance margins (too_close) reach at most `margin` from A's new items, and try_face defers a
// face whose margin is not below 2m, so B's items could not have changed A's verdicts either: A
// decides as it would against the union's front. The union of A's and B's tetrahedra is then a
// set of positive, non-overlapping tetrahedra inside the domain, and the faces bounding its
// unmeshed rest (Mesher::init_merged) are a valid front for the serial mesher, which finishes the
// seam with every strategy (retreats into A's and B's tetrahedra included). The final
// verify_tiling checks the result exactly anyway.
//
// Determinism: A and B share nothing mutable (each has its own statistics, summed afterwards) and
// read the same const parameters, so their results do not depend on the thread count or timing;
// the merge numbers A's items before B's.
void mesh_two_regions(Mesher& merged, const std::vector<Point_3>& bpts, const std::vector<std::array<u32, 3>>& bfaces,
                      double mean_edge, const Aft_parameters& prm, Aft_statistics& st) {
  Stopwatch clock;
  int axis = 0;
  double split = 0;
  internal::region_plane(bpts, axis, split);
  double total_volume = 0;
  if (prm.region_split_rule == Region_split::volume_median) split = internal::volume_median_split(bpts, bfaces, axis, &total_volume);
  else {
    double top = -std::numeric_limits<double>::infinity();
    for (const Point_3& p : bpts) top = std::max(top, p[axis]);
    total_volume = internal::volume_below(bpts, bfaces, axis, top);
  }
  st.region_split_axis = axis;
  st.region_split = split;
  st.region_volume_below = total_volume > 0 ? internal::volume_below(bpts, bfaces, axis, split) / total_volume : 0;
  st.seconds_region_plane = clock.seconds();
  double h = prm.size_mm > 0 ? prm.size_mm : mean_edge;
  if (prm.size_field) {
    h = 0;
    for (const Point_3& p : bpts) {
      const double v = prm.size_field(p);
      if (v > 0 && std::isfinite(v)) h = std::max(h, v);
    }
    if (!(h > 0)) h = mean_edge; // the mesher itself reports the bad size
  }
  const double m = prm.region_margin_rel * h;
  Aft_statistics sa, sb;
  auto pa = std::make_unique<Mesher>(prm, sa), pb = std::make_unique<Mesher>(prm, sb);
  Mesher &A = *pa, &B = *pb;
  auto run = [&](Mesher& M, int side, double& cpu) {
    const double c0 = thread_cpu_seconds();
    M.init(bpts, bfaces, mean_edge);
    M.set_region(axis, side, split + side * m, m);
    M.region_advance();
    cpu = thread_cpu_seconds() - c0;
  };
  st.threads_used = internal::run_side_by_side(prm, [&] { run(A, -1, st.cpu_seconds_region_below); },
                                               [&] { run(B, +1, st.cpu_seconds_region_above); }, st.cpu_seconds_other_threads);
  st.seconds_regions = clock.seconds();
  clock.restart();
  merged.init_merged(A, B, bpts, bfaces.size(), mean_edge);
  st.seconds_merge = clock.seconds();
  const std::size_t n_region = merged.tets.size();
  st.seam_front_faces = merged.front_size();
  for (const Aft_statistics* r : {&sa, &sb}) {
    internal::add_counts(st, *r);
    st.region_retreats += r->retreats;
    st.region_star_fills += r->star_fills;
  }
  // The seam on this thread; meanwhile the other thread frees the regions' meshers (at 1.36 M
  // ~0.3 s of serial wall before, session 12: the free lists and the page faults of their heaps).
  double cpu_free = 0;
  internal::run_side_by_side(prm, [&] { pa.reset(); pb.reset(); },
                             [&] {
                               const Cpu_stopwatch seam_cpu;
                               merged.mesh_front();
                               st.cpu_seconds_seam_rest = seam_cpu.seconds();
                             },
                             cpu_free);
  st.cpu_seconds_other_threads += cpu_free;
  std::size_t region_alive = 0, alive = 0;
  for (std::size_t t = 0; t < merged.tets.size(); ++t)
    if (merged.talive[t]) {
      ++alive;
      if (t < n_region) ++region_alive;
    }
  st.region_tetrahedra = region_alive;
  st.seam_tetrahedra = alive - region_alive;
  st.seconds_seam = clock.seconds();
}

} // namespace

namespace internal {
void region_plane(const std::vector<Point_3>& points, int& axis, double& split) {
  axis = 0;
  split = 0;
  if (points.empty()) return;
  const Kernel::Iso_cuboid_3 box = CGAL::bounding_box(points.begin(), points.end());
  for (int k = 1; k < 3; ++k)
    if (box.max()[k] - box.min()[k] > box.max()[axis] - box.min()[axis]) axis = k;
  std::vector<double> xs;
  xs.reserve(points.size());
  for (const Point_3& p : points) xs.push_back(p[axis]);
  const std::size_t mid = xs.size() / 2;
  std::nth_element(xs.begin(), xs.begin() + static_cast<std::ptrdiff_t>(mid), xs.end());
  split = xs[mid];
}

double volume_below(const std::vector<Point_3>& points, const std::vector<std::array<u32, 3>>& faces, int axis,
                    double s) {
  if (faces.empty()) return 0;
  // The cones' apex O: on the plane, near the surface (its other coordinates the first point's).
  double O[3] = {points[faces[0][0]].x(), points[faces[0][0]].y(), points[faces[0][0]].z()};
  O[axis] = s;
  double v = 0;
  for (const auto& f : faces) {
    double P[3][3], d[3];
    int below = 0;
    for (int i = 0; i < 3; ++i) {
      const Point_3& p = points[f[i]];
      for (int k = 0; k < 3; ++k) P[i][k] = p[k] - O[k];
      d[i] = P[i][axis]; // signed distance to the plane
      below += d[i] <= 0;
    }
    if (below == 0) continue;
    // The triangle's part on the side x <= s: its corners there and the crossings of its edges.
    double Q[4][3];
    int n = 0;
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3;
      if (d[i] <= 0) {
        for (int k = 0; k < 3; ++k) Q[n][k] = P[i][k];
        ++n;
      }
      if ((d[i] < 0 && d[j] > 0) || (d[i] > 0 && d[j] < 0)) {
        const double t = d[i] / (d[i] - d[j]);
        for (int k = 0; k < 3; ++k) Q[n][k] = P[i][k] + t * (P[j][k] - P[i][k]);
        Q[n][axis] = 0; // on the plane exactly
        ++n;
      }
    }
    // Fan from Q[0]: the cones over its triangles from O (the origin of the shifted coordinates).
    for (int i = 1; i + 1 < n; ++i) {
      const double *a = Q[0], *b = Q[i], *c = Q[i + 1];
      v += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
    }
  }
  return v / 6;
}

double volume_median_split(const std::vector<Point_3>& points, const std::vector<std::array<u32, 3>>& faces, int axis,
                           double* total_volume) {
  if (faces.empty()) throw Invalid_input("advancing_front_mesh: the volume-median plane needs a surface (no faces)");
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& f : faces)
    for (const u32 i : f) {
      lo = std::min(lo, points[i][axis]);
      hi = std::max(hi, points[i][axis]);
    }
  const double total = volume_below(points, faces, axis, hi);
  if (!(total > 0) || !std::isfinite(total) || !(hi > lo)) {
    std::ostringstream m;
    m << "advancing_front_mesh: the volume-median plane (region_split_rule volume_median) needs a positive enclosed "
         "volume; the surface encloses "
      << total << " (open, inward oriented or flat?)";
    throw Invalid_input(m.str());
  }
  if (total_volume) *total_volume = total;
  // volume_below is nondecreasing: keep volume_below(lo) < total / 2 <= volume_below(hi).
  const double width = volume_median_tolerance_rel * (hi - lo);
  for (int it = 0; it < 100 && hi - lo > width; ++it) {
    const double mid = lo + (hi - lo) / 2;
    if (2 * volume_below(points, faces, axis, mid) < total) lo = mid;
    else hi = mid;
  }
  return lo + (hi - lo) / 2;
}

int run_side_by_side(const Aft_parameters& parameters, const std::function<void()>& first,
                     const std::function<void()>& second, double& cpu_first) {
  cpu_first = 0;
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const int threads = parameters.threads > 0 ? parameters.threads : static_cast<int>(std::min(2u, hw));
  if (threads < 2) {
    first();
    second();
    return 1;
  }
  std::exception_ptr error_first, error_second;
  std::thread worker([&] {
    try {
      const double c0 = thread_cpu_seconds();
      first();
      cpu_first = thread_cpu_seconds() - c0;
    } catch (...) {
      error_first = std::current_exception();
    }
  });
  try {
    second();
  } catch (...) {
    error_second = std::current_exception();
  }
  worker.join();
  if (error_first) std::rethrow_exception(error_first);
  if (error_second) std::rethrow_exception(error_second);
  return 2;
}
} // namespace internal

std::vector<double> dihedral_angles_deg(const volume::Volume_mesh& mesh) {
  std::vector<double> out;
  out.reserve(6 * mesh.tetrahedra.size());
  for (const auto& t : mesh.tetrahedra) {
    const auto& a = mesh.points[t[0]];
    const auto& b = mesh.points[t[1]];
    const auto& c = mesh.points[t[2]];
    const auto& d = mesh.points[t[3]];
    const auto angles = internal::dihedrals(Point_3(a[0], a[1], a[2]), Point_3(b[0], b[1], b[2]),
                                            Point_3(c[0], c[1], c[2]), Point_3(d[0], d[1], d[2]));
    out.insert(out.end(), angles.begin(), angles.end());
  }
  return out;
}

namespace {
void check_parameters(const Aft_parameters& p) {
  auto bad = [](const std::string& what) { throw Invalid_input("advancing_front_mesh: " + what); };
  if (!(p.size_mm >= 0) || !std::isfinite(p.size_mm)) bad("size_mm must be >= 0 (0 = mean boundary edge length)");
  if (!(p.min_size_rel > 0) || !(p.max_size_rel >= p.min_size_rel)) bad("need 0 < min_size_rel <= max_size_rel");
  if (!(p.degenerate_altitude_rel >= 0 && p.degenerate_altitude_rel < 1)) bad("degenerate_altitude_rel must be in [0, 1)");
  if (!(p.degenerate_min_elevation >= 0 && p.degenerate_min_elevation < 1)) bad("degenerate_min_elevation must be in [0, 1)");
  if (!(p.min_wedge_deg >= 0 && p.min_wedge_deg < 30)) bad("min_wedge_deg must be in [0, 30) degrees");
  for (int l = 0; l < 4; ++l) {
    if (!(p.min_quality[l] > 0 && p.min_quality[l] < 1)) bad("min_quality must be in (0, 1)");
    if (!(p.search_radius_rel[l] > 0)) bad("search_radius_rel must be > 0");
    if (!(p.margin_rel[l] >= 0 && p.margin_rel[l] < 1)) bad("margin_rel must be in [0, 1)");
  }
  if (!(p.new_point_factor > 0)) bad("new_point_factor must be > 0");
  if (p.improve_passes < 0) bad("improve_passes must be >= 0");
  if (!(p.improve_repair_below_deg >= 0 && p.improve_repair_below_deg < 90))
    bad("improve_repair_below_deg must be in [0, 90) degrees");
  if (p.regions != 1 && p.regions != 2) bad("regions must be 1 (serial) or 2 (two regions, then the seam)");
  if (!(p.region_margin_rel > 0) || !std::isfinite(p.region_margin_rel)) bad("region_margin_rel must be > 0");
  if (p.threads < 0) bad("threads must be >= 0 (0 = automatic)");
  if (p.improve_pieces < 0 || p.improve_pieces == 1 || p.improve_pieces > 250)
    bad("improve_pieces must be 0 (the two sides of the regions' plane) or in 2..250");
  if (!(p.grid_cell_rel > 0) || !std::isfinite(p.grid_cell_rel)) bad("grid_cell_rel must be > 0");
}
} // namespace

volume::Volume_mesh advancing_front_mesh(const Surface_mesh& surface, const Aft_parameters& parameters,
                                         Aft_statistics* statistics, Logger& logger) {
  namespace PMP = CGAL::Polygon_mesh_processing;
  Stopwatch total;
  check_parameters(parameters);
  Aft_statistics local_stats;
  Aft_statistics& st = statistics ? *statistics : local_stats;
  st = Aft_statistics{};

  if (surface.number_of_faces() < 4) throw Invalid_input("advancing_front_mesh: the surface has fewer than 4 faces");
  if (!CGAL::is_triangle_mesh(surface)) throw Invalid_input("advancing_front_mesh: the surface is not a triangle mesh");
  if (!CGAL::is_closed(surface)) throw Invalid_input("advancing_front_mesh: the surface is not closed (it has border edges)");
  // Points and faces in index order (the boundary faces of the result keep the input order).
  std::vector<Point_3> bpts;
  std::vector<u32> vmap(surface.num_vertices(), none);
  for (auto v : surface.vertices()) {
    const Point_3& p = surface.point(v);
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z()))
      throw Invalid_input("advancing_front_mesh: the surface has a non-finite point");
    vmap[v.idx()] = static_cast<u32>(bpts.size());
    bpts.push_back(p);
  }
  std::vector<std::array<u32, 3>> bfaces;
  std::vector<int> blabels;
  auto [labels, has_labels] = surface.property_map<Surface_mesh::Face_index, int>(face_label_property);
  double edge_sum = 0;
  std::size_t edge_count = 0;
  for (auto f : surface.faces()) {
    std::array<u32, 3> t{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(surface.halfedge(f), surface)) t[k++] = vmap[v.idx()];
    if (CGAL::collinear(bpts[t[0]], bpts[t[1]], bpts[t[2]]))
      throw Invalid_input("advancing_front_mesh: the surface has a degenerate (zero-area) face");
    bfaces.push_back(t);
    blabels.push_back(has_labels ? labels[f] : wall_label);
  }
  for (auto e : surface.edges()) {
    edge_sum += std::sqrt(CGAL::squared_distance(surface.point(surface.source(surface.halfedge(e))),
                                                 surface.point(surface.target(surface.halfedge(e)))));
    ++edge_count;
  }
  const double mean_edge = edge_sum / static_cast<double>(edge_count);
  {
    // Combinatorial closedness on our own face list: every directed edge matched by its reverse once.
    std::vector<std::pair<std::uint64_t, int>> edges;
    edges.reserve(3 * bfaces.size());
    for (const auto& t : bfaces)
      for (int k = 0; k < 3; ++k) {
        const u32 a = t[k], b = t[(k + 1) % 3];
        edges.push_back({(static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b), a < b ? 1 : -1});
      }
    std::sort(edges.begin(), edges.end());
    for (std::size_t i = 0; i < edges.size(); i += 2)
      if (i + 1 >= edges.size() || edges[i].first != edges[i + 1].first || edges[i].second + edges[i + 1].second != 0 ||
          (i + 2 < edges.size() && edges[i + 2].first == edges[i].first))
        throw Invalid_input("advancing_front_mesh: the surface is not a closed, consistently oriented 2-manifold "
                            "(an edge is not shared by exactly two faces traversing it in opposite directions)");
  }
  // Enclosed volume (signed): must be positive (outward orientation).
  double volume6 = 0;
  for (const auto& t : bfaces)
    volume6 += CGAL::determinant(bpts[t[0]] - CGAL::ORIGIN, bpts[t[1]] - CGAL::ORIGIN, bpts[t[2]] - CGAL::ORIGIN);
  if (!(volume6 > 0))
    throw Invalid_input("advancing_front_mesh: the surface encloses a non-positive volume (inward oriented?)");
  if (parameters.check_input && PMP::does_self_intersect(surface))
    throw Invalid_input("advancing_front_mesh: the surface self-intersects (exact test)");

  st.mean_boundary_edge_mm = mean_edge;
  st.seconds_input_check = total.seconds();
  logger.verbose("aft: " + std::to_string(bfaces.size()) + " boundary faces, mean edge " + std::to_string(mean_edge) + " mm");
  Stopwatch phase;
  Mesher mesher(parameters, st);
  if (parameters.regions == 1) {
    mesher.init(bpts, bfaces, mean_edge);
    mesher.mesh_front();
  } else {
    mesh_two_regions(mesher, bpts, bfaces, mean_edge, parameters, st);
  }
  st.seconds_front = phase.seconds();
  phase.restart();

  // Compact: alive tetrahedra, used points (boundary points first, in input order).
  std::vector<Tet> tets;
  tets.reserve(mesher.tets.size());
  for (std::size_t t = 0; t < mesher.tets.size(); ++t)
    if (mesher.talive[t]) tets.push_back(mesher.tets[t]);
  std::vector<std::uint8_t> movable;
  {
    std::vector<u32> remap(mesher.pts.size(), none);
    for (u32 i = 0; i < mesher.n_boundary_points; ++i) remap[i] = i;
    u32 next = static_cast<u32>(mesher.n_boundary_points);
    std::vector<Point_3> used(mesher.pts.begin(), mesher.pts.begin() + mesher.n_boundary_points);
    for (const Tet& t : tets)
      for (u32 v : t)
        if (remap[v] == none) {
          remap[v] = next++;
          used.push_back(mesher.pts[v]);
        }
    for (Tet& t : tets)
      for (u32& v : t) v = remap[v];
    mesher.pts.swap(used);
    movable.assign(mesher.pts.size(), 1);
    std::fill(movable.begin(), movable.begin() + mesher.n_boundary_points, 0);
  }
  st.seconds_compact = phase.seconds();
  // The post-condition runs once, on the final mesh (the improvement only makes exact-positive
  // replacements of tetrahedra with the same outer faces; a failure names both steps).
  phase.restart();
  if (parameters.improve_passes > 0) {
    st.min_dihedral_before_improve_deg =
        parameters.regions == 2 ? internal::improve_tetrahedra_by_regions(mesher.pts, tets, movable, parameters, st)
                                : internal::improve_tetrahedra(mesher.pts, tets, movable, parameters, st);
  } else {
    double mn = 180;
    for (const Tet& t : tets)
      mn = std::min(mn, min_dihedral_deg(mesher.pts[t[0]], mesher.pts[t[1]], mesher.pts[t[2]], mesher.pts[t[3]]));
    st.min_dihedral_before_improve_deg = mn;
  }
  st.seconds_improve = phase.seconds();
  phase.restart();
  // With two regions the post-condition and the dihedral range below run as two halves at once
  // (the same answers; session 11).
  const Aft_parameters* side_by_side = parameters.regions == 2 ? &parameters : nullptr;
  const std::string problem = internal::verify_tiling(mesher.pts, tets, bfaces, side_by_side, &st.cpu_seconds_other_threads);
  st.seconds_verify = phase.seconds();
  phase.restart();
  if (!problem.empty())
    throw Algorithm_failure("advancing_front_mesh: the front and the quality improvement produced an invalid mesh: " +
                            problem);

  volume::Volume_mesh out;
  out.points.reserve(mesher.pts.size());
  for (const Point_3& p : mesher.pts) out.points.push_back({p.x(), p.y(), p.z()});
  out.tetrahedra = std::move(tets);
  out.boundary_faces = std::move(bfaces);
  out.boundary_labels = std::move(blabels);

  st.tetrahedra = out.tetrahedra.size();
  st.points = out.points.size();
  st.interior_points = out.points.size() - mesher.n_boundary_points;
  st.boundary_faces = out.boundary_faces.size();
  auto range = [&](std::size_t t0, std::size_t t1, double& mn, double& mx) {
    mn = 180;
    mx = 0;
    for (std::size_t i = t0; i < t1; ++i) {
      const auto& t = out.tetrahedra[i];
      double a, b;
      internal::dihedral_min_max(mesher.pts[t[0]], mesher.pts[t[1]], mesher.pts[t[2]], mesher.pts[t[3]], a, b);
      mn = std::min(mn, a);
      mx = std::max(mx, b);
    }
  };
  const std::size_t nt = out.tetrahedra.size();
  double mn = 180, mx = 0;
  if (side_by_side) {
    double mn2 = 180, mx2 = 0, cpu = 0;
    internal::run_side_by_side(parameters, [&] { range(0, nt / 2, mn, mx); }, [&] { range(nt / 2, nt, mn2, mx2); }, cpu);
    st.cpu_seconds_other_threads += cpu;
    mn = std::min(mn, mn2);
    mx = std::max(mx, mx2);
  } else {
    range(0, nt, mn, mx);
  }
  st.min_dihedral_deg = mn;
  st.max_dihedral_deg = mx;
  st.seconds_output = phase.seconds();
  st.seconds_total = total.seconds();
  logger.verbose("aft: " + st.summary());
  return out;
}

} // namespace cgal_vasc::aft

/// \file improve_surface.h
/// \brief Surface mesh improvement of Cebral & Loehner 2001, section 3.5 (Figures 7 and 8): edge
/// collapse of distorted and small elements, diagonal swapping, guarded by non-mutating predicates
/// on the would-be configuration (link condition, exact inversion, normal turn), and element
/// (centroid) smoothing.
///
/// Normal guard: every face keeps a reference normal, its normal when the stage started; an
/// operation is refused when any would-be triangle's normal is more than `max_normal_turn_degrees`
/// from the reference normal of the face it replaces (a swapped pair must stay within the
/// tolerance of both references). The bound therefore holds for the whole stage, not only per
/// operation: after improve_surface() every face's normal is within the tolerance of the normal
/// that face index had before.
///
/// Labels: a collapse or swap never touches an edge between two labels, never merges two
/// constrained vertices (border, rim, junction: see smooth/vertex_constraints.h), collapses onto
/// the constrained end when there is one, and never changes a face's label.
#pragma once

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/improve/normal_guards.h>
#include <cgal_vasc/smooth/vertex_constraints.h>

#include <CGAL/boost/graph/Euler_operations.h>
#include <CGAL/boost/graph/helpers.h>
#include <CGAL/boost/graph/iterator.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace cgal_vasc::improve {

/// \brief Why a collapse was done or refused.
enum class Collapse_result : std::uint8_t {
  collapsed,
  vanished,        ///< the marked edge no longer exists (an earlier collapse removed it)
  not_needed,      ///< the edge is no longer short (an earlier operation changed its elements)
  border_edge,     ///< on an open boundary
  label_boundary,  ///< between two labels (a rim edge)
  constrained,     ///< both ends are constrained (border, rim, junction)
  link_condition,  ///< the collapse would make the surface non-manifold
  degenerate,      ///< a would-be triangle is exactly degenerate
  would_invert,    ///< a would-be triangle is inverted (exact sign)
  normal_turn,     ///< a would-be normal turns more than the tolerance (Figure 8a)
  self_intersection ///< a would-be triangle meets another triangle of the surface (exact)
};
inline constexpr int collapse_result_count = 11;
/// \brief Why a swap was done or refused.
enum class Swap_result : std::uint8_t {
  swapped,
  not_better,      ///< the maximum angle of the pair would not decrease
  border_edge,
  label_boundary,
  edge_exists,     ///< the other diagonal is already an edge (the swap would be non-manifold)
  degenerate,
  would_invert,    ///< Figure 8b
  normal_turn,     ///< Figure 8c
  self_intersection ///< a would-be triangle meets another triangle of the surface (exact)
};
inline constexpr int swap_result_count = 9;
/// \brief Why a centroid move was done or refused.
enum class Move_result : std::uint8_t { moved, constrained, degenerate, would_invert, normal_turn, self_intersection };
inline constexpr int move_result_count = 6;

const char* to_string(Collapse_result r);
const char* to_string(Swap_result r);
const char* to_string(Move_result r);

/// \brief Parameters of improve_surface(). Angles in degrees.
struct Improve_parameters {
  /// Edge-length ratio above which an element's shortest edge is marked for collapse (eq. 9;
  /// section 3.5: "typical value 10", an opposite angle of about 5 degrees).
  double edge_ratio_tolerance = 10.0;
  /// An element is "small" (Figure 7b: all three edges marked) when its longest edge is shorter
  /// than this fraction of the mean length of the other edges at its three vertices. The paper gives
  /// no value; 0.25 is this project's choice (doc/improve.md).
  double small_element_ratio = 0.25;
  /// Largest allowed change of an element normal (section 3.5: "changes in the element normal
  /// direction of more than 10 degrees are not allowed"), for collapse, swap and centroid moves.
  double max_normal_turn_degrees = 10.0;
  /// A swap must lower the maximum angle of the pair by at least this (degrees); avoids swapping
  /// back and forth on round-off (project choice).
  double swap_min_gain_degrees = 0.01;
  int collapse_passes = 5;         ///< mark-and-collapse passes (stop early when nothing collapses)
  int swap_passes = 10;            ///< swap sweeps over all edges (stop early when nothing swaps)
  /// Centroid (element) smoothing sweeps after collapse and swap (section 3.5: "in some cases ...
  /// useful"); each move guarded like the other operations. 0 disables.
  int centroid_passes = 1;
  /// Move only along the tangent plane (the part of the centroid displacement perpendicular to
  /// the area-weighted vertex normal). The paper moves to the centroid itself (false), which
  /// shrinks convex parts; tangential is this project's default (doc/improve.md).
  bool centroid_tangential = true;
  /// Refuse an operation whose would-be triangles meet any other triangle of the surface (exact
  /// predicates; candidates from a uniform grid of face boxes). The normal and inversion guards are
  /// local and do not see a triangle of another sheet: without this, improving the smoothed AVM
  /// threshold tree made self-intersections (doc/improve.md). Project choice: on by default.
  bool no_self_intersection = true;
  /// Leave removed elements as garbage (indices of the surviving faces unchanged, so that a caller
  /// can compare normals face by face); default false: collect_garbage() at the end.
  bool keep_garbage = false;
};

/// \brief Counts per outcome (index = enum value) and timings.
struct Improve_statistics {
  std::array<std::size_t, collapse_result_count> collapse{};
  std::array<std::size_t, swap_result_count> swap{};
  std::array<std::size_t, move_result_count> move{};
  std::size_t marked_edges = 0, small_elements = 0;
  std::size_t faces_before = 0, faces_after = 0;
  double collapse_seconds = 0, swap_seconds = 0, move_seconds = 0;
  std::size_t collapses() const { return collapse[0]; }
  std::size_t swaps() const { return swap[0]; }
  std::size_t moves() const { return move[0]; }
};

/// \brief Multi-line report of the statistics (for --report).
std::string to_string(const Improve_statistics& statistics);

/// \brief Checks the parameters. \throw Invalid_input naming the bad member.
void check_parameters(const Improve_parameters& parameters);

namespace internal {

template <class Mesh>
Vec3d point_of(const Mesh& mesh, typename boost::graph_traits<Mesh>::vertex_descriptor v) {
  const auto& p = get(CGAL::vertex_point, mesh, v);
  return {CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z())};
}

inline double angle_at(const Vec3d& a, const Vec3d& b, const Vec3d& c) { // angle at a, degrees
  const Vec3d u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double cr0 = u[1] * v[2] - u[2] * v[1], cr1 = u[2] * v[0] - u[0] * v[2], cr2 = u[0] * v[1] - u[1] * v[0];
  const double cr = std::sqrt(cr0 * cr0 + cr1 * cr1 + cr2 * cr2);
  const double dot = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
  return std::atan2(cr, dot) * 180.0 / 3.14159265358979323846;
}

inline double max_angle(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  return std::max({angle_at(a, b, c), angle_at(b, c, a), angle_at(c, a, b)});
}

inline double length(const Vec3d& a, const Vec3d& b) {
  const double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
  return std::sqrt(x * x + y * y + z * z);
}

inline bool is_fixed(smooth::Vertex_kind k) {
  return k == smooth::Vertex_kind::border || k == smooth::Vertex_kind::rim || k == smooth::Vertex_kind::junction;
}

/// Uniform grid of face bounding boxes (cell = the mean edge length): every live face is registered
/// in every cell its current box overlaps (faces are re-registered after they change; stale
/// entries only cost time, the candidates are tested on the current geometry). A face whose box
/// spans more than `max_span` cells on an axis (or whose cell coordinates do not fit) is kept in a
/// list of oversized faces that every query visits; a query box that large visits every
/// registered face. So candidates() never misses a face whose box overlaps the query box.
class Face_grid {
public:
  static constexpr std::int64_t max_span = 64; ///< cells per axis above which a box is "oversized"
  void reset(double cell) {
    m_inv = 1.0 / cell;
    m_cells.clear();
    m_oversized.clear();
    m_is_oversized.clear();
  }
  void insert(std::uint32_t f, const std::array<Vec3d, 3>& t) {
    std::int64_t lo[3], hi[3];
    if (!cell_range(t, lo, hi)) {
      if (f >= m_is_oversized.size())
        m_is_oversized.resize(std::size_t(f) + 1, 0);
      if (!m_is_oversized[f]) {
        m_is_oversized[f] = 1;
        m_oversized.push_back(f);
      }
      return;
    }
    for_cells(lo, hi, [&](std::uint64_t key) { m_cells[key].push_back(f); });
  }
  /// Calls visit(f) once for every face registered in a cell that the box of t overlaps, and for
  /// every oversized face (all registered faces when the box of t is itself oversized).
  template <class Visit>
  void candidates(const std::array<Vec3d, 3>& t, std::vector<std::uint32_t>& stamp, std::uint32_t& generation,
                  Visit&& visit) const {
    if (++generation == 0) {
      std::fill(stamp.begin(), stamp.end(), 0);
      generation = 1;
    }
    auto once = [&](std::uint32_t f) {
      if (f < stamp.size() && stamp[f] != generation) {
        stamp[f] = generation;
        visit(f);
      }
    };
    for (const std::uint32_t f : m_oversized)
      once(f);
    std::int64_t lo[3], hi[3];
    if (!cell_range(t, lo, hi)) {
      for (const auto& cell : m_cells)
        for (const std::uint32_t f : cell.second)
          once(f);
      return;
    }
    for_cells(lo, hi, [&](std::uint64_t key) {
      const auto it = m_cells.find(key);
      if (it != m_cells.end())
        for (const std::uint32_t f : it->second)
          once(f);
    });
  }
  std::size_t oversized_count() const { return m_oversized.size(); }

private:
  /// The cell range of the box of t; false when it spans more than max_span cells on an axis or
  /// its cell coordinates are not finite integers of at most 2^52 in magnitude.
  bool cell_range(const std::array<Vec3d, 3>& t, std::int64_t* lo, std::int64_t* hi) const {
    for (int d = 0; d < 3; ++d) {
      const double a = std::floor(std::min({t[0][d], t[1][d], t[2][d]}) * m_inv);
      const double b = std::floor(std::max({t[0][d], t[1][d], t[2][d]}) * m_inv);
      constexpr double limit = 4503599627370496.0; // 2^52
      if (!(a >= -limit && b <= limit) || b - a > double(max_span))
        return false;
      lo[d] = static_cast<std::int64_t>(a);
      hi[d] = static_cast<std::int64_t>(b);
    }
    return true;
  }
  template <class F>
  static void for_cells(const std::int64_t* lo, const std::int64_t* hi, F&& f) {
    // Coordinates wrap at 2^21 cells: distinct far cells may share a key (extra candidates only).
    for (auto z = lo[2]; z <= hi[2]; ++z)
      for (auto y = lo[1]; y <= hi[1]; ++y)
        for (auto x = lo[0]; x <= hi[0]; ++x)
          f((std::uint64_t(x & 0x1FFFFF) << 42) | (std::uint64_t(y & 0x1FFFFF) << 21) | std::uint64_t(z & 0x1FFFFF));
  }
  double m_inv = 1;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> m_cells;
  std::vector<std::uint32_t> m_oversized;
  std::vector<std::uint8_t> m_is_oversized;
};

/// A would-be triangle: vertex ids and positions.
struct New_triangle {
  std::array<std::size_t, 3> id;
  std::array<Vec3d, 3> p;
};

/// State shared by the operations of one improve_surface() call.
template <class Mesh>
struct Improve_state {
  using VD = typename boost::graph_traits<Mesh>::vertex_descriptor;
  using HD = typename boost::graph_traits<Mesh>::halfedge_descriptor;
  using FD = typename boost::graph_traits<Mesh>::face_descriptor;
  Mesh& mesh;
  std::vector<smooth::Vertex_kind> kind; // by vertex index
  std::vector<int> cap_label;            // by vertex index
  std::vector<int> label;                // by face index
  std::vector<Vec3d> reference;          // by face index
  std::map<int, smooth::Cap_plane> planes;
  double min_cosine;
  bool guard_intersections = false;
  Face_grid grid;
  mutable std::vector<std::uint32_t> stamp;
  mutable std::uint32_t generation = 0;
  explicit Improve_state(Mesh& m, double max_turn_degrees, bool no_self_intersection = false) : mesh(m) {
    const auto c = smooth::classify_vertices(m);
    kind = c.kind;
    cap_label = c.cap_label;
    planes = c.cap_planes;
    label = smooth::face_label_vector(m);
    reference.resize(num_faces(m));
    for (auto f : faces(m))
      reference[f.idx()] = face_normal(f);
    min_cosine = std::cos(max_turn_degrees * 3.14159265358979323846 / 180.0);
    guard_intersections = no_self_intersection;
    if (guard_intersections) {
      double sum = 0;
      std::size_t count = 0;
      for (auto h : halfedges(m))
        if (!is_border(h, m)) {
          sum += length(point_of(m, source(h, m)), point_of(m, target(h, m)));
          ++count;
        }
      grid.reset(count > 0 && sum > 0 ? sum / double(count) : 1.0);
      stamp.assign(m.num_faces(), 0); // face indices, removed ones included
      for (auto f : faces(m))
        register_face(f);
    }
  }
  void register_face(FD f) {
    if (guard_intersections)
      grid.insert(static_cast<std::uint32_t>(f.idx()), face_points(f));
  }
  void register_star(VD v) {
    for (HD h : CGAL::halfedges_around_target(v, mesh))
      if (!is_border(h, mesh))
        register_face(face(h, mesh));
  }
  std::array<std::size_t, 3> face_ids(FD f) const {
    const HD h = halfedge(f, mesh);
    return {std::size_t(source(h, mesh).idx()), std::size_t(target(h, mesh).idx()),
            std::size_t(target(next(h, mesh), mesh).idx())};
  }
  /// True when a would-be triangle meets a triangle of the surface other than those in `replaced`
  /// (which the operation removes or replaces), or another would-be triangle (exact predicates).
  bool would_self_intersect(const std::vector<New_triangle>& news, const std::vector<FD>& replaced) const {
    if (!guard_intersections)
      return false;
    for (std::size_t a = 0; a < news.size(); ++a) {
      const auto& t = news[a];
      bool hit = false;
      grid.candidates(t.p, stamp, generation, [&](std::uint32_t fi) {
        if (hit)
          return;
        const FD f(static_cast<typename FD::size_type>(fi));
        if (mesh.is_removed(f) || std::find(replaced.begin(), replaced.end(), f) != replaced.end())
          return;
        const auto q = face_points(f);
        // Boxes first (exact: min/max of the same doubles).
        for (int d = 0; d < 3; ++d)
          if (std::max({q[0][d], q[1][d], q[2][d]}) < std::min({t.p[0][d], t.p[1][d], t.p[2][d]}) ||
              std::min({q[0][d], q[1][d], q[2][d]}) > std::max({t.p[0][d], t.p[1][d], t.p[2][d]}))
            return;
        hit = triangles_meet(t.p, t.id, q, face_ids(f));
      });
      if (hit)
        return true;
      for (std::size_t b = a + 1; b < news.size(); ++b)
        if (triangles_meet(t.p, t.id, news[b].p, news[b].id))
          return true;
    }
    return false;
  }
  /// The faces incident to one of `moved` (except `removed`) with the vertices of `moved` placed at
  /// `goal` and renamed to moved[0]; `star` receives every face incident to one of `moved`.
  std::vector<New_triangle> new_star(const std::vector<VD>& moved, const Vec3d& goal, const std::vector<FD>& removed,
                                     std::vector<FD>& star) const {
    std::vector<New_triangle> out;
    star.clear();
    for (VD v : moved)
      for (HD h : CGAL::halfedges_around_target(v, mesh)) {
        if (is_border(h, mesh))
          continue;
        const FD f = face(h, mesh);
        if (std::find(star.begin(), star.end(), f) != star.end())
          continue;
        star.push_back(f);
        if (std::find(removed.begin(), removed.end(), f) != removed.end())
          continue;
        const HD fh = halfedge(f, mesh);
        const std::array<VD, 3> vs{source(fh, mesh), target(fh, mesh), target(next(fh, mesh), mesh)};
        New_triangle t;
        for (int k = 0; k < 3; ++k) {
          const bool m = std::find(moved.begin(), moved.end(), vs[k]) != moved.end();
          t.id[k] = m ? std::size_t(moved[0].idx()) : std::size_t(vs[k].idx());
          t.p[k] = m ? goal : point_of(mesh, vs[k]);
        }
        out.push_back(t);
      }
    return out;
  }
  std::array<Vec3d, 3> face_points(FD f) const {
    const HD h = halfedge(f, mesh);
    return {point_of(mesh, source(h, mesh)), point_of(mesh, target(h, mesh)),
            point_of(mesh, target(next(h, mesh), mesh))};
  }
  Vec3d face_normal(FD f) const {
    const auto p = face_points(f);
    return normal_vector(p[0], p[1], p[2]);
  }
  /// Checks every face incident to one of `moved` (except the faces in `removed`) with the
  /// vertices of `moved` placed at `target`.
  Triangle_verdict check_star(const std::vector<VD>& moved, const Vec3d& goal, const std::vector<FD>& removed) const {
    std::vector<FD> seen;
    for (VD v : moved)
      for (HD h : CGAL::halfedges_around_target(v, mesh)) {
        if (is_border(h, mesh))
          continue;
        const FD f = face(h, mesh);
        if (std::find(removed.begin(), removed.end(), f) != removed.end() ||
            std::find(seen.begin(), seen.end(), f) != seen.end())
          continue;
        seen.push_back(f);
        const HD fh = halfedge(f, mesh);
        const std::array<VD, 3> vs{source(fh, mesh), target(fh, mesh), target(next(fh, mesh), mesh)};
        std::array<Vec3d, 3> now, would;
        for (int k = 0; k < 3; ++k) {
          now[k] = point_of(mesh, vs[k]);
          would[k] = std::find(moved.begin(), moved.end(), vs[k]) != moved.end() ? goal : now[k];
        }
        const auto verdict = check_triangle(now[0], now[1], now[2], would[0], would[1], would[2],
                                            reference[f.idx()], min_cosine);
        if (verdict != Triangle_verdict::ok)
          return verdict;
      }
    return Triangle_verdict::ok;
  }
};

template <class Verdict>
Collapse_result collapse_verdict(Verdict v) {
  switch (v) {
  case Triangle_verdict::degenerate: return Collapse_result::degenerate;
  case Triangle_verdict::inverted: return Collapse_result::would_invert;
  case Triangle_verdict::normal_turn: return Collapse_result::normal_turn;
  default: return Collapse_result::collapsed;
  }
}

} // namespace internal

/// \brief Collapses the edge (u, v) if every guard accepts it (section 3.5, Figure 7a). The kept
/// vertex goes to `target` unless an end is constrained, in which case it stays at that end.
/// Cap-interior targets are projected onto the cap plane.
template <class Mesh>
[[nodiscard]] Collapse_result collapse_edge_guarded(internal::Improve_state<Mesh>& s,
                                                    typename boost::graph_traits<Mesh>::vertex_descriptor u,
                                                    typename boost::graph_traits<Mesh>::vertex_descriptor v,
                                                    Vec3d goal) {
  using HD = typename boost::graph_traits<Mesh>::halfedge_descriptor;
  using VD = typename boost::graph_traits<Mesh>::vertex_descriptor;
  using FD = typename boost::graph_traits<Mesh>::face_descriptor;
  Mesh& m = s.mesh;
  if (u == v || m.is_removed(u) || m.is_removed(v))
    return Collapse_result::vanished;
  const auto [h, found] = halfedge(u, v, m); // h: u -> v
  if (!found)
    return Collapse_result::vanished;
  if (is_border_edge(h, m))
    return Collapse_result::border_edge;
  const FD f1 = face(h, m), f2 = face(opposite(h, m), m);
  if (s.label[f1.idx()] != s.label[f2.idx()])
    return Collapse_result::label_boundary;
  const auto ku = s.kind[u.idx()], kv = s.kind[v.idx()];
  const bool fu = internal::is_fixed(ku), fv = internal::is_fixed(kv);
  if (fu && fv)
    return Collapse_result::constrained;
  if (fu)
    goal = internal::point_of(m, u);
  else if (fv)
    goal = internal::point_of(m, v);
  else if (ku == smooth::Vertex_kind::cap_interior) {
    const auto& pl = s.planes.at(s.cap_label[u.idx()]);
    const double t = (goal[0] - pl.point[0]) * pl.normal[0] + (goal[1] - pl.point[1]) * pl.normal[1] +
                     (goal[2] - pl.point[2]) * pl.normal[2];
    for (int d = 0; d < 3; ++d)
      goal[d] -= t * pl.normal[d];
  }
  if (!CGAL::Euler::does_satisfy_link_condition(edge(h, m), m))
    return Collapse_result::link_condition;
  const auto verdict = s.check_star(std::vector<VD>{u, v}, goal, std::vector<FD>{f1, f2});
  if (verdict != Triangle_verdict::ok)
    return internal::collapse_verdict(verdict);
  if (s.guard_intersections) {
    std::vector<FD> star;
    const auto news = s.new_star(std::vector<VD>{u, v}, goal, std::vector<FD>{f1, f2}, star);
    if (s.would_self_intersect(news, star))
      return Collapse_result::self_intersection;
  }
  // Do it: keep the constrained end (its kind and index), else v.
  const auto merged_kind = fu ? ku : kv;
  const HD e = halfedge(edge(h, m), m);
  const VD kept = CGAL::Euler::collapse_edge(edge(e, m), m);
  s.kind[kept.idx()] = merged_kind;
  s.cap_label[kept.idx()] = fu ? s.cap_label[u.idx()] : s.cap_label[v.idx()];
  using Point = typename boost::property_traits<typename boost::property_map<Mesh, CGAL::vertex_point_t>::type>::value_type;
  put(get(CGAL::vertex_point, m), kept, Point(goal[0], goal[1], goal[2]));
  s.register_star(kept);
  return Collapse_result::collapsed;
}

/// \brief Swaps the diagonal of the two faces at edge (u, v) if the maximum angle of the pair
/// decreases and every guard accepts it (section 3.5, Figures 7c, 8b, 8c).
template <class Mesh>
[[nodiscard]] Swap_result swap_edge_guarded(internal::Improve_state<Mesh>& s,
                                            typename boost::graph_traits<Mesh>::halfedge_descriptor h,
                                            double min_gain_degrees) {
  using internal::point_of;
  Mesh& m = s.mesh;
  if (is_border_edge(h, m))
    return Swap_result::border_edge;
  const auto f1 = face(h, m), f2 = face(opposite(h, m), m);
  if (s.label[f1.idx()] != s.label[f2.idx()])
    return Swap_result::label_boundary;
  // f1 = (a, b, c) with h: a -> b, f2 = (b, a, d).
  const auto va = source(h, m), vb = target(h, m), vc = target(next(h, m), m),
             vd = target(next(opposite(h, m), m), m);
  const Vec3d a = point_of(m, va), b = point_of(m, vb), c = point_of(m, vc), d = point_of(m, vd);
  const double before = std::max(internal::max_angle(a, b, c), internal::max_angle(b, a, d));
  // After: (c, a, d) and (d, b, c) (the orientation of the flipped pair).
  const double after = std::max(internal::max_angle(c, a, d), internal::max_angle(d, b, c));
  if (!(after < before - min_gain_degrees))
    return Swap_result::not_better;
  if (halfedge(vc, vd, m).second)
    return Swap_result::edge_exists;
  if (is_degenerate(c, a, d) || is_degenerate(d, b, c))
    return Swap_result::degenerate;
  for (const auto& t : {std::array<Vec3d, 3>{c, a, d}, std::array<Vec3d, 3>{d, b, c}}) {
    if (normal_dot_sign(a, b, c, t[0], t[1], t[2]) != CGAL::POSITIVE ||
        normal_dot_sign(b, a, d, t[0], t[1], t[2]) != CGAL::POSITIVE)
      return Swap_result::would_invert;
    const Vec3d n = normal_vector(t[0], t[1], t[2]);
    if (cosine(n, s.reference[f1.idx()]) < s.min_cosine || cosine(n, s.reference[f2.idx()]) < s.min_cosine)
      return Swap_result::normal_turn;
  }
  if (s.guard_intersections) {
    using internal::New_triangle;
    const std::vector<New_triangle> news{
        New_triangle{{std::size_t(vc.idx()), std::size_t(va.idx()), std::size_t(vd.idx())}, {c, a, d}},
        New_triangle{{std::size_t(vd.idx()), std::size_t(vb.idx()), std::size_t(vc.idx())}, {d, b, c}}};
    if (s.would_self_intersect(news, {f1, f2}))
      return Swap_result::self_intersection;
  }
  CGAL::Euler::flip_edge(h, m);
  s.register_face(f1);
  s.register_face(f2);
  // Both faces keep their index and label; each must now satisfy both references, so keep the
  // references as they are (the test above checked each new face against both).
  return Swap_result::swapped;
}

/// \brief Moves `v` to the area centroid of the polygon formed by its surrounding triangles
/// (section 3.5, Figure 7d) if every guard accepts it. Cap-interior vertices: projected onto the
/// cap plane; border, rim and junction vertices do not move.
template <class Mesh>
[[nodiscard]] Move_result move_to_centroid_guarded(internal::Improve_state<Mesh>& s,
                                                   typename boost::graph_traits<Mesh>::vertex_descriptor v,
                                                   bool tangential = false) {
  using VD = typename boost::graph_traits<Mesh>::vertex_descriptor;
  using FD = typename boost::graph_traits<Mesh>::face_descriptor;
  Mesh& m = s.mesh;
  const auto k = s.kind[v.idx()];
  if (internal::is_fixed(k))
    return Move_result::constrained;
  const Vec3d x = internal::point_of(m, v);
  // Area centroid of the star polygon: the triangles around v tile it, so sum A_t c_t / sum A_t.
  double area = 0;
  Vec3d c{0, 0, 0}, normal{0, 0, 0};
  for (auto h : CGAL::halfedges_around_target(v, m)) {
    if (is_border(h, m))
      continue;
    const auto p = s.face_points(face(h, m));
    const Vec3d n = normal_vector(p[0], p[1], p[2]);
    const double a = 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int d = 0; d < 3; ++d)
      normal[d] += n[d];
    area += a;
    for (int d = 0; d < 3; ++d)
      c[d] += a * (p[0][d] + p[1][d] + p[2][d]) / 3.0;
  }
  if (!(area > 0))
    return Move_result::degenerate;
  for (int d = 0; d < 3; ++d)
    c[d] /= area;
  const double nn = normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2];
  if (tangential && k != smooth::Vertex_kind::cap_interior && nn > 0) {
    const double t = ((c[0] - x[0]) * normal[0] + (c[1] - x[1]) * normal[1] + (c[2] - x[2]) * normal[2]) / nn;
    for (int d = 0; d < 3; ++d)
      c[d] -= t * normal[d];
  }
  if (k == smooth::Vertex_kind::cap_interior) {
    const auto& pl = s.planes.at(s.cap_label[v.idx()]);
    const double t = (c[0] - x[0]) * pl.normal[0] + (c[1] - x[1]) * pl.normal[1] + (c[2] - x[2]) * pl.normal[2];
    for (int d = 0; d < 3; ++d)
      c[d] -= t * pl.normal[d];
  }
  switch (s.check_star(std::vector<VD>{v}, c, std::vector<FD>{})) {
  case Triangle_verdict::degenerate: return Move_result::degenerate;
  case Triangle_verdict::inverted: return Move_result::would_invert;
  case Triangle_verdict::normal_turn: return Move_result::normal_turn;
  default: break;
  }
  if (s.guard_intersections) {
    std::vector<FD> star;
    const auto news = s.new_star(std::vector<VD>{v}, c, std::vector<FD>{}, star);
    if (s.would_self_intersect(news, star))
      return Move_result::self_intersection;
  }
  using Point = typename boost::property_traits<typename boost::property_map<Mesh, CGAL::vertex_point_t>::type>::value_type;
  put(get(CGAL::vertex_point, m), v, Point(c[0], c[1], c[2]));
  s.register_star(v);
  return Move_result::moved;
}

/// \brief Collapse (marked short edges of distorted elements and all edges of small elements),
/// then diagonal swaps, then centroid smoothing; removed elements are garbage-collected at the end.
/// \pre `mesh` is a triangle mesh with the Surface_mesh interface (idx(), is_removed()).
/// \post face labels are those of the surviving faces; every face normal is within
/// max_normal_turn_degrees of the normal its index had before; no face is degenerate or inverted
/// with respect to the step that created it.
/// \throw Invalid_input for bad parameters or a non-triangle mesh.
template <class Mesh>
Improve_statistics improve_surface(Mesh& mesh, const Improve_parameters& parameters = {},
                                   Logger& logger = null_logger()) {
  using VD = typename boost::graph_traits<Mesh>::vertex_descriptor;
  using internal::length;
  using internal::point_of;
  check_parameters(parameters);
  if (!CGAL::is_triangle_mesh(mesh))
    throw Invalid_input("improve_surface: the mesh has non-triangle faces");
  if (mesh.has_garbage())
    mesh.collect_garbage();
  Improve_statistics st;
  st.faces_before = mesh.number_of_faces();
  internal::Improve_state<Mesh> s(mesh, parameters.max_normal_turn_degrees, parameters.no_self_intersection);

  Stopwatch clock;
  for (int pass = 0; pass < parameters.collapse_passes; ++pass) {
    // Pass 1 (section 3.5): mark the short edge of distorted elements, and the three edges of
    // small elements.
    std::vector<std::pair<VD, VD>> marked;
    std::vector<std::array<VD, 3>> small;
    for (auto f : faces(mesh)) {
      const auto h = halfedge(f, mesh);
      const std::array<VD, 3> v{source(h, mesh), target(h, mesh), target(next(h, mesh), mesh)};
      const std::array<Vec3d, 3> p{point_of(mesh, v[0]), point_of(mesh, v[1]), point_of(mesh, v[2])};
      const std::array<double, 3> l{length(p[1], p[2]), length(p[2], p[0]), length(p[0], p[1])}; // opposite v[k]
      const int shortest = int(std::min_element(l.begin(), l.end()) - l.begin());
      const double lmax = *std::max_element(l.begin(), l.end());
      // Small element: its longest edge against the mean of the other edges at its vertices.
      double sum = 0;
      std::size_t count = 0;
      for (int k = 0; k < 3; ++k)
        for (auto hh : CGAL::halfedges_around_target(v[k], mesh)) {
          const auto w = source(hh, mesh);
          if (w == v[0] || w == v[1] || w == v[2])
            continue;
          sum += length(p[k], point_of(mesh, w));
          ++count;
        }
      if (count > 0 && lmax < parameters.small_element_ratio * sum / double(count)) {
        small.push_back(v);
        continue;
      }
      if (l[shortest] * parameters.edge_ratio_tolerance < lmax)
        marked.emplace_back(v[(shortest + 1) % 3], v[(shortest + 2) % 3]);
    }
    st.marked_edges += marked.size();
    st.small_elements += small.size();
    std::size_t done = 0;
    // Pass 2: collapse. Small elements first (Figure 7b: the element and its three neighbours go).
    for (const auto& t : small) {
      if (mesh.is_removed(t[0]) || mesh.is_removed(t[1]) || mesh.is_removed(t[2]) ||
          !halfedge(t[0], t[1], mesh).second || !halfedge(t[1], t[2], mesh).second ||
          !halfedge(t[2], t[0], mesh).second) {
        ++st.collapse[std::size_t(Collapse_result::vanished)];
        continue;
      }
      const Vec3d a = point_of(mesh, t[0]), b = point_of(mesh, t[1]), c = point_of(mesh, t[2]);
      const Vec3d centroid{(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3};
      const auto r1 = collapse_edge_guarded(s, t[0], t[1], centroid);
      ++st.collapse[std::size_t(r1)];
      if (r1 != Collapse_result::collapsed)
        continue;
      ++done;
      const VD merged = mesh.is_removed(t[0]) ? t[1] : t[0];
      const auto r2 = collapse_edge_guarded(s, merged, t[2], point_of(mesh, merged));
      ++st.collapse[std::size_t(r2)];
      done += (r2 == Collapse_result::collapsed);
    }
    for (const auto& [u, v] : marked) {
      if (mesh.is_removed(u) || mesh.is_removed(v) || !halfedge(u, v, mesh).second) {
        ++st.collapse[std::size_t(Collapse_result::vanished)];
        continue;
      }
      // Still short in one of its elements?
      const auto h = halfedge(u, v, mesh).first;
      const Vec3d pu = point_of(mesh, u), pv = point_of(mesh, v);
      const double luv = length(pu, pv);
      bool still = false;
      for (auto hh : {h, opposite(h, mesh)}) {
        if (is_border(hh, mesh))
          continue;
        const Vec3d w = point_of(mesh, target(next(hh, mesh), mesh));
        still |= luv * parameters.edge_ratio_tolerance < std::max({luv, length(pu, w), length(pv, w)});
      }
      if (!still) {
        ++st.collapse[std::size_t(Collapse_result::not_needed)];
        continue;
      }
      const Vec3d mid{(pu[0] + pv[0]) / 2, (pu[1] + pv[1]) / 2, (pu[2] + pv[2]) / 2};
      const auto r = collapse_edge_guarded(s, u, v, mid);
      ++st.collapse[std::size_t(r)];
      done += (r == Collapse_result::collapsed);
    }
    logger.verbose("improve: collapse pass " + std::to_string(pass + 1) + ": " + std::to_string(done) + " collapses");
    if (done == 0)
      break;
  }
  st.collapse_seconds = clock.seconds();

  clock.restart();
  for (int pass = 0; pass < parameters.swap_passes; ++pass) {
    std::size_t done = 0;
    for (auto e : edges(mesh)) {
      const auto r = swap_edge_guarded(s, halfedge(e, mesh), parameters.swap_min_gain_degrees);
      ++st.swap[std::size_t(r)];
      done += (r == Swap_result::swapped);
    }
    logger.verbose("improve: swap pass " + std::to_string(pass + 1) + ": " + std::to_string(done) + " swaps");
    if (done == 0)
      break;
  }
  st.swap_seconds = clock.seconds();

  clock.restart();
  for (int pass = 0; pass < parameters.centroid_passes; ++pass)
    for (auto v : vertices(mesh)) {
      const auto r = move_to_centroid_guarded(s, v, parameters.centroid_tangential);
      ++st.move[std::size_t(r)];
    }
  st.move_seconds = clock.seconds();
  if (!parameters.keep_garbage)
    mesh.collect_garbage();
  st.faces_after = mesh.number_of_faces();
  return st;
}

extern template Improve_statistics improve_surface<Surface_mesh>(Surface_mesh&, const Improve_parameters&, Logger&);

} // namespace cgal_vasc::improve

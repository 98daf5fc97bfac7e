// Surface re-triangulation by an advancing front on discrete surface patches (paper section 4).
#include <cgal_vasc/remesh/remesh_surface.h>

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/surface/check_surface.h>

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Polygon_mesh_processing/manifoldness.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/boost/graph/Euler_operations.h>
#include <CGAL/boost/graph/helpers.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <cmath>
#include <limits>
#include <memory>
#include <queue>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

namespace cgal_vasc::remesh {

namespace {

using Mesh = Surface_mesh;
using VI = Mesh::Vertex_index;
using FI = Mesh::Face_index;
using HI = Mesh::Halfedge_index;
using EI = Mesh::Edge_index;
using Point_2 = Kernel::Point_2;
using Segment_2 = Kernel::Segment_2;
using Primitive = CGAL::AABB_face_graph_triangle_primitive<Mesh>;
using Aabb_traits = CGAL::AABB_traits<Kernel, Primitive>;
using Tree = CGAL::AABB_tree<Aabb_traits>;

constexpr double pi = 3.14159265358979323846;

double deg2rad(double d) { return d * pi / 180.0; }

Vector_3 normalized(const Vector_3& v) {
  const double l = std::sqrt(v.squared_length());
  return l > 0 ? v / l : v;
}

double length(const Vector_3& v) { return std::sqrt(v.squared_length()); }

/// Minimum angle of a triangle (degrees); 0 when degenerate.
double min_angle_deg(const Point_3& a, const Point_3& b, const Point_3& c) {
  const double la = CGAL::squared_distance(b, c), lb = CGAL::squared_distance(a, c), lc = CGAL::squared_distance(a, b);
  const Point_3* p[3] = {&a, &b, &c};
  const double l2[3] = {la, lb, lc};
  double best = 180.0;
  for (int i = 0; i < 3; ++i) {
    const Vector_3 u = *p[(i + 1) % 3] - *p[i], w = *p[(i + 2) % 3] - *p[i];
    const double d = std::sqrt(u.squared_length() * w.squared_length());
    if (d <= 0) return 0.0;
    const double cosv = std::clamp(u * w / d, -1.0, 1.0);
    best = std::min(best, std::acos(cosv) * 180.0 / pi);
  }
  (void)l2;
  return best;
}

// ------------------------------------------------------------------------------------------------
// The old surface of one patch: closest point (AABB tree over the patch's faces) and the local
// quadratic reconstruction (one least-squares quadric per old vertex, blended barycentrically).
// ------------------------------------------------------------------------------------------------
struct Quadric {
  bool valid = false;
  Point_3 origin;
  Vector_3 u, v, w;
  double scale = 1;
  double c[5] = {0, 0, 0, 0, 0}; // z = c0 x^2 + c1 xy + c2 y^2 + c3 x + c4 y   (x = u-coord / scale)
};

struct Projection {
  Point_3 point;
  Vector_3 normal;
  FI face;
};

class Patch_surface {
public:
  Patch_surface(const Mesh& mesh, const std::vector<int>& face_patch, int patch, Placement placement)
      : m_mesh(mesh), m_face_patch(face_patch), m_patch(patch), m_placement(placement) {
    for (FI f : mesh.faces())
      if (face_patch[std::size_t(f)] == patch) m_faces.push_back(f);
    m_tree.insert(m_faces.begin(), m_faces.end(), mesh);
    m_tree.build();
    m_tree.accelerate_distance_queries();
  }

  const std::vector<FI>& faces() const { return m_faces; }

  Vector_3 face_normal(FI f) const {
    const HI h = m_mesh.halfedge(f);
    const Point_3& a = m_mesh.point(m_mesh.source(h));
    const Point_3& b = m_mesh.point(m_mesh.target(h));
    const Point_3& c = m_mesh.point(m_mesh.target(m_mesh.next(h)));
    return CGAL::cross_product(b - a, c - a);
  }

  Projection project(const Point_3& x) const {
    const auto cp = m_tree.closest_point_and_primitive(x);
    const FI f = cp.second;
    const Point_3 c = cp.first;
    Projection out{c, normalized(face_normal(f)), f};
    if (m_placement == Placement::linear) return out;
    // barycentric coordinates of c in f
    const HI h = m_mesh.halfedge(f);
    const VI vs[3] = {m_mesh.source(h), m_mesh.target(h), m_mesh.target(m_mesh.next(h))};
    const Point_3 &p0 = m_mesh.point(vs[0]), &p1 = m_mesh.point(vs[1]), &p2 = m_mesh.point(vs[2]);
    const Vector_3 n = face_normal(f);
    const double area2 = n.squared_length();
    if (area2 <= 0) return out;
    double lam[3];
    lam[0] = CGAL::cross_product(p1 - c, p2 - c) * n / area2;
    lam[1] = CGAL::cross_product(p2 - c, p0 - c) * n / area2;
    lam[2] = 1.0 - lam[0] - lam[1];
    double sx = 0, sy = 0, sz = 0;
    Vector_3 sn(0, 0, 0);
    const double longest = std::sqrt(std::max({CGAL::squared_distance(p0, p1), CGAL::squared_distance(p1, p2),
                                               CGAL::squared_distance(p2, p0)}));
    for (int i = 0; i < 3; ++i) {
      const Quadric& q = quadric(vs[i]);
      Point_3 lifted = c;
      Vector_3 nn = out.normal;
      if (q.valid) {
        const Vector_3 d = c - q.origin;
        const double x = (d * q.u) / q.scale, y = (d * q.v) / q.scale;
        const double z = q.scale * (q.c[0] * x * x + q.c[1] * x * y + q.c[2] * y * y + q.c[3] * x + q.c[4] * y);
        const Point_3 cand = q.origin + (d * q.u) * q.u + (d * q.v) * q.v + z * q.w;
        if (CGAL::squared_distance(cand, c) < 0.25 * longest * longest) {
          lifted = cand;
          const double zx = 2 * q.c[0] * x + q.c[1] * y + q.c[3], zy = q.c[1] * x + 2 * q.c[2] * y + q.c[4];
          nn = normalized(q.w - zx * q.u - zy * q.v);
        }
      }
      sx += lam[i] * lifted.x();
      sy += lam[i] * lifted.y();
      sz += lam[i] * lifted.z();
      sn = sn + lam[i] * nn;
    }
    out.point = Point_3(sx, sy, sz);
    if (sn.squared_length() > 0) out.normal = normalized(sn);
    return out;
  }

private:
  const Quadric& quadric(VI v) const {
    auto it = m_quadrics.find(std::size_t(v));
    if (it != m_quadrics.end()) return it->second;
    Quadric& q = m_quadrics[std::size_t(v)];
    fit(v, q);
    return q;
  }

  void fit(VI v, Quadric& q) const {
    // stencil: vertices of the faces of this patch within two rings of v
    std::vector<FI> ring1;
    for (FI f : CGAL::faces_around_target(m_mesh.halfedge(v), m_mesh))
      if (f != Mesh::null_face() && m_face_patch[std::size_t(f)] == m_patch) ring1.push_back(f);
    if (ring1.empty()) return;
    Vector_3 w(0, 0, 0);
    for (FI f : ring1) w = w + face_normal(f);
    if (w.squared_length() <= 0) return;
    w = normalized(w);
    std::unordered_set<std::size_t> seen{std::size_t(v)};
    std::vector<VI> stencil;
    std::vector<VI> ring1v;
    for (FI f : ring1)
      for (VI u : CGAL::vertices_around_face(m_mesh.halfedge(f), m_mesh))
        if (seen.insert(std::size_t(u)).second) {
          stencil.push_back(u);
          ring1v.push_back(u);
        }
    for (VI r : ring1v)
      for (FI f : CGAL::faces_around_target(m_mesh.halfedge(r), m_mesh))
        if (f != Mesh::null_face() && m_face_patch[std::size_t(f)] == m_patch)
          for (VI u : CGAL::vertices_around_face(m_mesh.halfedge(f), m_mesh))
            if (seen.insert(std::size_t(u)).second) stencil.push_back(u);
    if (stencil.size() < 5) return;
    Vector_3 u = std::abs(w.x()) < 0.6 ? CGAL::cross_product(w, Vector_3(1, 0, 0)) : CGAL::cross_product(w, Vector_3(0, 1, 0));
    u = normalized(u);
    const Vector_3 vv = CGAL::cross_product(w, u);
    const Point_3 o = m_mesh.point(v);
    double scale = 0;
    for (VI s : stencil) scale += std::sqrt(CGAL::squared_distance(o, m_mesh.point(s)));
    scale /= double(stencil.size());
    if (scale <= 0) return;
    Eigen::MatrixXd A(stencil.size(), 5);
    Eigen::VectorXd b(stencil.size());
    for (std::size_t i = 0; i < stencil.size(); ++i) {
      const Vector_3 d = m_mesh.point(stencil[i]) - o;
      const double x = d * u / scale, y = d * vv / scale, z = d * w / scale;
      A(Eigen::Index(i), 0) = x * x;
      A(Eigen::Index(i), 1) = x * y;
      A(Eigen::Index(i), 2) = y * y;
      A(Eigen::Index(i), 3) = x;
      A(Eigen::Index(i), 4) = y;
      b(Eigen::Index(i)) = z;
    }
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
    qr.setThreshold(1e-8);
    if (qr.rank() < 5) return;
    const Eigen::VectorXd sol = qr.solve(b);
    for (int i = 0; i < 5; ++i) {
      if (!std::isfinite(sol(i))) return;
      q.c[i] = sol(i);
    }
    q.origin = o;
    q.u = u;
    q.v = vv;
    q.w = w;
    q.scale = scale;
    q.valid = true;
  }

  const Mesh& m_mesh;
  const std::vector<int>& m_face_patch;
  int m_patch;
  Placement m_placement;
  std::vector<FI> m_faces;
  Tree m_tree;
  mutable std::unordered_map<std::size_t, Quadric> m_quadrics;
};

// ------------------------------------------------------------------------------------------------
// Spatial hash of points.
// ------------------------------------------------------------------------------------------------
class Point_grid {
public:
  explicit Point_grid(double cell) : m_cell(cell) {}
  void insert(int id, const Point_3& p) { m_cells[key(cell_of(p.x()), cell_of(p.y()), cell_of(p.z()))].push_back(id); }
  void remove(int id, const Point_3& p) {
    auto it = m_cells.find(key(cell_of(p.x()), cell_of(p.y()), cell_of(p.z())));
    if (it == m_cells.end()) return;
    auto& vec = it->second;
    vec.erase(std::remove(vec.begin(), vec.end(), id), vec.end());
  }
  template <class F>
  void query(const Point_3& p, double r, F&& f) const {
    const long i0 = cell_of(p.x() - r), i1 = cell_of(p.x() + r);
    const long j0 = cell_of(p.y() - r), j1 = cell_of(p.y() + r);
    const long k0 = cell_of(p.z() - r), k1 = cell_of(p.z() + r);
    if ((i1 - i0 + 1) * (j1 - j0 + 1) * (k1 - k0 + 1) > long(4 * m_cells.size() + 64)) {
      for (const auto& [k, vec] : m_cells)
        for (int id : vec) f(id);
      return;
    }
    for (long i = i0; i <= i1; ++i)
      for (long j = j0; j <= j1; ++j)
        for (long k = k0; k <= k1; ++k) {
          auto it = m_cells.find(key(i, j, k));
          if (it == m_cells.end()) continue;
          for (int id : it->second) f(id);
        }
  }

private:
  long cell_of(double x) const { return long(std::floor(x / m_cell)); }
  static std::uint64_t key(long i, long j, long k) {
    return (std::uint64_t(i & 0x1fffff) << 42) | (std::uint64_t(j & 0x1fffff) << 21) | std::uint64_t(k & 0x1fffff);
  }
  double m_cell;
  std::unordered_map<std::uint64_t, std::vector<int>> m_cells;
};

std::uint64_t directed_key(int a, int b) { return (std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b); }

// ------------------------------------------------------------------------------------------------
// The new surface under construction.
// ------------------------------------------------------------------------------------------------
struct Builder {
  std::vector<Point_3> points;
  std::vector<char> on_line;     // fixed: on a feature line (corners included)
  std::vector<int> vertex_patch; // patch of an interior point (-1 on lines)
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> triangle_patch;
  std::vector<char> triangle_alive;
  std::unordered_set<std::uint64_t> directed_edges; // directed sides of the triangles
  std::unordered_set<std::uint64_t> line_edges;     // undirected sides on feature lines (min, max)
};

// ------------------------------------------------------------------------------------------------
// The advancing front of one patch.
// ------------------------------------------------------------------------------------------------
struct Front_edge {
  int a, b;
  int prev = -1, next = -1;
  bool alive = true;
  int level = 0;
};

class Patch_front {
public:
  Patch_front(Builder& builder, const Patch_surface& surface, const Size_function& size,
              const Remesh_parameters& params, Remesh_statistics& stats, int patch, double grid_cell)
      : m_b(builder), m_surface(surface), m_size(size), m_p(params), m_stats(stats), m_patch(patch),
        m_grid(grid_cell), m_tri_grid(grid_cell) {}

  /// Adds a directed boundary side (patch on its left).
  void add_boundary_edge(int a, int b) {
    ensure_vertex(a);
    ensure_vertex(b);
    m_boundary.push_back({a, b});
  }

  bool has_boundary() const { return !m_boundary.empty(); }

  /// A front that makes many more triangles than the patch's area asks for has run over itself
  /// (double coverage, e.g. across a thin vessel whose wall turns by more than 90 degrees within
  /// the search radius): stop early so that the caller can retry the patch (remesh_surface).
  void set_triangle_budget(std::size_t budget) { m_triangle_budget = budget; }


  /// Starts a patch without boundary from an equilateral seed triangle near an old face.
  void seed(FI f, const Mesh& old) {
    const HI h = old.halfedge(f);
    const Point_3 &p0 = old.point(old.source(h)), &p1 = old.point(old.target(h)),
                  &p2 = old.point(old.target(old.next(h)));
    const Point_3 c = CGAL::centroid(p0, p1, p2);
    const Projection pc = m_surface.project(c);
    const double hs = m_size(pc.point);
    const Vector_3 n = pc.normal;
    Vector_3 t = normalized(p1 - p0);
    t = normalized(t - (t * n) * n);
    const Vector_3 d = CGAL::cross_product(n, t);
    int ids[3];
    for (int i = 0; i < 3; ++i) {
      const double th = deg2rad(90.0 + 120.0 * i);
      const Point_3 x = pc.point + (hs / std::sqrt(3.0)) * (std::cos(th) * t + std::sin(th) * d);
      ids[i] = new_point(m_surface.project(x));
    }
    add_triangle(ids[0], ids[1], ids[2]);
    m_boundary.push_back({ids[1], ids[0]});
    m_boundary.push_back({ids[2], ids[1]});
    m_boundary.push_back({ids[0], ids[2]});
    ++m_stats.seeded_patches;
  }

  void run(Logger& logger) {
    link_boundary();
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
    for (std::size_t i = 0; i < m_edges.size(); ++i)
      if (m_edges[i].alive) queue.push({edge_length(int(i)), int(i)});
    std::vector<int> stalled;
    bool progress = false;
    // after a loop fill or a retreat: every live side back in the queue at the first quality level
    auto restart_front = [&] {
      for (std::size_t i = 0; i < m_edges.size(); ++i)
        if (m_edges[i].alive) {
          m_edges[i].level = 0;
          queue.push({edge_length(int(i)), int(i)});
        }
      stalled.clear();
      progress = false;
    };
    const int max_level = int(m_p.quality_levels_deg.size()) - 1;
    std::size_t iterations = 0;
    while (true) {
      if (queue.empty()) {
        stalled.erase(std::remove_if(stalled.begin(), stalled.end(), [&](int e) { return !m_edges[e].alive; }),
                      stalled.end());
        if (stalled.empty()) break;
        if (!progress) {
          bool any = false;
          for (int e : stalled)
            if (m_edges[e].level < max_level) {
              ++m_edges[e].level;
              any = true;
            }
          if (!any) {
            // a small front loop that no candidate can close (a spike or a tunnel thinner than
            // the size: the cap stage leaves ends narrower than 2 edges closed) is filled as a
            // polygon (CGAL's minimum-area hole triangulation) before any retreat
            bool filled = false;
            for (int e0 : stalled)
              if (m_edges[e0].alive && fill_loop(e0)) filled = true;
            if (filled) {
              restart_front();
              continue;
            }
          }
          if (!any && m_retreats_left > 0) {
            // retreat around the first stalled side; repeated retreats nearby remove more
            const int e0 = stalled[0];
            const Point_3 c = CGAL::midpoint(m_b.points[m_edges[e0].a], m_b.points[m_edges[e0].b]);
            const double hc = m_size(c);
            int nearby = 0;
            for (const Point_3& r : m_retreat_centres)
              if (CGAL::squared_distance(r, c) < 9 * hc * hc) ++nearby;
            m_retreat_centres.push_back(c);
            --m_retreats_left;
            retreat(c, hc * (1.2 + 0.6 * nearby));
            if (std::getenv("CGAL_VASC_REMESH_DEBUG")) {
              std::size_t alive = 0;
              for (const auto& fe : m_edges) alive += fe.alive ? 1 : 0;
              std::cerr << "retreat " << m_stats.retreats << " patch " << m_patch << " at " << c << " radius "
                        << hc * (1.2 + 0.6 * nearby) << " stalled " << stalled.size() << " front " << alive
                        << " triangles " << m_b.triangles.size() << "\n";
            }
            restart_front();
            continue;
          }
          if (!any) {
            std::ostringstream msg;
            msg << "remesh: the advancing front of patch " << m_patch << " stalled with " << stalled.size()
                << " sides left at the lowest quality level (near " << m_b.points[m_edges[stalled[0]].a] << ")";
            if (std::getenv("CGAL_VASC_REMESH_DEBUG")) {
              for (int e : stalled) {
                std::array<std::size_t, std::size_t(Candidate_outcome::count)> before = m_stats.refusals;
                advance(e);
                std::cerr << "edge " << e << " " << m_edges[e].a << "->" << m_edges[e].b << " prev " << m_edges[m_edges[e].prev].a
                          << " next " << m_edges[m_edges[e].next].b << " at " << m_b.points[m_edges[e].a] << " len "
                          << edge_length(e) << " :";
                for (std::size_t i = 0; i < before.size(); ++i)
                  if (m_stats.refusals[i] != before[i]) std::cerr << " " << to_string(Candidate_outcome(i)) << " " << m_stats.refusals[i] - before[i];
                std::cerr << "\n";
              }
            }
            throw Algorithm_failure(msg.str());
          }
          ++m_stats.relaxations;
        }
        for (int e : stalled) queue.push({edge_length(e), e});
        stalled.clear();
        progress = false;
      }
      const int e = queue.top().second;
      queue.pop();
      if (!m_edges[e].alive) continue;
      if ((++iterations & 1023) == 0) logger.progress("remesh patch " + std::to_string(m_patch), m_b.triangles.size(), 0);
      if (m_b.points.size() > m_p.max_vertices)
        throw Resource_error("remesh: more than " + std::to_string(m_p.max_vertices) +
                             " points; the size is too small for this surface");
      const std::size_t before = m_edges.size();
      if (advance(e)) {
        progress = true;
        for (std::size_t i = before; i < m_edges.size(); ++i)
          if (m_edges[i].alive) queue.push({edge_length(int(i)), int(i)});
      } else {
        stalled.push_back(e);
      }
    }
    logger.progress_end();
  }

private:
  void ensure_vertex(int v) {
    if (std::size_t(v) >= m_out.size()) {
      m_out.resize(m_b.points.size() + 1);
      m_in.resize(m_b.points.size() + 1);
    }
    if (m_normal.find(v) == m_normal.end()) m_normal[v] = m_surface.project(m_b.points[v]).normal;
  }

  int new_point(const Projection& p) {
    const int id = int(m_b.points.size());
    m_b.points.push_back(p.point);
    m_b.on_line.push_back(0);
    m_b.vertex_patch.push_back(m_patch);
    m_normal[id] = p.normal;
    ensure_vertex(id);
    ++m_stats.new_points;
    return id;
  }

  void add_triangle(int a, int b, int c) {
    if (m_tris.size() - m_removed >= m_triangle_budget) {
      std::ostringstream msg;
      msg << "remesh: the front of patch " << m_patch << " made " << m_tris.size()
          << " triangles where its area asks for about " << std::size_t(double(m_triangle_budget) / 2.0)
          << " (the front runs over itself near " << m_b.points[std::size_t(a)] << ")";
      throw Algorithm_failure(msg.str());
    }
    m_tris.push_back(int(m_b.triangles.size()));
    m_tri_grid.insert(int(m_b.triangles.size()), CGAL::centroid(m_b.points[std::size_t(a)], m_b.points[std::size_t(b)],
                                                               m_b.points[std::size_t(c)]));
    m_b.triangles.push_back({a, b, c});
    m_b.triangle_patch.push_back(m_patch);
    m_b.triangle_alive.push_back(1);
    m_b.directed_edges.insert(directed_key(a, b));
    m_b.directed_edges.insert(directed_key(b, c));
    m_b.directed_edges.insert(directed_key(c, a));
  }

  double edge_length(int e) const {
    return std::sqrt(CGAL::squared_distance(m_b.points[m_edges[e].a], m_b.points[m_edges[e].b]));
  }

  int make_edge(int a, int b, int level = 0) {
    const int id = int(m_edges.size());
    m_edges.push_back({a, b, -1, -1, true, level});
    if (m_out[a].empty() && m_in[a].empty()) m_grid.insert(a, m_b.points[a]);
    if (m_out[b].empty() && m_in[b].empty()) m_grid.insert(b, m_b.points[b]);
    m_out[a].push_back(id);
    m_in[b].push_back(id);
    return id;
  }

  void kill(int e) {
    Front_edge& f = m_edges[e];
    if (!f.alive) return;
    f.alive = false;
    auto drop = [e](std::vector<int>& v) { v.erase(std::remove(v.begin(), v.end(), e), v.end()); };
    drop(m_out[f.a]);
    drop(m_in[f.b]);
    if (m_out[f.a].empty() && m_in[f.a].empty()) m_grid.remove(f.a, m_b.points[f.a]);
    if (m_out[f.b].empty() && m_in[f.b].empty()) m_grid.remove(f.b, m_b.points[f.b]);
  }

  // 2D frame of the local tangent plane
  struct Frame {
    Point_3 o;
    Vector_3 t, d, n;
    Point_2 operator()(const Point_3& p) const {
      const Vector_3 v = p - o;
      return Point_2(v * t, v * d);
    }
  };

  static double ccw_angle(const Point_2& c, const Point_2& from, const Point_2& to) {
    const double a0 = std::atan2(from.y() - c.y(), from.x() - c.x());
    const double a1 = std::atan2(to.y() - c.y(), to.x() - c.x());
    double d = a1 - a0;
    while (d < 0) d += 2 * pi;
    while (d >= 2 * pi) d -= 2 * pi;
    return d;
  }

  /// Links the boundary sides into loops: at a vertex with several outgoing sides, the next one is
  /// the first met turning clockwise from the incoming side reversed.
  void link_boundary() {
    for (const auto& [a, b] : m_boundary) make_edge(a, b);
    relink(true);
  }

  /// Links every alive front side to its successor. At a vertex with one incoming and one outgoing
  /// side they are linked; at a vertex where the front touches itself (k incoming, k outgoing) the
  /// sides are matched one to one: each incoming side to the outgoing side met first turning
  /// clockwise from the incoming side reversed (in the vertex's tangent plane), pairs taken in
  /// increasing turn so that no outgoing side is chosen twice (a perfect matching: every side gets
  /// exactly one successor and one predecessor, so the front always forms loops). Immediate
  /// reversals (u->v followed by v->u) are taken last. Unbalanced counts mean a broken front.
  void relink(bool initial) {
    std::vector<int> vertices;
    for (std::size_t i = 0; i < m_edges.size(); ++i)
      if (m_edges[i].alive) {
        m_edges[i].next = m_edges[i].prev = -1;
        vertices.push_back(m_edges[i].b);
      }
    std::sort(vertices.begin(), vertices.end());
    vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
    for (int v : vertices) {
      const auto& ins = m_in[std::size_t(v)];
      const auto& outs = m_out[std::size_t(v)];
      if (ins.size() != outs.size()) {
        std::ostringstream msg;
        if (initial) {
          msg << "remesh: the boundary of patch " << m_patch << " is not closed at " << m_b.points[std::size_t(v)]
              << " (" << ins.size() << " sides in, " << outs.size()
              << " out: an open feature line ends inside the patch)";
          throw Invalid_input(msg.str());
        }
        msg << "remesh: the front of patch " << m_patch << " is broken after a retreat at " << m_b.points[std::size_t(v)]
            << "; try another --size, --placement linear, or a smaller --ridge-angle";
        throw Algorithm_failure(msg.str());
      }
      if (ins.size() == 1) {
        link(ins[0], outs[0]);
        continue;
      }
      const Vector_3 n = m_normal[v];
      const Point_3& P = m_b.points[std::size_t(v)];
      // tangent frame at v
      Vector_3 t = std::abs(n.x()) < 0.6 ? CGAL::cross_product(n, Vector_3(1, 0, 0)) : CGAL::cross_product(n, Vector_3(0, 1, 0));
      t = normalized(t);
      const Frame fr{P, t, CGAL::cross_product(n, t), n};
      const Point_2 c = fr(P);
      struct Pair {
        double cw;
        bool reversal;
        int in, out;
      };
      std::vector<Pair> pairs;
      for (int i : ins)
        for (int o : outs) {
          const Point_2 back = fr(m_b.points[std::size_t(m_edges[i].a)]);
          const double cw = 2 * pi - ccw_angle(c, back, fr(m_b.points[std::size_t(m_edges[o].b)]));
          pairs.push_back({cw, m_edges[o].b == m_edges[i].a, i, o});
        }
      std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) {
        return x.reversal != y.reversal ? !x.reversal : x.cw < y.cw;
      });
      for (const Pair& pr : pairs)
        if (m_edges[pr.in].next < 0 && m_edges[pr.out].prev < 0) link(pr.in, pr.out);
    }
    for (const auto& e : m_edges)
      if (e.alive && (e.prev < 0 || e.next < 0 || !m_edges[e.prev].alive || !m_edges[e.next].alive)) {
        if (initial) throw Invalid_input("remesh: the boundary of patch " + std::to_string(m_patch) + " does not form loops");
        throw Algorithm_failure("remesh: the front of patch " + std::to_string(m_patch) +
                                " does not form loops after a retreat; try another --size or --placement linear");
      }
  }

  /// Recovery of a stalled front: removes the patch's triangles with a vertex within `radius` of
  /// `centre`, puts their sides back on the front (opposite sides annihilate) and relinks the front.
  void retreat(const Point_3& centre, double radius) {
    std::vector<int> removed;
    for (int t : m_tris) {
      if (!m_b.triangle_alive[std::size_t(t)]) continue;
      const auto& tr = m_b.triangles[std::size_t(t)];
      bool near = false;
      for (int k = 0; k < 3; ++k)
        if (CGAL::squared_distance(m_b.points[tr[k]], centre) < radius * radius) near = true;
      if (near) removed.push_back(t);
    }
    for (int t : removed) {
      m_b.triangle_alive[std::size_t(t)] = 0;
      const auto tr = m_b.triangles[std::size_t(t)];
      for (int k = 0; k < 3; ++k) m_b.directed_edges.erase(directed_key(tr[k], tr[(k + 1) % 3]));
      for (int k = 0; k < 3; ++k) {
        const int u = tr[k], w = tr[(k + 1) % 3];
        int opposite = -1;
        for (int o : m_out[w])
          if (m_edges[o].b == u) opposite = o;
        if (opposite >= 0) kill(opposite);
        else make_edge(u, w);
      }
    }
    relink(false);
    m_removed += removed.size();
    ++m_stats.retreats;
    m_stats.retreat_triangles += removed.size();
  }

  /// Fills the front loop through side e0 by CGAL::Polygon_mesh_processing::triangulate_hole_polyline
  /// when it is small (at most 40 sides, within 4 sizes across, no repeated point), every new
  /// triangle is new (no directed side used twice), agrees with the loop's mean normal and
  /// intersects no other triangle of the patch (exact 3D test). Returns whether it was filled.
  bool fill_loop(int e0) {
    std::vector<int> loop;
    int e = e0;
    do {
      loop.push_back(e);
      e = m_edges[std::size_t(e)].next;
      if (e < 0 || loop.size() > 40) return false;
    } while (e != e0);
    const std::size_t n = loop.size();
    if (n < 3) return false;
    std::vector<int> vs;
    std::vector<Point_3> pts;
    Vector_3 mean_normal(0, 0, 0);
    for (int x : loop) {
      vs.push_back(m_edges[std::size_t(x)].a);
      pts.push_back(m_b.points[std::size_t(vs.back())]);
      mean_normal = mean_normal + m_normal[vs.back()];
    }
    {
      std::vector<int> sorted = vs;
      std::sort(sorted.begin(), sorted.end());
      if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) return false;
    }
    const Point_3 g = CGAL::centroid(pts.begin(), pts.end());
    const double h = m_size(g);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j)
        if (CGAL::squared_distance(pts[i], pts[j]) > 16 * h * h) return false;
    std::vector<CGAL::Triple<int, int, int>> fill;
    CGAL::Polygon_mesh_processing::triangulate_hole_polyline(pts, std::back_inserter(fill));
    if (fill.size() != n - 2) return false;
    // orientation: the side a->b of the loop must appear as a->b in its triangle
    int direct = 0, reversed = 0;
    for (const auto& t : fill) {
      const int id[3] = {t.first, t.second, t.third};
      for (int k = 0; k < 3; ++k) {
        const int u = id[k], w = id[(k + 1) % 3];
        if (w == int((std::size_t(u) + 1) % n)) ++direct;
        if (u == int((std::size_t(w) + 1) % n)) ++reversed;
      }
    }
    if (direct > 0 && reversed > 0) return false;
    std::vector<std::array<int, 3>> tris;
    for (const auto& t : fill) {
      if (direct > 0) tris.push_back({vs[std::size_t(t.first)], vs[std::size_t(t.second)], vs[std::size_t(t.third)]});
      else tris.push_back({vs[std::size_t(t.first)], vs[std::size_t(t.third)], vs[std::size_t(t.second)]});
    }
    std::unordered_set<std::uint64_t> mine;
    for (const auto& t : tris) {
      const Vector_3 tn = CGAL::cross_product(m_b.points[std::size_t(t[1])] - m_b.points[std::size_t(t[0])],
                                              m_b.points[std::size_t(t[2])] - m_b.points[std::size_t(t[0])]);
      if (!(tn * mean_normal > 0)) return false;
      for (int k = 0; k < 3; ++k) {
        const std::uint64_t key = directed_key(t[k], t[(k + 1) % 3]);
        if (m_b.directed_edges.count(key) || !mine.insert(key).second) return false;
      }
      const Kernel::Triangle_3 T(m_b.points[std::size_t(t[0])], m_b.points[std::size_t(t[1])], m_b.points[std::size_t(t[2])]);
      bool bad = false;
      m_tri_grid.query(CGAL::centroid(T.vertex(0), T.vertex(1), T.vertex(2)), 6 * h, [&](int u) {
        if (bad || !m_b.triangle_alive[std::size_t(u)]) return;
        const auto& o = m_b.triangles[std::size_t(u)];
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j)
            if (o[i] == t[j]) return;
        if (CGAL::do_intersect(T, Kernel::Triangle_3(m_b.points[std::size_t(o[0])], m_b.points[std::size_t(o[1])],
                                                     m_b.points[std::size_t(o[2])])))
          bad = true;
      });
      if (bad) return false;
    }
    for (int x : loop) kill(x);
    for (const auto& t : tris) add_triangle(t[0], t[1], t[2]);
    ++m_stats.loop_fills;
    m_stats.loop_fill_triangles += tris.size();
    return true;
  }

  struct Candidate {
    int vertex = -1; // existing front vertex, or -1 for a new point
    Projection point;
    double score = 0;
  };

  bool advance(int e) {
    const int a = m_edges[e].a, b = m_edges[e].b;
    const int pe = m_edges[e].prev, ne = m_edges[e].next;
    const int p = m_edges[pe].a, q = m_edges[ne].b;
    const Point_3 &A = m_b.points[a], &B = m_b.points[b];
    const double L = std::sqrt(CGAL::squared_distance(A, B));
    const Point_3 M = CGAL::midpoint(A, B);
    Vector_3 n = m_normal[a] + m_normal[b];
    if (n.squared_length() < 1e-6) n = m_surface.project(M).normal;
    Vector_3 t = (B - A) / L;
    n = normalized(n - (n * t) * t);
    const Vector_3 d = CGAL::cross_product(n, t);
    const Frame fr{M, t, d, n};
    const double h = m_size(M);
    const double delta = std::clamp(h, 0.55 * L, 2.0 * L);
    const double height = std::sqrt(std::max(delta * delta - 0.25 * L * L, 0.0));
    const int level = m_edges[e].level;
    const double qmin = m_p.quality_levels_deg[std::size_t(level)];
    // Nearby front vertices (on this side of the surface).
    const double radius = 2.2 * std::max(delta, L);
    std::vector<int> near;
    m_grid.query(M, radius, [&](int v) {
      if (CGAL::squared_distance(m_b.points[v], M) <= radius * radius && m_normal[v] * n > 0.0) near.push_back(v);
    });
    std::vector<int> near_edges;
    for (int v : near) {
      for (int x : m_out[v]) near_edges.push_back(x);
      for (int x : m_in[v]) near_edges.push_back(x);
    }
    std::sort(near_edges.begin(), near_edges.end());
    near_edges.erase(std::unique(near_edges.begin(), near_edges.end()), near_edges.end());

    std::vector<Candidate> candidates;
    std::vector<Candidate> existing;
    const Projection ideal = m_surface.project(M + height * d);
    for (int v : near) {
      if (v == a || v == b) continue;
      const Point_3& V = m_b.points[v];
      if (CGAL::cross_product(B - A, V - A) * n <= 0) continue;
      Candidate c;
      c.vertex = v;
      c.point = Projection{V, m_normal[v], FI()};
      c.score = std::sqrt(CGAL::squared_distance(V, ideal.point)) / delta;
      if (v == p || v == q) c.score *= 0.8; // closing a corner of the front is preferred
      existing.push_back(c);
    }
    std::sort(existing.begin(), existing.end(), [](const Candidate& x, const Candidate& y) { return x.score < y.score; });
    for (const auto& c : existing)
      if (c.score < m_p.snap_distance_rel) candidates.push_back(c);
    {
      Candidate c;
      c.point = ideal;
      candidates.push_back(c);
      for (double f : {0.7, 0.45}) {
        Candidate s;
        s.point = m_surface.project(M + f * height * d);
        candidates.push_back(s);
      }
    }
    for (const auto& c : existing)
      if (c.score >= m_p.snap_distance_rel && c.score < 2.0) candidates.push_back(c);

    for (const auto& c : candidates) {
      int sector_out = -1, sector_in = -1;
      const Candidate_outcome r = check(e, a, b, p, q, pe, ne, c, fr, n, h, qmin, level, near, near_edges, sector_out, sector_in);
      ++m_stats.refusals[std::size_t(r)];
      if (r != Candidate_outcome::accepted) continue;
      commit(e, a, b, p, q, pe, ne, c, sector_out, sector_in);
      return true;
    }
    return false;
  }

  Candidate_outcome check(int e, int a, int b, int p, int q, int pe, int ne, const Candidate& cand, const Frame& fr,
                          const Vector_3& n, double h, double qmin, int level, const std::vector<int>& near,
                          const std::vector<int>& near_edges, int& sector_out, int& sector_in) {
    (void)e;
    const int c = cand.vertex;
    const Point_3 &A = m_b.points[a], &B = m_b.points[b];
    const Point_3 C = cand.point.point;
    // orientation against the old surface's normal
    const Vector_3 tn = CGAL::cross_product(B - A, C - A);
    const double tl = length(tn);
    // the normal guard relaxes with the quality level, up to relaxed_normal_deviation_deg at the last
    const double levels = double(std::max<std::size_t>(1, m_p.quality_levels_deg.size() - 1));
    const double dev = m_p.max_normal_deviation_deg +
                       (m_p.relaxed_normal_deviation_deg - m_p.max_normal_deviation_deg) * double(level) / levels;
    const double cos_max = std::cos(deg2rad(dev));
    if (tl <= 0 || tn * n < cos_max * tl || tn * cand.point.normal < cos_max * tl) return Candidate_outcome::wrong_orientation;
    if (min_angle_deg(A, B, C) < qmin) return Candidate_outcome::poor_quality;
    // existing directed sides: a triangle side used twice in the same direction would overlap
    if (c >= 0) {
      if ((c != q && m_b.directed_edges.count(directed_key(b, c))) ||
          (c != p && m_b.directed_edges.count(directed_key(c, a))))
        return Candidate_outcome::crosses_front;
      if (m_b.directed_edges.count(directed_key(b, c)) || m_b.directed_edges.count(directed_key(c, a)))
        return Candidate_outcome::crosses_front;
    }
    if (c < 0) {
      const double dmin = m_p.min_point_distance_rel * std::min(h, m_size(C));
      for (int v : near) {
        if (v == a || v == b) continue;
        if (CGAL::squared_distance(m_b.points[v], C) < dmin * dmin) return Candidate_outcome::too_close;
      }
      for (int x : near_edges) {
        if (x == e) continue;
        const Kernel::Segment_3 s(m_b.points[m_edges[x].a], m_b.points[m_edges[x].b]);
        if (CGAL::squared_distance(s, C) < 0.25 * dmin * dmin) return Candidate_outcome::too_close;
      }
    }
    const Point_2 a2 = fr(A), b2 = fr(B), c2 = fr(C);
    if (CGAL::orientation(a2, b2, c2) != CGAL::LEFT_TURN) return Candidate_outcome::wrong_orientation;
    // sector at a: the new side a->c inside the free sector from a->b (ccw) to a->p
    auto inside_sector = [&](const Point_2& centre, const Point_2& from, const Point_2& to, const Point_2& w) {
      const double s = ccw_angle(centre, from, to), x = ccw_angle(centre, from, w);
      if (s == 0) return x > 0; // a slit: the whole turn is free
      return x > 0 && x < s;
    };
    if (c != p && !inside_sector(a2, b2, fr(m_b.points[p]), c2)) return Candidate_outcome::outside_sector;
    if (c != q && !inside_sector(b2, fr(m_b.points[q]), a2, c2)) return Candidate_outcome::outside_sector;
    // at an existing vertex: the triangle's wedge (c->a ccw to c->b) inside one free sector of c
    if (c >= 0 && c != p && c != q) {
      bool found = false;
      for (int o : m_out[c]) {
        const int in = m_edges[o].prev;
        const Point_2 y2 = fr(m_b.points[m_edges[o].b]), x2 = fr(m_b.points[m_edges[in].a]);
        double s = ccw_angle(c2, y2, x2);
        if (s == 0) s = 2 * pi;
        const double aa = ccw_angle(c2, y2, a2), bb = ccw_angle(c2, y2, b2);
        if (aa > 0 && aa < bb && bb < s) {
          found = true;
          sector_out = o;
          sector_in = in;
          break;
        }
      }
      if (!found) return Candidate_outcome::outside_sector;
    } else if (c == p && c != q) {
      // at p: the side p->b inside p's sector (p->a ccw to p->x)
      const int in = m_edges[pe].prev;
      const Point_2 p2 = c2;
      double s = ccw_angle(p2, a2, fr(m_b.points[m_edges[in].a]));
      if (s == 0) s = 2 * pi;
      const double bb = ccw_angle(p2, a2, b2);
      if (!(bb > 0 && bb < s)) return Candidate_outcome::outside_sector;
    } else if (c == q && c != p) {
      const int out = m_edges[ne].next;
      const Point_2 q2 = c2;
      const Point_2 y2 = fr(m_b.points[m_edges[out].b]);
      double s = ccw_angle(q2, y2, b2);
      if (s == 0) s = 2 * pi;
      const double aa = ccw_angle(q2, y2, a2);
      if (!(aa > 0 && aa < s)) return Candidate_outcome::outside_sector;
    }
    // new sides against the front sides
    const int cid = c; // -1 for a new point
    for (int x : near_edges) {
      const int u = m_edges[x].a, w = m_edges[x].b;
      const Segment_2 fs(fr(m_b.points[u]), fr(m_b.points[w]));
      if (c != p) { // side a-c
        if (u != a && w != a && u != cid && w != cid && CGAL::do_intersect(Segment_2(a2, c2), fs))
          return Candidate_outcome::crosses_front;
      }
      if (c != q) { // side c-b
        if (u != b && w != b && u != cid && w != cid && CGAL::do_intersect(Segment_2(c2, b2), fs))
          return Candidate_outcome::crosses_front;
      }
    }
    // no front point inside the triangle (closed)
    for (int v : near) {
      if (v == a || v == b || v == c) continue;
      const Point_2 v2 = fr(m_b.points[v]);
      if (CGAL::orientation(a2, b2, v2) != CGAL::RIGHT_TURN && CGAL::orientation(b2, c2, v2) != CGAL::RIGHT_TURN &&
          CGAL::orientation(c2, a2, v2) != CGAL::RIGHT_TURN)
        return Candidate_outcome::contains_front_point;
    }
    if (overlaps_mesh(a, b, c, C, tn, h, std::max(L_of(a, b), h)))
      return Candidate_outcome::overlaps_mesh;
    return Candidate_outcome::accepted;
  }

  double L_of(int a, int b) const { return std::sqrt(CGAL::squared_distance(m_b.points[std::size_t(a)], m_b.points[std::size_t(b)])); }

  /// The candidate triangle (a, b, C) (C = point of vertex c, or a new point when c < 0) against the
  /// patch's existing triangles, not only the front: where the surface turns strongly within a few
  /// elements, the side's tangent-plane projection folds, and the front tests (sectors from the
  /// front's links at a vertex where the front touches itself, crossings of front sides, front
  /// points inside) can pass a triangle that lies over triangles already made behind the front
  /// (the front then runs over itself: measured on the VMTK aorta wall at 1 mm, doc/remesh.md).
  /// Refused when it shares an edge with a triangle folded onto it (normals opposed), shares one
  /// vertex with a triangle whose wedge at that vertex overlaps its own (in the vertex's tangent
  /// plane), or, sharing no vertex, intersects a triangle (exact 3D test: any sheet, the opposite
  /// wall of a thin vessel included) or overlaps it in the candidate's plane (same sheet: normals
  /// within 60 degrees, heights within half the size).
  bool overlaps_mesh(int a, int b, int c, const Point_3& C, const Vector_3& tn, double h, double scale) const {
    const Point_3 &A = m_b.points[std::size_t(a)], &B = m_b.points[std::size_t(b)];
    const Kernel::Triangle_3 T(A, B, C);
    const Vector_3 n1 = normalized(tn);
    const Point_3 g = CGAL::centroid(A, B, C);
    const int ids[3] = {a, b, c};
    const Point_3* cp[3] = {&A, &B, &C};
    const Vector_3 t1 = normalized(B - A);
    const Frame F{A, t1, CGAL::cross_product(n1, t1), n1};
    auto shrunk2 = [&](const Point_3& p0, const Point_3& p1, const Point_3& p2) {
      Point_2 q[3] = {F(p0), F(p1), F(p2)};
      const Point_2 gc = CGAL::centroid(q[0], q[1], q[2]);
      for (auto& x : q) x = gc + 0.98 * (x - gc);
      return Kernel::Triangle_2(q[0], q[1], q[2]);
    };
    bool bad = false;
    m_tri_grid.query(g, 2.5 * scale, [&](int u) {
      if (bad || !m_b.triangle_alive[std::size_t(u)]) return;
      const auto& o = m_b.triangles[std::size_t(u)];
      const Point_3 *op[3] = {&m_b.points[std::size_t(o[0])], &m_b.points[std::size_t(o[1])], &m_b.points[std::size_t(o[2])]};
      int shared = 0, mine = -1, theirs = -1;
      for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j)
          if (ids[j] >= 0 && o[k] == ids[j]) {
            ++shared;
            mine = j;
            theirs = k;
          }
      const Vector_3 n2 = CGAL::cross_product(*op[1] - *op[0], *op[2] - *op[0]);
      if (shared >= 2) { // an edge in common: folded onto it?
        if (shared == 3 || n2 * n1 <= 0) bad = true;
        return;
      }
      if (shared == 1) { // a vertex in common: the two wedges at it must not overlap
        const int v = ids[mine];
        const auto nit = m_normal.find(v);
        if (nit == m_normal.end()) return;
        const Vector_3 nv = nit->second;
        Vector_3 tv = std::abs(nv.x()) < 0.6 ? CGAL::cross_product(nv, Vector_3(1, 0, 0)) : CGAL::cross_product(nv, Vector_3(0, 1, 0));
        tv = normalized(tv);
        const Frame fv{*cp[mine], tv, CGAL::cross_product(nv, tv), nv};
        const Point_2 o2 = fv(*cp[mine]);
        const Point_2 s1 = fv(*cp[(mine + 1) % 3]), e1 = fv(*cp[(mine + 2) % 3]);
        const Point_2 s2 = fv(*op[(theirs + 1) % 3]), e2 = fv(*op[(theirs + 2) % 3]);
        const double w1 = ccw_angle(o2, s1, e1), w2 = ccw_angle(o2, s2, e2);
        if (w1 > 0 && w1 < pi && w2 > 0 && w2 < pi) { // (a wedge flipped in this plane: no judgement)
        const double d12 = ccw_angle(o2, s1, s2), d21 = ccw_angle(o2, s2, s1);
        if (d12 < w1 - 1e-9 || d21 < w2 - 1e-9) {
          bad = true;
          return;
        }
        }
      } else {
        const Kernel::Triangle_3 U(*op[0], *op[1], *op[2]);
        if (CGAL::do_intersect(T, U)) {
          bad = true;
          return;
        }
      }
      const double l2 = length(n2);
      if (l2 <= 0 || n2 * n1 < 0.3 * l2) return;
      for (int k = 0; k < 3; ++k)
        if (std::abs((*op[k] - A) * n1) > 0.5 * h) return;
      if (CGAL::do_intersect(shrunk2(A, B, C), shrunk2(*op[0], *op[1], *op[2]))) bad = true;
    });
    return bad;
  }

  void link(int x, int y) {
    m_edges[x].next = y;
    m_edges[y].prev = x;
  }

  /// Two opposite front sides u->w and w->u close each other.
  void annihilate(int E) {
    if (!m_edges[E].alive) return;
    const int u = m_edges[E].a, w = m_edges[E].b;
    int F = -1;
    for (int o : m_out[w])
      if (m_edges[o].b == u) F = o;
    if (F < 0) return;
    const int pE = m_edges[E].prev, nE = m_edges[E].next, pF = m_edges[F].prev, nF = m_edges[F].next;
    if (nE == F && nF == E) {
    } else if (nE == F) {
      link(pE, nF);
    } else if (nF == E) {
      link(pF, nE);
    } else {
      link(pE, nF);
      link(pF, nE);
    }
    kill(E);
    kill(F);
  }

  void commit(int e, int a, int b, int p, int q, int pe, int ne, const Candidate& cand, int sector_out, int sector_in) {
    int c = cand.vertex;
    if (c < 0) c = new_point(cand.point);
    else ++m_stats.existing_point_closures;
    add_triangle(a, b, c);
    const int pp = m_edges[pe].prev, nn = m_edges[ne].next;
    if (c == p && c == q) {
      kill(e);
      kill(pe);
      kill(ne);
      return;
    }
    std::vector<int> created;
    if (c == p) {
      kill(e);
      kill(pe);
      const int x = make_edge(p, b);
      link(pp, x);
      link(x, ne);
      created.push_back(x);
    } else if (c == q) {
      kill(e);
      kill(ne);
      const int x = make_edge(a, q);
      link(pe, x);
      link(x, nn);
      created.push_back(x);
    } else if (cand.vertex < 0) {
      kill(e);
      const int x = make_edge(a, c), y = make_edge(c, b);
      link(pe, x);
      link(x, y);
      link(y, ne);
      created = {x, y};
    } else {
      kill(e);
      const int x = make_edge(a, c), y = make_edge(c, b);
      link(pe, x);
      link(x, sector_out);
      link(sector_in, y);
      link(y, ne);
      created = {x, y};
    }
    for (int x : created) annihilate(x);
  }

  Builder& m_b;
  const Patch_surface& m_surface;
  const Size_function& m_size;
  const Remesh_parameters& m_p;
  Remesh_statistics& m_stats;
  int m_patch;
  Point_grid m_grid;
  Point_grid m_tri_grid; // centroids of the patch's triangles (overlaps_mesh)
  int m_retreats_left = 200;
  std::size_t m_triangle_budget = std::numeric_limits<std::size_t>::max();
  std::size_t m_removed = 0; // triangles removed by retreats (not counted in the budget)
  std::vector<std::pair<int, int>> m_boundary;
  std::vector<Front_edge> m_edges;
  std::vector<std::vector<int>> m_out, m_in;
  std::unordered_map<int, Vector_3> m_normal;
  std::vector<int> m_tris; // triangles made in this patch
  std::vector<Point_3> m_retreat_centres;
};

// ------------------------------------------------------------------------------------------------
// Input checks and line discretisation.
// ------------------------------------------------------------------------------------------------
void check_input(const Labelled_surface<Surface_mesh>& input, const features::Feature_set& fs, const Size_function& size) {
  const Mesh& m = input.mesh;
  if (m.number_of_faces() == 0) throw Invalid_input("remesh: the input surface has no face");
  if (m.has_garbage()) throw Invalid_input("remesh: the input mesh has removed elements (call collect_garbage first)");
  if (!size) throw Invalid_input("remesh: no size function");
  for (FI f : m.faces())
    if (m.degree(f) != 3) throw Invalid_input("remesh: the input has a non-triangle face (" + std::to_string(std::size_t(f)) + ")");
  for (VI v : m.vertices()) {
    if (CGAL::Polygon_mesh_processing::is_non_manifold_vertex(v, m))
      throw Invalid_input("remesh: the input surface is not 2-manifold at vertex " + std::to_string(std::size_t(v)));
  }
  if (fs.face_patch.size() != m.number_of_faces() || fs.ridge_edge.size() != m.number_of_edges() ||
      fs.patch_label.size() != fs.patch_count)
    throw Invalid_input("remesh: the feature set does not describe this mesh (sizes differ)");
  for (FI f : m.faces())
    if (fs.face_patch[std::size_t(f)] < 0 || std::size_t(fs.face_patch[std::size_t(f)]) >= fs.patch_count)
      throw Invalid_input("remesh: face " + std::to_string(std::size_t(f)) + " has no valid patch id");
  std::vector<char> on_line(m.number_of_edges(), 0);
  for (const auto& line : fs.lines) {
    const std::size_t n = line.vertices.size();
    if (n < 2) throw Invalid_input("remesh: a feature line has fewer than 2 vertices");
    if (line.left_patch == line.right_patch)
      throw Invalid_input("remesh: feature line " + std::to_string(&line - fs.lines.data()) + " lies inside patch " +
                          std::to_string(line.left_patch) +
                          " (same patch on both sides): the front cannot advance along a slit; call "
                          "simplify_features() first (it drops such lines and merges small patches)");
    for (std::size_t i = 0; i + 1 < n + (line.closed ? 1 : 0); ++i) {
      const auto hh = CGAL::halfedge(line.vertices[i], line.vertices[(i + 1) % n], m);
      if (!hh.second) throw Invalid_input("remesh: a feature line follows a pair of vertices that is not an edge");
      on_line[std::size_t(m.edge(hh.first))] = 1;
    }
  }
  for (EI e : m.edges())
    if (m.is_border(e) && !on_line[std::size_t(e)])
      throw Invalid_input("remesh: the surface is open and border edge " + std::to_string(std::size_t(e)) +
                          " is not on a feature line (open surface without features)");
  for (VI v : m.vertices()) {
    const double h = size(m.point(v));
    if (!(h > 0) || !std::isfinite(h)) {
      std::ostringstream msg;
      msg << "remesh: the size must be positive and finite; it is " << h << " at " << m.point(v);
      throw Invalid_input(msg.str());
    }
  }
}

/// Points along a polyline at a spacing equal to the local size (ends kept).
std::vector<Point_3> discretise_polyline(const std::vector<Point_3>& poly, const Size_function& size, std::size_t min_segments) {
  // fine samples with cumulative integral of ds / h
  std::vector<Point_3> samples{poly[0]};
  std::vector<double> integral{0.0};
  for (std::size_t i = 0; i + 1 < poly.size(); ++i) {
    const Point_3 &p0 = poly[i], &p1 = poly[i + 1];
    const double len = std::sqrt(CGAL::squared_distance(p0, p1));
    if (len <= 0) continue;
    const double hm = size(CGAL::midpoint(p0, p1));
    const int sub = std::clamp(int(std::ceil(8.0 * len / hm)), 2, 100000);
    for (int k = 1; k <= sub; ++k) {
      const double s0 = double(k - 1) / sub, s1 = double(k) / sub;
      const Point_3 mid = p0 + (0.5 * (s0 + s1)) * (p1 - p0);
      const Point_3 end = p0 + s1 * (p1 - p0);
      integral.push_back(integral.back() + (len / sub) / size(mid));
      samples.push_back(end);
    }
  }
  const double total = integral.back();
  const std::size_t n = std::max<std::size_t>(min_segments, std::size_t(std::llround(total)));
  std::vector<Point_3> out{poly.front()};
  std::size_t j = 1;
  for (std::size_t k = 1; k < n; ++k) {
    const double target = total * double(k) / double(n);
    while (j + 1 < integral.size() && integral[j] < target) ++j;
    const double i0 = integral[j - 1], i1 = integral[j];
    const double s = i1 > i0 ? (target - i0) / (i1 - i0) : 0.0;
    out.push_back(samples[j - 1] + s * (samples[j] - samples[j - 1]));
  }
  out.push_back(poly.back());
  return out;
}

// ------------------------------------------------------------------------------------------------
// Cleanup on the halfedge mesh: swaps and smoothing (never across or on feature lines).
// ------------------------------------------------------------------------------------------------
struct Cleanup {
  Mesh& mesh;
  const std::vector<char>& fixed;
  const std::vector<int>& vertex_patch;
  const std::unordered_set<std::uint64_t>& line_edges;
  const std::vector<std::unique_ptr<Patch_surface>>& surfaces;
  const Remesh_parameters& p;
  Remesh_statistics& stats;

  static std::uint64_t undirected(std::size_t a, std::size_t b) { return directed_key(int(std::min(a, b)), int(std::max(a, b))); }

  Vector_3 fnormal(const Point_3& a, const Point_3& b, const Point_3& c) const { return CGAL::cross_product(b - a, c - a); }

  Swap_outcome try_swap(EI e) {
    HI h = mesh.halfedge(e);
    if (mesh.is_border(e)) return Swap_outcome::on_line;
    const VI u = mesh.source(h), w = mesh.target(h);
    if (line_edges.count(undirected(std::size_t(u), std::size_t(w)))) return Swap_outcome::on_line;
    const VI x = mesh.target(mesh.next(h)), y = mesh.target(mesh.next(mesh.opposite(h)));
    if (x == y || CGAL::halfedge(x, y, mesh).second) return Swap_outcome::edge_exists;
    const Point_3 &U = mesh.point(u), &W = mesh.point(w), &X = mesh.point(x), &Y = mesh.point(y);
    const double before = std::min(min_angle_deg(U, W, X), min_angle_deg(W, U, Y));
    const double after = std::min(min_angle_deg(X, Y, W), min_angle_deg(Y, X, U));
    if (after <= before + 1e-6) return Swap_outcome::not_better;
    const Vector_3 ref = normalized(normalized(fnormal(U, W, X)) + normalized(fnormal(W, U, Y)));
    const double cmax = std::cos(deg2rad(p.max_swap_normal_deg));
    const Vector_3 n1 = fnormal(X, Y, W), n2 = fnormal(Y, X, U);
    if (n1 * ref < cmax * length(n1) || n2 * ref < cmax * length(n2)) return Swap_outcome::normal_turn;
    CGAL::Euler::flip_edge(h, mesh);
    return Swap_outcome::swapped;
  }

  void swaps() {
    for (int pass = 0; pass < p.swap_passes; ++pass) {
      std::size_t done = 0;
      for (EI e : mesh.edges()) {
        const Swap_outcome r = try_swap(e);
        ++stats.swaps[std::size_t(r)];
        if (r == Swap_outcome::swapped) ++done;
      }
      if (done == 0) break;
    }
  }

  void smooth() {
    for (int pass = 0; pass < p.smoothing_passes; ++pass) {
      for (VI v : mesh.vertices()) {
        if (fixed[std::size_t(v)]) continue;
        const int patch = vertex_patch[std::size_t(v)];
        if (patch < 0) continue;
        double sx = 0, sy = 0, sz = 0;
        int k = 0;
        for (VI u : CGAL::vertices_around_target(mesh.halfedge(v), mesh)) {
          const Point_3& P = mesh.point(u);
          sx += P.x();
          sy += P.y();
          sz += P.z();
          ++k;
        }
        if (k < 3) continue;
        const Point_3 old = mesh.point(v);
        const Projection pr = surfaces[std::size_t(patch)]->project(Point_3(sx / k, sy / k, sz / k));
        double before = 180, after = 180;
        bool ok = true;
        const double cmax = std::cos(deg2rad(p.max_normal_deviation_deg));
        for (HI h : CGAL::halfedges_around_target(mesh.halfedge(v), mesh)) {
          if (mesh.is_border(h)) continue;
          const Point_3& P1 = mesh.point(mesh.target(mesh.next(h)));
          const Point_3& P2 = mesh.point(mesh.source(h));
          before = std::min(before, min_angle_deg(old, P1, P2));
          after = std::min(after, min_angle_deg(pr.point, P1, P2));
          const Vector_3 fn = fnormal(pr.point, P1, P2);
          if (fn * pr.normal < cmax * length(fn)) ok = false;
        }
        if (ok && after >= std::min(before, 30.0) - 1e-9) {
          mesh.point(v) = pr.point;
          ++stats.smoothing_moves;
        } else {
          ++stats.smoothing_refused;
        }
      }
    }
  }
};

} // namespace

namespace detail {

namespace {
// Cosine of the angle between the normals of two triangles sharing an edge (1 when either is degenerate).
double normal_cos(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d, const Point_3& e, const Point_3& f) {
  const Vector_3 n1 = CGAL::cross_product(b - a, c - a), n2 = CGAL::cross_product(e - d, f - d);
  const double l = std::sqrt(n1.squared_length() * n2.squared_length());
  return l > 0 ? (n1 * n2) / l : 1.0;
}
} // namespace

std::size_t collapse_folds(const std::vector<Point_3>& points, const std::vector<char>& fixed,
                           std::vector<std::array<int, 3>>& triangles, std::vector<char>& alive,
                           const Size_function& size, double fold_deg, double max_edge_rel) {
  if (!(fold_deg > 0)) return 0;
  const double fold_cos = -std::cos(deg2rad(fold_deg)); // normals farther apart than 180 - fold_deg
  std::vector<std::vector<int>> star(points.size());     // alive triangles of each point
  std::unordered_map<std::uint64_t, int> edge_tri;       // directed side -> its alive triangle
  auto link_in = [&](int t) {
    for (int k = 0; k < 3; ++k) {
      star[std::size_t(triangles[std::size_t(t)][k])].push_back(t);
      edge_tri[directed_key(triangles[std::size_t(t)][k], triangles[std::size_t(t)][(k + 1) % 3])] = t;
    }
  };
  for (std::size_t t = 0; t < triangles.size(); ++t)
    if (alive[t]) link_in(int(t));
  const auto P = [&](int v) -> const Point_3& { return points[std::size_t(v)]; };
  // Triangle t's points with point r read as k (the triangle after the collapse of r into k).
  auto relabel = [&](int t, int r, int k) {
    std::array<int, 3> O = triangles[std::size_t(t)];
    for (int& v : O)
      if (v == r) v = k;
    return O;
  };
  // The largest normal angle (as the smallest cosine) over the sides of the given triangles after
  // the collapse of r into k (`dead`: the two triangles on side (r, k), gone), each side against
  // the triangle across it: the alive triangle with the reversed side, found in edge_tri under the
  // reversed side itself or, for a side at k, under the same side at r (the link condition leaves
  // at most one of the two).
  auto worst_cos = [&](const std::vector<int>& tris, int r, int k, const std::vector<int>& dead) {
    double w = 1.0;
    auto is_dead = [&](int t) { return std::find(dead.begin(), dead.end(), t) != dead.end(); };
    auto across_of = [&](int t, int x, int y) {
      const int keys[3][2] = {{y, x}, {y == k ? r : -1, x}, {y, x == k ? r : -1}};
      for (const auto& kk : keys) {
        if (kk[0] < 0 || kk[1] < 0) continue;
        const auto it = edge_tri.find(directed_key(kk[0], kk[1]));
        if (it == edge_tri.end()) continue;
        const int o = it->second;
        if (o != t && alive[std::size_t(o)] && !is_dead(o)) return o;
      }
      return -1;
    };
    for (int t : tris) {
      if (is_dead(t)) continue;
      const std::array<int, 3> v = relabel(t, r, k);
      for (int i = 0; i < 3; ++i) {
        const int x = v[std::size_t(i)], y = v[std::size_t((i + 1) % 3)], z = v[std::size_t((i + 2) % 3)];
        const int across = across_of(t, x, y);
        if (across < 0) continue;
        const std::array<int, 3> O = relabel(across, r, k);
        int apex = -1;
        for (int m = 0; m < 3; ++m)
          if (O[std::size_t(m)] != x && O[std::size_t(m)] != y) apex = O[std::size_t(m)];
        if (apex < 0) continue;
        w = std::min(w, normal_cos(P(x), P(y), P(z), P(y), P(x), P(apex)));
      }
    }
    return w;
  };
  std::size_t collapses = 0;
  for (int pass = 0; pass < 4; ++pass) {
    std::size_t done = 0;
    for (std::size_t t0 = 0; t0 < triangles.size(); ++t0) {
      if (!alive[t0]) continue;
      for (int i = 0; i < 3 && alive[t0]; ++i) {
        const auto& T = triangles[t0];
        const int u = T[i], w = T[(i + 1) % 3], x = T[(i + 2) % 3];
        const auto it = edge_tri.find(directed_key(w, u));
        if (it == edge_tri.end() || !alive[std::size_t(it->second)]) continue;
        const int s0 = it->second;
        const auto& S = triangles[std::size_t(s0)];
        int y = -1;
        for (int m = 0; m < 3; ++m)
          if (S[m] != u && S[m] != w) y = S[m];
        if (normal_cos(P(u), P(w), P(x), P(w), P(u), P(y)) >= fold_cos) continue; // not a fold
        // Candidate collapses: the five sides of the two triangles, each way (r into k, r not fixed).
        const int sides[5][2] = {{u, w}, {w, x}, {x, u}, {u, y}, {y, w}};
        double best = fold_cos;
        int best_r = -1, best_k = -1;
        for (const auto& sd : sides)
          for (int dir = 0; dir < 2; ++dir) {
            const int r = sd[dir], k = sd[1 - dir];
            if (fixed[std::size_t(r)]) continue;
            if (CGAL::squared_distance(P(r), P(k)) > std::pow(max_edge_rel * size(CGAL::midpoint(P(r), P(k))), 2)) continue;
            // Link condition: the common neighbours of r and k are the two apexes of side (r, k).
            std::vector<int> nk, nr, dead;
            for (int o : star[std::size_t(k)])
              for (int m = 0; m < 3; ++m) nk.push_back(triangles[std::size_t(o)][m]);
            for (int o : star[std::size_t(r)]) {
              bool has_k = false;
              for (int m = 0; m < 3; ++m) {
                nr.push_back(triangles[std::size_t(o)][m]);
                has_k = has_k || triangles[std::size_t(o)][m] == k;
              }
              if (has_k) dead.push_back(o);
            }
            if (dead.size() != 2) continue;
            std::sort(nk.begin(), nk.end());
            nk.erase(std::unique(nk.begin(), nk.end()), nk.end());
            std::sort(nr.begin(), nr.end());
            nr.erase(std::unique(nr.begin(), nr.end()), nr.end());
            std::vector<int> common;
            std::set_intersection(nk.begin(), nk.end(), nr.begin(), nr.end(), std::back_inserter(common));
            if (common.size() != 4) continue; // r, k and the two apexes
            // The triangles around k after the collapse: none degenerate, no fold among their sides.
            std::vector<int> after = star[std::size_t(k)];
            after.insert(after.end(), star[std::size_t(r)].begin(), star[std::size_t(r)].end());
            std::sort(after.begin(), after.end());
            after.erase(std::unique(after.begin(), after.end()), after.end());
            bool degenerate = false;
            for (int o : after) {
              if (std::find(dead.begin(), dead.end(), o) != dead.end()) continue;
              const std::array<int, 3> O = relabel(o, r, k);
              if (min_angle_deg(P(O[0]), P(O[1]), P(O[2])) < 1.0) degenerate = true;
            }
            if (degenerate) continue;
            const double wc = worst_cos(after, r, k, dead);
            if (wc > best) {
              best = wc;
              best_r = r;
              best_k = k;
            }
          }
        if (best_r < 0) continue;
        // No new triangle may cross another triangle (exact), those sharing a point with it aside.
        const int r = best_r, k = best_k;
        // (A box test first: triangles apart from the new ones' box cannot cross them.)
        std::vector<std::array<int, 3>> fresh;
        CGAL::Bbox_3 fresh_box;
        for (int o : star[std::size_t(r)]) {
          const auto& O = triangles[std::size_t(o)];
          if (O[0] == k || O[1] == k || O[2] == k) continue;
          fresh.push_back(relabel(o, r, k));
          for (int v : fresh.back()) fresh_box += P(v).bbox();
        }
        bool crosses = false;
        for (std::size_t o = 0; o < triangles.size() && !crosses; ++o) {
          if (!alive[o]) continue;
          const auto& O = triangles[o];
          if (!CGAL::do_overlap(fresh_box, P(O[0]).bbox() + P(O[1]).bbox() + P(O[2]).bbox())) continue;
          for (const auto& F : fresh) {
            bool shares = false;
            for (int m = 0; m < 3; ++m)
              for (int n = 0; n < 3; ++n) shares = shares || O[m] == F[n] || O[m] == r;
            if (shares) continue;
            if (CGAL::do_intersect(Kernel::Triangle_3(P(F[0]), P(F[1]), P(F[2])),
                                   Kernel::Triangle_3(P(O[0]), P(O[1]), P(O[2])))) {
              crosses = true;
              break;
            }
          }
        }
        if (crosses) continue;
        // Apply: the two triangles on side (r, k) die, r's others take k.
        const std::vector<int> rstar = star[std::size_t(r)];
        for (int o : rstar) {
          auto& O = triangles[std::size_t(o)];
          for (int m = 0; m < 3; ++m) edge_tri.erase(directed_key(O[m], O[(m + 1) % 3]));
          for (int m = 0; m < 3; ++m) {
            auto& list = star[std::size_t(O[m])];
            list.erase(std::remove(list.begin(), list.end(), o), list.end());
          }
          if (O[0] == k || O[1] == k || O[2] == k) {
            alive[std::size_t(o)] = 0;
            continue;
          }
          for (int m = 0; m < 3; ++m)
            if (O[m] == r) O[m] = k;
          link_in(o);
        }
        ++collapses;
        ++done;
      }
    }
    if (done == 0) break;
  }
  return collapses;
}

} // namespace detail

const char* to_string(Candidate_outcome o) {
  switch (o) {
  case Candidate_outcome::accepted: return "accepted";
  case Candidate_outcome::wrong_orientation: return "wrong_orientation";
  case Candidate_outcome::crosses_front: return "crosses_front";
  case Candidate_outcome::outside_sector: return "outside_sector";
  case Candidate_outcome::contains_front_point: return "contains_front_point";
  case Candidate_outcome::too_close: return "too_close";
  case Candidate_outcome::poor_quality: return "poor_quality";
  case Candidate_outcome::overlaps_mesh: return "overlaps_mesh";
  default: return "?";
  }
}

const char* to_string(Swap_outcome o) {
  switch (o) {
  case Swap_outcome::swapped: return "swapped";
  case Swap_outcome::not_better: return "not_better";
  case Swap_outcome::on_line: return "on_line";
  case Swap_outcome::edge_exists: return "edge_exists";
  case Swap_outcome::normal_turn: return "normal_turn";
  default: return "?";
  }
}

std::string to_string(const Remesh_statistics& s) {
  std::ostringstream o;
  o << "patches " << s.patches << " (seeded " << s.seeded_patches << "), lines " << s.lines << ", line points "
    << s.line_points << "\n";
  o << "vertices " << s.vertices << ", faces " << s.faces << ", new points " << s.new_points
    << ", closures on existing points " << s.existing_point_closures << ", quality relaxations " << s.relaxations << ", retreats " << s.retreats << " (" << s.retreat_triangles
    << " triangles), loop fills " << s.loop_fills << " (" << s.loop_fill_triangles << " triangles), patch retries "
    << s.patch_retries << ", patch merges " << s.patch_merges << ", fold collapses " << s.fold_collapses << "\n";
  o << "candidates:";
  for (std::size_t i = 0; i < s.refusals.size(); ++i) o << " " << to_string(Candidate_outcome(i)) << " " << s.refusals[i];
  o << "\nswaps:";
  for (std::size_t i = 0; i < s.swaps.size(); ++i) o << " " << to_string(Swap_outcome(i)) << " " << s.swaps[i];
  o << "\nsmoothing moves " << s.smoothing_moves << ", refused " << s.smoothing_refused << "\n";
  o << "seconds: lines " << s.seconds_lines << ", front " << s.seconds_front << ", cleanup " << s.seconds_cleanup
    << ", total " << s.seconds_total << "\n";
  return o.str();
}

namespace detail {
std::vector<std::pair<std::size_t, std::size_t>> intersecting_face_pairs(const Surface_mesh& mesh); // simplify_features.cpp
}

namespace {

// A patch that could not be meshed after every retry (remesh_surface may merge it and start again).
class Patch_failure : public Algorithm_failure {
public:
  Patch_failure(const std::string& what, std::size_t patch) : Algorithm_failure(what), patch(patch) {}
  std::size_t patch;
};

Remesh_result remesh_once(const Labelled_surface<Surface_mesh>& input, const features::Feature_set& fs,
                          const Size_function& size, const Remesh_parameters& params, Logger& logger) {
  Stopwatch total;
  check_input(input, fs, size);
  if (params.quality_levels_deg.empty()) throw Invalid_input("remesh: no quality level");
  const Mesh& old = input.mesh;
  Remesh_result result;
  Remesh_statistics& st = result.statistics;
  st.patches = fs.patch_count;
  st.lines = fs.lines.size();

  // Expected number of points: refuse absurd sizes before allocating.
  {
    double expected = 0;
    for (FI f : old.faces()) {
      const HI h = old.halfedge(f);
      const Point_3 &a = old.point(old.source(h)), &b = old.point(old.target(h)), &c = old.point(old.target(old.next(h)));
      const double hs = size(CGAL::centroid(a, b, c));
      expected += 0.5 * length(CGAL::cross_product(b - a, c - a)) / (0.433 * hs * hs);
    }
    if (expected > double(params.max_vertices))
      throw Resource_error("remesh: the size field asks for about " + std::to_string(std::size_t(expected)) +
                           " points, more than max_vertices = " + std::to_string(params.max_vertices));
  }
  // Grid cell: median size at the old vertices.
  std::vector<double> hs;
  for (VI v : old.vertices()) hs.push_back(size(old.point(v)));
  std::nth_element(hs.begin(), hs.begin() + hs.size() / 2, hs.end());
  const double cell = hs[hs.size() / 2];

  Builder B;
  Stopwatch sw;
  // 1. lines
  std::unordered_map<std::size_t, int> corner_id;
  auto line_point = [&](const Point_3& p) {
    B.points.push_back(p);
    B.on_line.push_back(1);
    B.vertex_patch.push_back(-1);
    ++st.line_points;
    return int(B.points.size()) - 1;
  };
  std::map<std::pair<std::size_t, std::size_t>, int> endpoint_pairs;
  for (const auto& line : fs.lines)
    if (!line.closed) {
      const std::pair<std::size_t, std::size_t> k = // a copy: std::minmax returns references to its temporaries
          std::minmax(std::size_t(line.vertices.front()), std::size_t(line.vertices.back()));
      ++endpoint_pairs[{k.first, k.second}];
    }
  std::vector<std::vector<int>> line_chain(fs.lines.size());
  for (std::size_t li = 0; li < fs.lines.size(); ++li) {
    const auto& line = fs.lines[li];
    std::vector<Point_3> poly;
    for (VI v : line.vertices) poly.push_back(old.point(v));
    if (line.closed) poly.push_back(old.point(line.vertices.front()));
    std::size_t min_seg = 1;
    if (line.closed || line.vertices.front() == line.vertices.back()) min_seg = 3;
    else {
      const std::pair<std::size_t, std::size_t> k = // a copy: std::minmax returns references to its temporaries
          std::minmax(std::size_t(line.vertices.front()), std::size_t(line.vertices.back()));
      if (endpoint_pairs[{k.first, k.second}] > 1) min_seg = 2;
    }
    const std::vector<Point_3> pts = discretise_polyline(poly, size, min_seg);
    std::vector<int>& chain = line_chain[li];
    if (line.closed) {
      for (std::size_t i = 0; i + 1 < pts.size(); ++i) chain.push_back(line_point(pts[i]));
      chain.push_back(chain.front());
    } else {
      auto corner = [&](VI v) {
        auto it = corner_id.find(std::size_t(v));
        if (it != corner_id.end()) return it->second;
        const int id = line_point(old.point(v));
        corner_id[std::size_t(v)] = id;
        return id;
      };
      chain.push_back(corner(line.vertices.front()));
      for (std::size_t i = 1; i + 1 < pts.size(); ++i) chain.push_back(line_point(pts[i]));
      chain.push_back(corner(line.vertices.back()));
    }
    for (std::size_t i = 0; i + 1 < chain.size(); ++i)
      B.line_edges.insert(Cleanup::undirected(std::size_t(chain[i]), std::size_t(chain[i + 1])));
  }
  st.seconds_lines = sw.seconds();
  sw.restart();

  // 2. fronts, patch by patch. A patch whose front fails (Algorithm_failure: stalled after every
  // recovery, or running over itself) is rolled back and meshed again with the other placement,
  // then with the other placement at 0.85 x the size inside the patch (the lines keep their
  // points); only when every attempt fails is the failure thrown, with what to try.
  std::vector<std::unique_ptr<Patch_surface>> surfaces(fs.patch_count);
  for (std::size_t pi = 0; pi < fs.patch_count; ++pi) {
    double expected = 0;
    for (FI f : old.faces())
      if (fs.face_patch[std::size_t(f)] == int(pi)) {
        const HI h = old.halfedge(f);
        const Point_3 &a = old.point(old.source(h)), &b = old.point(old.target(h)), &c = old.point(old.target(old.next(h)));
        const double hf = size(CGAL::centroid(a, b, c));
        expected += 0.5 * length(CGAL::cross_product(b - a, c - a)) / (0.433 * hf * hf);
      }
    const Placement other = params.placement == Placement::quadratic ? Placement::linear : Placement::quadratic;
    struct Attempt {
      Placement placement;
      double size_scale;
    };
    const Attempt attempts[] = {{params.placement, 1.0}, {other, 1.0}, {other, 0.85}};
    std::string failures;
    bool done = false;
    for (const Attempt& at : attempts) {
      surfaces[pi] = std::make_unique<Patch_surface>(old, fs.face_patch, int(pi), at.placement);
      if (surfaces[pi]->faces().empty()) {
        done = true;
        break;
      }
      Remesh_parameters pp = params;
      pp.placement = at.placement;
      const Size_function scaled = [&size, k = at.size_scale](const Point_3& x) { return k * size(x); };
      const Size_function& patch_size = at.size_scale == 1.0 ? size : scaled;
      // snapshot of the builder: the patch's points and triangles are appended, so a failed
      // attempt is undone by truncation
      const std::size_t n_points = B.points.size(), n_triangles = B.triangles.size();
      Patch_front front(B, *surfaces[pi], patch_size, pp, st, int(pi), cell);
      front.set_triangle_budget(std::size_t(2.0 * expected / (at.size_scale * at.size_scale)) + 64);
      for (std::size_t li = 0; li < fs.lines.size(); ++li) {
        const auto& line = fs.lines[li];
        const auto hh = CGAL::halfedge(line.vertices[0], line.vertices[1], old).first;
        const FI left = old.face(hh), right = old.face(old.opposite(hh));
        const bool on_left = left != Mesh::null_face() && fs.face_patch[std::size_t(left)] == int(pi);
        const bool on_right = right != Mesh::null_face() && fs.face_patch[std::size_t(right)] == int(pi);
        const auto& ch = line_chain[li];
        if (on_left)
          for (std::size_t i = 0; i + 1 < ch.size(); ++i) front.add_boundary_edge(ch[i], ch[i + 1]);
        if (on_right)
          for (std::size_t i = 0; i + 1 < ch.size(); ++i) front.add_boundary_edge(ch[i + 1], ch[i]);
      }
      try {
        if (!front.has_boundary()) front.seed(surfaces[pi]->faces().front(), old);
        front.run(logger);
        done = true;
        break;
      } catch (const Algorithm_failure& e) {
        logger.progress_end();
        for (std::size_t t = n_triangles; t < B.triangles.size(); ++t)
          if (B.triangle_alive[t]) {
            const auto& tr = B.triangles[t];
            for (int k = 0; k < 3; ++k) B.directed_edges.erase(directed_key(tr[k], tr[(k + 1) % 3]));
          }
        B.points.resize(n_points);
        B.on_line.resize(n_points);
        B.vertex_patch.resize(n_points);
        B.triangles.resize(n_triangles);
        B.triangle_patch.resize(n_triangles);
        B.triangle_alive.resize(n_triangles);
        ++st.patch_retries;
        std::ostringstream one;
        one << (failures.empty() ? "" : "; ") << (at.placement == Placement::quadratic ? "quadratic" : "linear")
            << " placement at " << at.size_scale << " x size: " << e.what();
        failures += one.str();
        logger.info("remesh: patch " + std::to_string(pi) + " failed (" + e.what() + "), retrying");
      }
    }
    if (!done)
      throw Patch_failure("remesh: patch " + std::to_string(pi) + " (label " + std::to_string(fs.patch_label[pi]) +
                              ") could not be meshed: " + failures +
                              ". Try another size, a larger ridge angle (fewer, larger patches), or smoothing the "
                              "surface more before remeshing",
                          pi);
  }
  st.seconds_front = sw.seconds();
  sw.restart();

  // 2b. folds the fronts or their loop fills left (two triangles nearly back to back across a side,
  // e.g. at a closed thin end): repaired by collapsing a short side (doc/remesh.md, session 11)
  st.fold_collapses = detail::collapse_folds(B.points, B.on_line, B.triangles, B.triangle_alive, size, params.fold_repair_deg,
                                             params.fold_collapse_max_edge_rel);

  // 3. the halfedge mesh, then cleanup
  Mesh& out = result.surface.mesh;
  // points no alive triangle uses (inside a retreat's hole) are dropped: renumber
  std::vector<int> remap(B.points.size(), -1);
  std::size_t alive_triangles = 0;
  for (std::size_t t = 0; t < B.triangles.size(); ++t)
    if (B.triangle_alive[t]) {
      ++alive_triangles;
      for (int k = 0; k < 3; ++k) remap[std::size_t(B.triangles[t][k])] = 0;
    }
  std::vector<char> fixed;
  std::vector<int> vpatch;
  out.reserve(B.points.size(), 3 * alive_triangles / 2, alive_triangles);
  for (std::size_t i = 0; i < B.points.size(); ++i) {
    if (remap[i] < 0) {
      if (B.on_line[i]) throw Algorithm_failure("remesh: a feature line point was left without triangle");
      continue;
    }
    remap[i] = int(out.add_vertex(B.points[i]));
    fixed.push_back(B.on_line[i]);
    vpatch.push_back(B.vertex_patch[i]);
  }
  std::unordered_set<std::uint64_t> line_edges;
  for (std::uint64_t k : B.line_edges)
    line_edges.insert(Cleanup::undirected(std::size_t(remap[std::size_t(k >> 32)]), std::size_t(remap[std::size_t(k & 0xffffffffu)])));
  auto labels = face_labels(out, wall_label);
  std::vector<int> out_patch;                            // per new face: its patch (swaps never cross a line)
  std::vector<std::size_t> patch_faces(fs.patch_count, 0); // per patch: its new faces
  for (std::size_t t = 0; t < B.triangles.size(); ++t) {
    if (!B.triangle_alive[t]) continue;
    const auto& tr = B.triangles[t];
    const FI f = out.add_face(VI(remap[tr[0]]), VI(remap[tr[1]]), VI(remap[tr[2]]));
    if (f == Mesh::null_face())
      throw Algorithm_failure("remesh: the new triangles do not form a 2-manifold surface (triangle " +
                              std::to_string(t) + " of patch " + std::to_string(B.triangle_patch[t]) + ")");
    labels[f] = fs.patch_label[std::size_t(B.triangle_patch[t])];
    if (out_patch.size() <= std::size_t(f)) out_patch.resize(std::size_t(f) + 1, -1);
    out_patch[std::size_t(f)] = B.triangle_patch[t];
    ++patch_faces[std::size_t(B.triangle_patch[t])];
  }
  Cleanup cleanup{out, fixed, vpatch, line_edges, surfaces, params, st};
  cleanup.swaps();
  cleanup.smooth();
  cleanup.swaps();
  st.seconds_cleanup = sw.seconds();
  result.surface.names = input.names;
  for (std::size_t li = 0; li < fs.lines.size(); ++li) {
    New_line nl;
    nl.closed = fs.lines[li].closed;
    nl.source_line = li;
    auto ch = line_chain[li];
    if (nl.closed) ch.pop_back();
    for (int v : ch) nl.vertices.push_back(VI(remap[std::size_t(v)]));
    result.lines.push_back(std::move(nl));
  }
  st.vertices = out.number_of_vertices();
  st.faces = out.number_of_faces();
  if (params.check_result) {
    std::string why;
    if (!valid_like_input(out, old, &why)) {
      // Triangles that cross: of two patches (each front sees only its own patch's triangles, e.g.
      // the two sides of a closed end thinner than the size), the smaller patch can be merged into
      // a neighbour; within one patch (the front or the cleanup folded it), that patch.
      for (const auto& [f, g] : detail::intersecting_face_pairs(out)) {
        const int pf = out_patch[f], pg = out_patch[g];
        const std::size_t worse = patch_faces[std::size_t(pf)] <= patch_faces[std::size_t(pg)] ? std::size_t(pf) : std::size_t(pg);
        throw Patch_failure("remesh: the new surface is not valid (triangles of patches " + std::to_string(pf) + " and " +
                                std::to_string(pg) + " cross): " + why,
                            worse);
      }
      throw Algorithm_failure("remesh: the new surface is not valid: " + why);
    }
  }
  st.seconds_total = total.seconds();
  return result;
}

} // namespace

Remesh_result remesh_surface(const Labelled_surface<Surface_mesh>& input, const features::Feature_set& fs,
                             const Size_function& size, const Remesh_parameters& params, Logger& logger) {
  Stopwatch total;
  features::Feature_set merged;
  const features::Feature_set* current = &fs;
  std::size_t merges = 0, retries = 0;
  while (true) {
    try {
      Remesh_result r = remesh_once(input, *current, size, params, logger);
      r.statistics.patch_merges = merges;
      r.statistics.patch_retries += retries;
      r.statistics.seconds_total = total.seconds();
      return r;
    } catch (const Patch_failure& e) {
      logger.progress_end();
      if (int(merges) >= params.max_patch_merges) throw Algorithm_failure(e.what());
      features::Feature_set next;
      try {
        next = merge_patch(input, *current, e.patch);
      } catch (const Invalid_input&) {
        throw Algorithm_failure(e.what()); // no neighbour of its label: nothing to merge into
      }
      ++merges;
      retries += 3;
      logger.info("remesh: patch " + std::to_string(e.patch) + " could not be meshed; merged into a neighbour (" +
                  std::to_string(next.patch_count) + " patches), meshing again");
      merged = std::move(next);
      current = &merged;
    }
  }
}

bool valid_like_input(const Surface_mesh& out, const Surface_mesh& input, std::string* why) {
  bool open = false;
  for (EI e : input.edges())
    if (input.is_border(e)) open = true;
  const surface::Surface_report rep = surface::check_surface(out);
  surface::Check_parameters cp;
  cp.self_intersections = false;
  const std::size_t input_inward = open ? 0 : surface::check_surface(input, cp).inward_components;
  const bool ok = rep.faces > 0 && (open || rep.closed()) && rep.manifold() && rep.inconsistent_edges == 0 &&
                  rep.inward_components <= input_inward && rep.self_intersecting_pairs == 0 && rep.degenerate_faces == 0;
  if (!ok && why) *why = surface::to_text(rep, open);
  return ok;
}

features::Feature_set label_features(const Labelled_surface<Surface_mesh>& input) {
  const Mesh& m = input.mesh;
  if (m.has_garbage()) throw Invalid_input("label_features: the mesh has removed elements (call collect_garbage first)");
  for (FI f : m.faces())
    if (m.degree(f) != 3) throw Invalid_input("label_features: the input has a non-triangle face");
  auto lab = m.property_map<FI, int>(face_label_property);
  auto label = [&](FI f) { return lab.second ? lab.first[f] : wall_label; };
  features::Feature_set fs;
  fs.ridge_edge.assign(m.number_of_edges(), 0);
  fs.corner_vertex.assign(m.number_of_vertices(), 0);
  fs.face_patch.assign(m.number_of_faces(), -1);
  std::vector<int> degree(m.number_of_vertices(), 0);
  for (EI e : m.edges()) {
    const HI h = m.halfedge(e);
    const bool ridge = m.is_border(e) || label(m.face(h)) != label(m.face(m.opposite(h)));
    if (ridge) {
      fs.ridge_edge[std::size_t(e)] = 1;
      ++degree[std::size_t(m.source(h))];
      ++degree[std::size_t(m.target(h))];
    }
  }
  // patches
  for (FI f0 : m.faces()) {
    if (fs.face_patch[std::size_t(f0)] >= 0) continue;
    const int id = int(fs.patch_count++);
    fs.patch_label.push_back(label(f0));
    std::vector<FI> stack{f0};
    fs.face_patch[std::size_t(f0)] = id;
    while (!stack.empty()) {
      const FI f = stack.back();
      stack.pop_back();
      for (HI h : CGAL::halfedges_around_face(m.halfedge(f), m)) {
        if (fs.ridge_edge[std::size_t(m.edge(h))]) continue;
        const FI g = m.face(m.opposite(h));
        if (g != Mesh::null_face() && fs.face_patch[std::size_t(g)] < 0) {
          fs.face_patch[std::size_t(g)] = id;
          stack.push_back(g);
        }
      }
    }
  }
  for (VI v : m.vertices())
    if (degree[std::size_t(v)] != 0 && degree[std::size_t(v)] != 2) fs.corner_vertex[std::size_t(v)] = 1;
  // lines
  std::vector<char> used(m.number_of_edges(), 0);
  auto walk = [&](HI h0, bool closed_allowed) {
    features::Feature_line line;
    HI h = h0;
    line.vertices.push_back(m.source(h));
    while (true) {
      used[std::size_t(m.edge(h))] = 1;
      const VI t = m.target(h);
      if (fs.corner_vertex[std::size_t(t)]) {
        line.vertices.push_back(t);
        break;
      }
      if (t == line.vertices.front() && closed_allowed) {
        line.closed = true;
        break;
      }
      line.vertices.push_back(t);
      HI next;
      bool found = false;
      for (HI g : CGAL::halfedges_around_source(t, m))
        if (fs.ridge_edge[std::size_t(m.edge(g))] && !used[std::size_t(m.edge(g))]) {
          next = g;
          found = true;
          break;
        }
      if (!found) break;
      h = next;
    }
    const HI first = CGAL::halfedge(line.vertices[0], line.vertices[1], m).first;
    const FI l = m.face(first), r = m.face(m.opposite(first));
    line.left_patch = l == Mesh::null_face() ? -1 : fs.face_patch[std::size_t(l)];
    line.right_patch = r == Mesh::null_face() ? -1 : fs.face_patch[std::size_t(r)];
    fs.lines.push_back(std::move(line));
  };
  for (VI v : m.vertices())
    if (fs.corner_vertex[std::size_t(v)])
      for (HI g : CGAL::halfedges_around_source(v, m))
        if (fs.ridge_edge[std::size_t(m.edge(g))] && !used[std::size_t(m.edge(g))]) walk(g, false);
  for (EI e : m.edges())
    if (fs.ridge_edge[std::size_t(e)] && !used[std::size_t(e)]) walk(m.halfedge(e), true);
  return fs;
}

std::vector<double> edge_size_ratios(const Surface_mesh& mesh, const Size_function& size) {
  std::vector<double> r;
  r.reserve(mesh.number_of_edges());
  for (EI e : mesh.edges()) {
    const Point_3 &a = mesh.point(mesh.vertex(e, 0)), &b = mesh.point(mesh.vertex(e, 1));
    r.push_back(std::sqrt(CGAL::squared_distance(a, b)) / size(CGAL::midpoint(a, b)));
  }
  return r;
}

double polyline_hausdorff(const std::vector<Point_3>& a, bool a_closed, const std::vector<Point_3>& b, bool b_closed,
                          int samples_per_segment) {
  auto segments = [](const std::vector<Point_3>& p, bool closed) {
    std::vector<Kernel::Segment_3> s;
    for (std::size_t i = 0; i + 1 < p.size(); ++i) s.emplace_back(p[i], p[i + 1]);
    if (closed && p.size() > 2) s.emplace_back(p.back(), p.front());
    return s;
  };
  const auto sa = segments(a, a_closed), sb = segments(b, b_closed);
  auto one_sided = [&](const std::vector<Kernel::Segment_3>& from, const std::vector<Kernel::Segment_3>& to) {
    double worst = 0;
    for (const auto& s : from)
      for (int k = 0; k <= samples_per_segment; ++k) {
        const Point_3 x = s.source() + (double(k) / samples_per_segment) * (s.target() - s.source());
        double best = std::numeric_limits<double>::infinity();
        for (const auto& t : to) best = std::min(best, CGAL::squared_distance(x, t));
        worst = std::max(worst, best);
      }
    return std::sqrt(worst);
  };
  return std::max(one_sided(sa, sb), one_sided(sb, sa));
}

} // namespace cgal_vasc::remesh

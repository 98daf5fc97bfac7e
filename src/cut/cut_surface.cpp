// Cutting branches (paper 3.4): geodesic contour + average plane, plane + box, automatic ends.
#include <cgal_vasc/cut/cut_surface.h>
#include <cgal_vasc/cut/internal/border_cycles.h>

#include <cgal_vasc/core/exceptions.h>

#include <CGAL/Polygon_mesh_processing/bbox.h>
#include <CGAL/boost/graph/Euler_operations.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <queue>
#include <set>
#include <sstream>

namespace cgal_vasc::cut {

using V = Surface_mesh::Vertex_index;
using F = Surface_mesh::Face_index;
using H = Surface_mesh::Halfedge_index;
using E = Surface_mesh::Edge_index;

namespace {

// ---------------------------------------------------------------------------------------------
// helpers

void check_triangle_mesh(Surface_mesh& m, const char* what) {
  if (m.number_of_faces() == 0)
    throw Invalid_input(std::string(what) + ": the surface has no face");
  if (m.has_garbage())
    m.collect_garbage();
  for (F f : m.faces())
    if (m.degree(f) != 3)
      throw Invalid_input(std::string(what) + ": face " + std::to_string(std::size_t(f)) + " is not a triangle");
}

double bbox_diagonal(const Surface_mesh& m) {
  const auto bb = CGAL::Polygon_mesh_processing::bbox(m);
  return std::sqrt(CGAL::square(bb.xmax() - bb.xmin()) + CGAL::square(bb.ymax() - bb.ymin()) +
                   CGAL::square(bb.zmax() - bb.zmin()));
}

std::array<V, 3> face_vertices(const Surface_mesh& m, F f) {
  H h = m.halfedge(f);
  return {m.source(h), m.target(h), m.target(m.next(h))};
}

Point_3 face_centroid(const Surface_mesh& m, F f) {
  auto v = face_vertices(m, f);
  return CGAL::centroid(m.point(v[0]), m.point(v[1]), m.point(v[2]));
}

/// Closest point of triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5), as
/// barycentric coordinates.
std::array<double, 3> closest_barycentric(const Point_3& p, const Point_3& a, const Point_3& b, const Point_3& c) {
  const Vector_3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab * ap, d2 = ac * ap;
  if (d1 <= 0 && d2 <= 0)
    return {1, 0, 0};
  const Vector_3 bp = p - b;
  const double d3 = ab * bp, d4 = ac * bp;
  if (d3 >= 0 && d4 <= d3)
    return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Vector_3 cp = p - c;
  const double d5 = ab * cp, d6 = ac * cp;
  if (d6 >= 0 && d5 <= d6)
    return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return {1 - v - w, v, w};
}

struct Surface_location {
  F face;
  std::array<double, 3> bary{};
  Point_3 point;
  double distance = 0;
};

Surface_location locate(const Surface_mesh& m, const Point_3& p) {
  Surface_location best;
  best.distance = std::numeric_limits<double>::infinity();
  for (F f : m.faces()) {
    auto v = face_vertices(m, f);
    const auto b = closest_barycentric(p, m.point(v[0]), m.point(v[1]), m.point(v[2]));
    const Point_3 q(b[0] * m.point(v[0]).x() + b[1] * m.point(v[1]).x() + b[2] * m.point(v[2]).x(),
                    b[0] * m.point(v[0]).y() + b[1] * m.point(v[1]).y() + b[2] * m.point(v[2]).y(),
                    b[0] * m.point(v[0]).z() + b[1] * m.point(v[1]).z() + b[2] * m.point(v[2]).z());
    const double d = std::sqrt(CGAL::squared_distance(p, q));
    if (d < best.distance) {
      best.distance = d;
      best.face = f;
      best.bary = b;
      best.point = q;
    }
  }
  return best;
}

std::string str(const Point_3& p) {
  std::ostringstream o;
  o << p.x() << "," << p.y() << "," << p.z();
  return o.str();
}

// ---------------------------------------------------------------------------------------------
// the level set of a vertex field

struct Contour {
  std::vector<F> faces;            // crossed faces of the chosen component
  std::size_t components = 0;      // components of the whole level set
  Point_3 centroid;
  Vector_3 normal;                 // least-squares normal, oriented towards increasing field
  double rms = 0;
  double length = 0;
  double axis_ratio = 1;       // smallest / middle eigenvalue of the band's normal covariance
  bool from_elements = false;  // normal from the band's element normals (else contour least squares)
};

/// Crossing test: a vertex is "above" when field >= level.
struct Level_set {
  const Surface_mesh& m;
  const std::vector<double>& d;
  double level;
  bool above(V v) const { return d[v] >= level; }
  bool crosses(V a, V b) const { return above(a) != above(b) && std::isfinite(d[a]) && std::isfinite(d[b]); }
  bool crosses(F f) const {
    auto v = face_vertices(m, f);
    return crosses(v[0], v[1]) || crosses(v[1], v[2]) || crosses(v[2], v[0]);
  }
  Point_3 crossing(V a, V b) const {
    const double t = (level - d[a]) / (d[b] - d[a]);
    return m.point(a) + t * (m.point(b) - m.point(a));
  }
};

/// Components of the level set (crossed faces joined through crossed edges).
std::vector<std::vector<F>> level_set_components(const Level_set& ls) {
  const Surface_mesh& m = ls.m;
  std::vector<int> comp(m.num_faces(), -1);
  std::vector<std::vector<F>> out;
  for (F f : m.faces()) {
    if (comp[f] >= 0 || !ls.crosses(f))
      continue;
    std::vector<F> c;
    std::queue<F> q;
    q.push(f);
    comp[f] = int(out.size());
    while (!q.empty()) {
      F g = q.front();
      q.pop();
      c.push_back(g);
      for (H h : m.halfedges_around_face(m.halfedge(g))) {
        if (!ls.crosses(m.source(h), m.target(h)))
          continue;
        F o = m.face(m.opposite(h));
        if (o != Surface_mesh::null_face() && comp[o] < 0) {
          comp[o] = comp[f];
          q.push(o);
        }
      }
    }
    out.push_back(std::move(c));
  }
  return out;
}

/// Average plane of a contour component (paper 3.4 "average plane (normal and centroid) of the
/// elements cut by the contour"). Centroid: length-weighted centroid of the contour segments.
/// Normal: the direction most nearly perpendicular to the normals of the elements in a band of
/// the field around the contour (smallest eigenvector of sum A_f n_f n_f^T), which is the vessel
/// axis for a tube even when the contour itself is tilted (a point source on the side wall makes
/// geodesic circles tilt by about atan((pi r)^2 / (4 r L)) at distance L); when the band is not
/// tube-like (eigenvalue ratio above 0.3), the least-squares normal of the contour segments.
/// Oriented towards increasing field.
Contour fit_contour(const Level_set& ls, std::vector<F> faces, double band_diameters) {
  const Surface_mesh& m = ls.m;
  Contour c;
  c.faces = std::move(faces);
  struct Seg {
    Point_3 p, q;
  };
  std::vector<Seg> segs;
  Vector_3 uphill(0, 0, 0);
  for (F f : c.faces) {
    std::vector<Point_3> pts;
    for (H h : m.halfedges_around_face(m.halfedge(f))) {
      V a = m.source(h), b = m.target(h);
      if (ls.crosses(a, b)) {
        pts.push_back(ls.crossing(a, b));
        const Vector_3 e = ls.above(b) ? m.point(b) - m.point(a) : m.point(a) - m.point(b);
        uphill = uphill + e;
      }
    }
    if (pts.size() == 2)
      segs.push_back({pts[0], pts[1]});
  }
  double total = 0;
  Eigen::Vector3d cen = Eigen::Vector3d::Zero();
  for (const auto& s : segs) {
    const double l = std::sqrt(CGAL::squared_distance(s.p, s.q));
    total += l;
    cen += l * Eigen::Vector3d((s.p.x() + s.q.x()) / 2, (s.p.y() + s.q.y()) / 2, (s.p.z() + s.q.z()) / 2);
  }
  if (!(total > 0))
    throw Algorithm_failure("cut: the geodesic contour has zero length");
  cen /= total;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& s : segs) {
    const Eigen::Vector3d p(s.p.x(), s.p.y(), s.p.z()), q(s.q.x(), s.q.y(), s.q.z());
    const double l = (q - p).norm();
    const Eigen::Vector3d mid = (p + q) / 2 - cen, dir = q - p;
    cov += l * (mid * mid.transpose() + dir * dir.transpose() / 12.0);
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  Eigen::Vector3d n = es.eigenvectors().col(0);
  c.rms = std::sqrt(std::max(0.0, es.eigenvalues()(0)) / total);
  c.length = total;
  // The band of elements around the contour: |d - level| <= band_diameters * (length / pi).
  const double w = band_diameters * total / M_PI;
  std::vector<char> in_band(m.num_faces(), 0);
  std::queue<F> q;
  for (F f : c.faces) {
    in_band[f] = 1;
    q.push(f);
  }
  Eigen::Matrix3d ncov = Eigen::Matrix3d::Zero();
  while (!q.empty()) {
    F f = q.front();
    q.pop();
    auto v = face_vertices(m, f);
    const Vector_3 an = CGAL::cross_product(m.point(v[1]) - m.point(v[0]), m.point(v[2]) - m.point(v[0])) * 0.5;
    const double area = std::sqrt(an.squared_length());
    if (area > 0) {
      const Eigen::Vector3d un(an.x() / area, an.y() / area, an.z() / area);
      ncov += area * un * un.transpose();
    }
    for (H h : m.halfedges_around_face(m.halfedge(f))) {
      if (m.is_border(m.opposite(h)))
        continue;
      F o = m.face(m.opposite(h));
      if (in_band[o])
        continue;
      bool inside = true;
      for (V x : face_vertices(m, o))
        inside = inside && std::abs(ls.d[x] - ls.level) <= w;
      if (inside) {
        in_band[o] = 1;
        q.push(o);
      }
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ns(ncov);
  c.axis_ratio = ns.eigenvalues()(1) > 0 ? ns.eigenvalues()(0) / ns.eigenvalues()(1) : 1.0;
  if (c.axis_ratio < 0.3) {
    n = ns.eigenvectors().col(0);
    c.from_elements = true;
    // Refine: the band becomes the slab |n.(p - c)| <= w around the current plane (connected to
    // the contour), whose element normals give the next axis and whose area centroid the next
    // centre: independent of how the geodesic contour itself is tilted.
    for (int iteration = 0; iteration < 4; ++iteration) {
      auto in_slab = [&](F f) {
        for (V x : face_vertices(m, f)) {
          const Point_3& p = m.point(x);
          if (std::abs(n.x() * (p.x() - cen.x()) + n.y() * (p.y() - cen.y()) + n.z() * (p.z() - cen.z())) > w)
            return false;
        }
        return true;
      };
      std::vector<char> seen(m.num_faces(), 0);
      std::queue<F> sq;
      for (F f : c.faces)
        if (in_slab(f)) {
          seen[f] = 1;
          sq.push(f);
        }
      Eigen::Matrix3d scov = Eigen::Matrix3d::Zero();
      Eigen::Vector3d scen = Eigen::Vector3d::Zero();
      double sarea = 0;
      while (!sq.empty()) {
        F f = sq.front();
        sq.pop();
        auto v = face_vertices(m, f);
        const Vector_3 an = CGAL::cross_product(m.point(v[1]) - m.point(v[0]), m.point(v[2]) - m.point(v[0])) * 0.5;
        const double area = std::sqrt(an.squared_length());
        if (area > 0) {
          const Eigen::Vector3d un(an.x() / area, an.y() / area, an.z() / area);
          scov += area * un * un.transpose();
          const Point_3 g = face_centroid(m, f);
          scen += area * Eigen::Vector3d(g.x(), g.y(), g.z());
          sarea += area;
        }
        for (H h : m.halfedges_around_face(m.halfedge(f))) {
          if (m.is_border(m.opposite(h)))
            continue;
          F o = m.face(m.opposite(h));
          if (!seen[o] && in_slab(o)) {
            seen[o] = 1;
            sq.push(o);
          }
        }
      }
      if (!(sarea > 0))
        break;
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ss(scov);
      const double ratio = ss.eigenvalues()(1) > 0 ? ss.eigenvalues()(0) / ss.eigenvalues()(1) : 1.0;
      if (!(ratio < 0.3))
        break;
      Eigen::Vector3d next = ss.eigenvectors().col(0);
      if (next.dot(n) < 0)
        next = -next;
      c.axis_ratio = ratio;
      const bool converged = (next - n).norm() < 1e-6;
      n = next;
      cen = scen / sarea;
      if (converged)
        break;
    }
  }
  c.centroid = Point_3(cen.x(), cen.y(), cen.z());
  c.normal = Vector_3(n.x(), n.y(), n.z());
  if (c.normal * uphill < 0)
    c.normal = -c.normal;
  return c;
}

// ---------------------------------------------------------------------------------------------
// the plane cut

struct Plane_cut_request {
  Cut_plane plane;
  std::function<bool(F)> eligible;   // empty: every face
  std::vector<F> hint_faces;         // choose the plane loop overlapping these most
  std::optional<Point_3> hint_point; // ... or nearest to this point
  bool all_components = false;       // cut every loop (box method)
  std::optional<V> keep_vertex;      // must not be removed
  std::string what = "cut";
};

struct Plane_cut_outcome {
  std::size_t loops = 0, snapped = 0, created = 0, split = 0, removed = 0;
};

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x)
    x = parent[x] = parent[parent[x]];
  return x;
}

/// Builds a new mesh with the faces not removed (labels carried), unreferenced vertices dropped.
void rebuild_without(Surface_mesh& m, const std::vector<char>& removed) {
  auto labels = face_labels(m);
  Surface_mesh out;
  auto out_labels = face_labels(out);
  std::vector<V> map(m.num_vertices());
  for (F f : m.faces()) {
    if (removed[f])
      continue;
    for (V v : face_vertices(m, f))
      map[v] = V(0); // mark used
  }
  for (V v : m.vertices())
    if (map[v].is_valid())
      map[v] = out.add_vertex(m.point(v));
  for (F f : m.faces()) {
    if (removed[f])
      continue;
    auto v = face_vertices(m, f);
    F nf = out.add_face(map[v[0]], map[v[1]], map[v[2]]);
    if (nf == Surface_mesh::null_face())
      throw Algorithm_failure("cut: removing the far side would leave a non-manifold surface");
    out_labels[nf] = labels[f];
  }
  m = std::move(out);
}

Plane_cut_outcome plane_cut(Surface_mesh& input, const Plane_cut_request& req, const Cut_params& params) {
  // Work on a copy (same indices) so that a refused cut leaves the input untouched.
  Surface_mesh m = input;
  Plane_cut_outcome out;
  const Vector_3 n = req.plane.normal;
  const Point_3 c = req.plane.point;
  auto labels = face_labels(m);
  std::vector<double> s(m.num_vertices());
  std::vector<int> sigma(m.num_vertices());
  for (V v : m.vertices()) {
    s[v] = (m.point(v) - c) * n;
    double len = 0;
    int k = 0;
    if (!m.is_isolated(v))
      for (H h : m.halfedges_around_target(m.halfedge(v))) {
        len += std::sqrt(CGAL::squared_distance(m.point(m.source(h)), m.point(v)));
        ++k;
      }
    const double tol = k > 0 ? params.snap_fraction * len / k : 0.0;
    sigma[v] = std::abs(s[v]) <= tol ? 0 : (s[v] > 0 ? 1 : -1);
  }
  auto edge_touches = [&](V a, V b) { return sigma[a] == 0 || sigma[b] == 0 || sigma[a] * sigma[b] < 0; };
  std::vector<char> touching(m.num_faces(), 0);
  for (F f : m.faces()) {
    if (req.eligible && !req.eligible(f))
      continue;
    auto v = face_vertices(m, f);
    bool pos = false, neg = false, zero = false;
    for (V x : v) {
      pos |= sigma[x] > 0;
      neg |= sigma[x] < 0;
      zero |= sigma[x] == 0;
    }
    touching[f] = zero || (pos && neg);
  }
  std::vector<int> parent(m.num_faces());
  std::iota(parent.begin(), parent.end(), 0);
  for (F f : m.faces()) {
    if (!touching[f])
      continue;
    for (H h : m.halfedges_around_face(m.halfedge(f))) {
      F o = m.face(m.opposite(h));
      if (o != Surface_mesh::null_face() && touching[o] && edge_touches(m.source(h), m.target(h)))
        parent[find_root(parent, int(f))] = find_root(parent, int(o));
    }
  }
  std::map<int, std::vector<F>> comps;
  for (F f : m.faces())
    if (touching[f])
      comps[find_root(parent, int(f))].push_back(f);
  if (comps.empty())
    throw Invalid_input(req.what + ": the plane through " + str(c) + " does not meet the surface" +
                        (req.eligible ? " inside the box" : ""));
  std::vector<char> region(m.num_faces(), 0);
  if (req.all_components) {
    for (auto& [r, fs] : comps)
      for (F f : fs)
        region[f] = 1;
    out.loops = comps.size();
  } else {
    std::set<F> hint;
    for (F f : req.hint_faces) {
      hint.insert(f);
      for (H h : m.halfedges_around_face(m.halfedge(f)))
        if (!m.is_border(m.opposite(h)))
          hint.insert(m.face(m.opposite(h)));
    }
    int best = -1;
    std::size_t best_overlap = 0;
    double best_dist = std::numeric_limits<double>::infinity();
    for (auto& [r, fs] : comps) {
      std::size_t overlap = 0;
      double dist = std::numeric_limits<double>::infinity();
      for (F f : fs) {
        overlap += hint.count(f);
        if (req.hint_point)
          dist = std::min(dist, CGAL::squared_distance(face_centroid(m, f), *req.hint_point));
      }
      if (overlap > best_overlap || (overlap == best_overlap && dist < best_dist)) {
        best = r;
        best_overlap = overlap;
        best_dist = dist;
      }
    }
    for (F f : comps[best])
      region[f] = 1;
    out.loops = 1;
  }

  // Fig. 9: snap the region's near-plane vertices onto the plane.
  auto on_plane = m.add_property_map<V, char>("v:cut_on_plane", 0).first;
  auto sval = m.add_property_map<V, double>("v:cut_s", 0.0).first;
  auto freg = m.add_property_map<F, char>("f:cut_region", 0).first;
  for (V v : m.vertices())
    sval[v] = s[v];
  for (F f : m.faces())
    if (region[f]) {
      freg[f] = 1;
      for (V v : face_vertices(m, f))
        if (sigma[v] == 0 && !on_plane[v]) {
          m.point(v) = m.point(v) - s[v] * n;
          sval[v] = 0;
          on_plane[v] = 1;
          ++out.snapped;
        }
    }
  // Split the region's crossing edges at the plane.
  std::vector<H> to_split;
  {
    std::set<E> seen;
    for (F f : m.faces())
      if (freg[f])
        for (H h : m.halfedges_around_face(m.halfedge(f))) {
          V a = m.source(h), b = m.target(h);
          if (!on_plane[a] && !on_plane[b] && sval[a] * sval[b] < 0 && seen.insert(m.edge(h)).second)
            to_split.push_back(h);
        }
  }
  std::set<F> polygons;
  for (H h : to_split) {
    V a = m.source(h), b = m.target(h);
    const double t = sval[a] / (sval[a] - sval[b]);
    const Point_3 p = m.point(a) + t * (m.point(b) - m.point(a));
    H hn = CGAL::Euler::split_edge(h, m);
    V nv = m.target(hn);
    m.point(nv) = p;
    sval[nv] = 0;
    on_plane[nv] = 1;
    ++out.created;
    for (H g : {hn, m.opposite(hn)})
      if (!m.is_border(g))
        polygons.insert(m.face(g));
  }
  // Triangulate the split faces: first chords between on-plane vertices, then the best diagonal.
  auto min_angle = [&](V a, V b, V d) {
    auto ang = [&](V p, V q, V r) {
      const Vector_3 u = m.point(q) - m.point(p), w = m.point(r) - m.point(p);
      const double den = std::sqrt(u.squared_length() * w.squared_length());
      return den > 0 ? std::acos(std::clamp(u * w / den, -1.0, 1.0)) : 0.0;
    };
    return std::min({ang(a, b, d), ang(b, d, a), ang(d, a, b)});
  };
  std::vector<F> work(polygons.begin(), polygons.end());
  while (!work.empty()) {
    F f = work.back();
    work.pop_back();
    if (m.degree(f) <= 3)
      continue;
    ++out.split;
    std::vector<H> ring;
    for (H h : m.halfedges_around_face(m.halfedge(f)))
      ring.push_back(h);
    const std::size_t k = ring.size();
    H h1, h2;
    bool found = false;
    for (std::size_t i = 0; i < k && !found; ++i)
      for (std::size_t j = i + 2; j < k && !found; ++j) {
        if (i == 0 && j == k - 1)
          continue; // adjacent
        V a = m.target(ring[i]), b = m.target(ring[j]);
        if (on_plane[a] && on_plane[b] && !CGAL::halfedge(a, b, m).second) {
          h1 = ring[i];
          h2 = ring[j];
          found = true;
        }
      }
    if (!found && k == 4) {
      // quad: the diagonal giving the larger minimum angle
      V q0 = m.target(ring[0]), q1 = m.target(ring[1]), q2 = m.target(ring[2]), q3 = m.target(ring[3]);
      const double a02 = std::min(min_angle(q0, q1, q2), min_angle(q0, q2, q3));
      const double a13 = std::min(min_angle(q1, q2, q3), min_angle(q1, q3, q0));
      const bool ok02 = !CGAL::halfedge(q0, q2, m).second, ok13 = !CGAL::halfedge(q1, q3, m).second;
      if (ok02 && (a02 >= a13 || !ok13)) {
        h1 = ring[0];
        h2 = ring[2];
        found = true;
      } else if (ok13) {
        h1 = ring[1];
        h2 = ring[3];
        found = true;
      }
    }
    if (!found)
      throw Algorithm_failure("cut: cannot triangulate a cut face of " + std::to_string(k) + " vertices");
    const int label = labels[f];
    const char reg = freg[f];
    H hn = CGAL::Euler::split_face(h1, h2, m);
    for (H g : {hn, m.opposite(hn)}) {
      labels[m.face(g)] = label;
      freg[m.face(g)] = reg;
      work.push_back(m.face(g));
    }
  }
  // Sides of the faces; cut edges separate a region face of the removed side (+) from one of the
  // kept side (-) along on-plane vertices.
  auto side = [&](F f) {
    double sum = 0;
    for (V v : face_vertices(m, f))
      if (!on_plane[v])
        sum += sval[v];
    return sum > 0 ? 1 : (sum < 0 ? -1 : 0);
  };
  std::vector<char> cut_edge(m.num_edges(), 0);
  std::vector<F> seeds;
  std::vector<char> keep_side_face(m.num_faces(), 0);
  std::size_t n_cut_edges = 0;
  for (E e : m.edges()) {
    H h = m.halfedge(e);
    if (m.is_border(e) || !on_plane[m.source(h)] || !on_plane[m.target(h)])
      continue;
    F f = m.face(h), g = m.face(m.opposite(h));
    if (!freg[f] && !freg[g])
      continue;
    const int sf = side(f), sg = side(g);
    if (sf * sg >= 0)
      continue;
    cut_edge[e] = 1;
    ++n_cut_edges;
    seeds.push_back(sf > 0 ? f : g);
    keep_side_face[sf > 0 ? g : f] = 1;
  }
  if (n_cut_edges == 0)
    throw Algorithm_failure(req.what + ": the plane through " + str(c) + " makes no cut loop");
  // Flood the removed side from the cut loop, never across it.
  std::vector<char> removed(m.num_faces(), 0);
  std::queue<F> q;
  for (F f : seeds)
    if (!removed[f]) {
      removed[f] = 1;
      q.push(f);
    }
  while (!q.empty()) {
    F f = q.front();
    q.pop();
    if (keep_side_face[f])
      throw Algorithm_failure(req.what + ": the cut loop of the plane through " + str(c) +
                              " does not separate the branch (the part beyond it wraps around to the kept side)");
    for (H h : m.halfedges_around_face(m.halfedge(f))) {
      if (cut_edge[m.edge(h)] || m.is_border(m.opposite(h)))
        continue;
      F o = m.face(m.opposite(h));
      if (!removed[o]) {
        removed[o] = 1;
        q.push(o);
      }
    }
  }
  if (req.keep_vertex)
    for (F f : m.faces())
      if (removed[f])
        for (V v : face_vertices(m, f))
          if (v == *req.keep_vertex)
            throw Algorithm_failure(req.what + ": the part beyond the cut loop holds the source point: the plane through " +
                                    str(c) + " does not separate the branch from the source");
  for (F f : m.faces())
    out.removed += removed[f];
  m.remove_property_map(on_plane);
  m.remove_property_map(sval);
  m.remove_property_map(freg);
  rebuild_without(m, removed);
  input = std::move(m);
  return out;
}

Cut_result cut_along_contour(Surface_mesh& m, const std::vector<double>& d, double level, V keep,
                             std::optional<F> through_face, const std::optional<Point_3>& hint_point,
                             bool remove_uphill, const Cut_params& params, const std::string& what) {
  Level_set ls{m, d, level};
  auto comps = level_set_components(ls);
  if (comps.empty())
    throw Invalid_input(what + ": no geodesic contour at level " + std::to_string(level) + " mm");
  std::size_t pick = 0;
  bool picked = false;
  if (through_face)
    for (std::size_t i = 0; i < comps.size() && !picked; ++i)
      if (std::find(comps[i].begin(), comps[i].end(), *through_face) != comps[i].end()) {
        pick = i;
        picked = true;
      }
  if (!picked && hint_point) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < comps.size(); ++i)
      for (F f : comps[i]) {
        const double dd = CGAL::squared_distance(face_centroid(m, f), *hint_point);
        if (dd < best) {
          best = dd;
          pick = i;
        }
      }
  }
  Contour ct = fit_contour(ls, comps[pick], params.axis_band_diameters);
  Cut_result r;
  r.level = level;
  r.source_vertex = std::size_t(keep);
  r.contour_faces = ct.faces.size();
  r.contour_components = comps.size();
  r.contour_plane_rms = ct.rms;
  r.axis_eigen_ratio = ct.axis_ratio;
  r.normal_from_elements = ct.from_elements;
  r.plane.point = ct.centroid;
  r.plane.normal = remove_uphill ? ct.normal : -ct.normal;
  Plane_cut_request req;
  req.plane = r.plane;
  req.hint_faces = ct.faces;
  req.hint_point = hint_point ? *hint_point : ct.centroid;
  req.keep_vertex = keep;
  req.what = what;
  auto o = plane_cut(m, req, params);
  r.loops_cut = o.loops;
  r.vertices_snapped = o.snapped;
  r.vertices_created = o.created;
  r.faces_split = o.split;
  r.faces_removed = o.removed;
  return r;
}


/// Total length of the level set at `level`.
double level_set_length(const Surface_mesh& m, const std::vector<double>& d, double level) {
  Level_set ls{m, d, level};
  double total = 0;
  for (F f : m.faces()) {
    std::vector<Point_3> pts;
    for (H h : m.halfedges_around_face(m.halfedge(f)))
      if (ls.crosses(m.source(h), m.target(h)))
        pts.push_back(ls.crossing(m.source(h), m.target(h)));
    if (pts.size() == 2)
      total += std::sqrt(CGAL::squared_distance(pts[0], pts[1]));
  }
  return total;
}

double mean_edge_length(const Surface_mesh& m) {
  double total = 0;
  for (E e : m.edges())
    total += std::sqrt(CGAL::squared_distance(m.point(m.vertex(e, 0)), m.point(m.vertex(e, 1))));
  return m.number_of_edges() ? total / m.number_of_edges() : 0.0;
}

} // namespace

std::vector<std::vector<V>> internal::border_cycles(const Surface_mesh& m) {
  std::vector<std::vector<V>> cycles;
  std::vector<bool> seen(m.num_halfedges(), false);
  for (H h : m.halfedges()) {
    if (!m.is_border(h) || seen[h])
      continue;
    std::vector<V> cyc;
    H g = h;
    do {
      seen[g] = true;
      cyc.push_back(m.source(g));
      g = m.next(g);
    } while (g != h && cyc.size() <= m.num_halfedges());
    cycles.push_back(std::move(cyc));
  }
  return cycles;
}

// -----------------------------------------------------------------------------------------------

Cut_result cut_by_geodesic_contour(Labelled_surface<Surface_mesh>& surface, const Point_3& at,
                                   const std::optional<Point_3>& source, const Cut_params& params, Logger& logger) {
  Surface_mesh& m = surface.mesh;
  check_triangle_mesh(m, "geodesic cut");
  if (!(params.snap_fraction >= 0 && params.snap_fraction < 0.5))
    throw Invalid_input("geodesic cut: snap_fraction must be in [0, 0.5)");
  const double diag = bbox_diagonal(m);
  const Surface_location loc = locate(m, at);
  if (loc.distance > 0.25 * diag)
    throw Invalid_input("geodesic cut: the point " + str(at) + " is " + std::to_string(loc.distance) +
                        " mm from the surface (more than a quarter of its bounding-box diagonal)");
  Geodesic_solver solver(m, params.geodesic);
  const auto fv = face_vertices(m, loc.face);
  V src;
  if (source) {
    src = nearest_vertex(m, *source);
  } else {
    const V click = fv[std::max_element(loc.bary.begin(), loc.bary.end()) - loc.bary.begin()];
    const auto dc = solver.distances({click});
    double best = -1;
    for (V v : m.vertices())
      if (std::isfinite(dc[v]) && dc[v] > best) {
        best = dc[v];
        src = v;
      }
  }
  if (solver.components()[src] != solver.components()[fv[0]])
    throw Invalid_input("geodesic cut: the source " + (source ? str(*source) : std::string("vertex")) +
                        " is not on the connected part of the surface clicked at " + str(at));
  const auto d = solver.distances({src});
  const double level = loc.bary[0] * d[fv[0]] + loc.bary[1] * d[fv[1]] + loc.bary[2] * d[fv[2]];
  if (!(level > 0))
    throw Invalid_input("geodesic cut: the cut point " + str(at) + " is at the source");
  logger.verbose("geodesic cut: source vertex " + std::to_string(std::size_t(src)) + " at " + str(m.point(src)) +
                 ", contour level " + std::to_string(level) + " mm");
  return cut_along_contour(m, d, level, src, loc.face, loc.point, true, params, "geodesic cut");
}

Cut_result cut_by_plane(Labelled_surface<Surface_mesh>& surface, const Cut_plane& plane, const Box& box,
                        const Cut_params& params, Logger& logger) {
  Surface_mesh& m = surface.mesh;
  check_triangle_mesh(m, "plane cut");
  const double len = std::sqrt(plane.normal.squared_length());
  if (!(len > 0) || !std::isfinite(len))
    throw Invalid_input("plane cut: the plane normal is zero or not finite");
  for (int k = 0; k < 3; ++k)
    if (!(box.min[k] <= box.max[k]))
      throw Invalid_input("plane cut: the box minimum exceeds its maximum on axis " + std::to_string(k));
  if (!(params.snap_fraction >= 0 && params.snap_fraction < 0.5))
    throw Invalid_input("plane cut: snap_fraction must be in [0, 0.5)");
  Plane_cut_request req;
  req.plane = Cut_plane{plane.point, plane.normal / len};
  req.eligible = [&](F f) { return box.contains(face_centroid(m, f)); };
  req.all_components = true;
  req.what = "plane cut";
  auto o = plane_cut(m, req, params);
  Cut_result r;
  r.plane = req.plane;
  r.loops_cut = o.loops;
  r.vertices_snapped = o.snapped;
  r.vertices_created = o.created;
  r.faces_split = o.split;
  r.faces_removed = o.removed;
  logger.verbose("plane cut: " + std::to_string(o.loops) + " loop(s), " + std::to_string(o.removed) + " faces removed");
  return r;
}

std::vector<V> geodesic_extremities(const Surface_mesh& m, double radius_rel, const Geodesic_params& params) {
  Geodesic_solver solver(m, params);
  const auto& comp = solver.components();
  std::vector<V> tips;
  std::set<int> done;
  for (V v0 : m.vertices()) {
    if (m.is_isolated(v0) || done.count(comp[v0]))
      continue;
    done.insert(comp[v0]);
    const auto d0 = solver.distances({v0});
    V a = v0;
    for (V v : m.vertices())
      if (comp[v] == comp[v0] && d0[v] > d0[a])
        a = v;
    const auto da = solver.distances({a});
    double dmax = 0;
    for (V v : m.vertices())
      if (comp[v] == comp[v0])
        dmax = std::max(dmax, da[v]);
    const double rho = radius_rel * dmax;
    tips.push_back(a);
    for (V v : m.vertices()) {
      if (comp[v] != comp[v0] || m.is_isolated(v))
        continue;
      bool local = true;
      for (V w : m.vertices_around_target(m.halfedge(v)))
        if (da[w] > da[v] || (da[w] == da[v] && w < v))
          local = false;
      if (!local)
        continue;
      // a maximum within geodesic (graph) radius rho
      std::map<V, double> dist;
      std::priority_queue<std::pair<double, V>, std::vector<std::pair<double, V>>, std::greater<>> pq;
      dist[v] = 0;
      pq.push({0, v});
      while (!pq.empty() && local) {
        auto [dd, u] = pq.top();
        pq.pop();
        if (dd > dist[u])
          continue;
        if (da[u] > da[v])
          local = false;
        for (H h : m.halfedges_around_target(m.halfedge(u))) {
          V w = m.source(h);
          const double nd = dd + std::sqrt(CGAL::squared_distance(m.point(u), m.point(w)));
          if (nd <= rho && (!dist.count(w) || nd < dist[w])) {
            dist[w] = nd;
            pq.push({nd, w});
          }
        }
      }
      if (local)
        tips.push_back(v);
    }
  }
  return tips;
}

Ends_statistics cut_vessel_ends(Labelled_surface<Surface_mesh>& surface, double n_diameters, const Cut_params& params,
                                Logger& logger) {
  Surface_mesh& m = surface.mesh;
  if (!(n_diameters > 0) || !std::isfinite(n_diameters))
    throw Invalid_input("auto-ends cut: the distance must be a positive number of diameters, got " +
                        std::to_string(n_diameters));
  check_triangle_mesh(m, "auto-ends cut");
  Ends_statistics stats;
  const auto cycles = internal::border_cycles(m);
  struct End {
    bool loop;
    std::vector<Point_3> points; // loop vertices, or the tip
    Point_3 centre;
  };
  std::vector<End> ends;
  if (!cycles.empty()) {
    for (const auto& cyc : cycles) {
      End e{true, {}, {}};
      double x = 0, y = 0, z = 0;
      for (V v : cyc) {
        e.points.push_back(m.point(v));
        x += m.point(v).x();
        y += m.point(v).y();
        z += m.point(v).z();
      }
      e.centre = Point_3(x / cyc.size(), y / cyc.size(), z / cyc.size());
      ends.push_back(e);
    }
  } else {
    for (V v : geodesic_extremities(m, 0.05, params.geodesic))
      ends.push_back(End{false, {m.point(v)}, m.point(v)});
  }
  logger.info("auto-ends cut: " + std::to_string(ends.size()) + (cycles.empty() ? " tips" : " open loops"));
  if (!(params.min_end_diameter >= 0) || !(params.min_end_diameter_edges >= 0) ||
      !std::isfinite(params.min_end_diameter) || !std::isfinite(params.min_end_diameter_edges))
    throw Invalid_input("auto-ends cut: the minimum end diameter must be a finite number >= 0");
  // The relative bound applies to closed tips only: an open loop is an opening of the input that is
  // capped anyway, whatever its size.
  const double tip_bound = std::max(params.min_end_diameter, params.min_end_diameter_edges * mean_edge_length(m));
  stats.min_tip_diameter = tip_bound;
  for (const auto& e : ends) {
    End_result er;
    er.open_loop = e.loop;
    er.end_point = e.centre;
    // Find the end again on the current surface (earlier cuts may have removed it).
    std::vector<V> sources;
    std::map<Point_3, V> where;
    for (V v : m.vertices())
      where.emplace(m.point(v), v);
    for (const Point_3& p : e.points) {
      auto it = where.find(p);
      if (it != where.end())
        sources.push_back(it->second);
    }
    if (sources.size() != e.points.size()) {
      er.outcome = End_outcome::overlaps_previous;
      ++stats.overlaps_previous;
      stats.ends.push_back(er);
      continue;
    }
    Geodesic_solver solver(m, params.geodesic);
    const auto d = solver.distances(sources);
    double diameter = 0;
    if (e.loop) {
      Vector_3 N(0, 0, 0);
      for (std::size_t i = 0; i < e.points.size(); ++i)
        N = N + CGAL::cross_product(e.points[i] - e.centre, e.points[(i + 1) % e.points.size()] - e.centre);
      diameter = 2.0 * std::sqrt(0.5 * std::sqrt(N.squared_length()) / M_PI);
    } else {
      // D = P(t)/pi at the first level t where P(t)/pi <= t: one diameter in from the tip.
      const double h = 0.5 * mean_edge_length(m);
      double dmax = 0;
      for (V v : m.vertices())
        if (std::isfinite(d[v]))
          dmax = std::max(dmax, d[v]);
      for (double t = h; t < dmax; t += h) {
        const double D = level_set_length(m, d, t) / M_PI;
        if (D <= t) {
          diameter = D;
          break;
        }
      }
    }
    er.diameter = diameter;
    const double bound = e.loop ? params.min_end_diameter : tip_bound;
    if (diameter > 0 && diameter < bound) {
      er.outcome = End_outcome::too_narrow;
      ++stats.too_narrow;
      stats.ends.push_back(er);
      logger.info("auto-ends cut: end at " + str(e.centre) + " skipped: diameter " + std::to_string(diameter) +
                  " mm is below the minimum " + std::to_string(bound) + " mm");
      continue;
    }
    V keep = sources.front();
    for (V v : m.vertices())
      if (std::isfinite(d[v]) && d[v] > d[keep])
        keep = v;
    const double level = n_diameters * diameter;
    Level_set ls{m, d, level};
    const auto comps = level_set_components(ls);
    if (!(diameter > 0) || comps.size() != 1 || !(level < d[keep])) {
      er.outcome = End_outcome::branch_too_short;
      ++stats.branch_too_short;
      stats.ends.push_back(er);
      logger.info("auto-ends cut: end at " + str(e.centre) + " skipped: branch shorter than " +
                  std::to_string(n_diameters) + " diameters (" + std::to_string(comps.size()) + " contour pieces)");
      continue;
    }
    try {
      er.cut = cut_along_contour(m, d, level, keep, std::nullopt, std::nullopt, false, params, "auto-ends cut");
      er.outcome = End_outcome::cut;
      ++stats.cut;
    } catch (const Algorithm_failure& ex) {
      er.outcome = End_outcome::not_separating;
      ++stats.not_separating;
      logger.info(std::string("auto-ends cut: end at ") + str(e.centre) + " skipped: " + ex.what());
    }
    stats.ends.push_back(er);
  }
  return stats;
}

} // namespace cgal_vasc::cut

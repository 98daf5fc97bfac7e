// Exact conflict tests, quality measures and the tiling post-condition of the advancing-front mesher.
#include <cgal_vasc/aft/internal/aft_internal.h>
#include <cgal_vasc/surface/exact_triangles.h>

#include <CGAL/Gmpzf.h>
#include <CGAL/QP_functions.h>
#include <CGAL/QP_models.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace cgal_vasc::aft::internal {

namespace {
constexpr double rad_to_deg = 57.29577951308232;
} // namespace

double mean_ratio(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d) {
  const Vector_3 ab = b - a, ac = c - a, ad = d - a;
  const double v6 = CGAL::determinant(ab, ac, ad); // 6 V
  if (!(v6 > 0))
    return v6 < 0 ? -1.0 : 0.0;
  const double l2 = ab.squared_length() + ac.squared_length() + ad.squared_length() + (c - b).squared_length() +
                    (d - b).squared_length() + (d - c).squared_length();
  return 12.0 * std::cbrt(0.25 * v6 * v6) / l2; // (3V)^(2/3) = (v6/2)^(2/3)
}

std::array<double, 6> dihedrals(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d) {
  // Outward normals of the faces opposite each vertex, from the vertex order alone (no sign test,
  // which is meaningless for a nearly flat tetrahedron): for a positive (a,b,c,d) the outward faces
  // are (b,c,d), (a,d,c), (a,b,d), (a,c,b).
  Vector_3 n[4];
  double len[4];
  n[0] = CGAL::cross_product(c - b, d - b);
  n[1] = CGAL::cross_product(d - a, c - a);
  n[2] = CGAL::cross_product(b - a, d - a);
  n[3] = CGAL::cross_product(c - a, b - a);
  for (int k = 0; k < 4; ++k)
    len[k] = std::sqrt(n[k].squared_length());
  std::array<double, 6> out{};
  int e = 0;
  for (int k = 0; k < 4; ++k)
    for (int l = k + 1; l < 4; ++l) {
      const double denom = len[k] * len[l];
      double cs = denom > 0 ? -(n[k] * n[l]) / denom : 1.0;
      cs = std::max(-1.0, std::min(1.0, cs));
      out[e++] = std::acos(cs) * rad_to_deg;
    }
  return out;
}

namespace {
// Largest and smallest cosine of the six dihedral angles (same normals as dihedrals()).
inline void dihedral_cos_range(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d,
                               double& max_cos, double& min_cos) {
  double cs[4][4];
  dihedral_cosines(a, b, c, d, cs, 1.0);
  max_cos = -1.0;
  min_cos = 1.0;
  for (int k = 0; k < 4; ++k)
    for (int l = k + 1; l < 4; ++l) {
      max_cos = std::max(max_cos, cs[k][l]);
      min_cos = std::min(min_cos, cs[k][l]);
    }
  max_cos = std::max(-1.0, std::min(1.0, max_cos));
  min_cos = std::max(-1.0, std::min(1.0, min_cos));
}
} // namespace

void dihedral_min_max(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d, double& min_deg,
                      double& max_deg) {
  // acos is decreasing: the smallest angle is acos of the largest cosine (2 acos instead of 6).
  double max_cos, min_cos;
  dihedral_cos_range(a, b, c, d, max_cos, min_cos);
  min_deg = std::acos(max_cos) * rad_to_deg;
  max_deg = std::acos(min_cos) * rad_to_deg;
}

double min_dihedral(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d) {
  return std::acos(dihedral_max_cos(a, b, c, d)) * rad_to_deg; // the same cosine as dihedral_cos_range's max
}

bool triangles_conflict(const std::vector<Point_3>& P, const u32* t1, const u32* t2) {
  return surface::triangles_conflict(P, t1, t2); // the project's one exact test (surface/exact_triangles.h)
}

namespace {
// One oriented face in check_faces' buckets: the bucket is the face's smallest point index, the
// entry holds the other two (ascending) and source << 1 | parity (source: the tetrahedron's index,
// or tets.size() + the boundary face's index; parity: of the permutation sorting the face's points,
// i.e. its orientation class). 12 bytes (session 13: 20 before, written twice).
struct Tiling_entry {
  u32 k1, k2, sp;
};
// The sorted points of face (a, b, c) and the parity of the permutation sorting it.
inline void sorted_face(u32 a, u32 b, u32 c, u32 k[3], u32& parity) {
  k[0] = a, k[1] = b, k[2] = c;
  parity = 0;
  if (k[0] > k[1]) std::swap(k[0], k[1]), parity ^= 1;
  if (k[1] > k[2]) std::swap(k[1], k[2]), parity ^= 1;
  if (k[0] > k[1]) std::swap(k[0], k[1]), parity ^= 1;
}

// The first tetrahedron of [t0, t1) with a point index out of range or not positive (exact).
std::string check_tetrahedra(const std::vector<Point_3>& P, const std::vector<Tet>& tets, std::size_t t0, std::size_t t1) {
  const u32 n = static_cast<u32>(P.size());
  for (std::size_t t = t0; t < t1; ++t) {
    const Tet& T = tets[t];
    for (int i = 0; i < 4; ++i)
      if (T[i] >= n) {
        std::ostringstream s;
        s << "tetrahedron " << t << " has a point index out of range";
        return s.str();
      }
    if (CGAL::orientation(P[T[0]], P[T[1]], P[T[2]], P[T[3]]) != CGAL::POSITIVE) {
      std::ostringstream s;
      s << "tetrahedron " << t << " is not positively oriented (exact), near " << P[T[0]];
      return s.str();
    }
  }
  return {};
}

// The face pairing of the faces whose smallest point index is in [lo, hi) (every entry of one face
// has the same smallest index, so the ranges can be checked apart): the first problem in key order.
// A counting sort by the smallest index straight into the buckets (a pass counting, a pass filling,
// both in source order, so each bucket starts in source order), then each bucket (the faces of one
// point, a few dozen) sorted by the rest (session 11: one sort of 4 entries per tetrahedron was
// most of the check's time; session 13: no intermediate copy, 12-byte entries).
std::string check_faces(const std::vector<Point_3>& P, const std::vector<Tet>& tets,
                        const std::vector<std::array<u32, 3>>& boundary, u32 lo, u32 hi) {
  // Every face of the tetrahedra, then the boundary faces reversed (a boundary face must cancel
  // exactly one tetrahedron face), each as (a, b, c, source).
  auto each_face = [&](auto&& f) {
    for (std::size_t t = 0; t < tets.size(); ++t) {
      const Tet& T = tets[t];
      const u32 src = static_cast<u32>(t);
      f(T[0], T[2], T[1], src);
      f(T[0], T[1], T[3], src);
      f(T[1], T[2], T[3], src);
      f(T[0], T[3], T[2], src);
    }
    for (std::size_t b = 0; b < boundary.size(); ++b)
      f(boundary[b][0], boundary[b][2], boundary[b][1], static_cast<u32>(tets.size() + b));
  };
  const std::size_t n_buckets = static_cast<std::size_t>(hi - lo);
  std::vector<std::size_t> start(n_buckets + 1, 0);
  each_face([&](u32 a, u32 b, u32 c, u32) {
    const u32 m = std::min(a, std::min(b, c));
    if (m >= lo && m < hi) ++start[m - lo + 1];
  });
  for (std::size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
  std::vector<Tiling_entry> entries(start[n_buckets]);
  {
    std::vector<std::size_t> at(start.begin(), start.end() - 1);
    each_face([&](u32 a, u32 b, u32 c, u32 src) {
      u32 k[3], parity;
      sorted_face(a, b, c, k, parity);
      if (k[0] >= lo && k[0] < hi) entries[at[k[0] - lo]++] = Tiling_entry{k[1], k[2], src << 1 | parity};
    });
  }
  // Within a bucket: by (k1, k2), then source (then parity: only a tetrahedron with a repeated point
  // has two faces with one key, and it fails either way).
  auto less = [](const Tiling_entry& x, const Tiling_entry& y) {
    return x.k1 != y.k1 ? x.k1 < y.k1 : (x.k2 != y.k2 ? x.k2 < y.k2 : x.sp < y.sp);
  };
  for (std::size_t bkt = 0; bkt < n_buckets; ++bkt) {
    Tiling_entry* const first = entries.data() + start[bkt];
    Tiling_entry* const last = entries.data() + start[bkt + 1];
    if (last - first <= 32) {
      for (Tiling_entry* i = first + (first != last); i < last; ++i) // insertion sort (small buckets)
        for (Tiling_entry* j = i; j > first && less(*j, *(j - 1)); --j) std::swap(*j, *(j - 1));
    } else {
      std::sort(first, last, less);
    }
    const u32 k0 = lo + static_cast<u32>(bkt);
    for (Tiling_entry* i = first; i < last;) {
      Tiling_entry* j = i + 1;
      while (j < last && j->k1 == i->k1 && j->k2 == i->k2) ++j;
      const std::size_t uses = static_cast<std::size_t>(j - i);
      const bool ok = uses == 2 && (i[0].sp & 1) != (i[1].sp & 1) && !((i[0].sp >> 1) >= tets.size() && (i[1].sp >> 1) >= tets.size());
      if (!ok) {
        std::ostringstream s;
        s << "face (" << k0 << "," << i->k1 << "," << i->k2 << ") near " << P[k0] << " is used " << uses << " times"
          << (uses == 2 ? " with the same orientation" : "") << " (tetrahedra + reversed boundary faces)";
        return s.str();
      }
      i = j;
    }
  }
  return {};
}
} // namespace

std::string verify_tiling(const std::vector<Point_3>& P, const std::vector<Tet>& tets,
                          const std::vector<std::array<u32, 3>>& boundary, const Aft_parameters* side_by_side,
                          double* cpu_other_threads) {
  const u32 n = static_cast<u32>(P.size());
  if (tets.size() + boundary.size() >= (std::size_t(1) << 31))
    return "too many tetrahedra and boundary faces for the tiling check (2^31 or more)";
  if (!side_by_side) {
    std::string problem = check_tetrahedra(P, tets, 0, tets.size());
    return problem.empty() ? check_faces(P, tets, boundary, 0, n) : problem;
  }
  // Two halves at once (the two-region path, session 11): tetrahedra [0, T/2) and [T/2, T), then
  // the faces by smallest point index below and above n/2. The answer is the serial one: the first
  // bad tetrahedron by index, else the first bad face in key order (the lower range's first).
  const std::size_t half_t = tets.size() / 2;
  const u32 half_p = n / 2;
  std::string t_first, t_second, f_first, f_second;
  double cpu = 0;
  run_side_by_side(*side_by_side, [&] { t_first = check_tetrahedra(P, tets, 0, half_t); },
                   [&] { t_second = check_tetrahedra(P, tets, half_t, tets.size()); }, cpu);
  if (cpu_other_threads) *cpu_other_threads += cpu;
  if (!t_first.empty()) return t_first;
  if (!t_second.empty()) return t_second;
  // An index out of range was ruled out above, so every key is below n.
  run_side_by_side(*side_by_side, [&] { f_first = check_faces(P, tets, boundary, 0, half_p); },
                   [&] { f_second = check_faces(P, tets, boundary, half_p, n); }, cpu);
  if (cpu_other_threads) *cpu_other_threads += cpu;
  return !f_first.empty() ? f_first : f_second;
}


namespace {
// The faces' planes for the kernel searches, relative to the faces' points' mean o (conditioning):
// unit normal (h[0..2]) and offset h[3] = n . (a - o); the longest edge. False for a degenerate face.
struct Kernel_planes {
  double o[3] = {0, 0, 0}, longest = 0;
  std::vector<std::array<double, 4>> h;
};
bool kernel_planes(const std::vector<Point_3>& points, const std::vector<std::array<u32, 3>>& once, Kernel_planes& k) {
  if (once.size() < 4) return false;
  double longest2 = 0;
  for (const auto& f : once)
    for (int i = 0; i < 3; ++i) {
      k.o[0] += points[f[i]].x();
      k.o[1] += points[f[i]].y();
      k.o[2] += points[f[i]].z();
      longest2 = std::max(longest2, CGAL::squared_distance(points[f[i]], points[f[(i + 1) % 3]]));
    }
  for (double& x : k.o) x /= 3.0 * static_cast<double>(once.size());
  k.longest = std::sqrt(longest2);
  if (!(k.longest > 0)) return false;
  k.h.reserve(once.size());
  for (const auto& f : once) {
    const Point_3 &a = points[f[0]], &b = points[f[1]], &c = points[f[2]];
    const Vector_3 n = CGAL::cross_product(b - a, c - a);
    const double len = std::sqrt(n.squared_length());
    if (!(len > 0)) return false;
    const double nx = n.x() / len, ny = n.y() / len, nz = n.z() / len;
    k.h.push_back({nx, ny, nz, nx * (a.x() - k.o[0]) + ny * (a.y() - k.o[1]) + nz * (a.z() - k.o[2])});
  }
  return true;
}
// kernel_centre on the planes: variables x, y, z (the centre less o) and r; maximise r subject to
// n . x - h3 >= r, i.e. -n . x + r <= -h3, with 0 <= r <= the longest edge. Solved exactly (Gmpzf)
// on these doubles, so the answer depends on the input only.
bool inscribed_ball(const Kernel_planes& k, Point_3& centre, double& radius) {
  CGAL::Quadratic_program<double> lp(CGAL::SMALLER, false, 0, false, 0);
  for (std::size_t i = 0; i < k.h.size(); ++i) {
    const int row = static_cast<int>(i);
    lp.set_a(0, row, -k.h[i][0]);
    lp.set_a(1, row, -k.h[i][1]);
    lp.set_a(2, row, -k.h[i][2]);
    lp.set_a(3, row, 1.0);
    lp.set_b(row, -k.h[i][3]);
  }
  lp.set_l(3, true, 0.0);
  lp.set_u(3, true, k.longest);
  lp.set_c(3, -1.0);
  const auto solution = CGAL::solve_linear_program(lp, CGAL::Gmpzf());
  if (!solution.is_optimal()) return false;
  double x[4];
  int n = 0;
  for (auto it = solution.variable_values_begin(); it != solution.variable_values_end() && n < 4; ++it)
    x[n++] = CGAL::to_double(*it);
  if (n != 4 || !(x[3] > 0)) return false;
  centre = Point_3(x[0] + k.o[0], x[1] + k.o[1], x[2] + k.o[2]);
  radius = x[3];
  return true;
}
} // namespace

bool kernel_centre(const std::vector<Point_3>& points, const std::vector<std::array<u32, 3>>& once, Point_3& centre,
                   double& radius) {
  Kernel_planes k;
  return kernel_planes(points, once, k) && inscribed_ball(k, centre, radius);
}

bool kernel_point(const std::vector<Point_3>& points, const std::vector<std::array<u32, 3>>& once, Point_3& point,
                  double& depth) {
  Kernel_planes k;
  if (!kernel_planes(points, once, k)) return false;
  // The smallest signed distance to the planes, a concave function: the pattern search (steps from
  // a quarter of the longest edge, halved 12 times) can stall on a ridge, and then the exact
  // program decides.
  double x[3] = {0, 0, 0}, g = 1e300;
  for (const auto& h : k.h) g = std::min(g, -h[3]);
  pattern_search_14(x, 0.25 * k.longest, 12, [&](const double* y) {
    double d = 1e300;
    for (const auto& h : k.h) d = std::min(d, h[0] * y[0] + h[1] * y[1] + h[2] * y[2] - h[3]);
    if (!(d > g)) return false;
    g = d;
    return true;
  });
  if (g > 1e-9 * k.longest) {
    point = Point_3(x[0] + k.o[0], x[1] + k.o[1], x[2] + k.o[2]);
    depth = g;
    return true;
  }
  return inscribed_ball(k, point, depth);
}

} // namespace cgal_vasc::aft::internal

namespace cgal_vasc::aft {

namespace {
struct D3 {
  double x, y, z;
};
inline D3 operator-(const D3& a, const D3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline D3 cross3(const D3& a, const D3& b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline double dot3(const D3& a, const D3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline double len3(const D3& a) { return std::sqrt(dot3(a, a)); }

// Smallest dihedral angle (degrees) by atan2 (accurate near 0, unlike acos): the angle at an edge
// between the outward normals u, w of its two faces is pi - angle(u, w).
double min_dihedral_atan2(const D3 p[4]) {
  const D3 n[4] = {cross3(p[2] - p[1], p[3] - p[1]), cross3(p[3] - p[0], p[2] - p[0]), cross3(p[1] - p[0], p[3] - p[0]),
                   cross3(p[2] - p[0], p[1] - p[0])};
  double best = 180;
  for (int k = 0; k < 4; ++k)
    for (int l = k + 1; l < 4; ++l) {
      const double s = len3(cross3(n[k], n[l])), c = -dot3(n[k], n[l]);
      best = std::min(best, std::atan2(s, c) * 57.29577951308232);
    }
  return best;
}
} // namespace

double min_dihedral_deg(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d) {
  const D3 p[4] = {{a.x(), a.y(), a.z()}, {b.x(), b.y(), b.z()}, {c.x(), c.y(), c.z()}, {d.x(), d.y(), d.z()}};
  return min_dihedral_atan2(p);
}

namespace {
// The pattern-search objective of best_apex: -(largest cosine of the six dihedral angles) of
// (A, B, C, d), increasing in the smallest dihedral angle, no atan2 (evaluated thousands of times
// per face), for d given in the face's frame; the base's unit normal is computed once.
struct Apex_objective {
  D3 A, B, C, g, t1, t2, n, n3; // n3: the unit outward normal of the base (A, B, C)
  double L;
  bool n3_ok;
  D3 at(const double q[3]) const {
    return {g.x + L * (q[0] * t1.x + q[1] * t2.x + q[2] * n.x), g.y + L * (q[0] * t1.y + q[1] * t2.y + q[2] * n.y),
            g.z + L * (q[0] * t1.z + q[1] * t2.z + q[2] * n.z)};
  }
  // With a floor >= -1 (speed, the same decisions): the normals are made one at a time and the
  // evaluation stops as soon as a cosine already puts the value at or below the floor; it then
  // returns a value <= floor (the caller only asks "above floor?"). The full value is the same
  // (the same cosines; max is exact). A floor below -1 would tell -1 (a degenerate normal found
  // later) from the partial value, so it never stops early.
  double operator()(const double q[3], double floor = -2.0) const {
    if (!(q[2] > 0) || !n3_ok) return -1.0;
    const D3 d = at(q);
    const D3 raw[3] = {cross3(C - B, d - B), cross3(d - A, C - A), cross3(B - A, d - A)};
    const bool early = floor >= -1.0;
    D3 nn[3];
    double mx = -1;
    for (int k = 0; k < 3; ++k) {
      const D3& v = raw[k];
      const double l = len3(v);
      if (!(l > 0)) return -1.0;
      nn[k] = {v.x / l, v.y / l, v.z / l};
      for (int j = 0; j < k; ++j) mx = std::max(mx, -dot3(nn[j], nn[k]));
      mx = std::max(mx, -dot3(nn[k], n3));
      if (early && -mx <= floor) return -mx;
    }
    return -mx;
  }
};
// Pattern search from q (value fq) with steps halved from `step` while above `end_step`.
// A trial landing bit for bit on the point the search last moved from (the -step trial right after
// a +step move, and the like) reuses that point's value instead of evaluating f again: f is a pure
// function of its arguments, so the search takes the same steps (speed, same result).
// With `centre` (the fast search's refinement, session 13): a trial farther than `reach` from it
// (L1, in the frame's units) is not taken, so the search ends within that distance of it.
void pattern_search(const Apex_objective& f, double q[3], double& fq, double& step, double end_step,
                    const double* centre = nullptr, double reach = 0) {
  double from[3] = {0, 0, 0}, f_from = 0;
  bool have_from = false;
  while (step > end_step) {
    bool moved = false;
    for (int axis = 0; axis < 3; ++axis)
      for (double sign : {1.0, -1.0}) {
        double r[3] = {q[0], q[1], q[2]};
        r[axis] += sign * step;
        if (centre && std::abs(r[0] - centre[0]) + std::abs(r[1] - centre[1]) + std::abs(r[2] - centre[2]) > reach)
          continue;
        const bool known = have_from && r[0] == from[0] && r[1] == from[1] && r[2] == from[2];
        const double fr = known ? f_from : f(r, fq); // only "fr > fq" is asked
        if (fr > fq) {
          from[0] = q[0], from[1] = q[1], from[2] = q[2];
          f_from = fq;
          have_from = true;
          fq = fr;
          q[0] = r[0], q[1] = r[1], q[2] = r[2];
          moved = true;
        }
      }
    if (!moved) step *= 0.5;
  }
}

// The objective of best_apex for face (a, b, c); false when the face is degenerate (no frame).
// Frame: origin the centroid, t1 along the longest edge, n the normal, t2 = n x t1; unit L = longest edge.
bool apex_objective(const Point_3& a, const Point_3& b, const Point_3& c, Apex_objective& f) {
  const D3 A{a.x(), a.y(), a.z()}, B{b.x(), b.y(), b.z()}, C{c.x(), c.y(), c.z()};
  const D3 e[3] = {B - A, C - B, A - C};
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (dot3(e[i], e[i]) > dot3(e[k], e[k])) k = i;
  const double L = len3(e[k]);
  D3 n = cross3(B - A, C - A);
  const double nl = len3(n);
  if (!(L > 0) || !(nl > 0)) return false;
  n = {n.x / nl, n.y / nl, n.z / nl};
  f.A = A, f.B = B, f.C = C, f.L = L, f.n = n;
  f.t1 = {e[k].x / L, e[k].y / L, e[k].z / L};
  f.t2 = cross3(n, f.t1);
  f.g = {(A.x + B.x + C.x) / 3, (A.y + B.y + C.y) / 3, (A.z + B.z + C.z) / 3};
  f.n3 = cross3(C - A, B - A);
  const double l3 = len3(f.n3);
  f.n3_ok = l3 > 0;
  if (f.n3_ok) f.n3 = {f.n3.x / l3, f.n3.y / l3, f.n3.z / l3};
  return true;
}
constexpr double apex_starts[8][3] = {{0, 0, 0.8}, {0, 0, 0.3}, {0, 0, 1.5}, {0.5, 0, 0.5}, {-0.5, 0, 0.5},
                                      {0, 0.5, 0.5}, {0, -0.5, 0.5}, {0, 0, 0.05}};
// The best of the runs (ties: the earlier start): its apex, and its min dihedral (atan2) or 0.
double apex_of_runs(const Apex_objective& f, const double q[][3], const double* fq, int n, Point_3* apex) {
  double best = -2, best_q[3] = {0, 0, 0.8};
  for (int i = 0; i < n; ++i)
    if (fq[i] > best) best = fq[i], best_q[0] = q[i][0], best_q[1] = q[i][1], best_q[2] = q[i][2];
  const D3 d = f.at(best_q);
  if (apex) *apex = Point_3(d.x, d.y, d.z);
  const D3 p[4] = {f.A, f.B, f.C, d};
  return best > -1 ? min_dihedral_atan2(p) : 0.0;
}
} // namespace

void internal::apex_search_coarse(const Point_3& a, const Point_3& b, const Point_3& c, Apex_search_state& s) {
  Apex_objective f;
  s.degenerate = !apex_objective(a, b, c, f);
  s.refined = false;
  if (s.degenerate) return;
  for (int i = 0; i < 8; ++i) {
    double* q = s.q[i];
    q[0] = apex_starts[i][0], q[1] = apex_starts[i][1], q[2] = apex_starts[i][2];
    s.fq[i] = f(q), s.step[i] = 0.25;
    pattern_search(f, q, s.fq[i], s.step[i], 1.0 / 64);
  }
  // the apex_refined_runs best at the coarse end (ties: the earlier start) are searched on
  int order[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  std::stable_sort(order, order + 8, [&](int x, int y) { return s.fq[x] > s.fq[y]; });
  for (int j = 0; j < apex_refined_runs; ++j) {
    s.run[j] = order[j];
    const D3 d = f.at(s.q[order[j]]);
    s.start[j] = Point_3(d.x, d.y, d.z);
  }
  s.reach = apex_refine_reach * f.L;
}

double internal::apex_search_refine(const Point_3& a, const Point_3& b, const Point_3& c, Apex_search_state& s,
                                    Point_3* apex) {
  s.refined = true;
  Apex_objective f;
  if (s.degenerate || !apex_objective(a, b, c, f)) {
    if (apex) *apex = a;
    return 0.0;
  }
  double q[apex_refined_runs][3], fq[apex_refined_runs];
  int by_start[apex_refined_runs]; // the refined runs in start order (the ties of apex_of_runs)
  for (int j = 0; j < apex_refined_runs; ++j) by_start[j] = s.run[j];
  std::sort(by_start, by_start + apex_refined_runs);
  for (int j = 0; j < apex_refined_runs; ++j) {
    const int i = by_start[j];
    const double centre[3] = {s.q[i][0], s.q[i][1], s.q[i][2]};
    q[j][0] = centre[0], q[j][1] = centre[1], q[j][2] = centre[2];
    fq[j] = s.fq[i];
    double step = s.step[i];
    pattern_search(f, q[j], fq[j], step, 1e-4, centre, apex_refine_reach);
  }
  return apex_of_runs(f, q, fq, apex_refined_runs, apex);
}

double internal::best_apex(const Point_3& a, const Point_3& b, const Point_3& c, Point_3* apex, Apex_search search) {
  if (search == Apex_search::fast) {
    Apex_search_state s;
    apex_search_coarse(a, b, c, s);
    return apex_search_refine(a, b, c, s, apex);
  }
  // thorough: every start searched down to a step of 1e-4 of the edge.
  Apex_objective f;
  if (!apex_objective(a, b, c, f)) {
    if (apex) *apex = a;
    return 0.0;
  }
  double q[8][3], fq[8];
  for (int i = 0; i < 8; ++i) {
    q[i][0] = apex_starts[i][0], q[i][1] = apex_starts[i][1], q[i][2] = apex_starts[i][2];
    fq[i] = f(q[i]);
    double step = 0.25;
    pattern_search(f, q[i], fq[i], step, 1e-4);
  }
  return apex_of_runs(f, q, fq, 8, apex);
}

double face_dihedral_bound_deg(const Point_3& a, const Point_3& b, const Point_3& c) {
  return internal::best_apex(a, b, c, nullptr, internal::Apex_search::thorough);
}

} // namespace cgal_vasc::aft

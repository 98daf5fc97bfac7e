/// \file normal_guards.h
/// \brief Non-mutating predicates on would-be triangles used by the improvement operations
/// (section 3.5, Figure 8): exact sign of the dot product of two triangle normals (inversion),
/// exact collinearity (degeneracy), and the normal-turn test against a reference normal.
#pragma once

#include <CGAL/Interval_nt.h>
#include <CGAL/Mpzf.h>
#include <CGAL/enum.h>

#include <array>
#include <cmath>

namespace cgal_vasc::improve {

/// \brief A double 3-vector (normals are compared in double; only signs are computed exactly).
using Vec3d = std::array<double, 3>;

namespace internal {
template <class NT>
NT normal_dot(const NT* a, const NT* b, const NT* c, const NT* d, const NT* e, const NT* f) {
  const NT u0 = b[0] - a[0], u1 = b[1] - a[1], u2 = b[2] - a[2];
  const NT v0 = c[0] - a[0], v1 = c[1] - a[1], v2 = c[2] - a[2];
  const NT s0 = e[0] - d[0], s1 = e[1] - d[1], s2 = e[2] - d[2];
  const NT t0 = f[0] - d[0], t1 = f[1] - d[1], t2 = f[2] - d[2];
  const NT n0 = u1 * v2 - u2 * v1, n1 = u2 * v0 - u0 * v2, n2 = u0 * v1 - u1 * v0;
  const NT m0 = s1 * t2 - s2 * t1, m1 = s2 * t0 - s0 * t2, m2 = s0 * t1 - s1 * t0;
  return n0 * m0 + n1 * m1 + n2 * m2;
}
} // namespace internal

/// \brief Exact sign of ((b-a) x (c-a)) . ((e-d) x (f-d)) for points given as double triples:
/// interval arithmetic first, exact multiprecision (CGAL::Mpzf) when the interval contains 0.
/// Negative: the second triangle is inverted with respect to the first; zero: one is degenerate or
/// they are perpendicular.
inline CGAL::Sign normal_dot_sign(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d, const Vec3d& e,
                                  const Vec3d& f) {
  {
    CGAL::Protect_FPU_rounding<true> protect;
    using I = CGAL::Interval_nt<false>;
    const I A[3] = {a[0], a[1], a[2]}, B[3] = {b[0], b[1], b[2]}, C[3] = {c[0], c[1], c[2]};
    const I D[3] = {d[0], d[1], d[2]}, E[3] = {e[0], e[1], e[2]}, F[3] = {f[0], f[1], f[2]};
    const I r = internal::normal_dot(A, B, C, D, E, F);
    if (r.inf() > 0)
      return CGAL::POSITIVE;
    if (r.sup() < 0)
      return CGAL::NEGATIVE;
  }
  const CGAL::Mpzf A[3] = {a[0], a[1], a[2]}, B[3] = {b[0], b[1], b[2]}, C[3] = {c[0], c[1], c[2]};
  const CGAL::Mpzf D[3] = {d[0], d[1], d[2]}, E[3] = {e[0], e[1], e[2]}, F[3] = {f[0], f[1], f[2]};
  return CGAL::sign(internal::normal_dot(A, B, C, D, E, F));
}

/// \brief Exact test that the triangle (a, b, c) is degenerate (its normal is exactly zero):
/// the sign of its normal dotted with itself, computed exactly.
inline bool is_degenerate(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  return normal_dot_sign(a, b, c, a, b, c) == CGAL::ZERO;
}

/// \brief Unnormalised normal (b-a) x (c-a) in double.
inline Vec3d normal_vector(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const double u0 = b[0] - a[0], u1 = b[1] - a[1], u2 = b[2] - a[2];
  const double v0 = c[0] - a[0], v1 = c[1] - a[1], v2 = c[2] - a[2];
  return {u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0};
}

/// \brief Cosine of the angle between two (unnormalised) vectors; -1 if one is zero.
inline double cosine(const Vec3d& n, const Vec3d& m) {
  const double nn = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
  const double mm = m[0] * m[0] + m[1] * m[1] + m[2] * m[2];
  if (!(nn > 0) || !(mm > 0))
    return -1.0;
  return (n[0] * m[0] + n[1] * m[1] + n[2] * m[2]) / std::sqrt(nn * mm);
}

/// \brief Verdict of the guard on one would-be triangle.
enum class Triangle_verdict { ok, degenerate, inverted, normal_turn };

/// \brief Checks the would-be triangle (a2, b2, c2) that replaces the current (a, b, c):
/// exactly degenerate, exactly inverted (normal dot product <= 0), or its normal turned away from
/// `reference` (the face's normal at the start of the stage) by more than acos(min_cosine).
[[nodiscard]] inline Triangle_verdict check_triangle(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& a2,
                                                     const Vec3d& b2, const Vec3d& c2, const Vec3d& reference,
                                                     double min_cosine) {
  if (is_degenerate(a2, b2, c2))
    return Triangle_verdict::degenerate;
  if (normal_dot_sign(a, b, c, a2, b2, c2) != CGAL::POSITIVE)
    return Triangle_verdict::inverted;
  if (cosine(normal_vector(a2, b2, c2), reference) < min_cosine)
    return Triangle_verdict::normal_turn;
  return Triangle_verdict::ok;
}

/// \brief Exact test: do the triangles a and b, whose vertices have the ids ia and ib, meet
/// anywhere other than in the vertices (or the edge) they share? A thin call to the project's one
/// test, surface::triangles_conflict (surface/exact_triangles.h), whose rules it documents.
bool triangles_meet(const std::array<Vec3d, 3>& a, const std::array<std::size_t, 3>& ia, const std::array<Vec3d, 3>& b,
                    const std::array<std::size_t, 3>& ib);

} // namespace cgal_vasc::improve

// The one exact triangle-triangle conflict test (see include/cgal_vasc/surface/exact_triangles.h).
// Formerly aft::internal::triangles_conflict (src/aft/aft_geometry.cpp), whose rules are kept
// unchanged; improve::triangles_meet and the aft mesher call it.
#include <cgal_vasc/surface/exact_triangles.h>

#include <CGAL/intersections.h>

namespace cgal_vasc::surface {

namespace {

// Is x (coplanar with v, c, d) in the closed angular cone at v spanned by c and d?
bool in_cone(const Point_3& v, const Point_3& c, const Point_3& d, const Point_3& x) {
  const auto o1 = CGAL::coplanar_orientation(v, c, d, x);
  const auto o2 = CGAL::coplanar_orientation(v, d, c, x);
  if (o1 == CGAL::NEGATIVE || o2 == CGAL::NEGATIVE)
    return false;
  if (o1 == CGAL::COLLINEAR && CGAL::collinear_are_ordered_along_line(x, v, c))
    return false;
  if (o2 == CGAL::COLLINEAR && CGAL::collinear_are_ordered_along_line(x, v, d))
    return false;
  return true;
}

// p[k] is the point of vertex k, i[k] its id.
template <class Points, class Ids>
bool conflict(const Points& p1, const Ids& t1, const Points& p2, const Ids& t2) {
  int shared = 0;
  int s1[3] = {-1, -1, -1}; // s1[i] = index in t2 of t1[i], or -1
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (t1[i] == t2[j]) {
        s1[i] = j;
        ++shared;
      }
  if (shared >= 3)
    return true;
  if (shared == 2) {
    int a = -1; // the non-shared vertex of t1
    for (int i = 0; i < 3; ++i)
      if (s1[i] < 0)
        a = i;
    const int iu = (a + 1) % 3, iw = (a + 2) % 3;
    int b = 0; // the non-shared vertex of t2
    for (int j = 0; j < 3; ++j)
      if (j != s1[iu] && j != s1[iw])
        b = j;
    const Point_3 &pu = *p1[iu], &pw = *p1[iw], &pa = *p1[a], &pb = *p2[b];
    if (CGAL::orientation(pu, pw, pa, pb) != CGAL::COPLANAR)
      return false;
    return CGAL::coplanar_orientation(pu, pw, pa, pb) == CGAL::POSITIVE;
  }
  if (CGAL::collinear(*p1[0], *p1[1], *p1[2]) || CGAL::collinear(*p2[0], *p2[1], *p2[2]))
    return true; // degenerate: CGAL's triangle intersections exclude it (conservative)
  if (shared == 0) {
    const Kernel::Triangle_3 A(*p1[0], *p1[1], *p1[2]), B(*p2[0], *p2[1], *p2[2]);
    return CGAL::do_intersect(A, B);
  }
  // One shared vertex v: t1 = (v, a, b), t2 = (v, c, d).
  int iv = 0;
  for (int i = 0; i < 3; ++i)
    if (s1[i] >= 0)
      iv = i;
  const int jv = s1[iv];
  const Point_3& v = *p1[iv];
  const Point_3& a = *p1[(iv + 1) % 3];
  const Point_3& b = *p1[(iv + 2) % 3];
  const Point_3& c = *p2[(jv + 1) % 3];
  const Point_3& d = *p2[(jv + 2) % 3];
  const Kernel::Triangle_3 T1(v, a, b), T2(v, c, d);
  if (CGAL::do_intersect(Kernel::Segment_3(a, b), T2))
    return true;
  if (CGAL::do_intersect(Kernel::Segment_3(c, d), T1))
    return true;
  for (const Point_3* x : {&a, &b})
    if (CGAL::orientation(v, c, d, *x) == CGAL::COPLANAR && in_cone(v, c, d, *x))
      return true;
  for (const Point_3* x : {&c, &d})
    if (CGAL::orientation(v, a, b, *x) == CGAL::COPLANAR && in_cone(v, a, b, *x))
      return true;
  return false;
}

} // namespace

bool triangles_conflict(const std::array<Point_3, 3>& a, const std::array<std::uint64_t, 3>& ia,
                        const std::array<Point_3, 3>& b, const std::array<std::uint64_t, 3>& ib) {
  const std::array<const Point_3*, 3> pa{&a[0], &a[1], &a[2]}, pb{&b[0], &b[1], &b[2]};
  return conflict(pa, ia, pb, ib);
}

bool triangles_conflict(const std::vector<Point_3>& P, const std::uint32_t* t1, const std::uint32_t* t2) {
  const std::array<const Point_3*, 3> pa{&P[t1[0]], &P[t1[1]], &P[t1[2]]}, pb{&P[t2[0]], &P[t2[1]], &P[t2[2]]};
  return conflict(pa, t1, pb, t2);
}

} // namespace cgal_vasc::surface

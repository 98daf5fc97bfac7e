// Tests of the surface improvement (section 3.5): guards on hand-built configurations, the
// real aorta surface (smoothed, then improved), labels on a capped cylinder, the tool.
#include "test_support.h"
#include "fixtures/real_data.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/improve/improve_surface.h>
#include <cgal_vasc/quality/quality.h>
#include <cgal_vasc/cut/labels.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/segment/segment.h>
#include <cgal_vasc/surface/exact_triangles.h>
#include <cgal_vasc/surface/tessellate_direct.h>
#include <cgal_vasc/surface/topology.h>
#include <cgal_vasc/smooth/internal/icosphere.h>
#include <cgal_vasc/smooth/smooth_surface.h>

#include <CGAL/Cartesian_converter.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <random>
#include <cmath>

using namespace cgal_vasc;
using improve::Collapse_result;
using improve::Swap_result;

namespace {

using VI = Surface_mesh::Vertex_index;

// Two triangles (a, b, c) and (b, a, d) sharing edge a-b.
Surface_mesh pair_of_triangles(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d) {
  Surface_mesh m;
  auto va = m.add_vertex(a), vb = m.add_vertex(b), vc = m.add_vertex(c), vd = m.add_vertex(d);
  m.add_face(va, vb, vc);
  m.add_face(vb, va, vd);
  return m;
}

Surface_mesh::Halfedge_index edge_ab(const Surface_mesh& m) { return m.halfedge(VI(0), VI(1)); }

// Largest angle between the normal of every face and the normal the same face index had before.
double max_normal_turn(const Surface_mesh& before, const Surface_mesh& after) {
  double worst = 0;
  for (auto f : after.faces()) {
    auto n = [&](const Surface_mesh& m) {
      auto h = m.halfedge(f);
      return CGAL::normal(m.point(m.source(h)), m.point(m.target(h)), m.point(m.target(m.next(h))));
    };
    const auto n0 = n(before), n1 = n(after);
    const double c = (n0 * n1) / std::sqrt(n0.squared_length() * n1.squared_length());
    worst = std::max(worst, std::acos(std::max(-1.0, std::min(1.0, c))) * 180 / 3.14159265358979323846);
  }
  return worst;
}

} // namespace

TEST_CASE("improve: diagonal swap guards (Figures 7c, 8b, 8c)", "[improve]") {
  SECTION("a swap that lowers the maximum angle is done") {
    // Flat rhombus with a long diagonal a-b: swapping to the short one lowers the max angle.
    Surface_mesh m = pair_of_triangles({0, 0, 0}, {4, 0, 0}, {2, 1, 0}, {2, -1, 0});
    improve::internal::Improve_state<Surface_mesh> s(m, 10.0);
    const double before = quality::measure_quality(m).max_angle.max;
    CHECK(improve::swap_edge_guarded(s, edge_ab(m), 0.01) == Swap_result::swapped);
    CHECK(quality::measure_quality(m).max_angle.max < before);
    CHECK_FALSE(m.halfedge(VI(0), VI(1)).is_valid());
  }
  SECTION("a swap in a non-convex quad would invert an element (Figure 8b)") {
    // d lies so that the quad a, d, b, c is not convex at a: the new diagonal c-d leaves it.
    Surface_mesh m = pair_of_triangles({0, 0, 0}, {4, 0, 0}, {-1, 0.5, 0}, {-1, -0.5, 0});
    improve::internal::Improve_state<Surface_mesh> s(m, 10.0);
    const auto r = improve::swap_edge_guarded(s, edge_ab(m), 0.01);
    CHECK((r == Swap_result::would_invert || r == Swap_result::not_better));
    // Force the comparison: a configuration that would improve the angle but inverts.
    Surface_mesh m2 = pair_of_triangles({0, 0, 0}, {1, 0, 0}, {-0.2, 0.1, 0}, {-0.2, -0.1, 0});
    improve::internal::Improve_state<Surface_mesh> s2(m2, 10.0);
    const auto r2 = improve::swap_edge_guarded(s2, edge_ab(m2), 0.0);
    CHECK((r2 == Swap_result::would_invert || r2 == Swap_result::not_better));
    CHECK(m2.halfedge(VI(0), VI(1)).is_valid()); // untouched
  }
  SECTION("a swap across a ridge turns the normals (Figure 8c)") {
    // Rhombus folded by 40 degrees along the long diagonal: swapping changes the shape.
    const double h = std::tan(20 * 3.14159265358979323846 / 180);
    Surface_mesh m = pair_of_triangles({0, 0, 0}, {4, 0, 0}, {2, 1, h}, {2, -1, h});
    improve::internal::Improve_state<Surface_mesh> s(m, 10.0);
    CHECK(improve::swap_edge_guarded(s, edge_ab(m), 0.01) == Swap_result::normal_turn);
    CHECK(m.halfedge(VI(0), VI(1)).is_valid());
    improve::internal::Improve_state<Surface_mesh> loose(m, 60.0);
    CHECK(improve::swap_edge_guarded(loose, edge_ab(m), 0.01) == Swap_result::swapped);
  }
  SECTION("never across two labels, never on a border edge") {
    Surface_mesh m = pair_of_triangles({0, 0, 0}, {4, 0, 0}, {2, 1, 0}, {2, -1, 0});
    auto labels = face_labels(m);
    labels[Surface_mesh::Face_index(1)] = 2;
    improve::internal::Improve_state<Surface_mesh> s(m, 10.0);
    CHECK(improve::swap_edge_guarded(s, edge_ab(m), 0.01) == Swap_result::label_boundary);
    CHECK(improve::swap_edge_guarded(s, m.halfedge(VI(1), VI(2)), 0.01) == Swap_result::border_edge);
  }
}

TEST_CASE("improve: triangles_meet, exact, with shared vertices and edges", "[improve]") {
  using improve::Vec3d;
  using T = std::array<Vec3d, 3>;
  using I = std::array<std::size_t, 3>;
  const T base{Vec3d{0, 0, 0}, Vec3d{1, 0, 0}, Vec3d{0, 1, 0}};
  // No shared vertex: a triangle piercing the base, and one beside it.
  CHECK(improve::triangles_meet(base, I{0, 1, 2}, T{Vec3d{0.2, 0.2, -1}, Vec3d{0.3, 0.2, 1}, Vec3d{0.2, 0.3, 1}}, I{3, 4, 5}));
  CHECK_FALSE(improve::triangles_meet(base, I{0, 1, 2}, T{Vec3d{2, 2, -1}, Vec3d{3, 2, 1}, Vec3d{2, 3, 1}}, I{3, 4, 5}));
  // One shared vertex (0): a fan neighbour meets only there; a coplanar overlapping wedge and a
  // triangle folding through the base meet elsewhere.
  CHECK_FALSE(improve::triangles_meet(base, I{0, 1, 2}, T{Vec3d{0, 0, 0}, Vec3d{-1, 0, 0}, Vec3d{0, -1, 0}}, I{0, 3, 4}));
  CHECK(improve::triangles_meet(base, I{0, 1, 2}, T{Vec3d{0, 0, 0}, Vec3d{0.5, 0.1, 0}, Vec3d{0.1, 0.5, 0}}, I{0, 3, 4}));
  CHECK(improve::triangles_meet(base, I{0, 1, 2}, T{Vec3d{0, 0, 0}, Vec3d{0.5, 0.5, 1}, Vec3d{0.5, 0.5, -1}}, I{0, 3, 4}));
  // The same coordinates with different ids are not "shared": touching at (0, 0, 0) counts.
  CHECK(improve::triangles_meet(base, I{0, 1, 2}, T{Vec3d{0, 0, 0}, Vec3d{-1, 0, 0}, Vec3d{0, -1, 0}}, I{5, 3, 4}));
  // A shared edge (0-1): a dihedral neighbour does not meet, a coplanar fold does.
  CHECK_FALSE(improve::triangles_meet(base, I{0, 1, 2}, T{Vec3d{1, 0, 0}, Vec3d{0, 0, 0}, Vec3d{0.5, -1, 0.3}}, I{1, 0, 3}));
  CHECK_FALSE(improve::triangles_meet(base, I{0, 1, 2}, T{Vec3d{1, 0, 0}, Vec3d{0, 0, 0}, Vec3d{0.5, -1, 0}}, I{1, 0, 3}));
  CHECK(improve::triangles_meet(base, I{0, 1, 2}, T{Vec3d{1, 0, 0}, Vec3d{0, 0, 0}, Vec3d{0.5, 0.2, 0}}, I{1, 0, 3}));
  CHECK(improve::triangles_meet(base, I{0, 1, 2}, base, I{0, 1, 2}));
}

TEST_CASE("surface::triangles_conflict: the shared exact test (improve guard and aft mesher)", "[improve]") {
  using A = std::array<Point_3, 3>;
  using I = std::array<std::uint64_t, 3>;
  const A base{Point_3(0, 0, 0), Point_3(1, 0, 0), Point_3(0, 1, 0)};
  const I ib{0, 1, 2};
  // Disjoint; crossing; touching by coordinates only (different ids count).
  CHECK_FALSE(surface::triangles_conflict(base, ib, A{Point_3(2, 2, -1), Point_3(3, 2, 1), Point_3(2, 3, 1)}, I{3, 4, 5}));
  CHECK(surface::triangles_conflict(base, ib, A{Point_3(0.2, 0.2, -1), Point_3(0.3, 0.2, 1), Point_3(0.2, 0.3, 1)}, I{3, 4, 5}));
  CHECK(surface::triangles_conflict(base, ib, A{Point_3(0, 0, 0), Point_3(-1, 0, 0), Point_3(0, -1, 0)}, I{5, 3, 4}));
  // A shared vertex: touching there only; a coplanar overlapping wedge; a coplanar fan neighbour
  // that shares a ray with the base (0,0)-(1,0) beyond it, and one that stops on it.
  CHECK_FALSE(surface::triangles_conflict(base, ib, A{Point_3(0, 0, 0), Point_3(-1, 0, 0), Point_3(0, -1, 0)}, I{0, 3, 4}));
  CHECK_FALSE(surface::triangles_conflict(base, ib, A{Point_3(0, 0, 0), Point_3(0, -1, 0), Point_3(1, -1, 0)}, I{0, 3, 4}));
  CHECK(surface::triangles_conflict(base, ib, A{Point_3(0, 0, 0), Point_3(0.5, 0.1, 0), Point_3(0.1, 0.5, 0)}, I{0, 3, 4}));
  CHECK(surface::triangles_conflict(base, ib, A{Point_3(0, 0, 0), Point_3(1, -1, 0), Point_3(2, 0, 0)}, I{0, 3, 4}));
  CHECK(surface::triangles_conflict(base, ib, A{Point_3(0, 0, 0), Point_3(0.5, -1, 0), Point_3(0.5, 0, 0)}, I{0, 3, 4}));
  // A shared vertex, not coplanar: a triangle folding through the base, and one above it.
  CHECK(surface::triangles_conflict(base, ib, A{Point_3(0, 0, 0), Point_3(0.5, 0.5, 1), Point_3(0.5, 0.5, -1)}, I{0, 3, 4}));
  CHECK_FALSE(surface::triangles_conflict(base, ib, A{Point_3(0, 0, 0), Point_3(0.5, 0.5, 1), Point_3(0.2, 0.3, 1)}, I{0, 3, 4}));
  // A shared edge: dihedral neighbour, flat neighbour, coplanar fold; a duplicate face.
  CHECK_FALSE(surface::triangles_conflict(base, ib, A{Point_3(1, 0, 0), Point_3(0, 0, 0), Point_3(0.5, -1, 0.3)}, I{1, 0, 3}));
  CHECK_FALSE(surface::triangles_conflict(base, ib, A{Point_3(1, 0, 0), Point_3(0, 0, 0), Point_3(0.5, -1, 0)}, I{1, 0, 3}));
  CHECK(surface::triangles_conflict(base, ib, A{Point_3(1, 0, 0), Point_3(0, 0, 0), Point_3(0.5, 0.2, 0)}, I{1, 0, 3}));
  CHECK(surface::triangles_conflict(base, ib, base, ib));
  // Degenerate (collinear) triangles: a conservative "meets", no CGAL precondition failure.
  CHECK(surface::triangles_conflict(base, ib, A{Point_3(5, 5, 5), Point_3(6, 6, 6), Point_3(7, 7, 7)}, I{3, 4, 5}));
  // The index form (the aft mesher's) gives the same answers.
  const std::vector<Point_3> P{Point_3(0, 0, 0), Point_3(1, 0, 0), Point_3(0, 1, 0), Point_3(0.5, 0.1, 0), Point_3(0.1, 0.5, 0),
                               Point_3(-1, 0, 0), Point_3(0, -1, 0)};
  const std::uint32_t t0[3] = {0, 1, 2}, t1[3] = {0, 3, 4}, t2[3] = {0, 5, 6};
  CHECK(surface::triangles_conflict(P, t0, t1));
  CHECK_FALSE(surface::triangles_conflict(P, t0, t2));
  // improve::triangles_meet is a thin call to it.
  using improve::Vec3d;
  CHECK(improve::triangles_meet({Vec3d{0, 0, 0}, Vec3d{1, 0, 0}, Vec3d{0, 1, 0}}, {0, 1, 2},
                                {Vec3d{0, 0, 0}, Vec3d{0.5, 0.1, 0}, Vec3d{0.1, 0.5, 0}}, {0, 3, 4}));
}

TEST_CASE("surface::triangles_conflict agrees with exact constructions (Epeck) on random small-grid triangles",
          "[improve][random]") {
  // Reference: the exact intersection of the two closed triangles, constructed with Epeck, equals
  // what they share (nothing, the shared vertex, or the shared edge). Coordinates on a 7^3 grid
  // (half the cases in one plane) so that coplanar, collinear and touching cases are frequent.
  using EK = CGAL::Exact_predicates_exact_constructions_kernel;
  std::mt19937 rng(20261215);
  std::uniform_int_distribution<int> coordinate(-3, 3);
  std::size_t cases = 0, meets = 0, by_shared[3] = {0, 0, 0};
  for (int it = 0; it < 6000; ++it) {
    const int shared = it % 3; // 0, 1 or 2 shared vertices (the first `shared` of each triangle)
    const bool flat = (it / 3) % 2 == 0;
    std::array<Point_3, 3> a, b;
    for (auto& p : a)
      p = Point_3(coordinate(rng), coordinate(rng), flat ? 0 : coordinate(rng));
    for (auto& p : b)
      p = Point_3(coordinate(rng), coordinate(rng), flat ? 0 : coordinate(rng));
    std::array<std::uint64_t, 3> ia{0, 1, 2}, ib{3, 4, 5};
    for (int k = 0; k < shared; ++k) {
      b[std::size_t(k)] = a[std::size_t(k)];
      ib[std::size_t(k)] = ia[std::size_t(k)];
    }
    if (CGAL::collinear(a[0], a[1], a[2]) || CGAL::collinear(b[0], b[1], b[2]))
      continue;
    // Equal coordinates under different ids are not shared: keep the cases where they are distinct.
    bool coincide = false;
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l < 3; ++l)
        coincide |= ia[std::size_t(k)] != ib[std::size_t(l)] && a[std::size_t(k)] == b[std::size_t(l)];
    if (coincide)
      continue;
    const CGAL::Cartesian_converter<Kernel, EK> to_exact;
    const EK::Triangle_3 ta(to_exact(a[0]), to_exact(a[1]), to_exact(a[2])), tb(to_exact(b[0]), to_exact(b[1]), to_exact(b[2]));
    const auto x = CGAL::intersection(ta, tb);
    bool reference = false;
    if (x) {
      if (shared == 0)
        reference = true;
      else if (const EK::Point_3* p = boost::get<EK::Point_3>(&*x))
        reference = !(shared == 1 && *p == to_exact(a[0])); // with a shared edge, a point cannot be all
      else if (const EK::Segment_3* s = boost::get<EK::Segment_3>(&*x))
        reference = !(shared == 2 && ((s->source() == to_exact(a[0]) && s->target() == to_exact(a[1])) ||
                                      (s->source() == to_exact(a[1]) && s->target() == to_exact(a[0]))));
      else
        reference = true; // a triangle or a polygon: an overlap
    }
    const bool ours = surface::triangles_conflict(a, ia, b, ib);
    if (ours != reference)
      FAIL_CHECK("disagreement, shared " << shared << ": (" << a[0] << "), (" << a[1] << "), (" << a[2] << ") vs ("
                                         << b[0] << "), (" << b[1] << "), (" << b[2] << "): ours " << ours);
    ++cases;
    meets += reference;
    ++by_shared[shared];
  }
  INFO("cases " << cases << ", meeting " << meets);
  CHECK(by_shared[0] > 500);
  CHECK(by_shared[1] > 500);
  CHECK(by_shared[2] > 500);
  CHECK(meets > cases / 10);
  CHECK(meets < cases);
}

TEST_CASE("improve: a swap whose triangles would cross another sheet is refused (self-intersection guard)",
          "[improve]") {
  // A roof (ridge a-b at z = 0.1 over c, d at z = 0): swapping to c-d lowers the max angle from
  // 126.6 to 63.4 degrees and turns the normals by 6.4 degrees only, so the local guards accept it;
  // but it lowers the surface at the centre from 0.1 to 0, through a small triangle of another sheet
  // (vertical, z from -0.02 to 0.05) that the roof does not touch.
  auto build = [] {
    Surface_mesh m = pair_of_triangles({-2, 0, 0.1}, {2, 0, 0.1}, {0, -1, 0}, {0, 1, 0});
    auto p = m.add_vertex({0.1, 0.05, -0.02}), q = m.add_vertex({0.15, 0.05, -0.02}), r = m.add_vertex({0.1, 0.05, 0.05});
    m.add_face(p, q, r);
    return m;
  };
  quality::Quality_parameters qp;
  qp.check_self_intersections = true;
  Surface_mesh m = build();
  REQUIRE_FALSE(quality::measure_quality(m, qp).self_intersecting);
  improve::internal::Improve_state<Surface_mesh> guarded(m, 10.0, true);
  CHECK(improve::swap_edge_guarded(guarded, edge_ab(m), 0.01) == Swap_result::self_intersection);
  CHECK_FALSE(quality::measure_quality(m, qp).self_intersecting);
  // Without the guard the swap is done and the surface self-intersects.
  Surface_mesh raw = build();
  improve::internal::Improve_state<Surface_mesh> unguarded(raw, 10.0, false);
  CHECK(improve::swap_edge_guarded(unguarded, edge_ab(raw), 0.01) == Swap_result::swapped);
  CHECK(quality::measure_quality(raw, qp).self_intersecting);
  // improve_surface() with the defaults refuses it too (and counts it).
  Surface_mesh whole = build();
  const auto st = improve::improve_surface(whole);
  CHECK(st.swap[std::size_t(Swap_result::self_intersection)] >= 1);
  CHECK_FALSE(quality::measure_quality(whole, qp).self_intersecting);
}

TEST_CASE("improve: the face grid finds a face whose box spans more than 64 cells", "[improve]") {
  using improve::Vec3d;
  improve::internal::Face_grid grid;
  grid.reset(1.0);
  // Face 0 spans 1000 cells on x and y; face 1 is one cell wide, near (500, 400).
  grid.insert(0, {Vec3d{0, 0, 0}, Vec3d{1000, 0, 0}, Vec3d{0, 1000, 0}});
  grid.insert(1, {Vec3d{500, 400, 0.2}, Vec3d{500.5, 400, 0.2}, Vec3d{500, 400.5, 0.2}});
  CHECK(grid.oversized_count() == 1);
  std::vector<std::uint32_t> stamp(2, 0);
  std::uint32_t generation = 0;
  auto found = [&](const std::array<Vec3d, 3>& q) {
    std::vector<std::uint32_t> out;
    grid.candidates(q, stamp, generation, [&](std::uint32_t f) { out.push_back(f); });
    std::sort(out.begin(), out.end());
    return out;
  };
  // A small query far from the first 65 cells of face 0 (the old grid clamped it there).
  CHECK(found({Vec3d{500, 400, -0.5}, Vec3d{501, 400, 0.5}, Vec3d{500, 401, 0.5}}) == std::vector<std::uint32_t>{0, 1});
  CHECK(found({Vec3d{900, 50, -0.5}, Vec3d{901, 50, 0.5}, Vec3d{900, 51, 0.5}}) == std::vector<std::uint32_t>{0});
  // An oversized query visits every registered face, face 1 included (the old grid clamped the query).
  CHECK(found({Vec3d{0, 0, 0.2}, Vec3d{800, 0, 0.2}, Vec3d{0, 800, 0.2}}) == std::vector<std::uint32_t>{0, 1});
  // Non-finite or huge coordinates do not overflow the cell arithmetic: oversized.
  grid.insert(1, {Vec3d{1e300, 0, 0}, Vec3d{1e300, 1, 0}, Vec3d{1e300, 0, 1}});
  CHECK(grid.oversized_count() == 2);
}

TEST_CASE("improve: a swap crossing a huge triangle far from its first 65 grid cells is refused", "[improve]") {
  // The roof of the test above; the other sheet is one huge vertical triangle (plane y = 0.05,
  // top edge at z = 0.05, x from -100 to 100, down to z = -200) that the roof does not touch but
  // the swapped valley crosses near x = +-0.1. A fine sheet far away (3200 triangles, spacing
  // 0.05) makes the grid's cell (the mean edge) about 0.1, so the huge triangle spans ~2000 cells
  // on x and z and the swap happens ~1000 cells from the corner of its box: the grid before this
  // fix registered such a face in its first 65 cells per axis only and let the swap through.
  auto build = [] {
    Surface_mesh m = pair_of_triangles({-2, 0, 0.1}, {2, 0, 0.1}, {0, -1, 0}, {0, 1, 0});
    m.add_face(m.add_vertex({-100, 0.05, 0.05}), m.add_vertex({100, 0.05, 0.05}), m.add_vertex({0, 0.05, -200}));
    const int n = 40;
    std::vector<VI> grid_vertices;
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        grid_vertices.push_back(m.add_vertex({0.05 * i, 0.05 * j, 100.0}));
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const VI a = grid_vertices[std::size_t(j * (n + 1) + i)], b = grid_vertices[std::size_t(j * (n + 1) + i + 1)],
                 c = grid_vertices[std::size_t((j + 1) * (n + 1) + i)],
                 d = grid_vertices[std::size_t((j + 1) * (n + 1) + i + 1)];
        m.add_face(a, b, d);
        m.add_face(a, d, c);
      }
    return m;
  };
  quality::Quality_parameters qp;
  qp.check_self_intersections = true;
  Surface_mesh m = build();
  REQUIRE_FALSE(quality::measure_quality(m, qp).self_intersecting);
  improve::internal::Improve_state<Surface_mesh> guarded(m, 10.0, true);
  CHECK(guarded.grid.oversized_count() == 1);
  CHECK(improve::swap_edge_guarded(guarded, edge_ab(m), 0.01) == Swap_result::self_intersection);
  CHECK_FALSE(quality::measure_quality(m, qp).self_intersecting);
  Surface_mesh raw = build();
  improve::internal::Improve_state<Surface_mesh> unguarded(raw, 10.0, false);
  CHECK(improve::swap_edge_guarded(unguarded, edge_ab(raw), 0.01) == Swap_result::swapped);
  CHECK(quality::measure_quality(raw, qp).self_intersecting);
}

TEST_CASE("improve: collapse guards (Figures 7a, 8a) and the link condition", "[improve]") {
  SECTION("link condition: an edge of a tetrahedron cannot collapse") {
    Surface_mesh m;
    auto a = m.add_vertex(Point_3(0, 0, 0)), b = m.add_vertex(Point_3(1, 0, 0)), c = m.add_vertex(Point_3(0, 1, 0)),
         d = m.add_vertex(Point_3(0, 0, 1));
    m.add_face(a, c, b);
    m.add_face(a, b, d);
    m.add_face(a, d, c);
    m.add_face(b, c, d);
    improve::internal::Improve_state<Surface_mesh> s(m, 90.0 - 1e-9);
    CHECK(improve::collapse_edge_guarded(s, a, b, {0.5, 0, 0}) == Collapse_result::link_condition);
    CHECK(num_faces(m) == 4);
  }
  SECTION("a collapse that folds the surface is refused, one that is flat is done") {
    Surface_mesh m = smooth::internal::make_icosphere(2, 1.0);
    improve::internal::Improve_state<Surface_mesh> s(m, 10.0);
    // Collapse an edge to a point far outside the sphere: normals turn.
    const auto h = *m.halfedges().begin();
    const auto u = m.source(h), v = m.target(h);
    const auto far = improve::collapse_edge_guarded(s, u, v, {5, 5, 5});
    CHECK((far == Collapse_result::normal_turn || far == Collapse_result::would_invert));
    CHECK(m.halfedge(u, v).is_valid());
    // A flat fan: collapsing a short interior edge to its midpoint is harmless.
    Surface_mesh f;
    std::vector<VI> ring;
    auto centre = f.add_vertex(Point_3(0, 0, 0));
    auto near = f.add_vertex(Point_3(0.01, 0, 0));
    for (int k = 0; k < 8; ++k)
      ring.push_back(f.add_vertex(Point_3(std::cos(k * 0.785398), std::sin(k * 0.785398), 0)));
    for (int k = 0; k < 8; ++k) {
      const auto p = ring[k], q = ring[(k + 1) % 8];
      if (k == 0 || k == 7)
        f.add_face(near, p, q);
      else
        f.add_face(centre, p, q);
    }
    f.add_face(centre, near, ring[1]);
    f.add_face(centre, ring[7], near);
    REQUIRE(num_faces(f) == 10);
    improve::internal::Improve_state<Surface_mesh> sf(f, 10.0);
    // centre and near are interior; ring vertices are on the border.
    const auto flat = improve::collapse_edge_guarded(sf, centre, near, {0.005, 0, 0});
    INFO("flat fan collapse: " << improve::to_string(flat));
    CHECK(flat == Collapse_result::collapsed);
    CHECK(f.number_of_faces() == 8);
  }
  SECTION("labels: no collapse of an edge between two labels, none merging two fixed vertices") {
    Surface_mesh m = pair_of_triangles({0, 0, 0}, {4, 0, 0}, {2, 1, 0}, {2, -1, 0});
    auto labels = face_labels(m);
    labels[Surface_mesh::Face_index(1)] = 2;
    improve::internal::Improve_state<Surface_mesh> s(m, 10.0);
    CHECK(improve::collapse_edge_guarded(s, VI(0), VI(1), {2, 0, 0}) == Collapse_result::label_boundary);
    Surface_mesh same = pair_of_triangles({0, 0, 0}, {4, 0, 0}, {2, 1, 0}, {2, -1, 0});
    improve::internal::Improve_state<Surface_mesh> s2(same, 10.0);
    CHECK(improve::collapse_edge_guarded(s2, VI(0), VI(1), {2, 0, 0}) == Collapse_result::constrained);
    CHECK(improve::collapse_edge_guarded(s2, VI(1), VI(2), {2, 0, 0}) == Collapse_result::border_edge);
    CHECK(num_faces(same) == 2);
  }
}

TEST_CASE("improve: needles and small elements are collapsed on a sphere", "[improve]") {
  Surface_mesh m = smooth::internal::make_icosphere(4, 10.0);
  // Make needles: move some vertices very close to a neighbour (along the surface).
  std::size_t moved = 0;
  for (auto v : m.vertices()) {
    if (v.idx() % 37 != 0)
      continue;
    const auto w = m.source(m.halfedge(v));
    const Point_3 p = m.point(v), q = m.point(w);
    m.point(v) = p + 0.97 * (q - p);
    ++moved;
  }
  const auto q0 = quality::measure_quality(m);
  REQUIRE(q0.max_angle.max > 150);
  const Surface_mesh before = m;
  improve::Improve_parameters p;
  p.keep_garbage = true;
  const auto st = improve::improve_surface(m, p);
  INFO(improve::to_string(st));
  CHECK(st.collapses() > 0);
  CHECK(max_normal_turn(before, m) <= 10.0 + 1e-9);
  m.collect_garbage();
  const auto q1 = quality::measure_quality(m);
  CHECK(q1.closed);
  CHECK(q1.non_manifold_vertices == 0);
  CHECK_FALSE(q1.self_intersecting);
  CHECK(q1.degenerate == 0);
  CHECK(q1.max_angle.p95 <= q0.max_angle.p95);
  CHECK(q1.max_angle.mean < q0.max_angle.mean);
  CHECK(q1.min_angle.min > q0.min_angle.min);
  (void)moved;
}

namespace {
// Smooths `s` with `sp`, improves it with the defaults and checks the issue-4 claims.
void check_improvement(Labelled_surface<Surface_mesh> s, const smooth::Smoothing_parameters& sp, const std::string& what) {
  INFO(what);
  (void)smooth::smooth_surface(s.mesh, sp);
  const Surface_mesh before = s.mesh;
  const auto q0 = quality::measure_quality(before);
  REQUIRE(q0.closed);
  REQUIRE_FALSE(q0.self_intersecting);
  improve::Improve_parameters p;
  p.keep_garbage = true;
  const auto st = improve::improve_surface(s.mesh, p);
  INFO(improve::to_string(st));
  CHECK(st.swaps() > 0);
  // No element normal turned by more than the tolerance (face by face against the input).
  const double turn = max_normal_turn(before, s.mesh);
  CHECK(turn <= p.max_normal_turn_degrees + 1e-9);
  s.mesh.collect_garbage();
  const auto q1 = quality::measure_quality(s.mesh);
  WARN(what << ": max angle mean " << q0.max_angle.mean << " -> " << q1.max_angle.mean << ", p95 " << q0.max_angle.p95
                                << " -> " << q1.max_angle.p95 << ", max " << q0.max_angle.max << " -> "
                                << q1.max_angle.max << "; largest normal turn " << turn << " deg; "
                                << st.collapses() << " collapses, " << st.swaps() << " swaps, " << st.moves()
                                << " moves");
  CHECK(q1.degenerate == 0);
  CHECK(q1.closed);
  CHECK(q1.non_manifold_vertices == 0);
  CHECK_FALSE(q1.self_intersecting);
  CHECK(q1.connected_components == q0.connected_components);
  // Max-angle histogram better: fewer elements above 90 and 120 degrees, lower mean.
  auto above = [](const quality::Surface_quality& q, double angle) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < q.max_angle_histogram.counts.size(); ++i)
      if (q.max_angle_histogram.lo + double(i) * q.max_angle_histogram.bin_width >= angle)
        n += q.max_angle_histogram.counts[i];
    return n;
  };
  CHECK(above(q1, 90) < above(q0, 90));
  CHECK(above(q1, 120) <= above(q0, 120));
  CHECK(q1.max_angle.mean < q0.max_angle.mean);
  // And it stays close to the surface it came from.
  const auto f = quality::measure_fidelity(s.mesh, before);
  CHECK(f.hausdorff < 0.5 * q0.mean_edge);
  CHECK(std::abs(f.volume_change_percent) < 1.0);
}
} // namespace

TEST_CASE("improve: the smoothed real aorta surfaces (VMTK aorta-surface.stl; aorta.mha segmented and tessellated)", "[improve][real-data]") {
  {
    // VMTK's surface is a marching-cubes iso-surface with very uneven edges (0.0004 to 1.9 mm): the
    // paper's 1/d weights fold its slivers (section 3.2 warns that the smoothing suits the uniform
    // edges of direct tessellation); uniform weights smooth it without folds (doc/smooth.md).
    smooth::Smoothing_parameters sp;
    sp.weights = smooth::Edge_weights::uniform;
    check_improvement(cut::read_labelled_surface(test::shared_data("vmtk-aorta-mra/aorta-surface.stl")), sp,
                      "VMTK aorta-surface.stl");
  }
  {
    // the segment stage's aorta (doc/image.md), direct tessellation, the paper's defaults
    auto s = test::segmented_vmtk_aorta();
    check_improvement(std::move(s), smooth::Smoothing_parameters{}, "aorta.mha segmented, direct tessellation");
  }
}

TEST_CASE("improve: bad parameters are refused; vasc improve --report", "[improve][bad-input][tool]") {
  Surface_mesh m = smooth::internal::make_icosphere(1, 1.0);
  improve::Improve_parameters p;
  p.edge_ratio_tolerance = 0.5;
  CHECK_THROWS_AS(improve::improve_surface(m, p), Invalid_input);
  p = {};
  p.max_normal_turn_degrees = 95;
  CHECK_THROWS_AS(improve::improve_surface(m, p), Invalid_input);
  test::Temp_dir dir("improve_tool");
  const auto in = dir / "ico.off";
  cut::write_labelled_surface(in, {smooth::internal::make_icosphere(3, 5.0), {}});
  auto r = test::run_vasc("improve \"" + in.string() + "\" \"" + (dir / "out.ply").string() + "\" --report");
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(r.output.find("normal_turn") != std::string::npos);
  CHECK(r.output.find("link_condition") != std::string::npos);
  r = test::run_vasc("improve \"" + in.string() + "\" \"" + (dir / "x.ply").string() + "\" --max-normal-turn 0");
  CHECK(r.exit_code == 1);
  CHECK_FALSE(std::filesystem::exists(dir / "x.ply"));
}

TEST_CASE("improve: the smoothed AVM threshold tree stays free of self-intersections (guard against other sheets)",
          "[improve][real-data]") {
  // vasc bench chain's AVM recipe: AVM.nii.gz binarized at >= 150, direct tessellation, largest
  // component, smoothed with the defaults. Thin vessels lie a voxel apart there: without the
  // self-intersection guard, improvement's collapses and centroid moves (whose normal and inversion
  // guards are local) made triangles cross another vessel's wall (doc/improve.md).
  segment::Segment_parameters p;
  p.operations = {segment::Operation::binarize};
  p.binarize = segment::Binarize_parameters{150.0, 1e30};
  const auto seg = segment::run_segmentation(io::read_image(test::shared_data("cta-brain-avm/AVM.nii.gz")), p);
  auto soup = surface::tessellate_direct(seg.labels);
  surface::Component_selection sel;
  sel.keep_largest = 1;
  surface::select_components(soup, sel);
  Surface_mesh smoothed;
  surface::to_mesh(soup, smoothed);
  (void)smooth::smooth_surface(smoothed, smooth::Smoothing_parameters{});
  quality::Quality_parameters qp;
  qp.check_self_intersections = true;
  REQUIRE_FALSE(quality::measure_quality(smoothed, qp).self_intersecting);

  improve::Improve_parameters unguarded;
  unguarded.no_self_intersection = false;
  Surface_mesh raw = smoothed;
  (void)improve::improve_surface(raw, unguarded);
  const bool raw_intersects = quality::measure_quality(raw, qp).self_intersecting;
  WARN("without the guard: " << (raw_intersects ? "self-intersecting" : "no self-intersection"));
  CHECK(raw_intersects); // the defect this test guards against is real on this input

  Surface_mesh m = smoothed;
  const auto st = improve::improve_surface(m);
  INFO(improve::to_string(st));
  const auto q = quality::measure_quality(m, qp);
  CHECK_FALSE(q.self_intersecting);
  CHECK(q.closed);
  CHECK(q.degenerate == 0);
  CHECK(st.collapse[std::size_t(Collapse_result::self_intersection)] +
            st.swap[std::size_t(Swap_result::self_intersection)] +
            st.move[std::size_t(improve::Move_result::self_intersection)] >
        0);
  CHECK(st.collapses() > 0);
  CHECK(st.swaps() > 0);
}

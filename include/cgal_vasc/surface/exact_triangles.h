/// \file exact_triangles.h
/// \brief The project's one exact triangle-triangle conflict test (CGAL's filtered exact
/// predicates over the default Epick points), shared by the surface improvement guard
/// (improve/improve_surface.h) and the advancing-front mesher (aft/internal/aft_internal.h).
///
/// Deliberately small: it includes only core/mesh_types.h; the CGAL intersection headers stay in
/// src/surface/exact_triangles.cpp.
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <array>
#include <cstdint>
#include <vector>

namespace cgal_vasc::surface {

/// \brief Exact test: do the closed triangles a and b, whose vertices have the ids ia and ib, meet
/// anywhere other than in the vertices and the edge they share (shared = equal ids; equal
/// coordinates under different ids do not count as shared)?
///
/// - no shared id: CGAL::do_intersect of the two triangles;
/// - one shared vertex v, a = (v, a1, a2), b = (v, b1, b2): they meet elsewhere iff the edge
///   a1-a2 meets b, or b1-b2 meets a (a ray from v inside both leaves each through its opposite
///   edge or ends at a vertex of that edge), or, coplanar, a vertex of one lies in the closed
///   angular cone of the other at v (implied by the edge tests for non-degenerate triangles;
///   kept as the advancing-front mesher has always had it, doc/improve.md);
/// - a shared edge p-q with other vertices c, d: iff c, d and the edge are coplanar and c, d are
///   on the same side of it (a fold);
/// - three shared ids: always (a duplicate face).
///
/// A triangle whose vertices are exactly collinear (degenerate) is reported as meeting whenever
/// the non-shared test would need CGAL's triangle intersection (whose precondition excludes it):
/// a conservative answer, never undefined behaviour.
[[nodiscard]] bool triangles_conflict(const std::array<Point_3, 3>& a, const std::array<std::uint64_t, 3>& ia,
                                      const std::array<Point_3, 3>& b, const std::array<std::uint64_t, 3>& ib);

/// \brief The same test on triangles given as three indices into `points` (ids = indices).
[[nodiscard]] bool triangles_conflict(const std::vector<Point_3>& points, const std::uint32_t* t1,
                                      const std::uint32_t* t2);

} // namespace cgal_vasc::surface

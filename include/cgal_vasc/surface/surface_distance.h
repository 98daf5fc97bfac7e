/// \file surface_distance.h
/// \brief One-sided distance from the vertices of one surface to another (CGAL AABB tree over the
/// target's triangles): mean, 95th percentile and maximum, in mm. Used to compare a tessellation
/// with a reference surface (VMTK's aorta) and by tests.
#pragma once

#include <cgal_vasc/surface/triangle_soup.h>

namespace cgal_vasc::surface {

struct Distance_statistics {
  std::size_t samples = 0;
  double mean = 0.0;  ///< mm
  double p95 = 0.0;   ///< mm, 95th percentile
  double max = 0.0;   ///< mm (one-sided Hausdorff distance at the vertices)
};

/// \brief Distances from every vertex of `from` to the nearest point of the triangles of `to`.
/// \throw Invalid_input if `to` has no triangle.
Distance_statistics vertex_to_surface_distance(const Indexed_triangles& from, const Indexed_triangles& to);

} // namespace cgal_vasc::surface

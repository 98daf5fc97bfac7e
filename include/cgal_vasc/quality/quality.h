/// \file quality.h
/// \brief Element quality of a triangle surface (Cebral & Loehner 2001, section 3.2: "deviation
/// of the maximum angle from 60 degrees") and fidelity of one surface to another (Hausdorff,
/// mean and 95th percentile distances, volume change).
///
/// Definitions (doc/improve.md):
/// - max angle, min angle of each triangle, degrees; max-angle deviation = max angle - 60;
/// - aspect ratio = longest edge / (2 sqrt(3) inradius): 1 for an equilateral triangle, infinite
///   for a degenerate one (counted in `degenerate`, left out of the summaries);
/// - fidelity: points sampled on A (every vertex, and 4 points per face at barycentric
///   (1/3,1/3,1/3), (2/3,1/6,1/6), (1/6,2/3,1/6), (1/6,1/6,2/3)), their exact distance to the
///   triangles of B through a CGAL AABB tree; symmetric = max of the two one-sided Hausdorff
///   distances. Distances in mesh units (mm) and in voxels (divided by `voxel_size`).
///
/// The templates are declared here and defined in quality/internal/quality_impl.h, instantiated
/// once for Surface_mesh in src/quality/quality.cpp (include the impl for another mesh type).
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <cstddef>
#include <string>
#include <vector>

namespace cgal_vasc::quality {

/// \brief Counts in equal bins [lo + k w, lo + (k+1) w); values outside go to the end bins.
struct Histogram {
  double lo = 0, bin_width = 1;
  std::vector<std::size_t> counts;
  void add(double value);
  std::size_t total() const;
};

/// \brief min, max, mean and percentiles of a set of values (NaN-free; empty -> all zero).
struct Summary {
  double min = 0, max = 0, mean = 0, p05 = 0, p50 = 0, p95 = 0;
  std::size_t count = 0;
};
/// \brief Summary of `values` (sorted in place).
Summary summarize(std::vector<double>& values);

struct Quality_parameters {
  bool check_self_intersections = true; ///< exact (CGAL PMP::does_self_intersect); the costly part
  double max_angle_bin_degrees = 10;    ///< histogram bin width, max angle in [60, 180]
  double min_angle_bin_degrees = 5;     ///< histogram bin width, min angle in [0, 60]
};

struct Surface_quality {
  std::size_t vertices = 0, faces = 0, edges = 0, border_edges = 0, degenerate = 0;
  std::size_t connected_components = 0;
  std::size_t non_manifold_vertices = 0; ///< vertices whose incident faces form more than one fan
  bool closed = false;
  bool self_intersecting = false; ///< valid if self_intersections_checked
  bool self_intersections_checked = false;
  double area = 0;
  double volume = 0; ///< signed enclosed volume (0 when not closed)
  double min_edge = 0, max_edge = 0, mean_edge = 0;
  Summary max_angle, min_angle, max_angle_deviation, aspect_ratio;
  Histogram max_angle_histogram, min_angle_histogram;
};

/// \brief Measures `mesh`. \throw Invalid_input if the mesh has non-triangle faces.
template <class Mesh>
Surface_quality measure_quality(const Mesh& mesh, const Quality_parameters& parameters = {});

/// \brief Human-readable multi-line report (with histograms).
std::string to_string(const Surface_quality& q);
/// \brief The same as a JSON object.
std::string to_json(const Surface_quality& q);

struct Fidelity_parameters {
  /// Length of one voxel in mesh units (mm), to report distances in voxels as well. For an
  /// anisotropic image pass the smallest spacing (project choice).
  double voxel_size = 1.0;
};

/// \brief One-sided distances from the samples of one surface to the other.
struct Distance_summary {
  double max = 0, mean = 0, p95 = 0, rms = 0;
  std::size_t samples = 0;
};

struct Fidelity {
  Distance_summary a_to_b, b_to_a;
  double hausdorff = 0; ///< symmetric: max(a_to_b.max, b_to_a.max)
  double volume_a = 0, volume_b = 0;
  double volume_change_percent = 0; ///< 100 (volume_a - volume_b) / volume_b (A against reference B)
  double voxel_size = 1.0;
};

/// \brief Fidelity of surface `a` (e.g. smoothed) to the reference `b` (e.g. unsmoothed, or the
/// segmentation's iso-surface). \throw Invalid_input if a mesh is empty or has non-triangle faces.
template <class Mesh>
Fidelity measure_fidelity(const Mesh& a, const Mesh& b, const Fidelity_parameters& parameters = {});

/// \brief Distances of `points` to the triangles of `mesh` (AABB tree).
template <class Mesh>
std::vector<double> distances_to_mesh(const std::vector<typename Mesh::Point>& points, const Mesh& mesh);

std::string to_string(const Fidelity& f);
std::string to_json(const Fidelity& f);

extern template Surface_quality measure_quality<Surface_mesh>(const Surface_mesh&, const Quality_parameters&);
extern template Fidelity measure_fidelity<Surface_mesh>(const Surface_mesh&, const Surface_mesh&,
                                                        const Fidelity_parameters&);
extern template std::vector<double> distances_to_mesh<Surface_mesh>(const std::vector<Point_3>&, const Surface_mesh&);

} // namespace cgal_vasc::quality

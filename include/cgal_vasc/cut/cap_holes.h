/// \file cap_holes.h
/// \brief Closes every open boundary loop of a surface with a planar cap (paper 3.4: "planar
/// surfaces closing the ends of the arterial branches that were cut", section 5).
///
/// Each loop is projected onto its best-fit plane (centroid of the rim vertices, Newell normal);
/// if the rim lies within `planarity_tolerance_rel` of that plane (a loop made by a plane cut), its
/// vertices are first snapped exactly onto it. The projected polygon is triangulated by a 2D
/// constrained Delaunay triangulation with the rim edges as constraints, refined inside by
/// Delaunay_mesher_no_edge_refinement_2 (Ruppert/Chew refinement that never splits a constrained
/// edge, so the cap matches the wall's boundary edges exactly), and lifted back onto the plane.
/// Each cap gets a new label (max label + 1, ...); call order_cap_labels() for the stable numbering.
#pragma once

#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/core/mesh_types.h>

#include <cstddef>
#include <vector>

namespace cgal_vasc::cut {

/// \brief Parameters of the capping.
struct Cap_params {
  /// Rims whose vertices all lie within this fraction of the surface's bounding-box diagonal from
  /// their best-fit plane are snapped exactly onto it (dimensionless; a plane cut leaves ~1e-16).
  double planarity_tolerance_rel = 1e-6;
  /// Refinement shape bound B = 1/(4 sin^2 alpha_min) of Delaunay_mesh_criteria_2; 0.125 gives a
  /// minimum angle of 20.7 degrees for interior triangles (Shewchuk's bound, not in the paper).
  double shape_bound = 0.125;
  /// Longest interior cap edge, as a multiple of the mean rim edge length (dimensionless), so the
  /// cap's element size matches the wall's near the rim.
  double size_factor = 1.0;
  /// Rims that are not planar (an open input surface) are capped on their best-fit plane all the
  /// same when their farthest vertex is within this fraction of the rim's equivalent diameter;
  /// beyond it they are refused (the cap would cut through the wall) (dimensionless).
  double max_nonplanarity_rel = 0.25;
};

/// [[nodiscard]] reason why a loop was or was not capped.
enum class [[nodiscard]] Cap_outcome {
  capped,            ///< planar CDT cap added
  not_planar,        ///< rim farther than max_nonplanarity_rel from its plane: refused
  projection_folds,  ///< the rim projected onto its plane is not a simple polygon: refused
  degenerate         ///< fewer than 3 rim vertices or zero area
};

/// \brief What happened to one boundary loop.
struct Cap_result {
  Cap_outcome outcome = Cap_outcome::capped;
  int label = 0;                 ///< label given to the cap faces (0 if not capped)
  std::size_t rim_vertices = 0;
  std::size_t interior_vertices = 0; ///< Steiner points added inside
  std::size_t faces = 0;
  double area = 0;               ///< mm^2
  Point_3 centroid;              ///< rim centroid, mm
  Vector_3 normal;               ///< unit normal of the cap plane, outward (consistent with the wall)
  double rim_distance_max = 0;   ///< max distance of the rim from the plane before snapping, mm
  bool rim_snapped = false;      ///< the rim was snapped exactly onto the plane
  double min_angle_deg = 0;      ///< smallest angle of the cap triangles
};

/// \brief Statistics of cap_holes().
struct Cap_statistics {
  std::vector<Cap_result> loops;
  std::size_t capped = 0, refused_not_planar = 0, refused_projection_folds = 0, refused_degenerate = 0;
};

/// \brief Caps every boundary loop of `surface`.
/// \throw Invalid_input if the mesh is not a triangle mesh; Algorithm_failure if any loop could
/// not be capped (the statistics in the message name it), unless `allow_refusals`.
Cap_statistics cap_holes(Labelled_surface<Surface_mesh>& surface, const Cap_params& params = {},
                         bool allow_refusals = false, Logger& logger = null_logger());

} // namespace cgal_vasc::cut

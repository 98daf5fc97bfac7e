/// \file mesh3_mesher.h
/// \brief Tetrahedral meshes with CGAL Mesh_3 (Jamin, Alliez, Yvinec, Boissonnat 2015), the
/// Delaunay-refinement reference mesher, in two forms:
/// - from the closed labelled surface (Polyhedral_mesh_domain_with_features_3), with the label
///   boundaries (cap rims) as protected features so that caps stay planar and rims are sampled
///   exactly; boundary labels recovered from the nearest input triangle;
/// - from a Label_image directly (Labeled_mesh_domain_3::create_labeled_image_mesh_domain on a
///   CGAL::Image_3 built from it, spacing, origin and direction kept); region = image label;
///   boundary labels from a labelled surface when given (nearest triangle), else wall.
/// Each form is compiled once, in its own translation unit (src/volume/mesh3_*.cpp), serial and,
/// with TBB, parallel (CGAL::Parallel_tag).
///
/// Sizes are given as one target edge length and turned into Mesh_3's radius bounds for the
/// regular simplex of that edge: facet_size = l / sqrt 3 (circumradius of the equilateral
/// triangle), cell_size = l sqrt 6 / 4 (circumradius of the regular tetrahedron), edge_size = l.
#pragma once

#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/image/image.h>
#include <cgal_vasc/volume/volume_mesh.h>

#include <string>

namespace cgal_vasc::volume {

struct Mesh3_parameters {
  /// mm; target edge length, from which the bounds below are derived when they are 0.
  double size = 1.0;
  /// degrees; lower bound on surface facet angles (Mesh_3 facet_angle; <= 30 guarantees termination).
  double facet_angle = 25.0;
  /// mm; bound on surface Delaunay ball radii (0: size / sqrt 3).
  double facet_size = 0.0;
  /// mm; bound on the distance between facet circumcentres and the surface (0: size / 10).
  double facet_distance = 0.0;
  /// dimensionless; bound on cell circumradius / shortest edge (Mesh_3 cell_radius_edge_ratio;
  /// >= 2 guarantees termination).
  double cell_radius_edge_ratio = 2.0;
  /// mm; bound on cell circumradii (0: size sqrt 6 / 4).
  double cell_size = 0.0;
  /// mm; sampling of the protected features (0: size).
  double edge_size = 0.0;
  /// Optimisers, run in this order after refinement (as make_mesh_3 does); Mesh_3's defaults:
  /// no lloyd, no odt, perturb and exude on.
  bool lloyd = false, odt = false, perturb = true, exude = true;
  /// s; time limit of each optimiser (0: none).
  double optimiser_time_limit = 0.0;
  /// Use CGAL::Parallel_tag (TBB) when cgal_vasc was built with TBB; ignored otherwise.
  bool parallel = true;
  /// Surface form: protect the label boundaries (cap rims) as features.
  bool protect_label_boundaries = true;
  /// Surface form: also protect edges whose dihedral angle deviates from flat by more than this
  /// (degrees, 0 = off; Cebral & Loehner 2001 section 4 use 10 degrees for ridges).
  double feature_angle = 0.0;
  /// Image form: Labeled_mesh_domain_3 relative_error_bound (of the bounding box diagonal).
  double relative_error_bound = 1e-3;
  /// Seed of CGAL's random generator used by the domain (reproducible runs).
  unsigned int seed = 0;
};

struct Mesh3_statistics {
  std::string form;              ///< "surface" or "image"
  bool parallel = false;         ///< whether Parallel_tag was used
  bool tbb_available = false;    ///< whether cgal_vasc was built with TBB
  std::size_t protected_polylines = 0;
  double refine_seconds = 0.0, optimise_seconds = 0.0, seconds = 0.0;
  std::size_t removed_cells = 0; ///< cells of the complex dropped because they could not be oriented
};

/// \brief True when cgal_vasc was built with TBB (the parallel Mesh_3 is available).
bool mesh3_parallel_available();

/// \brief Meshes the inside of a closed, outward, labelled surface.
/// \throw Invalid_input: not a closed triangle mesh, bad parameters; Algorithm_failure: an empty mesh.
Volume_mesh mesh3_from_surface(const Labelled_surface<>& surface, const Mesh3_parameters& parameters = {},
                               Mesh3_statistics* statistics = nullptr, Logger& logger = null_logger());

/// \brief Meshes the labelled voxels (label > 0) of `labels`. Boundary faces take the label of
/// the nearest triangle of `label_source` when given (e.g. the capped surface of the same vessel),
/// wall (1) otherwise; regions are the image labels.
/// \throw Invalid_input: empty image, no labelled voxel, bad parameters; Algorithm_failure.
Volume_mesh mesh3_from_image(const image::Label_image& labels, const Mesh3_parameters& parameters = {},
                             const Labelled_surface<>* label_source = nullptr,
                             Mesh3_statistics* statistics = nullptr, Logger& logger = null_logger());

namespace internal {
/// Sets labels[f] of `mesh`'s boundary faces from the nearest face of `source` (centroid query).
void label_from_nearest_face(Volume_mesh& mesh, const Labelled_surface<>& source);
/// Validates Mesh3_parameters; throws Invalid_input naming the member.
void validate(const Mesh3_parameters& p);
} // namespace internal

} // namespace cgal_vasc::volume

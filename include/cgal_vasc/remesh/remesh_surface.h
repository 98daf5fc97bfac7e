/// \file remesh_surface.h
/// \brief Surface re-triangulation by an advancing front on discrete surface patches (Cebral &
/// Löhner 2001, section 4), new points placed on a local quadratic reconstruction of the old
/// surface (the default) or on the old triangles themselves (linear).
///
/// Algorithm:
/// 1. Every feature line (features/features.h) is discretised by the size field: points along the
///    old polyline at a spacing equal to the local size (the number of segments is the rounded
///    integral of ds / h(s)), corners kept. A line is discretised once, so the two patches it
///    separates share its points and sides: the new mesh is conforming across lines.
/// 2. Each patch in turn: the initial front is the discretised lines around it, oriented with the
///    patch on their left (seen from outside). A patch without boundary (a sphere) starts from a
///    seed triangle. The smallest front side first: an ideal point at the distance the size asks,
///    in the tangent plane of the old surface, projected onto the surface; candidates are the ideal
///    point and the nearby front points; a candidate triangle is accepted when it is oriented with
///    the old surface's normal, its new sides cross no front side and leave the front's free
///    sector at their ends, no front point lies inside it (all in the local tangent frame, with
///    CGAL's exact 2D orientation predicate on the projected points), a new point is not too close to
///    the front, and its minimum angle passes the current quality level. When the front stalls,
///    the quality level (and the normal guard) is relaxed step by step; if the front still stalls,
///    the patch's triangles around the stalled side are removed (a retreat, its radius growing when
///    repeated nearby) and the hole is meshed again (the documented recovery); after 200 retreats in
///    a patch, or when the front makes more than twice the triangles the patch's area asks for
///    (it runs over itself), the patch fails. A failed patch is rolled back and meshed again with
///    the other placement, then with the other placement at 0.85 x the size (`patch_retries`);
///    Algorithm_failure is thrown only when every attempt fails.
/// 3. Cleanup per patch: diagonal swaps (max-min angle, guarded by the old surface's normals,
///    never across a line) and Laplacian smoothing of interior points re-projected on the surface.
///
/// Every new face carries its patch's label ("f:label"); label names are copied.
#pragma once

#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/features/features.h>

#include <array>
#include <cstddef>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace cgal_vasc::remesh {

/// \brief Element size in mm at a point (the same type as aft::Size_function).
using Size_function = std::function<double(const Point_3&)>;

/// \brief A uniform size field.
inline Size_function uniform_size(double size_mm) {
  return [size_mm](const Point_3&) { return size_mm; };
}

/// \brief Where new points go.
enum class Placement {
  quadratic, ///< on a least-squares quadric fitted to the old vertices around the nearest old face (paper 4, default)
  linear     ///< on the old triangles (closest point, AABB tree) (paper 4, "linear interpolation")
};

/// \brief Parameters of remesh_surface().
struct Remesh_parameters {
  /// Point placement (section 4: "local parabolic element", the commonly used option).
  Placement placement = Placement::quadratic;
  /// Ideal triangle: equilateral with side = size (section 4, "desired element size").
  /// An existing front point within this fraction of the size from the ideal point is preferred
  /// to a new point (dimensionless; Löhner's AFT, project value).
  double snap_distance_rel = 0.6;
  /// A new point must be at least this fraction of the local size from every front point
  /// other than the side's ends (dimensionless; project value).
  double min_point_distance_rel = 0.55;
  /// Minimum angle (degrees) a new triangle must have at the first quality level; the front's
  /// recovery relaxes it level by level (project values: 30, 20, 12, 6, 2, 0).
  std::vector<double> quality_levels_deg{30.0, 20.0, 12.0, 6.0, 2.0, 0.0};
  /// A new triangle's normal must agree with the old surface's normal within this angle
  /// (degrees; project value).
  double max_normal_deviation_deg = 60.0;
  /// The guard above relaxes linearly with the quality level down to this angle at the last level
  /// (degrees; part of the front's recovery in strongly curved places, e.g. a thin vessel meshed
  /// with a size near its radius; project value).
  double relaxed_normal_deviation_deg = 85.0;
  /// Cleanup: swap sweeps (max-min angle criterion, normal guard max_swap_normal_deg).
  int swap_passes = 4;
  /// Cleanup: a swap is refused if a new face normal turns from the old surface's normal by more
  /// than this (degrees; section 3.5 uses 10 degrees between elements; project value here).
  double max_swap_normal_deg = 30.0;
  /// Cleanup: Laplacian smoothing sweeps of the interior points, re-projected on the surface.
  int smoothing_passes = 4;
  /// Refuse to create more than this many vertices (Resource_error): a size far too small.
  std::size_t max_vertices = 20'000'000;
  /// Check the result (closed unless the input is open, 2-manifold, consistently oriented, no
  /// self-intersection, no degenerate face) and throw Algorithm_failure if it is not valid. The
  /// input's orientation is kept: an inward-oriented input (VMTK's surfaces) gives an inward result.
  bool check_result = true;
  /// When a patch cannot be meshed after every retry, merge it into a neighbour of the same label
  /// (merge_patch) and mesh the whole surface again, at most this many times (0: throw at once).
  /// Small patches of detect_features() at a low ridge angle (a closed thin end, a patch a few
  /// elements across); label_features() patches have no neighbour of their label (project value).
  int max_patch_merges = 20;
  /// Fold repair after the fronts (before the cleanup): two triangles across a side whose normals
  /// are more than 180 - fold_repair_deg degrees apart (they meet at an angle below fold_repair_deg,
  /// a fin) are repaired by collapsing one of their sides shorter than fold_collapse_max_edge_rel x
  /// the size, when the collapse leaves no fold, no triangle with an angle below 1 degree and no
  /// crossing (degrees; 0 turns it off; project value: the input surfaces' sharpest ridges are
  /// above 45 degrees and lie on feature lines, whose points never move).
  double fold_repair_deg = 30.0;
  double fold_collapse_max_edge_rel = 0.5;
};

/// [[nodiscard]] reason why a candidate triangle was refused (counted in the statistics).
enum class [[nodiscard]] Candidate_outcome {
  accepted,
  wrong_orientation,    ///< normal against the old surface's normal, or flat
  crosses_front,        ///< a new side crosses a front side
  outside_sector,       ///< a new side leaves the free sector of the front at one of its ends
  contains_front_point, ///< a front point lies inside the new triangle
  too_close,            ///< a new point too close to a front point or side
  poor_quality,         ///< minimum angle below the current quality level
  overlaps_mesh,        ///< lies over a triangle already made (behind the front), or crosses one in 3D
  count
};
const char* to_string(Candidate_outcome outcome);

/// [[nodiscard]] reason why a swap was refused in the cleanup.
enum class [[nodiscard]] Swap_outcome {
  swapped, not_better, on_line, edge_exists, normal_turn, count
};
const char* to_string(Swap_outcome outcome);

/// \brief Statistics of one run.
struct Remesh_statistics {
  std::size_t patches = 0, lines = 0;
  std::size_t line_points = 0;       ///< points created on the feature lines (corners included)
  std::size_t seeded_patches = 0;    ///< patches without boundary started from a seed triangle
  std::size_t vertices = 0, faces = 0;
  std::size_t new_points = 0;        ///< points created inside patches by the front
  std::size_t existing_point_closures = 0; ///< triangles closed on an existing front point
  std::size_t relaxations = 0;       ///< times the quality level was relaxed (front recovery)
  std::size_t retreats = 0;          ///< times triangles around a stalled side were removed (front recovery)
  std::size_t retreat_triangles = 0; ///< triangles removed by the retreats
  std::size_t loop_fills = 0;          ///< small stalled front loops filled as polygons (front recovery, before retreats)
  std::size_t loop_fill_triangles = 0; ///< triangles made by those fills
  std::size_t patch_retries = 0;     ///< patches rolled back and meshed again (other placement, then 0.85 x size)
  std::size_t patch_merges = 0;      ///< patches merged into a neighbour after every retry failed (then meshed again)
  std::size_t fold_collapses = 0;    ///< short sides collapsed to repair folds (fins) the fronts left
  std::array<std::size_t, std::size_t(Candidate_outcome::count)> refusals{};
  std::array<std::size_t, std::size_t(Swap_outcome::count)> swaps{};
  std::size_t smoothing_moves = 0, smoothing_refused = 0;
  double seconds_lines = 0, seconds_front = 0, seconds_cleanup = 0, seconds_total = 0;
};
std::string to_string(const Remesh_statistics& statistics);

namespace detail {
/// Fold repair on a triangle soup (remesh_surface's step after the fronts; exposed for tests):
/// a side whose two triangles' normals are more than 180 - fold_deg degrees apart is a fold; it is
/// repaired by collapsing one of the two triangles' sides (point r into point k, r not `fixed`,
/// the side shorter than max_edge_rel x size at its midpoint) when the link condition holds, no
/// triangle of k's new star has an angle below 1 degree or a fold among its sides, and no new
/// triangle crosses another (exact). The best such collapse (smallest largest normal angle) is
/// taken; r is left without triangles. Returns the number of collapses.
std::size_t collapse_folds(const std::vector<Point_3>& points, const std::vector<char>& fixed,
                           std::vector<std::array<int, 3>>& triangles, std::vector<char>& alive,
                           const Size_function& size, double fold_deg, double max_edge_rel);
} // namespace detail

/// \brief A new feature line: new vertices in order (closed lines do not repeat the first).
struct New_line {
  std::vector<Surface_mesh::Vertex_index> vertices;
  bool closed = false;
  std::size_t source_line = 0; ///< index into Feature_set::lines
};

/// \brief Result of remesh_surface().
struct Remesh_result {
  Labelled_surface<Surface_mesh> surface;
  std::vector<New_line> lines;
  Remesh_statistics statistics;
};

/// \brief Re-triangulates `input` patch by patch (see the file comment).
/// \pre `features` describes `input` (detect_features, or label_features()).
/// \throw Invalid_input if the mesh has removed elements, a non-triangle face, a non-manifold
/// vertex, a border edge that is not on a feature line, features of another mesh, or a size that
/// is not positive and finite at an input vertex; Resource_error if more than max_vertices points
/// would be created; Algorithm_failure if a front cannot be closed or the result is not valid.
Remesh_result remesh_surface(const Labelled_surface<Surface_mesh>& input, const features::Feature_set& features,
                             const Size_function& size, const Remesh_parameters& parameters = {},
                             Logger& logger = null_logger());

/// \brief Features made of the label boundaries and border edges only (no angle criterion): one
/// patch per connected set of faces of one label; corners where three or more lines meet or a
/// line ends. What detect_features gives with a 180 degree ridge angle.
/// \throw Invalid_input if the mesh has removed elements or non-triangle faces.
features::Feature_set label_features(const Labelled_surface<Surface_mesh>& input);

/// \brief Parameters of simplify_features(): when a patch of detect_features() is too small for the
/// size field to mesh it (a few elements or fewer across), it is merged into a neighbour.
struct Simplify_parameters {
  /// A patch whose area is below this many squared local sizes is merged (dimensionless; an
  /// equilateral triangle of side h covers 0.433 h^2, so 4 h^2 is about 9 triangles; project value).
  double min_patch_area_rel = 4.0;
  /// A patch whose mean width, 2 area / perimeter (the radius of a disc, the width of a strip), is
  /// below this fraction of the local size is merged (dimensionless; project value).
  double min_patch_width_rel = 1.0;
};

/// \brief What simplify_features() did.
struct Simplify_statistics {
  std::size_t patches_before = 0, lines_before = 0, embedded_lines_before = 0;
  std::size_t patches_after = 0, lines_after = 0;
  std::size_t merged_patches = 0;     ///< patches merged into a neighbour
  std::size_t unmergeable_patches = 0;///< small patches without a neighbour of the same label (kept)
};
std::string to_string(const Simplify_statistics& statistics);

/// \brief Result of simplify_features().
struct Simplified_features {
  features::Feature_set features;
  Simplify_statistics statistics;
};

/// \brief Makes a feature set from detect_features() meshable at the size `size` (paper 4: a larger
/// tolerance "meshes over" the details; this does it per patch): small patches (area below
/// min_patch_area_rel h^2, or mean width below min_patch_width_rel h, with h the area-weighted mean
/// size over the patch) are merged, smallest first, into the neighbour of the same label with which
/// they share the longest boundary; then the lines are rebuilt as the boundaries between the merged
/// patches (and the label boundaries and borders, always kept): lines that lay inside one patch
/// (used twice) are dropped, so the new surface does not keep those creases (the front cannot
/// advance along a slit), corners are where three or more patch boundaries meet. Patches never
/// merge across labels. A set without small patches and embedded lines is returned unchanged.
/// \throw Invalid_input as remesh_surface() for features of another mesh or a bad size.
Simplified_features simplify_features(const Labelled_surface<Surface_mesh>& input, const features::Feature_set& features,
                                      const Size_function& size, const Simplify_parameters& parameters = {});

/// \brief `features` with patch `patch` merged into the neighbour of the same label with which it
/// shares the longest boundary, lines rebuilt as in simplify_features() (lines inside a patch
/// dropped). remesh_surface() uses it when a patch cannot be meshed (merge_failed_patches).
/// \throw Invalid_input if the patch does not exist or has no neighbour of its label.
features::Feature_set merge_patch(const Labelled_surface<Surface_mesh>& input, const features::Feature_set& features,
                                  std::size_t patch);

/// \brief The result checks of remesh_surface(): `out` is closed (unless `input` is open), 2-manifold,
/// consistently oriented with no more inward components than `input`, free of self-intersections
/// (exact predicates) and of degenerate faces. `why` gets the check_surface report when not.
bool valid_like_input(const Surface_mesh& out, const Surface_mesh& input, std::string* why = nullptr);

/// \brief Edge length / size at the edge's midpoint, for every edge of `mesh`.
std::vector<double> edge_size_ratios(const Surface_mesh& mesh, const Size_function& size);

/// \brief Symmetric Hausdorff distance between two polylines (mm), sampled on both (each segment
/// at `samples_per_segment` points) against the exact segments of the other.
double polyline_hausdorff(const std::vector<Point_3>& a, bool a_closed, const std::vector<Point_3>& b, bool b_closed,
                          int samples_per_segment = 8);

/// \brief Reference: CGAL::Polygon_mesh_processing::isotropic_remeshing of a copy of `input` with
/// the given target edge length and iterations, label boundaries protected (constrained and
/// kept), face labels carried.
Labelled_surface<Surface_mesh> isotropic_reference(const Labelled_surface<Surface_mesh>& input,
                                                   double target_edge_length_mm, unsigned iterations = 5);

} // namespace cgal_vasc::remesh

/// \file advancing_front_mesh.h
/// \brief Our own advancing-front tetrahedral mesher (Cebral & Löhner 2001, section 4: "advancing
/// front of tetrahedra from the new surface mesh as initial front"), boundary-conforming by
/// construction: the input triangles are the boundary faces of the result, triangle for triangle,
/// with their labels.
///
/// Algorithm (doc/aft.md has the details and the measured figures):
///  1. The front is the input triangles, oriented inward, in a min-heap keyed by size.
///  2. For the smallest front face: the ideal point at the height the size field asks along the
///     inward normal, plus the active front points near it (uniform-grid spatial index); every
///     candidate scored by the mean-ratio quality of its tetrahedron; the best valid one forms a
///     tetrahedron. Validity uses exact predicates only (CGAL::orientation, exact triangle-triangle
///     and segment-triangle intersection with the shared-vertex rules); the distance margins are
///     heuristics on top. Faces matching an existing front face with opposite orientation close.
///  3. Stall strategy: a face refused at every relaxation level makes the mesher retreat (the
///     tetrahedra around the stuck face's vertices are removed, their faces return to the front at a
///     relaxed level); a small remaining cavity is filled as a star from one point (exact
///     visibility test), or by the optional `cavity_filler` (e.g. TetGen -pY on the cavity).
///  4. Quality improvement: edge removal (3-2, 4-4, 5-6), face swaps (2-3), smoothing of interior
///     points, each guarded by exact positivity; the boundary is never touched.
///  5. Post-condition: every tetrahedron positively oriented (exact), every face paired with an
///     opposite face or equal to one input face; otherwise Algorithm_failure.
#pragma once

#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/volume/volume_mesh.h>

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace cgal_vasc::aft {

/// \brief Target edge length in mm at a point (issue 8's background grid plugs in here).
using Size_function = std::function<double(const Point_3&)>;

/// \brief Where the two-region path (Aft_parameters::regions = 2) puts its plane across the longest
/// axis of the boundary's bounding box (doc/aft.md, "Parallel path: two regions"; session 13).
enum class Region_split {
  boundary_median, ///< through the median of the boundary points along the axis (sessions 9-12)
  volume_median    ///< where the enclosed volume below the plane is half the total (bisection, session 13)
};

/// \brief A closed cavity left by the front: points (the cavity's boundary points come first, in
/// the numbering of `faces`) and its faces oriented into the cavity.
struct Cavity {
  std::vector<std::array<double, 3>> points;
  std::vector<std::array<std::uint32_t, 3>> faces; ///< normals point into the cavity
};
/// \brief Tetrahedra filling a cavity: may append new points after the cavity's points.
struct Cavity_fill {
  std::vector<std::array<double, 3>> new_points;
  std::vector<std::array<std::uint32_t, 4>> tetrahedra; ///< positively oriented, indices into points + new_points
};
/// \brief Last-resort filler of a cavity (e.g. TetGen -pY); returns false when it cannot.
using Cavity_filler = std::function<bool(const Cavity&, Cavity_fill&)>;

/// \brief Why a candidate point was refused for a front face (counted in Aft_statistics).
enum class [[nodiscard]] Candidate_refusal : int {
  accepted = 0,
  not_positive,       ///< orientation(face, point) is not POSITIVE (exact)
  low_quality,        ///< mean-ratio quality below the level's threshold
  wrong_closure,      ///< a new face equals a front face with the same orientation
  face_intersection,  ///< a new face intersects a front face (exact)
  point_inside,       ///< a front point lies in the closed new tetrahedron (exact)
  too_close,          ///< distance margin to the front violated (relative to the local size)
  beyond_neighbour,   ///< certainly beyond the plane of the front face across an edge where the front is convex
                      ///< (such a tetrahedron would contain part of that face: an intersection found cheaply)
  thin_wedge,         ///< a new face folded onto a front face across a shared edge (angle below min_wedge_deg)
  count
};
const char* to_string(Candidate_refusal reason);

/// \brief Parameters of advancing_front_mesh. Lengths in mm.
struct Aft_parameters {
  /// Uniform target edge length (mm); 0 = the mean boundary edge length. Paper section 4: the
  /// volume mesh uses the surface mesher's size field; this is the uniform default.
  double size_mm = 0.0;
  /// Size field (mm) overriding `size_mm` when set (issue 8's background grid + sources).
  Size_function size_field;
  /// Limits of the size used above a face, relative to its mean edge length (no source: the usual
  /// AFT guard against needles when the field and the front disagree).
  double min_size_rel = 0.55, max_size_rel = 1.8;
  /// Minimum mean-ratio quality (1 = regular) of a new tetrahedron at relaxation levels 0..3
  /// (project choice; Löhner's codes use a similar ladder).
  std::array<double, 4> min_quality = {0.35, 0.18, 0.06, 1e-6};
  /// Candidate search radius around the ideal point, relative to the local size, per level.
  std::array<double, 4> search_radius_rel = {1.2, 1.6, 2.2, 3.0};
  /// Distance margin of a new point from front faces and points, relative to the local size, per level.
  std::array<double, 4> margin_rel = {0.35, 0.22, 0.12, 0.04};
  /// A front face whose shortest altitude (2 area / longest edge) is below this times the local size
  /// is degenerate (a needle, a cap or a tiny triangle of the input): it makes no new point and
  /// connects to an existing one with any quality above min_quality[3] (project choice, for surfaces
  /// such as VMTK's aorta: angles down to 0.02 degrees, triangles of 0.4 micrometre).
  double degenerate_altitude_rel = 0.01;
  /// A degenerate face refuses candidates whose elevation above its plane (sine of the angle seen
  /// from its centroid) is below this: flat tetrahedra on planar caps (project choice).
  double degenerate_min_elevation = 1e-3;
  /// Smallest angle (degrees) between a new face and a front face sharing an edge with it (the
  /// wedge left between them must be filled later; project choice, 0.06 degrees).
  double min_wedge_deg = 0.06;
  /// Score factor of a new point against an existing one (< 1 prefers existing points).
  double new_point_factor = 0.8;
  /// Retreats allowed in total (0 = automatic: 100 + boundary faces / 4).
  int max_retreats = 0;
  /// Deepest retreat (rings of tetrahedra around the stuck face); a spot that stalls again retreats
  /// one ring deeper each time, up to this, then its face is deferred (filled as a cavity at the end).
  /// Measured on the capped VMTK aorta (doc/aft.md, session 7): 6 rings rebuilt 101 K tetrahedra for
  /// 210 K kept, the retreats of 4-6 rings (37 of 133) 84 K of them at the same spots, which stalled
  /// again; 3 rings: 12 K rebuilt, 20 % less CPU, min dihedral 0.047 instead of 0.0006 degrees.
  int max_retreat_layers = 3;
  /// Cavities up to this many faces are tried as a star fill before retreating.
  int star_fill_max_faces = 64;
  /// Optional last-resort cavity filler (e.g. TetGen); the result is verified exactly.
  Cavity_filler cavity_filler;
  /// Quality improvement: passes of swaps + smoothing (0 = none).
  int improve_passes = 4;
  /// Tetrahedra whose minimum dihedral angle (degrees) is below this are swap targets.
  double improve_target_dihedral_deg = 35.0;
  /// Interior points whose worst incident tetrahedron has a minimum dihedral angle (degrees) below
  /// this are moved by a max-min pattern search after the Laplacian step (project choice).
  double improve_optimise_below_deg = 15.0;
  /// Tetrahedra with a minimum dihedral angle (degrees) below this get a point inserted at the best
  /// apex of one of their faces when that improves the cavity (0 = no insertion; project choice).
  double improve_insert_below_deg = 10.0;
  /// From the second pass on, only tetrahedra below this (degrees, and below
  /// improve_insert_below_deg) are insertion targets (session 12: on the capped aorta, passes 2-4
  /// at 10 degrees tried ~3 000 targets for 17 insertions, 30 % of the improvement's CPU; at 5 the
  /// same minimum at ~100 K and 1.36 M; project choice). A value >= improve_insert_below_deg keeps
  /// one threshold for every pass.
  double improve_insert_later_below_deg = 5.0;
  /// Speed only, the same mesh either way (tested): the sliver insertion refuses, before the apex
  /// search, a cavity whose tetrahedra's dihedral angles at one edge add up to less than twice its
  /// worst quality (no star can beat it there; doc/aft.md, session 11).
  bool improve_insert_wedge_refusal = true;
  /// Speed only, the same mesh either way (tested): the sliver insertion stops a face's apex search
  /// after its coarse step when no apex its refinement can return (within a known distance of the
  /// refined runs' starts) is on the positive side of every face of a usable cavity (session 13).
  bool improve_insert_refine_refusal = true;
  /// Insertion targets below this (degrees) are also tried by the sliver repair (session 14; runs
  /// inside the insertion, so only when improve_insert_below_deg > 0): the tetrahedra around either
  /// end of each of their edges, around each of their vertices, or the target with its face
  /// neighbours, replaced by the star of one new point found inside the cavity's kernel
  /// (internal::kernel_point) and moved by a max-min search, when that beats the cavity's worst
  /// tetrahedron and the face apexes (0 = off; project choice: 3 or 10 make more slivers for the
  /// same minimum on the capped aorta, doc/aft-log.md session 14).
  double improve_repair_below_deg = 1.0;
  /// Interior points whose worst incident tetrahedron has a minimum dihedral angle (degrees) below
  /// this are tried by the smoothing pass (Laplacian step, then the max-min search); 0 = the swap
  /// target + 10 (improve_target_dihedral_deg + 10, the behaviour before session 10). 30 measured
  /// on the capped aorta (doc/aft-log.md, session 10): smoothing CPU -40 % at ~100 K, -67 % at
  /// 1.36 M, min dihedral and slivers as good or better, mean min dihedral about 0.8 deg lower.
  double improve_smooth_below_deg = 30.0;
  /// Check the input (closed, oriented, no self-intersection: exact) before meshing.
  bool check_input = true;
  /// Regions the front first advances in independently (doc/aft.md, session 9): 1 = the serial
  /// path; 2 = two half-spaces on either side of a slab through the median of the boundary points
  /// along the bounding box's longest axis, each advanced by its own copy of the mesher (no
  /// retreat, no fill), then the union's front (the seam) finished by the serial path. The mesh
  /// depends on `regions` (and the other options) only, never on `threads` or timing.
  int regions = 1;
  /// regions = 2 (session 12): once a region's heap is empty, the faces that failed every level go
  /// back to it and the region advances again, handling a stall as the serial path does where that
  /// stays inside the region: retreats (always: a region's tetrahedra have their four vertices in
  /// it) and star fills of cavities whose points and centre lie in it; never the cavity filler.
  /// What is still stalled is left to the seam. false = session 9's rule: a face that fails every
  /// level is left to the seam.
  bool region_stalls = true;
  /// Half-width of the slab between the regions, relative to the default size (size_mm, else the
  /// mean boundary edge); with a size field, relative to the largest size the field returns at the
  /// boundary points. Must be > max(margin_rel) / 2 (the validity argument of doc/aft.md).
  /// 1.5 since session 13 (2.5 before): the seam is smaller (aorta ~100 K: 8 298 instead of
  /// 13 663 tetrahedra, seam CPU 0.12 -> 0.05 s; 1.36 M: 0.31 -> 0.16 s), the regions do the rest.
  double region_margin_rel = 1.5;
  /// regions = 2 (session 13): the rule placing the regions' plane along the axis (Region_split).
  /// The improvement by regions takes the plane's axis only (it cuts where its own work halves).
  Region_split region_split_rule = Region_split::boundary_median;
  /// How many regions run at once (0 = min(regions, hardware threads); 1 = one after the other).
  /// With threads > 1 the size field must be safe to call from several threads.
  int threads = 0;
  /// regions = 2: 0 = the improvement runs on the two sides of a cut across the regions' axis where
  /// the estimated work halves (session 12; the regions' plane in sessions 10-11), then on the
  /// slab around it; N in 2..250 = on N pieces along the same axis (equal tetrahedron
  /// counts), taken in turn by the threads as each finishes one, then on the slabs around the N - 1
  /// cuts, the same way (session 11: balances the threads; not the default, see doc/aft-log.md).
  /// The mesh depends on it, never on the threads.
  int improve_pieces = 0;
  /// Cell of the front's two uniform grids (front points, front faces), relative to the mean boundary
  /// edge (the grids may enlarge it to stay within 16 cells per boundary point). Speed only: the
  /// scans see every entry overlapping their boxes in any cell layout and their verdicts do not
  /// depend on the order, so the mesh does not depend on it (tested; doc/aft-log.md, session 10).
  double grid_cell_rel = 1.5;
};

/// \brief One pass of the quality improvement (swaps, then smoothing, then sliver insertion) and
/// the mesh after it, measured (doc/aft.md, session 8). Entry 0 of Aft_statistics::improve_pass_log
/// is the mesh the front left (no operations).
struct Improve_pass_record {
  std::size_t swaps = 0, moves = 0, inserted = 0;              ///< operations taken
  std::size_t swap_tries = 0, smooth_tries = 0, insert_tries = 0; ///< tetrahedra / points examined
  double cpu_swap = 0, cpu_smooth = 0, cpu_insert = 0;        ///< thread CPU seconds of each step
  double min_dihedral_deg = 0;       ///< smallest per-tetrahedron min dihedral after the pass
  double mean_min_dihedral_deg = 0;  ///< mean over tetrahedra of their min dihedral
  std::size_t slivers = 0;           ///< tetrahedra with a min dihedral below 10 degrees
  std::size_t slivers_at_boundary = 0; ///< of them, with a boundary point
};

/// \brief What the mesher did.
struct Aft_statistics {
  std::size_t tetrahedra = 0, points = 0, interior_points = 0, boundary_faces = 0;
  double mean_boundary_edge_mm = 0;          ///< the default uniform size
  std::size_t tetrahedra_by_front = 0;       ///< formed by the advancing front
  std::size_t retreats = 0, tetrahedra_removed_by_retreat = 0;
  std::size_t star_fills = 0, tetrahedra_by_star_fill = 0;
  std::size_t cavity_fills = 0, tetrahedra_by_cavity_filler = 0;
  std::size_t postponed_faces = 0;           ///< faces pushed back to a relaxed level
  std::size_t deferred_faces = 0;            ///< stuck faces left in the front until the end (filled as cavities)
  std::size_t unfilled_cavities = 0;         ///< cavities left at the end that nothing could fill (then the mesher fails)
  std::array<std::size_t, static_cast<int>(Candidate_refusal::count)> refusals{};
  std::size_t swaps_2_3 = 0, swaps_3_2 = 0, swaps_4_4 = 0, swaps_5_6 = 0, smoothing_moves = 0;
  std::size_t swaps_6_8_7_10 = 0;      ///< edge removal with 6 or 7 tetrahedra around the edge
  std::size_t optimised_points = 0;    ///< interior points moved by the max-min dihedral search
  std::size_t inserted_points = 0;     ///< sliver removal: points inserted at a face's best apex
  std::size_t insert_cavities_refused_by_wedge = 0; ///< sliver removal: cavities refused before the apex search
  /// sliver removal: apex searches stopped before their refinement, no apex it can return being usable
  std::size_t insert_refinements_refused = 0;
  /// sliver repair (session 14): cavities tried (around a target's edges' ends, its vertices, the
  /// target with its neighbours), points inserted by it (also counted in inserted_points)
  std::size_t repair_cavities = 0, repaired_points = 0;
  std::vector<Improve_pass_record> improve_pass_log; ///< the front's mesh, then one entry per pass run
  double min_dihedral_before_improve_deg = 0, min_dihedral_deg = 0, max_dihedral_deg = 0;
  double seconds_input_check = 0, seconds_front = 0, seconds_improve = 0, seconds_total = 0;
  /// regions > 1 (session 9): tetrahedra the regions made on their own, those the serial seam
  /// phase made after the merge, the faces the regions left to the seam, wall seconds of the two
  /// phases, the threads used and the CPU seconds of the threads other than the caller's (a
  /// benchmark timing the calling thread adds them).
  std::size_t region_tetrahedra = 0, seam_tetrahedra = 0, seam_front_faces = 0;
  double seconds_regions = 0, seconds_seam = 0, cpu_seconds_other_threads = 0;
  int threads_used = 1;
  /// regions = 2 (session 11): thread CPU seconds of the two regions' fronts (below, above the
  /// plane), wall seconds of the merge of their results (the seam's start).
  double cpu_seconds_region_below = 0, cpu_seconds_region_above = 0, seconds_merge = 0;
  int region_split_axis = -1; ///< the regions' plane (axis 0/1/2, coordinate)
  double region_split = 0;
  /// regions = 2 (session 13): the share of the enclosed volume below the regions' plane (either
  /// rule) and the wall seconds of placing the plane.
  double region_volume_below = 0, seconds_region_plane = 0;
  /// Thread CPU seconds of the serial seam.
  double cpu_seconds_seam_rest = 0;
  /// regions = 2 (session 12): the faces the regions left to the seam (summed over both), by
  /// reason: a point outside the region, the best remaining candidate outside it, the distance
  /// margin not below 2m, a stall the region did not solve; the regions' own retreats and star
  /// fills (included in `retreats`, `star_fills`).
  std::size_t region_left_outside = 0, region_left_candidate = 0, region_left_margin = 0, region_left_stalled = 0;
  std::size_t region_retreats = 0, region_star_fills = 0;
  /// Calls of the cavity filler and their wall seconds (TetGen in a forked child, session 12).
  std::size_t cavity_filler_calls = 0;
  double seconds_cavity_filler = 0;
  /// Wall seconds of the steps after the improvement: the post-condition (verify_tiling) and the
  /// compaction, conversion to the volume mesh and its dihedral range.
  double seconds_compact = 0, seconds_verify = 0, seconds_output = 0;
  /// regions = 2, the improvement by regions (sessions 10-11): the axis (0/1/2), the pieces along
  /// it (improved side by side: tetrahedra, wall seconds), the slabs around the cuts between them
  /// (side by side: tetrahedra, wall seconds), and the thread CPU seconds of the calling thread and
  /// of the worker over both phases (their balance).
  int improve_split_axis = -1, improve_pieces = 0;
  std::size_t improve_piece_tetrahedra = 0, improve_slab_tetrahedra = 0;
  double seconds_improve_pieces = 0, seconds_improve_slabs = 0;
  double cpu_seconds_improve_caller = 0, cpu_seconds_improve_worker = 0;
  /// improve_pieces 0: where the two sides' cut lies along the axis (the plane that halves the
  /// improvement's estimated work, session 12).
  double improve_cut = 0;
  std::string summary() const; ///< multi-line human-readable report
};

/// \brief Tetrahedral mesh of the region enclosed by `surface` by advancing front.
/// \pre `surface` is a closed, 2-manifold, outward-oriented triangle mesh without self-intersections;
///      labels in "f:label" (wall_label when missing).
/// \post The result's boundary faces are the input triangles (same vertices, same orientation,
///       same order) with their labels; every tetrahedron is positively oriented; the tetrahedra
///       tile the enclosed region (checked: face pairing + exact orientation).
/// \throw Invalid_input for an open, non-triangle, inward-oriented or self-intersecting surface or
///        bad parameters; Algorithm_failure when the front stalls beyond every strategy (the
///        message names the position and the front size).
volume::Volume_mesh advancing_front_mesh(const Surface_mesh& surface, const Aft_parameters& parameters = {},
                                         Aft_statistics* statistics = nullptr, Logger& logger = null_logger());

/// \brief Dihedral angles (degrees, 6 per tetrahedron) of a volume mesh, for histograms.
std::vector<double> dihedral_angles_deg(const volume::Volume_mesh& mesh);

/// \brief Smallest dihedral angle (degrees) of tetrahedron (a, b, c, d), by atan2 (accurate near 0).
double min_dihedral_deg(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d);

/// \brief The bound a boundary triangle puts on any tetrahedron built on it: the largest minimum
/// dihedral angle (degrees) of (a, b, c, d) over every apex d, estimated by a pattern search from 8
/// starts (a lower estimate of the true maximum). A needle or cap triangle (an angle near 0 or 180)
/// forces a small value: no boundary-conforming mesh can beat min over boundary faces of this bound.
double face_dihedral_bound_deg(const Point_3& a, const Point_3& b, const Point_3& c);

} // namespace cgal_vasc::aft

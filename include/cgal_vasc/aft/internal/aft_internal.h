/// \file aft_internal.h
/// \brief Internal pieces shared by the advancing-front mesher's translation units: the exact
/// conflict tests, tetrahedron quality measures, the post-condition check and the quality
/// improvement pass. Not a public interface.
#pragma once

#include <cgal_vasc/aft/advancing_front_mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace cgal_vasc::aft::internal {

using u32 = std::uint32_t;
using Tet = std::array<u32, 4>;

/// \brief Mean-ratio quality 12 (3V)^(2/3) / sum l^2 (1 = regular, 0 = flat; negative V gives <= 0).
double mean_ratio(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d);
/// \brief Minimum and maximum dihedral angle (degrees).
void dihedral_min_max(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d, double& min_deg,
                      double& max_deg);
/// \brief The six dihedral cosines of tetrahedron (a, b, c, d): cs[k][l] = cs[l][k] (k != l) between
/// the outward normals of the faces opposite vertices k and l (the angle at the edge of the two
/// other vertices), from the vertex order alone, as in dihedrals(). A pair with a degenerate face
/// gets `degenerate` (1: angle 0, counted as the worst; -1: no bound from it). The one place this
/// expression is written: dihedral_max_cos, the range in aft_geometry.cpp and the swap pass's
/// bound use it, so they agree bit for bit (session 10).
inline void dihedral_cosines(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d, double cs[4][4],
                             double degenerate) {
  const Vector_3 n[4] = {CGAL::cross_product(c - b, d - b), CGAL::cross_product(d - a, c - a),
                         CGAL::cross_product(b - a, d - a), CGAL::cross_product(c - a, b - a)};
  double inv[4];
  for (int k = 0; k < 4; ++k) {
    const double l = std::sqrt(n[k].squared_length());
    inv[k] = l > 0 ? 1.0 / l : 0.0;
  }
  for (int k = 0; k < 4; ++k)
    for (int l = k + 1; l < 4; ++l)
      cs[k][l] = cs[l][k] = (inv[k] > 0 && inv[l] > 0) ? -(n[k] * n[l]) * inv[k] * inv[l] : degenerate;
}
/// \brief The largest cosine of the six dihedral angles, clamped to [-1, 1] (the smallest angle is
/// its acos). Inline so that the improvement's comparisons (quality below a floor) can skip the
/// acos (session 10).
inline double dihedral_max_cos(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d) {
  double cs[4][4];
  dihedral_cosines(a, b, c, d, cs, 1.0);
  double max_cos = -1.0;
  for (int k = 0; k < 4; ++k)
    for (int l = k + 1; l < 4; ++l) max_cos = std::max(max_cos, cs[k][l]);
  return std::max(-1.0, std::min(1.0, max_cos));
}
/// \brief Minimum dihedral angle (degrees), one acos: acos(dihedral_max_cos) in degrees.
double min_dihedral(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d);
/// \brief The six dihedral angles (degrees).
std::array<double, 6> dihedrals(const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d);

/// \brief How hard best_apex searches: `thorough` runs the pattern search of all 8 starts down to a
/// step of 1e-4 of the longest edge (face_dihedral_bound_deg); `fast` runs them to 1/64 and only
/// the apex_refined_runs (4) best there on to 1e-4, each within apex_refine_reach times the longest
/// edge (L1, in the face's frame) of where it starts (session 13; the improvement's sliver insertion).
enum class Apex_search { thorough, fast };
/// \brief face_dihedral_bound_deg with the apex that reaches it (on the side of the normal (b - a) x (c - a)).
double best_apex(const Point_3& a, const Point_3& b, const Point_3& c, Point_3* apex,
                 Apex_search search = Apex_search::thorough);
/// \brief The fast search's refined runs, and how far (L1 in the face's frame, in longest edges) a
/// refined run may go from where it starts: 400 random triangles' mean gap to the thorough search
/// 0.21 deg with 4 runs (1 run: 0.94), 0.26 with the reach. The reach 1/2 (session 13: on the
/// capped aorta ~100 K some refined runs end dozens of edges away; 1/8 moved the tests' small
/// capped Y's minimum from 1.15 to 0.97 deg, 1/2 and 2 keep it).
constexpr int apex_refined_runs = 4;
constexpr double apex_refine_reach = 1.0 / 2;
/// \brief The fast search in two steps (session 13): apex_search_coarse runs the 8 starts to 1/64
/// and records where the refined runs start (`start`, world coordinates); apex_search_refine runs
/// them on and returns what best_apex(fast) returns (the same apex, bit for bit). The apex lies
/// within `reach` (world distance) of one of the `start` points, so a caller that needs the apex in
/// a region can refuse it for certain before refining (the insertion's cavities).
struct Apex_search_state {
  double q[8][3], fq[8], step[8];
  int run[apex_refined_runs];
  Point_3 start[apex_refined_runs];
  double reach = 0;
  bool degenerate = true, refined = false;
};
void apex_search_coarse(const Point_3& a, const Point_3& b, const Point_3& c, Apex_search_state& state);
double apex_search_refine(const Point_3& a, const Point_3& b, const Point_3& c, Apex_search_state& state,
                          Point_3* apex);

/// \brief Exact test: do triangles (points[t1]) and (points[t2]) intersect anywhere except in the
/// vertices and edges they share (by index)? Shared-vertex rules in doc/aft.md.
bool triangles_conflict(const std::vector<Point_3>& points, const u32* t1, const u32* t2);

/// \brief Adds the counts of a part's statistics (a region's front, a sub-mesh's improvement:
/// tetrahedra made, retreats, fills, refusals, what a region left to the seam, swaps, moves,
/// insertions) to `st`. Figures that are not counts (times, minima, logs) are left alone.
void add_counts(Aft_statistics& st, const Aft_statistics& part);

/// \brief Empty string when `tets` tile the region bounded by `boundary` (outward faces): every
/// tetrahedron positive (exact), every face paired with an opposite one or equal to exactly one
/// boundary face, every boundary face used once. Otherwise the first problem found. With
/// `side_by_side` (the two-region path), two halves of the work run as run_side_by_side does with
/// those parameters (the second thread's CPU seconds added to *cpu_other_threads); the answer is
/// the same.
std::string verify_tiling(const std::vector<Point_3>& points, const std::vector<Tet>& tets,
                          const std::vector<std::array<u32, 3>>& boundary, const Aft_parameters* side_by_side = nullptr,
                          double* cpu_other_threads = nullptr);

/// \brief Swaps (2-3, 3-2, 4-4, 5-6) and smoothing of points with `movable[p]`, each guarded by
/// exact positivity; never changes a boundary face. Updates the statistics' swap/smoothing counts.
/// Returns the smallest min dihedral angle (degrees, atan2) of the input tetrahedra.
double improve_tetrahedra(std::vector<Point_3>& points, std::vector<Tet>& tets, const std::vector<std::uint8_t>& movable,
                        const Aft_parameters& parameters, Aft_statistics& statistics);

/// \brief The sliver insertion's certain refusal (session 11): true when, at some edge of the
/// cavity's tetrahedra, their dihedral angles there add up to less than 2 old_min_deg (less a
/// margin): then every star of the cavity's faces seen once from any point has a tetrahedron not
/// above old_min_deg, or one not positive. The two vectors are scratch storage.
bool cavity_wedge_refuses(const std::vector<Point_3>& points, const std::vector<Tet>& tets,
                          const std::vector<u32>& cavity, double old_min_deg,
                          std::vector<std::pair<std::uint64_t, double>>& scratch_angles,
                          std::vector<std::uint64_t>& scratch_edges);

/// \brief The sliver insertion's refusal before an apex search's refinement (session 13): true when
/// each of the state's refined-run starts has its ball of radius `reach` on the negative side of one
/// of `once` (oriented with the cavity on their positive side), so that no apex the refinement can
/// return makes a star of positive tetrahedra over those faces. False for a refined or degenerate
/// state. `normals` (the faces' unit normals) is made when `made` is false, then reused.
bool apex_refinement_refused(const std::vector<Point_3>& points, const std::vector<std::array<u32, 3>>& once,
                             const Apex_search_state& state, std::vector<Vector_3>& normals, bool& made);

/// \brief A pattern search over 14 directions (the axes and the cube's diagonals) from x: each
/// round tries the directions at the current step, the last successful one first, and moves to the
/// first that `better(y)` accepts (it records the value it compares against); a round with no move
/// halves the step, up to `halvings` times; at most 200 moves. The sliver repair's searches
/// (session 14: the kernel point, the star's max-min position).
template <class Better>
void pattern_search_14(double x[3], double step, int halvings, Better&& better) {
  static constexpr double r = 0.57735026918962573; // 1 / sqrt(3)
  static constexpr double dirs[14][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},   {0, -1, 0},  {0, 0, 1},
                                         {0, 0, -1}, {r, r, r},  {r, r, -r},  {r, -r, r},  {r, -r, -r},
                                         {-r, r, r}, {-r, r, -r}, {-r, -r, r}, {-r, -r, -r}};
  int last = 0;
  for (int halved = 0, moves = 0; halved < halvings && moves < 200;) {
    bool moved = false;
    for (int d = 0; d < 14 && !moved; ++d) {
      const int k = (last + d) % 14;
      const double y[3] = {x[0] + step * dirs[k][0], x[1] + step * dirs[k][1], x[2] + step * dirs[k][2]};
      if (better(static_cast<const double*>(y))) {
        x[0] = y[0];
        x[1] = y[1];
        x[2] = y[2];
        moved = true;
        last = k;
        ++moves;
      }
    }
    if (!moved) {
      step *= 0.5;
      ++halved;
    }
  }
}

/// \brief The centre and radius of the largest ball inside the kernel of `once` (faces with the region
/// on their positive side): maximises r subject to n . (c - a) >= r over the faces' unit normals n
/// (an exact linear program: CGAL's solver over Gmpzf, on the rounded normals). False when the
/// kernel has no interior, a face is degenerate or there are fewer than 4 faces. The sliver
/// insertion's repair (session 14) starts its max-min search there.
bool kernel_centre(const std::vector<Point_3>& points, const std::vector<std::array<u32, 3>>& once, Point_3& centre,
                   double& radius);

/// \brief A point inside the kernel of `once` and its distance to the nearest face plane: a pattern
/// search on that distance (cheap, double) from the faces' points' mean, and kernel_centre when the
/// search stays outside (session 14: the exact program was most of the repair's cost). False when
/// neither finds an interior point.
bool kernel_point(const std::vector<Point_3>& points, const std::vector<std::array<u32, 3>>& once, Point_3& point,
                  double& depth);

/// \brief improve_tetrahedra by regions (regions = 2; src/aft/improve_regions.cpp, doc/aft.md): the
/// tetrahedra below and above a cut across the two-region plane's axis (improvement_work_cut; or
/// improve_pieces pieces) improved at the same time (threads as for the regions), their cut points
/// fixed, then the slab around the cut. Same contract and
/// return value; the mesh does not depend on the thread count. Sums the statistics' counts; the
/// pass log is entry 0 (whole mesh), the side-by-side passes, then the slab's passes.
double improve_tetrahedra_by_regions(std::vector<Point_3>& points, std::vector<Tet>& tets,
                                     const std::vector<std::uint8_t>& movable, const Aft_parameters& parameters,
                                     Aft_statistics& statistics);

/// \brief The improvement's estimated work on one tetrahedron (improvement by regions, session 12):
/// improve_tetrahedra's CPU is in its tries, not in its tetrahedra: a swap target (quality below
/// `target_deg`) is tried by the swaps and the smoothing, and a sliver (below
/// improvement_work_sliver_deg) with a fixed point, which the smoothing cannot lift, comes back to
/// every pass's swaps and insertion. Measured per side of the capped aorta (doc/aft-log.md, session
/// 12): ~20 us per swap target, ~150-200 us per such sliver, ~0.05 us per other tetrahedron; the
/// weights below are those ratios, rounded.
constexpr std::uint64_t improvement_work_target = 400, improvement_work_fixed_sliver = 4000;
constexpr double improvement_work_sliver_deg = 10;
std::uint64_t improvement_work(double quality, bool fixed_point, double target_deg);

/// \brief improve_pieces 0: the cut of the improvement's two sides along `axis`, computed from the
/// mesh alone (never from timing or threads): the centroid (along the axis) of the tetrahedron at
/// which the improvement_work of the tetrahedra taken by (centroid, index) first reaches half the
/// total. `quality[t]` is t's quality (the improvement's measure), `movable` as for
/// improve_tetrahedra (fixed = not movable), [lo, hi] holds every point along the axis; `fallback`
/// when there is no tetrahedron. Two halves run as run_side_by_side does with `parameters`.
double improvement_work_cut(const Aft_parameters& parameters, const std::vector<Point_3>& points,
                            const std::vector<Tet>& tets, const std::vector<std::uint8_t>& movable,
                            const std::vector<double>& quality, int axis, double lo, double hi, double fallback,
                            double* cpu_other_threads = nullptr);

/// \brief The two-region path's plane: perpendicular to the longest axis of the bounding box of
/// `points` (the boundary points), through their median along it. The regions' fronts split by it;
/// the improvement by regions takes its axis (and cuts where the work halves, session 12). Empty
/// input: axis 0, split 0.
void region_plane(const std::vector<Point_3>& points, int& axis, double& split);

/// \brief The volume enclosed by the closed, outward-oriented triangles `faces` (indices into
/// `points`) on the side x <= s of the plane x = s (x = coordinate `axis`; session 13): every
/// triangle clipped to that side (a point with x == s counts as on it), each clipped polygon's
/// signed cone volume from an apex on the plane summed (the cap on the plane adds nothing: its cone
/// is flat). Exact up to rounding: the apex is the first face's first point moved onto the plane,
/// so the cones are no larger than the surface's extent. s at or beyond (finite) the largest coordinate gives the
/// enclosed volume (Polygon_mesh_processing::volume's up to rounding); nondecreasing in s for a
/// surface bounding a solid.
double volume_below(const std::vector<Point_3>& points, const std::vector<std::array<u32, 3>>& faces, int axis,
                    double s);

/// \brief Region_split::volume_median's plane (session 13): the coordinate s along `axis` where
/// volume_below(s) is half the enclosed volume, by bisection on [min, max] of the faces' points
/// along the axis until the bracket is at most `volume_median_tolerance_rel` x (max - min) wide
/// (about 30 evaluations of volume_below, each O(faces)); returns the bracket's middle, so within
/// that tolerance of the exact median of the computed volume function. Deterministic (a function of
/// the input alone). Throws Invalid_input when there are no faces or the enclosed volume is not a
/// positive finite number (an open, inward-oriented or degenerate surface). `*total_volume` gets
/// the enclosed volume when given.
constexpr double volume_median_tolerance_rel = 1e-9;
double volume_median_split(const std::vector<Point_3>& points, const std::vector<std::array<u32, 3>>& faces, int axis,
                           double* total_volume = nullptr);

/// \brief The two-region path's runner (the regions' fronts and their improvement): with
/// `parameters.threads` resolved (0 = min(2, hardware threads)) to 2 or more, `first` runs on a second
/// thread while `second` runs on this one; otherwise `first`, then `second`. An exception of either
/// is rethrown after both ended (first's before second's). Returns the threads used and, with 2,
/// the second thread's CPU seconds in `cpu_first` (0 otherwise).
int run_side_by_side(const Aft_parameters& parameters, const std::function<void()>& first,
                     const std::function<void()>& second, double& cpu_first);

} // namespace cgal_vasc::aft::internal

/// \file cut_surface.h
/// \brief Cutting vessel branches off a surface (paper 3.4): by a geodesic distance contour and
/// its average plane, by a plane restricted to a bounding box, and automatically at every vessel
/// end. Every cut removes only the connected part of the surface beyond the cut loop, never
/// another branch that the plane happens to cross, and leaves an open boundary loop lying exactly
/// on the cut plane (then cap_holes() closes it).
///
/// Degenerate slivers (paper Fig. 9): a vertex closer to the cut plane than `snap_fraction` of its
/// mean incident edge length is moved onto the plane instead of creating a new cut vertex next to
/// it, so every vertex the cut creates is at least that far from the existing ones.
#pragma once

#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/cut/geodesic_distance.h>

#include <array>
#include <cstddef>
#include <optional>
#include <vector>

namespace cgal_vasc::cut {

/// \brief Parameters shared by every cutting method.
struct Cut_params {
  /// Fig. 9: vertices within this fraction of their mean incident edge length from the cut plane
  /// are snapped onto it (merged with the cut) instead of creating a sliver (dimensionless).
  double snap_fraction = 0.1;
  /// 3.4 "average plane of the elements cut by the contour": half-width of the band of the
  /// geodesic field around the contour whose element normals give the plane normal (the direction
  /// most perpendicular to them, i.e. the vessel axis), in contour diameters (length / pi).
  double axis_band_diameters = 0.5;
  /// Heat method variant of the geodesic distance (3.4).
  Geodesic_params geodesic;
  /// cut_vessel_ends: an end whose estimated diameter is below this (mm) is left closed, part of
  /// the wall (a voxel spike or a branch stub would give a cap of a few triangles; 0: no absolute bound).
  /// Beyond the paper.
  double min_end_diameter = 0;
  /// cut_vessel_ends: an end whose estimated diameter is below this many mean edge lengths of the
  /// surface is left closed too (dimensionless; 0: no relative bound). A cap less than two edges
  /// across has at most a handful of triangles: on a tessellated segmentation such "ends" are voxel
  /// spikes (the aorta.mha chain gave a 0.15 mm outlet with the bound at 0). Beyond the paper; the
  /// effective bound is max(min_end_diameter, min_end_diameter_edges x mean edge length).
  double min_end_diameter_edges = 2.0;
};

/// \brief An oriented plane: the side `normal` points to is the side a cut removes.
struct Cut_plane {
  Point_3 point;
  Vector_3 normal; ///< unit
};

/// \brief Axis-aligned box, mm.
struct Box {
  std::array<double, 3> min{}, max{};
  bool contains(const Point_3& p) const {
    for (int k = 0; k < 3; ++k)
      if (p[k] < min[k] || p[k] > max[k])
        return false;
    return true;
  }
};

/// \brief What one cut did.
struct Cut_result {
  Cut_plane plane;                 ///< the plane used (normal towards the removed part)
  double level = 0;                ///< geodesic methods: the contour level, mm
  std::size_t source_vertex = 0;   ///< geodesic methods: index of the source vertex (before the cut)
  std::size_t contour_faces = 0;   ///< faces crossed by the chosen contour component
  std::size_t contour_components = 0; ///< components of the whole level set (other branches too)
  double contour_plane_rms = 0;    ///< rms distance of the contour from its least-squares plane, mm
  double axis_eigen_ratio = 1;     ///< smallest/middle eigenvalue of the band's normal covariance (0: a perfect tube)
  bool normal_from_elements = false; ///< normal from the band's elements (ratio < 0.3), else from the contour
  std::size_t loops_cut = 0;       ///< cut loops (one per branch cut)
  std::size_t vertices_snapped = 0, vertices_created = 0, faces_split = 0, faces_removed = 0;
};

/// [[nodiscard]] reason why a vessel end was or was not cut by cut_vessel_ends().
enum class [[nodiscard]] End_outcome {
  cut,                 ///< cut at the requested distance
  branch_too_short,    ///< the level set at that distance is not a single loop around the branch
  not_separating,      ///< the plane loop did not separate the end from the rest
  overlaps_previous,   ///< the end was removed by an earlier cut
  too_narrow           ///< the estimated diameter is below the bound of Cut_params::min_end_diameter(_edges)
};

/// \brief One vessel end found by cut_vessel_ends().
struct End_result {
  End_outcome outcome = End_outcome::cut;
  bool open_loop = false;  ///< the end is an open boundary loop (else a closed tip, a geodesic extremity)
  Point_3 end_point;       ///< tip vertex or loop centroid, mm
  double diameter = 0;     ///< estimated vessel diameter at the end, mm
  Cut_result cut;
};

/// \brief Statistics of cut_vessel_ends().
struct Ends_statistics {
  std::vector<End_result> ends;
  std::size_t cut = 0, branch_too_short = 0, not_separating = 0, overlaps_previous = 0, too_narrow = 0;
  double min_tip_diameter = 0; ///< the effective bound below which a closed tip was left closed, mm
};

/// \brief Paper 3.4, the one-click cut. The geodesic distance from `source` (the vertex nearest to
/// it; when absent, the vertex geodesically farthest from `at`) is evaluated at `at` (projected on
/// the surface) and sets the contour level; the component of that level set through `at` gives the
/// average plane (centroid of the contour; normal most perpendicular to the normals of the elements
/// around the contour, i.e. the vessel axis, oriented away from the source);
/// the triangles of that plane's loop around the clicked branch are cut and the part beyond the
/// loop (away from the source) is removed.
/// \throw Invalid_input on an empty surface, a point far from it, non-triangle faces;
/// Algorithm_failure if the cut loop does not separate the branch from the source.
Cut_result cut_by_geodesic_contour(Labelled_surface<Surface_mesh>& surface, const Point_3& at,
                                   const std::optional<Point_3>& source, const Cut_params& params = {},
                                   Logger& logger = null_logger());

/// \brief Paper 3.4, the alternative: a plane (point, normal) that cuts only the elements inside
/// `box` (elements whose centroid is inside); the part of each cut branch on the side the normal
/// points to, connected to the cut loop, is removed.
/// \throw Invalid_input if the plane does not meet the surface inside the box or the normal is 0;
/// Algorithm_failure if a loop does not separate (the box truncates it).
Cut_result cut_by_plane(Labelled_surface<Surface_mesh>& surface, const Cut_plane& plane, const Box& box,
                        const Cut_params& params = {}, Logger& logger = null_logger());

/// \brief Beyond the paper: cuts every vessel end at `n_diameters` times its diameter from the end.
/// Ends are the open boundary loops if the surface has any (distance from the loop, diameter from
/// the loop's area), else the geodesic extremities (tips) of the closed surface (distance from the
/// tip; the diameter D is where the tip's level-set perimeter P(t) first satisfies P/pi <= t).
/// \throw Invalid_input if n_diameters <= 0 or the surface is empty.
Ends_statistics cut_vessel_ends(Labelled_surface<Surface_mesh>& surface, double n_diameters,
                                const Cut_params& params = {}, Logger& logger = null_logger());

/// \brief Geodesic extremities of a closed surface (tips of the vessel branches), as vertex
/// indices: the vertex farthest from an arbitrary one, and the maxima of the distance from it
/// that are local maxima within `radius_rel` of that maximum distance.
std::vector<Surface_mesh::Vertex_index> geodesic_extremities(const Surface_mesh& mesh, double radius_rel = 0.05,
                                                             const Geodesic_params& params = {});

} // namespace cgal_vasc::cut

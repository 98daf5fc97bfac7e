/// \file tetgen_mesher.h
/// \brief Tetrahedral mesh of a closed, labelled surface with TetGen 1.5 (Si 2015), the
/// boundary-conforming reference mesher. The implementation (src/volume/tetgen/) links libtet,
/// which is AGPL: it is the separate target `cgal_vasc_tetgen` (CMake option
/// CGAL_VASC_WITH_TETGEN); code that uses this header must link it (CGAL_VASC_HAVE_TETGEN is
/// defined when it is available).
///
/// Switches: always -p (the surface is a piecewise linear complex; boundary conforming), -z
/// (zero-based), -Q (quiet); -Y with `keep_surface` (no Steiner point on the boundary: the
/// boundary is the input triangles exactly); -q ratio/angle; -a volume bound; -A region
/// attributes. Facet markers = the surface's "f:label" labels: every output boundary face carries
/// the label of the input triangle it lies in.
#pragma once

#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/volume/volume_mesh.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace cgal_vasc::volume {

struct Tetgen_parameters {
  /// -Y: keep the input surface triangles exactly (no Steiner points on the boundary). Without it
  /// TetGen may split boundary triangles (the boundary then conforms by splitting).
  bool keep_surface = false;
  /// -q: bound on the radius-edge ratio (dimensionless; TetGen's default 2.0; sqrt 2 ~ 1.414 is the
  /// smallest bound Si 2015 guarantees termination for). 0 = no quality refinement.
  double max_radius_edge_ratio = 1.414;
  /// -q/angle: minimum dihedral angle TetGen tries to reach, degrees (TetGen's default 0). A
  /// target, not a guarantee.
  double min_dihedral_angle = 10.0;
  /// mm; target edge length: -a with the volume of the regular tetrahedron of that edge,
  /// l^3 / (6 sqrt 2). 0 = no volume bound.
  double target_edge_length = 0.0;
  /// mm^3; an explicit -a volume bound (wins over target_edge_length when > 0).
  double max_volume = 0.0;
  /// mm, optional: the edge length wanted at a point (a size field). A tetrahedron is refined
  /// when its volume exceeds that of the regular tetrahedron of the size at its centroid
  /// (TetGen's tetunsuitable callback). Evaluated inside TetGen: must be thread-safe and cheap.
  std::function<double(const Point_3&)> size_function;
  /// Regions: a seed point strictly inside each subdomain and its id (-A; regions[] of the
  /// output). Empty: the one domain, region 0.
  std::vector<std::pair<Point_3, int>> region_seeds;
  /// s; wall-clock limit. TetGen runs in a forked child process (isolate) that is killed after
  /// this. <= 0: no limit.
  double time_limit = 600.0;
  /// Run TetGen in a forked child (time limit, a crash cannot take the caller down, the child's
  /// peak memory is measured). false: in this process (no limit).
  bool isolate = true;
  /// Check the input for self-intersections first (CGAL, exact predicates, O(n log n)): TetGen
  /// 1.5 may crash on such input instead of reporting it.
  bool check_self_intersections = true;
  /// Extra TetGen switches appended verbatim (expert use, e.g. "T1e-10"); must not contain spaces.
  std::string extra_switches;
};

struct Tetgen_statistics {
  std::string switches;            ///< what TetGen was run with
  bool surface_kept = false;       ///< -Y was given and the boundary is the input triangles
  std::size_t input_points = 0, input_faces = 0;
  std::size_t boundary_faces = 0;  ///< output boundary faces (= input_faces when surface_kept)
  std::size_t steiner_points = 0;  ///< output points - input points
  std::size_t unlabelled_faces = 0; ///< output boundary faces TetGen gave no marker (should be 0)
  double seconds = 0.0;            ///< wall time of TetGen (with the fork when isolated)
  std::uint64_t peak_memory_bytes = 0; ///< the child's peak RSS when isolated, 0 otherwise
};

/// \brief Meshes the inside of `surface` (closed, outward, labels in "f:label"; labels must be > 0).
/// \throw Invalid_input: not a closed triangle mesh, a label 0, bad parameters, or TetGen
///        rejecting the input (self-intersection, close facets, tiny features: said which);
///        Algorithm_failure: TetGen timed out, crashed or ran out of memory; Resource_error.
Volume_mesh tetgen_mesh(const Labelled_surface<>& surface, const Tetgen_parameters& parameters = {},
                        Tetgen_statistics* statistics = nullptr, Logger& logger = null_logger());

/// \brief The volume of the regular tetrahedron of edge `l`: l^3 / (6 sqrt 2).
inline double regular_tetrahedron_volume(double l) { return l * l * l / (6.0 * 1.4142135623730951); }

} // namespace cgal_vasc::volume

/// \file bench_volume.h
/// \brief `vasc bench volume`: volume meshers side by side on the same capped surfaces at a
/// comparable number of tetrahedra. A table over a list of mesher functions: any mesher (TetGen,
/// the two Mesh_3 forms, our advancing front) joins with register_volume_bench_mesher().
///
/// Per case and mesher the size is calibrated by iteration (see next_bench_size): a pilot at the case's nominal size, a
/// pilot at a fraction of the target, then measured runs until the count is within
/// [tolerance_low, tolerance_high] x target or max_measured_runs are spent (the row says whether
/// it was reached and lists every (size, count) tried; a count floor above the target stops the
/// runs, see Volume_bench_row::count_floor). Calibration points carry over from one
/// target to the next (the 1.5 M runs start from the 100 K ones). Every run is a forked child:
/// wall time of the mesher call alone; peak memory = the child's peak resident set during the
/// mesher call (Linux: /proc/self/clear_refs "5" resets VmHWM to the resident set just before
/// the call, VmHWM read just after; the resident set at the reset is printed beside it), else
/// wait4's ru_maxrss; tetrahedra per second, min dihedral, slivers, check_volume_mesh verdict.
#pragma once

#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/image/image.h>
#include <cgal_vasc/volume/volume_mesh.h>

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace cgal_vasc::volume {

/// \brief One input of the benchmark: a closed labelled surface and its voxelisation.
struct Volume_bench_case {
  std::string name;
  Labelled_surface<> surface;
  image::Label_image labels; ///< voxelisation of `surface` (for image-based meshers)
  double nominal_size = 1.0; ///< mm, a size that gives a small mesh (calibration starts here)
};

/// \brief A mesher in the table: meshes a case at a target edge length (mm).
struct Volume_bench_mesher {
  std::string name;
  std::function<Volume_mesh(const Volume_bench_case&, double size)> mesh;
  /// Whether its boundary must conform to the surface (check "conformity" required) or only
  /// approximate it (Mesh_3: within 5% of the size).
  bool conforming = true;
};

/// \brief One (size, tetrahedra) point of a calibration.
struct Volume_bench_point {
  double size = 0.0;      ///< mm
  double tetrahedra = 0.0;
};

/// \brief The next size to try for `target` tetrahedra from the points measured so far.
/// - Target bracketed (counts below and at/above it): the power law (secant in log-log) between
///   the highest count below and the lowest at/above, kept in the inner 80 % of the bracket (log
///   size); bisection in log size when the bracket is not monotone.
/// - All counts below: from the smallest size e and its neighbour in size nb: when the count rose
///   by more than 10 % and n = F + C size^-3 through them has F > 0 and C > 0 (a count floor, as
///   TetGen's), the size where F + C size^-3 = target; else the power law from e with alpha =
///   the local slope clamped to [3, 4] (a flat or noisy slope would overshoot).
/// - All counts above: from the largest size, alpha = the local slope clamped to [1, 4].
/// - One point: alpha 3. Every step is at most `max_shrink` (< 1) downwards and 8 x upwards.
/// \throw Invalid_input: no point, a point with size or count <= 0, target <= 0.
double next_bench_size(const std::vector<Volume_bench_point>& points, double target, double max_shrink = 0.3);

/// \brief Adds a mesher to the global list (call from a static initialiser of a cmd_*.cpp).
int register_volume_bench_mesher(const Volume_bench_mesher& mesher);
/// \brief The registered meshers, in registration order.
const std::vector<Volume_bench_mesher>& volume_bench_meshers();

struct Volume_bench_options {
  std::vector<std::size_t> targets{100000}; ///< target numbers of tetrahedra, in this order (count)
  double tolerance_low = 0.7, tolerance_high = 1.4; ///< accepted tetrahedra / target
  int max_measured_runs = 3;       ///< measured runs at the target scale per (case, mesher, target)
  double pilot_fraction = 0.125;   ///< the second pilot aims at this fraction of the target
  double time_limit = 1800.0;      ///< s per run (pilots and measured runs)
  std::vector<std::string> only;   ///< mesher names to run (empty: all)
  /// Whether to run (target, case, mesher) at all, after `only` (empty: every one); e.g. serial
  /// Mesh_3 or coarsened surfaces at the small target only.
  std::function<bool(std::size_t target, const Volume_bench_case&, const Volume_bench_mesher&)> run_if;
  /// Called in the parent before the runs of each target (e.g. to choose Mesh_3's optimisers:
  /// the children inherit the parent's state at fork).
  std::function<void(std::size_t target)> before_target;
};

struct Volume_bench_row {
  std::string case_name, mesher;
  std::size_t target = 0;
  bool ok = false;
  bool within_tolerance = false; ///< tetrahedra / target in [tolerance_low, tolerance_high]
  /// Stopped early: two measured or pilot runs above the target, sizes >= 2 x apart, counts within
  /// 5 % (the mesher cannot go below its floor, e.g. TetGen's boundary triangulation and -q).
  bool count_floor = false;
  std::string calibration;       ///< every (size mm: tetrahedra) tried, "[m]" marking measured runs
  std::uint64_t rss_at_start_bytes = 0; ///< resident set when the peak was reset (0: not available)
  std::string error;
  double size = 0.0, seconds = 0.0;
  std::uint64_t peak_rss_bytes = 0;
  std::size_t tetrahedra = 0, points = 0, boundary_faces = 0;
  double tets_per_second = 0.0, min_dihedral = 0.0, max_dihedral = 0.0, mean_radius_ratio = 0.0;
  std::size_t slivers = 0, slivers_at_wall = 0;
  bool check_passed = false;
  std::string conformity, failed_checks;
  double volume_difference_rel = 0.0;
};

/// \brief The standard cases: sphere (radius 5 mm, 1280 triangles, one label), capped cylinder
/// (radius 2 mm, 48 segments) and capped Y-bifurcation (radius 2 / 1.6 mm, 56 segments), voxelised at min(1/6 mm, (V / largest_target)^(1/3)) with V
/// the enclosed volume (about a third of the Mesh_3 size at that count, so that the image form
/// resolves the surface at the largest target too).
std::vector<Volume_bench_case> standard_volume_bench_cases(std::size_t largest_target = 100000);

/// \brief The voxel size used for a case of enclosed volume `volume` (mm^3): min(`coarsest`,
/// (volume / largest_target)^(1/3)), mm.
double bench_voxel_size(double volume, std::size_t largest_target, double coarsest);

/// \brief Runs every (target, case, mesher); prints progress to `logger`. Rows are grouped by
/// target, then case.
std::vector<Volume_bench_row> run_volume_bench(const std::vector<Volume_bench_case>& cases,
                                               const std::vector<Volume_bench_mesher>& meshers,
                                               const Volume_bench_options& options, Logger& logger = null_logger());

/// \brief The table: one line per (target, case, mesher), ratios to the case's tetgen row (else
/// its first row) at the same target, then the calibration of every row.
void print_volume_bench(std::ostream& out, const std::vector<Volume_bench_row>& rows);

} // namespace cgal_vasc::volume

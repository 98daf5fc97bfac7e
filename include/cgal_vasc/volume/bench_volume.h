/// \file bench_volume.h
/// \brief `vasc bench volume`: volume meshers side by side on the same capped surfaces at a
/// comparable number of tetrahedra. A table over a list of mesher functions: any mesher (TetGen,
/// the two Mesh_3 forms, our advancing front) joins with register_volume_bench_mesher().
///
/// Per case and mesher: a calibration run at a coarse size, the size rescaled by
/// (N_calibration / N_target)^(1/3) (tetrahedra ~ size^-3), then the measured run in a forked
/// child process: wall time of the mesher call alone, the child's peak RSS (wait4 ru_maxrss; it
/// includes the parent's resident pages at fork time, printed as the baseline), tetrahedra per
/// second, min dihedral, slivers, check_volume_mesh verdict.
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

/// \brief Adds a mesher to the global list (call from a static initialiser of a cmd_*.cpp).
int register_volume_bench_mesher(const Volume_bench_mesher& mesher);
/// \brief The registered meshers, in registration order.
const std::vector<Volume_bench_mesher>& volume_bench_meshers();

struct Volume_bench_options {
  std::size_t target_tetrahedra = 100000;
  double time_limit = 1800.0; ///< s per measured run
  std::vector<std::string> only; ///< mesher names to run (empty: all)
};

struct Volume_bench_row {
  std::string case_name, mesher;
  bool ok = false;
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

/// \brief The standard cases: capped cylinder (radius 2 mm, 48 segments) and capped Y-bifurcation
/// (radius 2 / 1.6 mm, 56 segments).
std::vector<Volume_bench_case> standard_volume_bench_cases();

/// \brief Runs every (case, mesher) pair; prints progress to `logger`.
std::vector<Volume_bench_row> run_volume_bench(const std::vector<Volume_bench_case>& cases,
                                               const std::vector<Volume_bench_mesher>& meshers,
                                               const Volume_bench_options& options, Logger& logger = null_logger());

/// \brief The table: one line per (case, mesher) and ratios to the first mesher of each case.
void print_volume_bench(std::ostream& out, const std::vector<Volume_bench_row>& rows);

} // namespace cgal_vasc::volume

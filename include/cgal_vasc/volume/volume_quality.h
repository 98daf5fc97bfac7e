/// \file volume_quality.h
/// \brief Element quality of a tetrahedral mesh: dihedral angles (min/max, histogram), radius
/// ratio, radius-edge ratio, edge length against a requested size, slivers and how many touch the
/// wall, faces per boundary label; as text and JSON.
///
/// Definitions (per tetrahedron; see doc/volume.md):
/// - dihedral angle at an edge: the angle between the two faces meeting there, inside the tet
///   (regular tet: 70.53 degrees);
/// - radius ratio: 3 r_in / R_circ (1 for the regular tet, 0 for a flat one);
/// - radius-edge ratio: R_circ / shortest edge (regular: 0.612; TetGen -q and Mesh_3's
///   cell_radius_edge_ratio bound this one);
/// - sliver: minimum dihedral angle below `sliver_angle` (10 degrees, issue 6).
#pragma once

#include <cgal_vasc/volume/volume_mesh.h>

#include <array>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace cgal_vasc::volume {

struct Volume_quality_parameters {
  /// mm; the edge length the mesher was asked for (0 = none: no size statistics).
  double requested_size = 0.0;
  /// degrees; a tetrahedron whose smallest dihedral angle is below this is a sliver (issue 6).
  double sliver_angle = 10.0;
  /// number of bins of the dihedral-angle histogram over [0, 180] degrees.
  int histogram_bins = 18;
  /// the boundary label of the vessel wall (core/mesh_types.h): slivers touching it are counted.
  int wall_label = cgal_vasc::wall_label;
};

struct Volume_quality_report {
  std::size_t tetrahedra = 0, points = 0, boundary_faces = 0;
  std::size_t degenerate_tetrahedra = 0; ///< zero or negative volume (left out of the statistics)
  double min_dihedral = 0.0, max_dihedral = 0.0, mean_min_dihedral = 0.0; ///< degrees
  std::vector<std::size_t> dihedral_histogram; ///< all 6 angles of every tet, bins of 180/bins degrees
  double min_radius_ratio = 0.0, mean_radius_ratio = 0.0;
  double max_radius_edge_ratio = 0.0, mean_radius_edge_ratio = 0.0;
  double min_edge = 0.0, max_edge = 0.0, mean_edge = 0.0; ///< mm, over unique edges
  double requested_size = 0.0;
  /// edge length / requested size over unique edges, and the fraction in [1/sqrt2, sqrt2]
  double min_size_ratio = 0.0, max_size_ratio = 0.0, mean_size_ratio = 0.0, fraction_within_sqrt2 = 0.0;
  double sliver_angle = 10.0;
  std::size_t slivers = 0;
  std::size_t slivers_with_wall_face = 0;   ///< a face of the sliver is a wall boundary face
  std::size_t slivers_with_wall_vertex = 0; ///< a vertex of the sliver is on a wall boundary face
  std::map<int, std::size_t> faces_per_label;
  std::map<int, std::size_t> tetrahedra_per_region;
  double total_volume = 0.0; ///< mm^3
};

/// \brief Measures `mesh`. \throw Invalid_input if a tetrahedron or face has an out-of-range vertex.
Volume_quality_report volume_quality(const Volume_mesh& mesh, const Volume_quality_parameters& parameters = {});

std::string to_text(const Volume_quality_report& report);
std::string to_json(const Volume_quality_report& report, int indent = 2);

/// \brief Dihedral angles (degrees) of a tetrahedron, at edges 01, 02, 03, 12, 13, 23.
std::array<double, 6> dihedral_angles(const std::array<double, 3>& a, const std::array<double, 3>& b,
                                      const std::array<double, 3>& c, const std::array<double, 3>& d);

} // namespace cgal_vasc::volume

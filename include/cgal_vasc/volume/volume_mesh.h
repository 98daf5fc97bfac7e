/// \file volume_mesh.h
/// \brief The volume mesh type shared by every volume mesher (TetGen, CGAL Mesh_3, our advancing
/// front), the validator, the quality report and the solver-format writers.
///
/// Conventions:
/// - `tetrahedra[t] = {a, b, c, d}` is positively oriented: orientation(p[a], p[b], p[c], p[d]) is
///   CGAL::POSITIVE (d on the positive side of abc, i.e. signed volume > 0 with the usual
///   det(b-a, c-a, d-a) / 6 convention).
/// - `boundary_faces[f] = {a, b, c}` is oriented with its normal pointing out of the meshed domain;
///   `boundary_labels[f]` is its boundary label (wall = 1, caps 2, 3, ...; see core/mesh_types.h).
/// - `regions[t]` (optional, empty or one per tetrahedron) is a subdomain id (0 = default).
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <array>
#include <cstdint>
#include <vector>

namespace cgal_vasc::volume {

struct Volume_mesh {
  std::vector<std::array<double, 3>> points;              ///< mm
  std::vector<std::array<std::uint32_t, 4>> tetrahedra;   ///< positively oriented
  std::vector<std::array<std::uint32_t, 3>> boundary_faces; ///< outward oriented
  std::vector<int> boundary_labels;                       ///< one per boundary face
  std::vector<int> regions;                               ///< empty, or one per tetrahedron
  Label_table label_names;                                ///< label id -> name

  std::size_t number_of_points() const { return points.size(); }
  std::size_t number_of_tetrahedra() const { return tetrahedra.size(); }
  std::size_t number_of_boundary_faces() const { return boundary_faces.size(); }
};

} // namespace cgal_vasc::volume

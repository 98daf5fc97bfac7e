/// \file lattice_map.h
/// \brief What both tessellators share (internal): the affine map from continuous index
/// coordinates of the voxel lattice to world coordinates, and whether triangles built in index
/// space must be reversed to get the wanted orientation in world space (a direction matrix of
/// determinant -1 mirrors).
#pragma once

#include <cgal_vasc/image/image.h>

#include <array>

namespace cgal_vasc::surface::internal {

class Lattice_map {
public:
  Lattice_map() = default;
  explicit Lattice_map(const image::Image_geometry& g) : m_m(g.index_to_world_matrix()), m_o(g.origin) {}

  /// \brief World point (mm) of the continuous index position (x, y, z).
  std::array<double, 3> operator()(double x, double y, double z) const {
    return {m_o[0] + m_m[0] * x + m_m[1] * y + m_m[2] * z, m_o[1] + m_m[3] * x + m_m[4] * y + m_m[5] * z,
            m_o[2] + m_m[6] * x + m_m[7] * y + m_m[8] * z};
  }
  /// \brief True when the map reverses orientation (determinant < 0).
  bool mirrors() const {
    const auto& m = m_m;
    return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]) <
           0;
  }
  /// \brief Triangles made outward in index space must be reversed to be `toward_increasing`
  /// (the paper's convention, inside -> outside reversed) or mirrored by the map; both: not.
  bool reverse_index_space_triangles(bool toward_increasing) const { return toward_increasing != mirrors(); }

private:
  image::Mat3 m_m{1, 0, 0, 0, 1, 0, 0, 0, 1};
  image::Vec3 m_o{0, 0, 0};
};

} // namespace cgal_vasc::surface::internal

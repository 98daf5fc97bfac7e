/// \file image.h
/// \brief The 3D image type: voxel values on a regular grid placed in the world (mm).
///
/// World coordinates follow the LPS convention of DICOM, ITK and MetaImage (x to the patient's
/// left, y to posterior, z to superior), in millimetres. A voxel index (i, j, k) is the centre of
/// voxel i + nx (j + ny k); its world position is
///     x = origin + D diag(spacing) (i, j, k)^T
/// with D the direction matrix (columns = world directions of the i, j, k axes). Readers convert
/// their file's convention into this one (NIfTI's RAS is turned into LPS by negating x and y); see
/// doc/image.md.
#pragma once

#include <cgal_vasc/core/exceptions.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace cgal_vasc::image {

using Vec3 = std::array<double, 3>;
using Mat3 = std::array<double, 9>; ///< row-major 3x3

/// \brief Integer voxel index; signed so that neighbours outside the grid can be represented.
struct Index3 {
  std::int64_t i = 0, j = 0, k = 0;
  friend bool operator==(const Index3& a, const Index3& b) { return a.i == b.i && a.j == b.j && a.k == b.k; }
  friend bool operator!=(const Index3& a, const Index3& b) { return !(a == b); }
};

/// \brief Largest number of voxels any image may have (2^34, 16 Gi voxels); dimensions whose
/// product exceeds it, or overflows, are refused before anything is allocated.
inline constexpr std::uint64_t max_voxel_count = std::uint64_t(1) << 34;

/// \brief Grid and placement of an image, without the values.
struct Image_geometry {
  std::array<std::size_t, 3> dims{0, 0, 0}; ///< voxels along i, j, k
  Vec3 spacing{1.0, 1.0, 1.0};              ///< mm between voxel centres along i, j, k
  Vec3 origin{0.0, 0.0, 0.0};               ///< world position (mm) of the centre of voxel (0,0,0)
  Mat3 direction{1, 0, 0, 0, 1, 0, 0, 0, 1}; ///< columns: unit world directions of i, j, k

  std::size_t voxel_count() const { return dims[0] * dims[1] * dims[2]; }
  bool empty() const { return voxel_count() == 0; }
  std::size_t nx() const { return dims[0]; }
  std::size_t ny() const { return dims[1]; }
  std::size_t nz() const { return dims[2]; }

  bool contains(const Index3& p) const {
    return p.i >= 0 && p.j >= 0 && p.k >= 0 && std::uint64_t(p.i) < dims[0] &&
           std::uint64_t(p.j) < dims[1] && std::uint64_t(p.k) < dims[2];
  }
  std::size_t linear(std::size_t i, std::size_t j, std::size_t k) const {
    return i + dims[0] * (j + dims[1] * k);
  }
  std::size_t linear(const Index3& p) const {
    return linear(std::size_t(p.i), std::size_t(p.j), std::size_t(p.k));
  }
  Index3 index_of(std::size_t linear_index) const {
    const std::size_t i = linear_index % dims[0];
    const std::size_t rest = linear_index / dims[0];
    return {std::int64_t(i), std::int64_t(rest % dims[1]), std::int64_t(rest / dims[1])};
  }

  /// \brief World position (mm) of a continuous index.
  Vec3 index_to_world(const Vec3& ijk) const {
    Vec3 w = origin;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        w[r] += direction[3 * r + c] * spacing[c] * ijk[c];
    return w;
  }
  Vec3 index_to_world(const Index3& p) const {
    return index_to_world(Vec3{double(p.i), double(p.j), double(p.k)});
  }

  /// \brief Continuous index of a world position (inverse of index_to_world).
  Vec3 world_to_index(const Vec3& world) const {
    const Mat3 inv = inverse_index_to_world_matrix();
    const Vec3 d{world[0] - origin[0], world[1] - origin[1], world[2] - origin[2]};
    Vec3 ijk{0, 0, 0};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        ijk[r] += inv[3 * r + c] * d[c];
    return ijk;
  }
  /// \brief Nearest voxel of a world position (may be outside the grid: check with contains()).
  Index3 nearest_index(const Vec3& world) const {
    const Vec3 c = world_to_index(world);
    return {std::int64_t(std::llround(c[0])), std::int64_t(std::llround(c[1])),
            std::int64_t(std::llround(c[2]))};
  }

  /// \brief The 3x3 matrix D diag(spacing), row-major.
  Mat3 index_to_world_matrix() const {
    Mat3 m{};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        m[3 * r + c] = direction[3 * r + c] * spacing[c];
    return m;
  }
  /// \brief Inverse of index_to_world_matrix().
  /// \throw Invalid_input if the matrix is singular (zero spacing or degenerate direction).
  Mat3 inverse_index_to_world_matrix() const {
    const Mat3 m = index_to_world_matrix();
    const double det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
                       m[2] * (m[3] * m[7] - m[4] * m[6]);
    if (!(std::abs(det) > 0.0) || !std::isfinite(det))
      throw Invalid_input("image geometry is singular (zero spacing or degenerate direction matrix)");
    const double s = 1.0 / det;
    return {(m[4] * m[8] - m[5] * m[7]) * s, (m[2] * m[7] - m[1] * m[8]) * s, (m[1] * m[5] - m[2] * m[4]) * s,
            (m[5] * m[6] - m[3] * m[8]) * s, (m[0] * m[8] - m[2] * m[6]) * s, (m[2] * m[3] - m[0] * m[5]) * s,
            (m[3] * m[7] - m[4] * m[6]) * s, (m[1] * m[6] - m[0] * m[7]) * s, (m[0] * m[4] - m[1] * m[3]) * s};
  }
  /// \brief Volume of one voxel in mm^3.
  double voxel_volume() const {
    const Mat3 m = index_to_world_matrix();
    return std::abs(m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
                    m[2] * (m[3] * m[7] - m[4] * m[6]));
  }
  /// \brief Smallest spacing, the "voxel size" used for tolerances given in voxels.
  double min_spacing() const { return std::min(spacing[0], std::min(spacing[1], spacing[2])); }

  /// \brief Throws Invalid_input (or Resource_error for too many voxels) unless the dimensions
  /// are positive, their product does not overflow and stays below max_voxel_count, and the
  /// spacing is finite and positive. `what` names the image in the message.
  void validate(const std::string& what) const {
    std::uint64_t n = 1;
    for (int a = 0; a < 3; ++a) {
      if (dims[a] == 0)
        throw Invalid_input(what + ": dimension " + std::to_string(a) + " is zero");
      if (n > max_voxel_count / dims[a])
        throw Resource_error(what + ": dimensions " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) +
                             "x" + std::to_string(dims[2]) + " exceed the limit of " +
                             std::to_string(max_voxel_count) + " voxels");
      n *= dims[a];
      if (!(spacing[a] > 0.0) || !std::isfinite(spacing[a]))
        throw Invalid_input(what + ": spacing " + std::to_string(a) + " is not a positive finite number");
      if (!std::isfinite(origin[a]))
        throw Invalid_input(what + ": origin is not finite");
    }
    for (double d : direction)
      if (!std::isfinite(d))
        throw Invalid_input(what + ": direction matrix is not finite");
  }
};

/// \brief A 3D image with voxels of type T, stored i fastest, then j, then k.
template <class T>
class Image {
public:
  using value_type = T;

  Image() = default;
  /// \throw Invalid_input / Resource_error if the geometry is invalid (see Image_geometry::validate).
  explicit Image(const Image_geometry& geometry, T fill = T{}) : m_geometry(geometry) {
    m_geometry.validate("image");
    m_data.assign(m_geometry.voxel_count(), fill);
  }
  Image(const Image_geometry& geometry, std::vector<T> data) : m_geometry(geometry), m_data(std::move(data)) {
    m_geometry.validate("image");
    if (m_data.size() != m_geometry.voxel_count())
      throw Invalid_input("image data has " + std::to_string(m_data.size()) + " values for " +
                          std::to_string(m_geometry.voxel_count()) + " voxels");
  }

  const Image_geometry& geometry() const { return m_geometry; }
  /// \brief Changes placement (spacing, origin, direction) but never the dimensions.
  void set_placement(const Vec3& spacing, const Vec3& origin, const Mat3& direction) {
    m_geometry.spacing = spacing;
    m_geometry.origin = origin;
    m_geometry.direction = direction;
  }
  const std::array<std::size_t, 3>& dims() const { return m_geometry.dims; }
  std::size_t size() const { return m_data.size(); }
  bool empty() const { return m_data.empty(); }

  T& operator()(std::size_t i, std::size_t j, std::size_t k) { return m_data[m_geometry.linear(i, j, k)]; }
  const T& operator()(std::size_t i, std::size_t j, std::size_t k) const { return m_data[m_geometry.linear(i, j, k)]; }
  T& operator[](std::size_t n) { return m_data[n]; }
  const T& operator[](std::size_t n) const { return m_data[n]; }
  T& at(const Index3& p) { return m_data[checked(p)]; }
  const T& at(const Index3& p) const { return m_data[checked(p)]; }
  /// \brief Value at p, or `outside` when p is outside the grid.
  T value_or(const Index3& p, T outside) const { return m_geometry.contains(p) ? m_data[m_geometry.linear(p)] : outside; }

  T* data() { return m_data.data(); }
  const T* data() const { return m_data.data(); }
  std::vector<T>& values() { return m_data; }
  const std::vector<T>& values() const { return m_data; }

private:
  std::size_t checked(const Index3& p) const {
    if (!m_geometry.contains(p))
      throw Invalid_input("voxel (" + std::to_string(p.i) + ", " + std::to_string(p.j) + ", " +
                          std::to_string(p.k) + ") is outside the image");
    return m_geometry.linear(p);
  }

  Image_geometry m_geometry;
  std::vector<T> m_data;
};

/// \brief Same grid and placement as `like`, values of another type, filled with `fill`.
template <class U, class T>
Image<U> make_image_like(const Image<T>& like, U fill = U{}) {
  return Image<U>(like.geometry(), fill);
}

using Image_u8 = Image<std::uint8_t>;
using Image_i16 = Image<std::int16_t>;
using Image_f = Image<float>;
using Label_image = Image<std::uint8_t>; ///< segmentation result: 0 outside, labels 1..255

} // namespace cgal_vasc::image

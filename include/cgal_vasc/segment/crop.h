/// \file crop.h
/// \brief Crop to a region of interest R (Cebral & Loehner 2001, eq. 1).
///
/// Eq. 1 keeps I inside the box R and sets 0 outside. By default we do what users expect from a
/// crop: the array shrinks to the box, and the origin moves so that every kept voxel keeps its world
/// position (spacing and direction unchanged). With `shrink = false` the literal eq. 1 is applied:
/// same grid, voxels outside R set to 0.
#pragma once

#include <cgal_vasc/image/image.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace cgal_vasc::segment {

/// \brief A box given either as inclusive voxel indices (file index order) or as a world box (mm).
struct Crop_box {
  enum class Units { voxels, mm };
  Units units = Units::voxels;
  image::Vec3 low{0, 0, 0};  ///< voxels: first kept index (integers); mm: one world corner
  image::Vec3 high{0, 0, 0}; ///< voxels: last kept index, inclusive; mm: the opposite corner
};

struct Crop_parameters {
  Crop_box box;       ///< the region of interest R (eq. 1)
  bool shrink = true; ///< true: a real crop (smaller array, same world positions); false: eq. 1 literally
};

/// \brief Inclusive index range [lo, hi] of the voxels of `g` inside the box. For a world box, the
/// voxels whose centres lie inside the axis-aligned world box (the index bounding box of its eight
/// corners, exact for axis-aligned directions). \throw Invalid_input if the box misses the image
/// or is inverted (low > high) or not finite.
void crop_index_range(const image::Image_geometry& g, const Crop_box& box, image::Index3& lo, image::Index3& hi);

/// \brief Eq. 1. \throw Invalid_input as crop_index_range.
template <class T>
image::Image<T> crop(const image::Image<T>& in, const Crop_parameters& parameters) {
  image::Index3 lo, hi;
  crop_index_range(in.geometry(), parameters.box, lo, hi);
  const auto& g = in.geometry();
  if (!parameters.shrink) {
    image::Image<T> out(g, T{});
    for (std::int64_t k = lo.k; k <= hi.k; ++k)
      for (std::int64_t j = lo.j; j <= hi.j; ++j) {
        const std::size_t row = g.linear(std::size_t(lo.i), std::size_t(j), std::size_t(k));
        std::copy(in.data() + row, in.data() + row + std::size_t(hi.i - lo.i + 1), out.data() + row);
      }
    return out;
  }
  image::Image_geometry og = g;
  og.dims = {std::size_t(hi.i - lo.i + 1), std::size_t(hi.j - lo.j + 1), std::size_t(hi.k - lo.k + 1)};
  og.origin = g.index_to_world(lo);
  image::Image<T> out(og);
  for (std::int64_t k = lo.k; k <= hi.k; ++k)
    for (std::int64_t j = lo.j; j <= hi.j; ++j) {
      const T* src = in.data() + g.linear(std::size_t(lo.i), std::size_t(j), std::size_t(k));
      std::copy(src, src + og.dims[0], out.data() + og.linear(0, std::size_t(j - lo.j), std::size_t(k - lo.k)));
    }
  return out;
}

} // namespace cgal_vasc::segment

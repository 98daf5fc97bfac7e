/// \file image_summary.h
/// \brief What `vasc info` reports about an image: grid, placement, voxel type, rescale, and
/// statistics of the real values (rescale applied, NaN/Inf excluded and counted).
#pragma once

#include <cgal_vasc/image/any_image.h>

#include <cstddef>
#include <utility>
#include <vector>

namespace cgal_vasc::io {

struct Image_summary {
  image::Voxel_type voxel_type = image::Voxel_type::u8;
  image::Image_geometry geometry;
  double slope = 1.0, intercept = 0.0;
  std::size_t voxels = 0;
  std::size_t non_finite = 0;        ///< NaN/Inf voxels (excluded from the statistics below)
  std::size_t first_non_finite = 0;  ///< linear index of the first one, if any
  double min = 0, max = 0, mean = 0, stddev = 0; ///< of the finite real values
  /// (q, value) for q = 0.01, 0.05, 0.25, 0.5, 0.75, 0.95, 0.99: the value of rank
  /// round(q (n - 1)) among the n finite real values (exact, not interpolated).
  std::vector<std::pair<double, double>> percentiles;
  /// Counts in `histogram.size()` equal bins over [min, max] (the last bin includes max).
  std::vector<std::size_t> histogram;
  /// For integer voxel types with at most 32 distinct values (label images): (value, count).
  std::vector<std::pair<double, std::size_t>> distinct;
};

/// \brief Computes the summary in a few passes over the voxels (exact percentiles: counting for
/// 8/16-bit types, selection otherwise).
/// \throw Invalid_input if the image is empty or `histogram_bins` is not in 1..4096.
Image_summary summarize_image(const image::Any_image& image, int histogram_bins = 16);

} // namespace cgal_vasc::io

// Statistics of an image for `vasc info`.
#include <cgal_vasc/io/image_summary.h>

#include <cgal_vasc/core/exceptions.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <type_traits>

namespace cgal_vasc::io {

namespace {

constexpr double quantiles[] = {0.01, 0.05, 0.25, 0.5, 0.75, 0.95, 0.99};

template <class T>
void summarize(const image::Image<T>& im, double slope, double intercept, int bins, Image_summary& s) {
  const std::size_t n = im.size();
  const T* d = im.data();
  auto real = [&](double v) { return slope * v + intercept; };
  // Pass 1: range, moments, NaN count (in stored values; the rescale is affine).
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, sum = 0, sum2 = 0;
  std::size_t finite = 0;
  for (std::size_t v = 0; v < n; ++v) {
    const double x = static_cast<double>(d[v]);
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(x)) {
        if (s.non_finite == 0)
          s.first_non_finite = v;
        ++s.non_finite;
        continue;
      }
    }
    lo = std::min(lo, x);
    hi = std::max(hi, x);
    sum += x;
    sum2 += x * x;
    ++finite;
  }
  if (finite == 0) {
    s.min = s.max = s.mean = s.stddev = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  const double mean_stored = sum / double(finite);
  const double var_stored = std::max(0.0, sum2 / double(finite) - mean_stored * mean_stored);
  s.mean = real(mean_stored);
  s.stddev = std::abs(slope) * std::sqrt(var_stored);
  s.min = std::min(real(lo), real(hi));
  s.max = std::max(real(lo), real(hi));

  // Pass 2: histogram of real values over [min, max].
  s.histogram.assign(std::size_t(bins), 0);
  const double width = (s.max - s.min) / bins;
  // Percentiles: exact ranks in the finite real values.
  std::vector<std::size_t> ranks;
  for (double q : quantiles)
    ranks.push_back(static_cast<std::size_t>(std::llround(q * double(finite - 1))));
  if constexpr (sizeof(T) <= 2 && std::is_integral_v<T>) {
    // Counting: one bin per stored value.
    std::vector<std::size_t> counts(std::size_t(1) << (8 * sizeof(T)), 0);
    const long offset = static_cast<long>(std::numeric_limits<T>::lowest());
    for (std::size_t v = 0; v < n; ++v)
      ++counts[std::size_t(long(d[v]) - offset)];
    // Real values in increasing order: stored order if slope > 0, reversed otherwise.
    std::vector<std::pair<double, std::size_t>> ordered;
    for (std::size_t c = 0; c < counts.size(); ++c)
      if (counts[c])
        ordered.emplace_back(real(double(long(c) + offset)), counts[c]);
    if (slope < 0)
      std::reverse(ordered.begin(), ordered.end());
    std::size_t seen = 0, r = 0;
    for (const auto& [value, count] : ordered) {
      while (r < ranks.size() && ranks[r] < seen + count) {
        s.percentiles.emplace_back(quantiles[r], value);
        ++r;
      }
      seen += count;
      const std::size_t b = width > 0 ? std::min(std::size_t(bins - 1), std::size_t((value - s.min) / width)) : 0;
      s.histogram[b] += count;
    }
    if (ordered.size() <= 32)
      s.distinct = ordered;
  } else {
    std::vector<float> values;
    values.reserve(finite);
    std::map<double, std::size_t> distinct;
    bool few = std::is_integral_v<T>;
    for (std::size_t v = 0; v < n; ++v) {
      const double x = static_cast<double>(d[v]);
      if (!std::isfinite(x))
        continue;
      const double r = real(x);
      values.push_back(static_cast<float>(r));
      const std::size_t b = width > 0 ? std::min(std::size_t(bins - 1), std::size_t((r - s.min) / width)) : 0;
      ++s.histogram[b];
      if (few) {
        ++distinct[r];
        few = distinct.size() <= 32;
      }
    }
    auto begin = values.begin();
    for (std::size_t r = 0; r < ranks.size(); ++r) {
      const auto it = values.begin() + std::ptrdiff_t(ranks[r]);
      std::nth_element(begin, it, values.end());
      s.percentiles.emplace_back(quantiles[r], *it);
      begin = it;
    }
    if (few)
      s.distinct.assign(distinct.begin(), distinct.end());
  }
}

} // namespace

Image_summary summarize_image(const image::Any_image& image, int histogram_bins) {
  if (histogram_bins < 1 || histogram_bins > 4096)
    throw Invalid_input("summarize_image: histogram_bins " + std::to_string(histogram_bins) + " is not in 1..4096");
  Image_summary s;
  s.voxel_type = image.voxel_type();
  s.geometry = image.geometry();
  s.slope = image.slope;
  s.intercept = image.intercept;
  s.voxels = s.geometry.voxel_count();
  if (s.voxels == 0)
    throw Invalid_input("summarize_image: the image is empty");
  std::visit([&](const auto& im) { summarize(im, image.slope, image.intercept, histogram_bins, s); }, image.stored);
  return s;
}

} // namespace cgal_vasc::io

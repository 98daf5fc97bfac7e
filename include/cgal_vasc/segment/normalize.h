/// \file normalize.h
/// \brief Intensities to floating point in [0, 1] (Cebral & Loehner 2001, section 2, first step).
///
/// The paper says only "converted to floating point numbers in the interval [0, 1]". Since the
/// region-growing rule I_min = alpha I(seed) is relative to 0, where 0 lies matters; we offer:
/// - data_range (default): I' = (I - min) / (max - min) over the image's own values;
/// - window: I' = (I - low) / (high - low) for a user window (e.g. CT Hounsfield units -100..700);
/// - percentiles: the window is [percentile(low), percentile(high)] of the image's values
///   (robust to a few outliers such as metal or noise spikes);
/// - type_range: I' = (I - type_min) / (type_max - type_min) of the stored voxel type (uint8:
///   I / 255, what the paper's 8-bit images would have used).
/// Values outside the window are clamped to [0, 1]. A constant image maps to 0.
#pragma once

#include <cgal_vasc/image/any_image.h>
#include <cgal_vasc/image/image.h>

namespace cgal_vasc::segment {

enum class Normalize_mode { data_range, window, percentiles, type_range };

struct Normalize_parameters {
  Normalize_mode mode = Normalize_mode::data_range; ///< how the window is chosen (see the file comment)
  double low = 0.0;              ///< window mode: image value (stored units after rescale) mapped to 0
  double high = 1.0;             ///< window mode: image value mapped to 1
  double low_percentile = 0.5;   ///< percentiles mode: percent (0..100) mapped to 0
  double high_percentile = 99.5; ///< percentiles mode: percent (0..100) mapped to 1
};

/// \brief The window [low, high] (image units) that `normalize` would use.
/// \throw Invalid_input for type_range (needs the stored type: use the Any_image overload), an
/// empty image, bad percentiles or a window with high <= low.
std::pair<double, double> normalize_window(const image::Image_f& image, const Normalize_parameters& parameters);

/// \brief Normalised copy, values in [0, 1]. \throw Invalid_input as normalize_window, or for
/// NaN/Inf voxels.
image::Image_f normalize(const image::Image_f& image, const Normalize_parameters& parameters = {});
/// \brief The same into `out` (its storage is reused when the dimensions match).
void normalize(const image::Image_f& image, image::Image_f& out, const Normalize_parameters& parameters);

/// \brief Normalises an image read from a file: real values (rescale applied); type_range uses the
/// stored type's limits mapped through the rescale.
image::Image_f normalize(const image::Any_image& image, const Normalize_parameters& parameters = {});

} // namespace cgal_vasc::segment

/// \file binarize.h
/// \brief Binarization (Cebral & Loehner 2001, eq. 3): 1 where I2 in [I_min, I_max], else 0.
#pragma once

#include <cgal_vasc/image/image.h>

namespace cgal_vasc::segment {

struct Binarize_parameters {
  double i_min = 0.5; ///< lower end of the interval, image units (after normalise: [0, 1]); eq. 3
  double i_max = 1.0; ///< upper end, inclusive; eq. 3 (paper: 1.0)
};

/// \brief Eq. 3. \throw Invalid_input if i_min > i_max or either is NaN.
image::Label_image binarize(const image::Image_f& image, const Binarize_parameters& parameters = {});
/// \brief The same into `out` (its storage is reused when the dimensions match).
void binarize(const image::Image_f& image, image::Label_image& out, const Binarize_parameters& parameters);

} // namespace cgal_vasc::segment

/// \file contrast.h
/// \brief Contrast sharpening (Cebral & Loehner 2001, eq. 2), repeatable.
///
/// theta = (I0 - 1/2) pi, I* = I0 + 1/2 [ 1/2 (sin theta + 1) - I0 ], I1 = clamp(I*, 0, 1).
/// The input is expected normalised to [0, 1]; values outside are clamped first (for them eq. 2
/// is not a contrast operator: sin wraps around). Fixed points: 0, 1/2, 1. sin is evaluated with
/// an odd polynomial of degree 11 on [-pi/2, pi/2] (error < 6e-8, below float resolution).
#pragma once

#include <cgal_vasc/image/image.h>

namespace cgal_vasc::segment {

struct Contrast_parameters {
  int iterations = 1; ///< times eq. 2 is applied (section 2: "may be applied repeatedly"); >= 0
};

/// \brief Eq. 2 applied `iterations` times, in place. \throw Invalid_input for iterations < 0.
void contrast(image::Image_f& image, const Contrast_parameters& parameters = {});

/// \brief Eq. 2 once on a single value (the reference the image version is tested against).
double contrast_value(double i0);

} // namespace cgal_vasc::segment

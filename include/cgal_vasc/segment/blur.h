/// \file blur.h
/// \brief 3x3x3 smoothing (Cebral & Loehner 2001, eq. 4), with weights that preserve a constant.
///
/// The paper gives the 6 face neighbours weight 2, the other 20 weight 1, and the centre -26: the
/// weights sum to 6, so a constant image is multiplied by 6 and a white voxel inside a white region
/// gets 6 - not a blur, and no iso-value of 0.5 would then mean "half way". We keep the neighbour
/// weights (2 for faces, 1 for edges and corners) and make the centre weight a parameter
/// (default 4: the centre counts as two face neighbours), and divide by the sum 32 + centre, so the
/// weights sum to 1: constants are kept, values stay in [min, max], a flat boundary between 0 and 1
/// keeps its 0.5 level at the same place. Outside the image the nearest voxel is repeated.
/// Computed as (box_3x3x3 + faces + (centre - 1) I) / (32 + centre), the box sum separable.
#pragma once

#include <cgal_vasc/image/image.h>

#include <vector>

namespace cgal_vasc::segment {

struct Blur_parameters {
  double centre_weight = 4.0; ///< weight of the voxel itself (paper: -26, see above); faces 2, others 1 (eq. 4); > -32
};

/// \brief Scratch arrays of blur, reusable between calls on images of one size.
struct Blur_workspace {
  std::vector<float> a, b;
};

/// \brief Eq. 4 with normalised weights. \throw Invalid_input if 32 + centre_weight <= 0.
image::Image_f blur(const image::Image_f& image, const Blur_parameters& parameters = {});
/// \brief The same into `out`, with caller-owned scratch space (no allocation when sizes repeat).
void blur(const image::Image_f& image, image::Image_f& out, const Blur_parameters& parameters, Blur_workspace& workspace);
/// \brief Eq. 4 on a binary image (0/1, nonzero = 1), giving gray values in [0, 1].
image::Image_f blur(const image::Label_image& labels, const Blur_parameters& parameters = {});

} // namespace cgal_vasc::segment

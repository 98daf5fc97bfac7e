/// \file auto_seed.h
/// \brief Automatic seed and intensity range (beyond Cebral & Loehner 2001, who leave this "under
/// investigation").
///
/// How it decides, on a normalised image:
///  1. Vesselness: at each scale sigma (mm) the image is smoothed with a Gaussian of that sigma and
///     the Hessian H is taken by central differences (scale-normalised: sigma^2 H). With eigenvalues
///     |l1| <= |l2| <= |l3|, a bright tube has l2, l3 < 0 and l1 ~ 0; Frangi et al. 1998:
///     V = (1 - exp(-Ra^2 / 2a^2)) exp(-Rb^2 / 2b^2) (1 - exp(-S^2 / 2c^2)), Ra = |l2/l3|,
///     Rb = |l1| / sqrt(|l2 l3|), S = |H|_F, a = b = 0.5, c = half the largest S at that scale.
///     The vesselness of a voxel is the largest over the scales.
///  2. Seed: the voxel maximising V * I_s (I_s: the image smoothed at the winning scale), among the
///     voxels at least `margin` voxels inside the image: bright and tubular.
///  3. Range: intensities in a cube of half-size `window` * sigma (at least 4 voxels) about the seed
///     are split into vessel and background by Otsu's threshold; I_min is that threshold (the half
///     way between the two classes' means in the Otsu sense: the boundary of a blurred vessel sits
///     near half its contrast), I_max = 1.
#pragma once

#include <cgal_vasc/image/image.h>

#include <vector>

namespace cgal_vasc::segment {

struct Auto_seed_parameters {
  std::vector<double> scales = {1.0, 2.0, 4.0}; ///< mm, Gaussian sigmas of the vesselness (vessel radius ~ sigma sqrt 2... 2 sigma)
  double alpha = 0.5;  ///< Frangi a (plate vs line), dimensionless
  double beta = 0.5;   ///< Frangi b (blob vs line), dimensionless
  double window = 4.0; ///< half-size of the statistics cube, in units of the winning sigma
  int margin = 2;      ///< voxels: seeds are not taken this close to the image border
};

struct Auto_seed_result {
  image::Index3 seed;      ///< chosen voxel
  double vesselness = 0;   ///< V at the seed (0..1)
  double scale = 0;        ///< winning sigma (mm)
  double value = 0;        ///< I at the seed
  double i_min = 0;        ///< Otsu threshold of the window
  double i_max = 1.0;
  double vessel_mean = 0, background_mean = 0; ///< class means of the window
};

/// \brief Frangi vesselness (bright tubes), the maximum over the scales. \throw Invalid_input for
/// an empty image or non-positive scales.
image::Image_f vesselness(const image::Image_f& image, const Auto_seed_parameters& parameters, image::Image_f* best_scale = nullptr);

/// \brief Chooses the seed and range. \throw Invalid_input for an empty image or one too small for
/// the margin; Algorithm_failure if nothing in the image looks like a bright tube (V = 0 everywhere).
Auto_seed_result auto_seed(const image::Image_f& image, const Auto_seed_parameters& parameters = {});

/// \brief Otsu's threshold of values (256 bins over their range). \throw Invalid_input if empty.
double otsu_threshold(const std::vector<float>& values);

} // namespace cgal_vasc::segment

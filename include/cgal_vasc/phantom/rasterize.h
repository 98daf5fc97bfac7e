/// \file rasterize.h
/// \brief Phantoms into images: gray (partial volume by supersampling, Gaussian blur, smooth bias
/// field, seeded Gaussian noise) and binary label images (voxel centre inside).
///
/// The gray value of a voxel is, in this order:
///  1. f = fraction of the voxel inside the phantom, from `supersampling`^3 sub-samples at the
///     centres of a regular sub-grid (voxels whose centre is deeper than half the voxel diagonal,
///     by signed_distance, are 0 or 1 without sampling);
///  2. v = background + (vessel - background) f;
///  3. Gaussian blur of standard deviation `blur_sigma` mm (separable, kernel cut at 3 sigma,
///     replicated borders), modelling the scanner's point spread function;
///  4. multiplied by the bias field b(x) = 1 + bias_amplitude * prod_c cos(pi (x_c - o_c) / bias_period)
///     shifted by seeded phases, a smooth multiplicative inhomogeneity (coil sensitivity in MRA);
///  5. plus Gaussian noise of standard deviation `noise_sigma`, from a 64-bit Mersenne twister
///     seeded with `seed` and our own Box-Muller transform (so the values, hence the files, are the
///     same on every platform and standard library).
#pragma once

#include <cgal_vasc/image/image.h>
#include <cgal_vasc/phantom/phantom.h>

#include <cstdint>
#include <random>

namespace cgal_vasc::phantom {

/// \brief A grid that holds the phantom's bounds plus `margin` mm on each side, with the given
/// spacing (mm, anisotropy allowed) and identity direction; voxel centres are symmetric about the
/// box centre. \throw Invalid_input for non-positive spacing or negative margin.
image::Image_geometry grid_around(const Phantom& phantom, const image::Vec3& spacing, double margin);

/// \brief A grid of the given dimensions and spacing (mm), identity direction, centred on the
/// centre of the phantom's bounds (it may cut the phantom if too small).
/// \throw Invalid_input for non-positive spacing or zero dimensions.
image::Image_geometry grid_centred(const Phantom& phantom, const image::Vec3& spacing,
                                   const std::array<std::size_t, 3>& dims);

struct Raster_parameters {
  double background = 0.1;   ///< gray value outside the vessel (arbitrary units; 0..1 for a normalised image)
  double vessel = 0.8;       ///< gray value inside the vessel (contrast-filled lumen)
  int supersampling = 4;     ///< sub-samples per axis for the partial-volume fraction (1 = centre only)
  double blur_sigma = 0.0;   ///< mm, Gaussian point spread function (0: none)
  double bias_amplitude = 0.0; ///< relative amplitude of the multiplicative bias field (0.2 = +-20 %)
  double bias_period = 120.0;  ///< mm, period of the bias field's cosines (smooth: much larger than a vessel)
  double noise_sigma = 0.0;  ///< standard deviation of additive Gaussian noise (gray units)
  std::uint64_t seed = 1;    ///< seed of the noise and of the bias phases (same seed, same image)
};

/// \brief Gray image of the phantom on `geometry`. \throw Invalid_input for bad parameters
/// (supersampling < 1 or > 16, negative sigmas, non-finite values) or an invalid geometry.
image::Image_f rasterize_gray(const Phantom& phantom, const image::Image_geometry& geometry,
                              const Raster_parameters& parameters = {});

/// \brief Binary image: 1 where the voxel centre is inside the phantom, 0 elsewhere.
image::Label_image rasterize_labels(const Phantom& phantom, const image::Image_geometry& geometry);

/// \brief Fraction of each voxel inside the phantom (the partial-volume image, in [0, 1]).
image::Image_f rasterize_fraction(const Phantom& phantom, const image::Image_geometry& geometry, int supersampling = 4);

/// \brief Gaussian blur in place, standard deviation sigma mm per axis (converted with the
/// spacing), kernel truncated at 3 sigma, replicated borders. Used by the rasteriser and available
/// to tests. \throw Invalid_input for negative or non-finite sigma.
void gaussian_blur(image::Image_f& image, double sigma);

/// \brief A reproducible standard normal generator: std::mt19937_64 (its output sequence is fixed
/// by the C++ standard) and our own Box-Muller transform (std::normal_distribution is not the same
/// across standard libraries).
class Normal_generator {
public:
  explicit Normal_generator(std::uint64_t seed) : m_engine(seed) {}
  double operator()();

private:
  std::mt19937_64 m_engine;
  bool m_has_spare = false;
  double m_spare = 0;
};

} // namespace cgal_vasc::phantom

/// \file mip.h
/// \brief Maximum-intensity projections (the paper's figures are MIPs): the image projected
/// along its three index axes, laid side by side in one picture with the physical aspect ratio
/// (anisotropic voxels are resampled to square pixels), optionally with a label image drawn over
/// it in colour. Used by `vasc mip` and by the pipeline report.
///
/// Layout, left to right: along k (picture x = i, y = j), along j (x = i, y = k), along i
/// (x = j, y = k). j grows downwards in the first panel; k grows upwards in the other two, so
/// that for an axial series with k towards the head the head is at the top. Projections follow
/// index axes, not world axes (the direction matrix is not applied): a reoriented image shows the
/// same panels as the stored grid.
#pragma once

#include <cgal_vasc/image/any_image.h>
#include <cgal_vasc/io/png.h>

#include <array>
#include <cstdint>
#include <limits>

namespace cgal_vasc::io {

/// \brief How labels are drawn over the projections.
enum class Label_style { outline, fill };

struct Mip_parameters {
  /// Intensity window (real values: rescale applied) mapped to black..white. NaN (default):
  /// from the 1st to the 99.5th percentile of the projected pixel values, so that a few very
  /// bright voxels (bone, calcium, artefacts) do not darken the vessels.
  double window_min = std::numeric_limits<double>::quiet_NaN();
  double window_max = std::numeric_limits<double>::quiet_NaN();
  /// Longest side (pixels) of the largest panel; pixel size (mm) = largest physical extent / size_px.
  int size_px = 512;
  /// Pixel size in mm; overrides size_px when > 0.
  double pixel_mm = 0.0;
  /// Background pixels between the panels.
  int gap_px = 6;
  /// Labels: coloured outlines of the projected label regions, or a translucent fill.
  Label_style label_style = Label_style::outline;
  /// Opacity of the fill (0..1) when label_style is fill.
  double fill_opacity = 0.45;
  std::array<std::uint8_t, 3> background{0, 0, 0};
};

/// \brief Colour of label l (1 red, 2 green, 3 blue, 4 yellow, 5 magenta, 6 cyan, then a fixed
/// pseudo-random palette).
std::array<std::uint8_t, 3> mip_label_colour(int label);

/// \brief The three MIPs of `image` as one RGB picture. `labels`, if given, must have the same
/// dimensions; along each ray the largest label is drawn.
/// \throw Invalid_input for an empty image, labels of other dimensions, a bad window or size.
Picture mip_picture(const image::Any_image& image, const image::Label_image* labels = nullptr,
                    const Mip_parameters& parameters = {});

/// \brief Same for typed images (no copy into an Any_image).
Picture mip_picture(const image::Image<float>& image, const image::Label_image* labels = nullptr,
                    const Mip_parameters& parameters = {});
Picture mip_picture(const image::Image<std::int16_t>& image, const image::Label_image* labels = nullptr,
                    const Mip_parameters& parameters = {});
Picture mip_picture(const image::Image<std::uint8_t>& image, const image::Label_image* labels = nullptr,
                    const Mip_parameters& parameters = {});

} // namespace cgal_vasc::io

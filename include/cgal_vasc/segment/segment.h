/// \file segment.h
/// \brief A chosen sequence of the section-2 operators, as `vasc segment` runs it, and the Dice
/// coefficient used to score segmentations.
#pragma once

#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/image/any_image.h>
#include <cgal_vasc/segment/auto_seed.h>
#include <cgal_vasc/segment/binarize.h>
#include <cgal_vasc/segment/blur.h>
#include <cgal_vasc/segment/contrast.h>
#include <cgal_vasc/segment/crop.h>
#include <cgal_vasc/segment/normalize.h>
#include <cgal_vasc/segment/paint.h>
#include <cgal_vasc/segment/region_grow.h>
#include <cgal_vasc/segment/statistical_filter.h>

#include <optional>
#include <string>
#include <vector>

namespace cgal_vasc::segment {

/// \brief The operators a sequence may name: normalise, crop, contrast, grow, binarize, filter, paint.
enum class Operation { normalise, crop, contrast, grow, binarize, filter, paint };

/// \brief Parses "normalise,contrast,grow" (also "normalize", "threshold" = binarize, "statistical"
/// = filter). \throw Invalid_input naming the unknown word.
std::vector<Operation> parse_operations(const std::string& text);
const char* operation_name(Operation op);

struct Segment_parameters {
  /// The paper's order (section 2): normalise, contrast, region growing, binarization, statistical filter.
  std::vector<Operation> operations = {Operation::normalise, Operation::contrast, Operation::grow,
                                       Operation::binarize, Operation::filter};
  Normalize_parameters normalize;
  std::optional<Crop_parameters> crop;  ///< a crop box; "crop" is put first if absent from `operations`
  Contrast_parameters contrast;
  Region_grow_parameters grow;          ///< seeds, alpha, range
  bool automatic = false;               ///< auto_seed replaces the seeds and the range at the grow step
  Auto_seed_parameters auto_seed;
  /// eq. 3 interval; when unset and a grow ran before, the grow's [min I_min, I_max]; else [0.5, 1]
  std::optional<Binarize_parameters> binarize;
  Statistical_filter_parameters filter;
  std::vector<Paint_shape> paint;       ///< shapes; "paint" is put before "grow" if absent from `operations`
  /// Beyond the paper: after the last operation keep only the 6-connected components of the labels
  /// that hold a grow seed (a grown region is connected, but the statistical filter's step 2 can
  /// split pieces off it and step 3 can add isolated ones). Only when a grow ran on the same grid.
  bool keep_seed_components = true;
};

struct Segment_result {
  image::Label_image labels;            ///< 0/1
  std::optional<Region_grow_result> grow; ///< region-growing report (without its region image)
  std::optional<Auto_seed_result> automatic;
  Statistical_filter_statistics filter;
  std::size_t painted = 0;
  std::size_t dropped = 0;              ///< voxels removed by keep_seed_components
  std::vector<std::string> log;         ///< one line per operation, what it did
};

/// \brief Runs the operations on a gray image (real values). The last operation must leave a label
/// image (binarize, filter or paint after binarize); a gray result is binarized with the default rule.
/// \throw Invalid_input for an operation that needs a label image before one exists (filter),
/// a grow without seeds and not automatic, and whatever the operators throw.
Segment_result run_segmentation(const image::Any_image& image, const Segment_parameters& parameters,
                                Logger& logger = null_logger());

/// \brief Keeps the 6-connected components of `labels` (nonzero = in) that hold one of `voxels`;
/// a voxel that is 0 takes the components of its nonzero 26-neighbours instead. Everything else
/// becomes 0. Returns the number of voxels removed. \throw Invalid_input for a voxel outside the image.
std::size_t keep_components_containing(image::Label_image& labels, const std::vector<image::Index3>& voxels);

/// \brief Dice coefficient 2 |A and B| / (|A| + |B|) of two label images on the same grid (nonzero =
/// in); 1 for two empty images. \throw Invalid_input if the dimensions differ.
double dice(const image::Label_image& a, const image::Label_image& b);

} // namespace cgal_vasc::segment

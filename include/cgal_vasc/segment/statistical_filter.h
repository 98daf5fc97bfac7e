/// \file statistical_filter.h
/// \brief The three-step statistical filter of Cebral & Loehner 2001, section 2 (Fig. 3).
///
/// On a binary image (nonzero = white = vessel), with 6-neighbours (outside the image = black):
///  1. black voxels with more than 3 white neighbours become white (fills pits and holes);
///  2. white voxels with fewer than 3 white neighbours become black (removes spikes, isolated voxels);
///  3. black neighbours of a white voxel become white if they are also neighbours of another white
///     voxel, i.e. black voxels with at least 2 white neighbours become white (closes cracks).
/// The paper does not say whether a step sees its own changes; we apply each step to the whole
/// image at once (the counts are taken before the step), in the order 1, 2, 3, so the result does
/// not depend on the voxel order. `iterations` repeats the three steps.
#pragma once

#include <cgal_vasc/image/image.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace cgal_vasc::segment {

struct Statistical_filter_parameters {
  int fill_more_than = 3;    ///< step 1: black -> white when white neighbours > this (paper: 3)
  int remove_fewer_than = 3; ///< step 2: white -> black when white neighbours < this (paper: 3)
  int bridge_at_least = 2;   ///< step 3: black -> white when white neighbours >= this (paper: "another", 2)
  bool step1 = true, step2 = true, step3 = true; ///< which steps run
  int iterations = 1;        ///< repetitions of steps 1-3
};

struct Statistical_filter_statistics {
  std::size_t filled = 0;  ///< voxels turned white by step 1
  std::size_t removed = 0; ///< voxels turned black by step 2
  std::size_t bridged = 0; ///< voxels turned white by step 3
};

/// \brief Applies the filter in place; the output is 0/1. `workspace` (optional) holds the
/// neighbour counts between calls, so that repeated calls do not allocate. \throw Invalid_input for thresholds
/// outside 0..7 or iterations < 0.
Statistical_filter_statistics statistical_filter(image::Label_image& labels,
                                                 const Statistical_filter_parameters& parameters = {},
                                                 std::vector<std::uint8_t>* workspace = nullptr);

/// \brief Number of white 6-neighbours of each voxel (0..6), outside = black.
image::Label_image count_white_neighbours(const image::Label_image& labels);

} // namespace cgal_vasc::segment

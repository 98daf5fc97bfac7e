/// \file region_grow.h
/// \brief Seeded 6-connected region growing (Cebral & Loehner 2001, section 2, Fig. 2).
///
/// From each seed x0 the region grows over 6-neighbours whose intensity lies in
/// R_I = [I_min, I_max], with the paper's rule I_min = alpha I(x0) (alpha = 0.9) and I_max = 1.0,
/// unless i_min / i_max are given. With several seeds (the paper's Fig. 6: two eyes) each seed
/// grows with its own range and the result is the union; a seed already inside an earlier region
/// adds nothing. Since all ranges are [a, I_max], regions of different seeds are nested or
/// disjoint, so the order of the seeds does not matter.
/// The result holds the region (0/1) and I2 = I1 inside the region, 0 outside.
/// Implemented as a scan-line flood fill (runs along i, one byte per voxel for the visited mask).
#pragma once

#include <cgal_vasc/image/image.h>

#include <optional>
#include <string>
#include <vector>

namespace cgal_vasc::segment {

/// \brief A seed point: a voxel index (rounded to the nearest integer) or a world position (mm,
/// taken at the nearest voxel centre).
struct Seed {
  enum class Units { voxels, mm };
  image::Vec3 position{0, 0, 0};
  Units units = Units::voxels;
  std::optional<double> i_min; ///< this seed's own I_min (overrides the parameters' i_min and alpha rule)
  std::optional<int> opening;  ///< this seed's own opening (voxels), overrides Region_grow_parameters::opening
};

struct Region_grow_parameters {
  std::vector<Seed> seeds;       ///< at least one (section 2: "selected interactively")
  double alpha = 0.9;            ///< I_min = alpha I(x0) (section 2: "alpha is usually 0.9")
  std::optional<double> i_min;   ///< overrides alpha I(x0) for every seed (image units)
  double i_max = 1.0;            ///< upper end of R_I (section 2: 1.0 for normalised bright vessels)
  /// Beyond the paper: leak stopping by opening by reconstruction, in voxels (0 = the paper's plain
  /// growing). The in-range mask is eroded `opening` times (6-neighbourhood), the region is grown
  /// in the eroded mask, then dilated back `opening` times inside the in-range mask. Bridges
  /// thinner than about 2 opening + 1 voxels (partial-volume contacts between neighbouring vessels)
  /// no longer connect; vessels thinner than that are lost, as is detail finer than the opening.
  int opening = 0;
};

struct Seed_report {
  image::Index3 voxel;   ///< the seed's voxel
  double value = 0;      ///< I(x0)
  double i_min = 0;      ///< the range it grew with
  double i_max = 0;
  std::size_t voxels = 0; ///< voxels this seed added (0 if it lay in an earlier seed's region)
};

struct Region_grow_result {
  image::Label_image region;     ///< 1 inside the grown region, 0 elsewhere
  std::vector<Seed_report> seeds;
  std::size_t voxels = 0;        ///< region size
  double min_i_min = 0;          ///< smallest I_min over the seeds (the interval eq. 3 should use)
  double i_max = 0;
};

/// \brief Voxel of a seed. \throw Invalid_input if it lies outside the image (the message gives the
/// seed, its voxel and the image's dimensions).
image::Index3 seed_voxel(const image::Image_geometry& g, const Seed& seed, std::size_t number = 0);

/// \brief Grows the region. \throw Invalid_input when there is no seed, a seed is outside the
/// image, a seed's own value is outside its range [I_min, I_max] (or not positive with the alpha
/// rule: I_min would be <= 0 and the whole image would be taken), the parameters are not finite,
/// or (with an opening) no voxel of the eroded mask lies within `opening` voxels of a seed.
Region_grow_result region_grow(const image::Image_f& image, const Region_grow_parameters& parameters);
/// \brief The same into `result` (its region's storage is reused when the dimensions match).
void region_grow(const image::Image_f& image, const Region_grow_parameters& parameters, Region_grow_result& result);

/// \brief I2 of section 2: the image inside the region, 0 outside.
image::Image_f masked(const image::Image_f& image, const image::Label_image& region);

/// \brief Grows a region from linear voxel indices over voxels with lo <= I <= hi into `visited`
/// (nonzero = already taken; those are never entered). Returns the number of voxels added. The
/// building block of region_grow (no checks).
std::size_t flood_fill_range(const image::Image_f& image, const std::vector<std::size_t>& starts, float lo, float hi,
                             image::Label_image& visited);

} // namespace cgal_vasc::segment

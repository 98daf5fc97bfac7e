/// \file paint.h
/// \brief Scriptable voxel painting (Cebral & Loehner 2001, section 2: remove details, cut branches,
/// add an aneurysm, stenosis or bypass), from a text file instead of a mouse.
///
/// Paint file: one shape per line, `#` starts a comment, blank lines are ignored:
///
///     box      VALUE UNITS  x0 y0 z0   x1 y1 z1        (two opposite corners)
///     sphere   VALUE UNITS  cx cy cz   r
///     cylinder VALUE UNITS  x0 y0 z0   x1 y1 z1   r    (axis end points, flat ends)
///
/// VALUE is the label painted (0 or 1 for a binary image; on a gray image the value itself, so 0
/// cuts and 1 is "brightest" after normalisation). UNITS is `mm` (world coordinates, LPS) or
/// `voxels` (continuous voxel indices, file order; lengths in voxels of index space). A voxel is
/// painted when its centre is inside the shape. Lines are applied in file order.
#pragma once

#include <cgal_vasc/image/image.h>

#include <filesystem>
#include <string>
#include <vector>

namespace cgal_vasc::segment {

struct Paint_shape {
  enum class Kind { box, sphere, cylinder };
  enum class Units { voxels, mm };
  Kind kind = Kind::box;
  Units units = Units::mm;
  double value = 0;            ///< value written into the voxels
  image::Vec3 a{0, 0, 0};      ///< box corner / sphere centre / cylinder axis start
  image::Vec3 b{0, 0, 0};      ///< box opposite corner / cylinder axis end (unused for spheres)
  double radius = 0;           ///< sphere / cylinder radius (mm or voxels, as `units`)
  int line = 0;                ///< line in the paint file (for messages), 0 if built in code
};

/// \brief Parses a paint script. \throw Format_error naming `source` and the line for an unknown
/// shape, a missing or extra number, a bad unit, a negative radius or a value outside 0..255.
std::vector<Paint_shape> parse_paint_script(const std::string& text, const std::string& source);
/// \brief Reads and parses a paint file. \throw Io_error if it cannot be read; Format_error as above.
std::vector<Paint_shape> read_paint_file(const std::filesystem::path& path);

/// \brief Paints the shapes into a label image; returns how many voxels changed value.
/// \throw Invalid_input if a value does not fit in 0..255.
std::size_t paint(image::Label_image& labels, const std::vector<Paint_shape>& shapes);
/// \brief Paints the shapes into a gray image (the value itself); returns how many voxels changed.
std::size_t paint(image::Image_f& image, const std::vector<Paint_shape>& shapes);

} // namespace cgal_vasc::segment

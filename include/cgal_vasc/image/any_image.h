/// \file any_image.h
/// \brief An image whose voxel type is known only at run time (what a reader returns).
#pragma once

#include <cgal_vasc/image/image.h>

#include <string>
#include <variant>

namespace cgal_vasc::image {

/// \brief The voxel types the readers and writers support.
enum class Voxel_type { u8, i8, u16, i16, u32, i32, f32, f64 };

/// \brief Name of a voxel type as used in messages and `vasc info` ("uint8", "float32", ...).
const char* voxel_type_name(Voxel_type t);

/// \brief The stored values of an image, in their stored type, plus the rescale that maps them to
/// real values (NIfTI scl_slope/scl_inter; identity for other formats): real = slope * stored + intercept.
struct Any_image {
  using Variant = std::variant<Image<std::uint8_t>, Image<std::int8_t>, Image<std::uint16_t>, Image<std::int16_t>,
                               Image<std::uint32_t>, Image<std::int32_t>, Image<float>, Image<double>>;
  Variant stored;
  double slope = 1.0;
  double intercept = 0.0;

  Voxel_type voxel_type() const { return static_cast<Voxel_type>(stored.index()); }
  const Image_geometry& geometry() const {
    return std::visit([](const auto& im) -> const Image_geometry& { return im.geometry(); }, stored);
  }
  bool has_rescale() const { return slope != 1.0 || intercept != 0.0; }
};

/// \brief Real values (rescale applied) as float32.
Image<float> to_float(const Any_image& image);

/// \brief Stored values converted to uint8 labels; throws Invalid_input if a value is not an
/// integer in [0, 255] (so that a gray image is never silently taken for a label image).
Label_image to_labels(const Any_image& image, const std::string& what);

} // namespace cgal_vasc::image

#include <cgal_vasc/image/any_image.h>

#include <cmath>

namespace cgal_vasc::image {

const char* voxel_type_name(Voxel_type t) {
  switch (t) {
  case Voxel_type::u8: return "uint8";
  case Voxel_type::i8: return "int8";
  case Voxel_type::u16: return "uint16";
  case Voxel_type::i16: return "int16";
  case Voxel_type::u32: return "uint32";
  case Voxel_type::i32: return "int32";
  case Voxel_type::f32: return "float32";
  case Voxel_type::f64: return "float64";
  }
  return "unknown";
}

Image<float> to_float(const Any_image& any) {
  return std::visit(
      [&](const auto& im) {
        Image<float> out(im.geometry());
        const std::size_t n = im.size();
        const double a = any.slope, b = any.intercept;
        if (any.has_rescale()) {
          for (std::size_t v = 0; v < n; ++v)
            out[v] = static_cast<float>(a * static_cast<double>(im[v]) + b);
        } else {
          for (std::size_t v = 0; v < n; ++v)
            out[v] = static_cast<float>(im[v]);
        }
        return out;
      },
      any.stored);
}

Label_image to_labels(const Any_image& any, const std::string& what) {
  return std::visit(
      [&](const auto& im) {
        Label_image out(im.geometry());
        const std::size_t n = im.size();
        for (std::size_t v = 0; v < n; ++v) {
          const double x = any.slope * static_cast<double>(im[v]) + any.intercept;
          if (!(x >= 0.0 && x <= 255.0) || x != std::floor(x))
            throw Invalid_input(what + ": voxel " + std::to_string(v) + " has value " + std::to_string(x) +
                                ", not a label in 0..255");
          out[v] = static_cast<std::uint8_t>(x);
        }
        return out;
      },
      any.stored);
}

} // namespace cgal_vasc::image

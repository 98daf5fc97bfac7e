// Image I/O: format dispatch and the helpers the format readers and writers share.
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/io/internal/image_formats.h>

#include <cgal_vasc/core/atomic_file.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <ostream>
#include <string_view>
#include <type_traits>

namespace cgal_vasc::io {

namespace internal {

std::size_t voxel_size(Voxel_type t) {
  switch (t) {
  case Voxel_type::u8:
  case Voxel_type::i8: return 1;
  case Voxel_type::u16:
  case Voxel_type::i16: return 2;
  case Voxel_type::u32:
  case Voxel_type::i32:
  case Voxel_type::f32: return 4;
  case Voxel_type::f64: return 8;
  }
  return 0;
}

bool is_float_type(Voxel_type t) { return t == Voxel_type::f32 || t == Voxel_type::f64; }

Image_geometry checked_geometry(const std::array<std::int64_t, 3>& dims, const Vec3& spacing, const Vec3& origin,
                                const Mat3& direction, const std::string& what) {
  std::uint64_t n = 1;
  for (int a = 0; a < 3; ++a)
    if (dims[a] < 1)
      throw Format_error(what + ": dimension " + std::to_string(a) + " is " + std::to_string(dims[a]) +
                         " (must be at least 1)");
  for (int a = 0; a < 3; ++a) {
    const auto d = static_cast<std::uint64_t>(dims[a]);
    if (d > image::max_voxel_count || n > image::max_voxel_count / d)
      throw Resource_error(what + ": dimensions " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
                           std::to_string(dims[2]) + " exceed the limit of " +
                           std::to_string(image::max_voxel_count) + " voxels; refused before allocating");
    n *= d;
  }
  for (int a = 0; a < 3; ++a) {
    if (!(spacing[a] > 0.0) || !std::isfinite(spacing[a]))
      throw Format_error(what + ": spacing along axis " + std::to_string(a) + " is " + format_number(spacing[a]) +
                         " (must be positive and finite)");
    if (!std::isfinite(origin[a]))
      throw Format_error(what + ": origin is not finite");
  }
  for (double d : direction)
    if (!std::isfinite(d))
      throw Format_error(what + ": direction matrix is not finite");
  // A singular direction matrix makes index <-> world meaningless.
  const Mat3& m = direction;
  const double det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
                     m[2] * (m[3] * m[7] - m[4] * m[6]);
  if (!(std::abs(det) > 1e-12))
    throw Format_error(what + ": direction matrix is singular");
  Image_geometry g;
  for (int a = 0; a < 3; ++a)
    g.dims[a] = static_cast<std::size_t>(dims[a]);
  g.spacing = spacing;
  g.origin = origin;
  g.direction = direction;
  return g;
}

std::uint64_t data_bytes(const Image_geometry& g, Voxel_type t) {
  return std::uint64_t(g.voxel_count()) * voxel_size(t);
}

namespace {
template <std::size_t I = 0>
Any_image allocate_index(std::size_t index, const Image_geometry& g) {
  if constexpr (I < std::variant_size_v<Any_image::Variant>) {
    if (index == I) {
      using Im = std::variant_alternative_t<I, Any_image::Variant>;
      return Any_image{Any_image::Variant(std::in_place_index<I>, Im(g))};
    }
    return allocate_index<I + 1>(index, g);
  } else {
    throw Invalid_input("allocate_image: bad voxel type");
  }
}
} // namespace

namespace {
/// Bytes of memory the system can give now: MemAvailable + SwapFree of /proc/meminfo, capped by the
/// environment variable CGAL_VASC_MEMORY_LIMIT (bytes) when set; 0 when unknown (no check).
std::uint64_t available_memory_bytes() {
  std::uint64_t available = 0;
  if (FILE* f = std::fopen("/proc/meminfo", "r")) {
    char line[256];
    while (std::fgets(line, sizeof line, f)) {
      unsigned long long kb = 0;
      if (std::sscanf(line, "MemAvailable: %llu kB", &kb) == 1 || std::sscanf(line, "SwapFree: %llu kB", &kb) == 1)
        available += std::uint64_t(kb) * 1024;
    }
    std::fclose(f);
  }
  if (const char* env = std::getenv("CGAL_VASC_MEMORY_LIMIT")) {
    const std::uint64_t limit = std::strtoull(env, nullptr, 10);
    if (limit > 0 && (available == 0 || limit < available))
      available = limit;
  }
  return available;
}
} // namespace

Any_image allocate_image(Voxel_type t, const Image_geometry& g) {
  // Refuse up front what cannot fit, with the number needed, instead of being killed mid-read.
  const std::uint64_t need = data_bytes(g, t);
  const std::uint64_t available = available_memory_bytes();
  if (available > 0 && need > available)
    throw Resource_error("an image of " + std::to_string(g.dims[0]) + "x" + std::to_string(g.dims[1]) + "x" +
                         std::to_string(g.dims[2]) + " voxels of " + std::to_string(voxel_size(t)) +
                         " bytes needs " + std::to_string(need) + " bytes, more than the " +
                         std::to_string(available) + " bytes of memory available; refused before allocating");
  return allocate_index(static_cast<std::size_t>(t), g);
}

void* voxel_data(Any_image& image) {
  return std::visit([](auto& im) -> void* { return im.data(); }, image.stored);
}
const void* voxel_data(const Any_image& image) {
  return std::visit([](const auto& im) -> const void* { return im.data(); }, image.stored);
}

Any_image image_from_bytes(Voxel_type t, const Image_geometry& g, std::string_view bytes, Endian order) {
  const std::uint64_t need = data_bytes(g, t);
  if (bytes.size() < need)
    throw Format_error("image_from_bytes: " + std::to_string(bytes.size()) + " bytes for " + std::to_string(need));
  Any_image im = allocate_image(t, g);
  if (need > 0)
    std::memcpy(voxel_data(im), bytes.data(), static_cast<std::size_t>(need));
  to_native_in_place(voxel_data(im), g.voxel_count(), voxel_size(t), order);
  return im;
}

Any_image without_rescale(const Any_image& image) {
  if (!image.has_rescale())
    return image;
  return Any_image{Any_image::Variant(image::to_float(image))};
}

bool is_identity(const Mat3& m) {
  return m[0] == 1 && m[1] == 0 && m[2] == 0 && m[3] == 0 && m[4] == 1 && m[5] == 0 && m[6] == 0 && m[7] == 0 &&
         m[8] == 1;
}

std::string format_number(double v) {
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, r.ptr);
}
std::string format_number(float v) {
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, r.ptr);
}

std::string_view trim(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; };
  while (!s.empty() && blank(s.front()))
    s.remove_prefix(1);
  while (!s.empty() && blank(s.back()))
    s.remove_suffix(1);
  return s;
}

std::string lower(std::string_view s) {
  std::string r(s);
  std::transform(r.begin(), r.end(), r.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return r;
}

std::vector<std::string_view> split_blanks(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; };
  while (i < s.size()) {
    while (i < s.size() && blank(s[i]))
      ++i;
    const std::size_t b = i;
    while (i < s.size() && !blank(s[i]))
      ++i;
    if (i > b)
      out.push_back(s.substr(b, i - b));
  }
  return out;
}

double parse_double(std::string_view text, const std::string& what, const std::string& field) {
  text = trim(text);
  if (!text.empty() && text.front() == '+')
    text.remove_prefix(1);
  double v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size())
    throw Format_error(what + ": " + field + " '" + std::string(text.substr(0, 40)) + "' is not a number");
  return v;
}

std::int64_t parse_int(std::string_view text, const std::string& what, const std::string& field) {
  text = trim(text);
  if (!text.empty() && text.front() == '+')
    text.remove_prefix(1);
  std::int64_t v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec == std::errc::result_out_of_range)
    throw Resource_error(what + ": " + field + " '" + std::string(text.substr(0, 40)) + "' is absurdly large");
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size())
    throw Format_error(what + ": " + field + " '" + std::string(text.substr(0, 40)) + "' is not an integer");
  return v;
}

namespace {

template <class T>
void parse_ascii_typed(std::string_view text, std::size_t& pos, std::size_t count, T* out, const std::string& what) {
  const char* p = text.data() + pos;
  const char* end = text.data() + text.size();
  for (std::size_t n = 0; n < count; ++n) {
    while (p < end && (*p == ' ' || *p == '\n' || *p == '\r' || *p == '\t' || *p == '\f' || *p == '\v'))
      ++p;
    if (p == end)
      throw Format_error(what + ": truncated: ASCII data ends after " + std::to_string(n) + " of " +
                         std::to_string(count) + " values");
    if (*p == '+')
      ++p;
    double v = 0;
    auto r = std::from_chars(p, end, v);
    if (r.ec == std::errc::result_out_of_range) {
      // from_chars reports overflow/underflow: take the IEEE value strtod would give.
      v = std::strtod(std::string(p, std::min<std::size_t>(64, std::size_t(end - p))).c_str(), nullptr);
    } else if (r.ec != std::errc()) {
      const char* q = p;
      while (q < end && !std::isspace(static_cast<unsigned char>(*q)) && q - p < 20)
        ++q;
      throw Format_error(what + ": ASCII value " + std::to_string(n) + " '" + std::string(p, q) +
                         "' is not a number");
    }
    if constexpr (std::is_integral_v<T>) {
      if (!(v == std::floor(v)) || v < double(std::numeric_limits<T>::lowest()) ||
          v > double(std::numeric_limits<T>::max()))
        throw Format_error(what + ": ASCII value " + std::to_string(n) + " (" + format_number(v) +
                           ") does not fit the voxel type");
    }
    out[n] = static_cast<T>(v);
    p = r.ec == std::errc::result_out_of_range ? std::find_if(p, end, [](char c) { return std::isspace(static_cast<unsigned char>(c)); }) : r.ptr;
  }
  pos = static_cast<std::size_t>(p - text.data());
}

template <class T>
void append_ascii_typed(std::string& out, const T* data, std::size_t count, int per_line) {
  char buffer[64];
  for (std::size_t n = 0; n < count; ++n) {
    std::to_chars_result r;
    if constexpr (std::is_integral_v<T>)
      r = std::to_chars(buffer, buffer + sizeof buffer, static_cast<std::int64_t>(data[n]));
    else
      r = std::to_chars(buffer, buffer + sizeof buffer, data[n]);
    out.append(buffer, r.ptr);
    out.push_back((n + 1) % std::size_t(per_line) == 0 || n + 1 == count ? '\n' : ' ');
  }
}

template <class F>
void dispatch_type(Voxel_type t, F&& f) {
  switch (t) {
  case Voxel_type::u8: f(std::uint8_t{}); return;
  case Voxel_type::i8: f(std::int8_t{}); return;
  case Voxel_type::u16: f(std::uint16_t{}); return;
  case Voxel_type::i16: f(std::int16_t{}); return;
  case Voxel_type::u32: f(std::uint32_t{}); return;
  case Voxel_type::i32: f(std::int32_t{}); return;
  case Voxel_type::f32: f(float{}); return;
  case Voxel_type::f64: f(double{}); return;
  }
}

} // namespace

void parse_ascii_values(std::string_view text, std::size_t& pos, std::size_t count, Voxel_type t, void* out,
                        const std::string& what) {
  dispatch_type(t, [&](auto tag) {
    using T = decltype(tag);
    parse_ascii_typed(text, pos, count, static_cast<T*>(out), what);
  });
}

void append_ascii_values(std::string& out, const void* data, std::size_t count, Voxel_type t, int per_line) {
  dispatch_type(t, [&](auto tag) {
    using T = decltype(tag);
    append_ascii_typed(out, static_cast<const T*>(data), count, per_line);
  });
}

void write_bytes(std::ostream& out, const void* data, std::size_t count, std::size_t element_size, Endian order) {
  const char* p = static_cast<const char*>(data);
  const std::size_t total = count * element_size;
  if (order == native_endian || element_size == 1) {
    out.write(p, static_cast<std::streamsize>(total));
    return;
  }
  constexpr std::size_t chunk_elements = 1 << 16;
  std::string buffer;
  for (std::size_t done = 0; done < count; done += chunk_elements) {
    const std::size_t n = std::min(chunk_elements, count - done);
    buffer.assign(p + done * element_size, n * element_size);
    byte_swap_in_place(buffer.data(), n, element_size);
    out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  }
}

} // namespace internal

namespace {

enum class Format { nifti, metaimage, inrimage, vtk_legacy, vti, unknown };

Format format_of(const std::filesystem::path& path) {
  const std::string ext = full_extension(path);
  if (ext == ".nii" || ext == ".nii.gz")
    return Format::nifti;
  if (ext == ".mha" || ext == ".mhd")
    return Format::metaimage;
  if (ext == ".inr" || ext == ".inr.gz")
    return Format::inrimage;
  if (ext == ".vtk")
    return Format::vtk_legacy;
  if (ext == ".vti")
    return Format::vti;
  return Format::unknown;
}

[[noreturn]] void unknown_format(const std::filesystem::path& path) {
  throw Format_error("'" + path.string() + "': unknown image format '" + full_extension(path) +
                     "' (known: .nii, .nii.gz, .mha, .mhd, .inr, .inr.gz, .vtk, .vti)");
}

template <class T>
void count_non_finite(const image::Image<T>& im, Non_finite_voxels& r) {
  if constexpr (std::is_floating_point_v<T>) {
    const T* p = im.data();
    const std::size_t n = im.size();
    // Fast pass: x - x is 0 for finite x and NaN otherwise; sum stays 0 iff all are finite.
    constexpr std::size_t block = 4096;
    for (std::size_t b = 0; b < n; b += block) {
      const std::size_t e = std::min(n, b + block);
      T s = 0;
      for (std::size_t v = b; v < e; ++v)
        s += p[v] - p[v];
      if (s == T(0))
        continue;
      for (std::size_t v = b; v < e; ++v)
        if (!std::isfinite(p[v])) {
          if (r.count == 0)
            r.first = v;
          ++r.count;
        }
    }
  } else {
    (void)im;
    (void)r;
  }
}

} // namespace

std::string image_format_name(const std::filesystem::path& path) {
  switch (format_of(path)) {
  case Format::nifti: return "NIfTI-1";
  case Format::metaimage: return "MetaImage";
  case Format::inrimage: return "INRIMAGE-4";
  case Format::vtk_legacy: return "VTK legacy";
  case Format::vti: return "VTK XML ImageData";
  case Format::unknown: break;
  }
  unknown_format(path);
}

bool is_image_file_name(const std::filesystem::path& path) { return format_of(path) != Format::unknown; }

Non_finite_voxels find_non_finite(const image::Any_image& image) {
  Non_finite_voxels r;
  std::visit([&](const auto& im) { count_non_finite(im, r); }, image.stored);
  return r;
}

void check_finite(const image::Any_image& image, const std::string& what) {
  const Non_finite_voxels r = find_non_finite(image);
  if (r.count == 0)
    return;
  const auto p = image.geometry().index_of(r.first);
  throw Format_error(what + ": " + std::to_string(r.count) + " voxel" + (r.count == 1 ? " is" : "s are") +
                     " NaN or infinite, the first at (" + std::to_string(p.i) + ", " + std::to_string(p.j) + ", " +
                     std::to_string(p.k) + ")");
}

image::Any_image read_image(const std::filesystem::path& path, const Image_read_options& options) {
  image::Any_image im;
  try {
    switch (format_of(path)) {
    case Format::nifti: im = internal::read_nifti(path); break;
    case Format::metaimage: im = internal::read_metaimage(path); break;
    case Format::inrimage: im = internal::read_inrimage(path); break;
    case Format::vtk_legacy: im = internal::read_vtk_legacy(path); break;
    case Format::vti: im = internal::read_vti(path); break;
    case Format::unknown: unknown_format(path);
    }
  } catch (const Resource_error& e) {
    const std::string name = "'" + path.string() + "'";
    if (std::string_view(e.what()).substr(0, name.size()) == name)
      throw;
    throw Resource_error(name + ": " + e.what()); // allocate_image does not know the file
  }
  if (!options.allow_non_finite)
    check_finite(im, "'" + path.string() + "'");
  return im;
}

image::Any_image read_image(const std::filesystem::path& path) { return read_image(path, Image_read_options{}); }

void write_image(const std::filesystem::path& path, const image::Any_image& image, const Image_write_options& options) {
  const auto& g = image.geometry();
  if (g.empty())
    throw Invalid_input("'" + path.string() + "': cannot write an empty image");
  switch (format_of(path)) {
  case Format::nifti: internal::write_nifti(path, image, options); return;
  case Format::metaimage: internal::write_metaimage(path, image, options); return;
  case Format::inrimage: internal::write_inrimage(path, image, options); return;
  case Format::vtk_legacy: internal::write_vtk_legacy(path, image, options); return;
  case Format::vti: internal::write_vti(path, image, options); return;
  case Format::unknown: break;
  }
  throw Invalid_input("'" + path.string() + "': unknown image format '" + full_extension(path) +
                      "' (known: .nii, .nii.gz, .mha, .mhd, .inr, .inr.gz, .vtk, .vti)");
}

void write_image(const std::filesystem::path& path, const image::Any_image& image) {
  write_image(path, image, Image_write_options{});
}

} // namespace cgal_vasc::io

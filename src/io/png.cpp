// PNG encoder/decoder (8-bit gray, RGB, RGBA; non-interlaced). PNG specification, ISO/IEC 15948.
#include <cgal_vasc/io/png.h>

#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/io/byte_order.h>
#include <cgal_vasc/io/compression.h>

#include <cstdlib>
#include <cstring>

namespace cgal_vasc::io {

namespace {

constexpr char signature[] = "\x89PNG\r\n\x1a\n";

void append_chunk(std::string& out, const char type[4], std::string_view data) {
  append_value(out, static_cast<std::uint32_t>(data.size()), Endian::big);
  std::string body(type, 4);
  body.append(data);
  out.append(body);
  append_value(out, crc32(body), Endian::big);
}

inline int paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc)
    return a;
  return pb <= pc ? b : c;
}

int color_type_of(int channels) { return channels == 1 ? 0 : (channels == 3 ? 2 : 6); }

} // namespace

std::string encode_png(const std::uint8_t* pixels, int width, int height, int channels, int level) {
  if (width < 1 || height < 1 || width > (1 << 24) || height > (1 << 24))
    throw Invalid_input("encode_png: picture size " + std::to_string(width) + "x" + std::to_string(height) +
                        " is not in 1..16777216");
  if (channels != 1 && channels != 3 && channels != 4)
    throw Invalid_input("encode_png: " + std::to_string(channels) + " channels (1 gray, 3 RGB or 4 RGBA)");
  const std::size_t stride = std::size_t(width) * std::size_t(channels);
  const std::size_t bpp = std::size_t(channels);
  std::string raw;
  raw.reserve((stride + 1) * std::size_t(height));
  std::vector<std::uint8_t> zero(stride, 0), candidate(stride), best(stride);
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* row = pixels + std::size_t(y) * stride;
    const std::uint8_t* up = y > 0 ? row - stride : zero.data();
    long best_score = -1;
    int best_filter = 0;
    for (int filter = 0; filter < 5; ++filter) {
      long score = 0;
      for (std::size_t x = 0; x < stride; ++x) {
        const int a = x >= bpp ? row[x - bpp] : 0, b = up[x], c = x >= bpp ? up[x - bpp] : 0;
        int predictor = 0;
        switch (filter) {
        case 1: predictor = a; break;
        case 2: predictor = b; break;
        case 3: predictor = (a + b) / 2; break;
        case 4: predictor = paeth(a, b, c); break;
        default: break;
        }
        const auto v = static_cast<std::uint8_t>(row[x] - predictor);
        candidate[x] = v;
        score += v < 128 ? v : 256 - v;
      }
      if (best_score < 0 || score < best_score) {
        best_score = score;
        best_filter = filter;
        best.swap(candidate);
      }
    }
    raw.push_back(static_cast<char>(best_filter));
    raw.append(reinterpret_cast<const char*>(best.data()), stride);
  }
  std::string out(signature, 8);
  std::string ihdr;
  append_value(ihdr, static_cast<std::uint32_t>(width), Endian::big);
  append_value(ihdr, static_cast<std::uint32_t>(height), Endian::big);
  ihdr.push_back(8);                                          // bit depth
  ihdr.push_back(static_cast<char>(color_type_of(channels))); // colour type
  ihdr.append(3, '\0');                                       // deflate, adaptive filtering, no interlace
  append_chunk(out, "IHDR", ihdr);
  append_chunk(out, "IDAT", zlib_compress(raw, level));
  append_chunk(out, "IEND", "");
  return out;
}

std::string encode_png(const Picture& p, int level) {
  if (p.pixels.size() != std::size_t(p.width) * std::size_t(p.height) * std::size_t(p.channels) || p.width < 1 ||
      p.height < 1)
    throw Invalid_input("encode_png: the pixel buffer does not match " + std::to_string(p.width) + "x" +
                        std::to_string(p.height) + "x" + std::to_string(p.channels));
  return encode_png(p.pixels.data(), p.width, p.height, p.channels, level);
}

void write_png(const std::filesystem::path& path, const Picture& picture) {
  const std::string bytes = encode_png(picture);
  Atomic_output_file out(path);
  out.stream().write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.commit();
}

Picture decode_png(std::string_view bytes, const std::string& what) {
  if (bytes.size() < 8 || bytes.substr(0, 8) != std::string_view(signature, 8))
    throw Format_error(what + ": not a PNG file (wrong signature)");
  std::size_t pos = 8;
  int width = 0, height = 0, channels = 0;
  std::string idat;
  bool seen_header = false, seen_end = false;
  while (pos < bytes.size() && !seen_end) {
    const std::uint32_t length = read_be<std::uint32_t>(bytes, pos, what);
    if (length > bytes.size() || bytes.size() - pos < 12 + std::size_t(length))
      throw Format_error(what + ": truncated PNG chunk at byte " + std::to_string(pos));
    const std::string_view type = bytes.substr(pos + 4, 4);
    const std::string_view data = bytes.substr(pos + 8, length);
    const std::uint32_t crc = read_be<std::uint32_t>(bytes, pos + 8 + length, what);
    if (crc != crc32(bytes.substr(pos + 4, 4 + std::size_t(length))))
      throw Format_error(what + ": bad CRC in PNG chunk '" + std::string(type) + "'");
    if (type == "IHDR") {
      if (length != 13)
        throw Format_error(what + ": bad IHDR chunk");
      width = static_cast<int>(read_be<std::uint32_t>(data, 0, what));
      height = static_cast<int>(read_be<std::uint32_t>(data, 4, what));
      const int depth = static_cast<unsigned char>(data[8]), color = static_cast<unsigned char>(data[9]);
      const int interlace = static_cast<unsigned char>(data[12]);
      if (depth != 8 || interlace != 0 || (color != 0 && color != 2 && color != 6))
        throw Format_error(what + ": unsupported PNG (only 8-bit non-interlaced gray, RGB, RGBA)");
      if (width < 1 || height < 1 || width > (1 << 24) || height > (1 << 24) ||
          std::uint64_t(width) * std::uint64_t(height) > (std::uint64_t(1) << 30))
        throw Format_error(what + ": absurd PNG size " + std::to_string(width) + "x" + std::to_string(height));
      channels = color == 0 ? 1 : (color == 2 ? 3 : 4);
      seen_header = true;
    } else if (type == "IDAT") {
      idat.append(data);
    } else if (type == "IEND") {
      seen_end = true;
    }
    pos += 12 + std::size_t(length);
  }
  if (!seen_header)
    throw Format_error(what + ": PNG without IHDR");
  if (!seen_end)
    throw Format_error(what + ": truncated PNG (no IEND chunk)");
  const std::size_t stride = std::size_t(width) * std::size_t(channels);
  const std::string raw = zlib_decompress(idat, (stride + 1) * std::size_t(height), what);
  Picture p(width, height, channels);
  const std::size_t bpp = std::size_t(channels);
  for (int y = 0; y < height; ++y) {
    const auto* src = reinterpret_cast<const std::uint8_t*>(raw.data()) + std::size_t(y) * (stride + 1);
    const int filter = src[0];
    ++src;
    std::uint8_t* row = p.pixels.data() + std::size_t(y) * stride;
    const std::uint8_t* up = y > 0 ? row - stride : nullptr;
    for (std::size_t x = 0; x < stride; ++x) {
      const int a = x >= bpp ? row[x - bpp] : 0, b = up ? up[x] : 0, c = (up && x >= bpp) ? up[x - bpp] : 0;
      int predictor = 0;
      switch (filter) {
      case 0: break;
      case 1: predictor = a; break;
      case 2: predictor = b; break;
      case 3: predictor = (a + b) / 2; break;
      case 4: predictor = paeth(a, b, c); break;
      default: throw Format_error(what + ": bad PNG filter type " + std::to_string(filter));
      }
      row[x] = static_cast<std::uint8_t>(src[x] + predictor);
    }
  }
  return p;
}

} // namespace cgal_vasc::io

/// \file png.h
/// \brief A self-contained PNG encoder (and a decoder for the files it writes, used by the tests
/// and by tools that want to check a picture): 8-bit gray, RGB or RGBA, non-interlaced, zlib
/// via compression.h, CRC-32 per chunk. No libpng dependency.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace cgal_vasc::io {

/// \brief An 8-bit picture, rows top to bottom, `channels` interleaved bytes per pixel
/// (1 gray, 3 RGB, 4 RGBA).
struct Picture {
  int width = 0;
  int height = 0;
  int channels = 3;
  std::vector<std::uint8_t> pixels; ///< width * height * channels bytes

  Picture() = default;
  Picture(int w, int h, int c, std::uint8_t fill = 0)
      : width(w), height(h), channels(c), pixels(std::size_t(w) * std::size_t(h) * std::size_t(c), fill) {}
  std::uint8_t* at(int x, int y) { return pixels.data() + (std::size_t(y) * std::size_t(width) + std::size_t(x)) * std::size_t(channels); }
  const std::uint8_t* at(int x, int y) const {
    return pixels.data() + (std::size_t(y) * std::size_t(width) + std::size_t(x)) * std::size_t(channels);
  }
};

/// \brief PNG bytes of `pixels` (rows top to bottom, `channels` = 1, 3 or 4). Each row gets the
/// PNG filter (none, sub, up, average, Paeth) with the smallest sum of absolute values, as libpng
/// does; `level` is the zlib level.
/// \throw Invalid_input for a size outside 1..2^24 or a channel count other than 1, 3, 4, or a
/// pixel buffer of the wrong size.
std::string encode_png(const std::uint8_t* pixels, int width, int height, int channels, int level = 6);
std::string encode_png(const Picture& picture, int level = 6);

/// \brief Writes a PNG file atomically (temporary name, then rename).
void write_png(const std::filesystem::path& path, const Picture& picture);

/// \brief Decodes an 8-bit, non-interlaced gray/RGB/RGBA PNG (what encode_png writes).
/// \throw Format_error naming `what` for anything else (bad signature, bad CRC, other bit
/// depths, palettes, interlacing, truncated data).
Picture decode_png(std::string_view bytes, const std::string& what);

} // namespace cgal_vasc::io

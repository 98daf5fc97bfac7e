/// \file image_io.h
/// \brief Read and write 3D images; the format is chosen from the file name.
///
/// Formats (doc/io.md has the details and each format's coordinate convention):
/// - NIfTI-1 (.nii, .nii.gz): sform (preferred) or qform or pixdim; RAS world turned into LPS by
///   negating x and y; scl_slope/scl_inter kept as Any_image::slope/intercept; spatial units
///   (m, mm, um) converted to mm.
/// - MetaImage (.mha, .mhd + separate raw file): TransformMatrix (column i = direction of axis i),
///   Offset, ElementSpacing, zlib CompressedData, either byte order. World is LPS as ITK reads it.
/// - INRIMAGE-4 (.inr, .inr.gz): TYPE/PIXSIZE/CPU, VX/VY/VZ spacing, TX/TY/TZ origin; identity
///   direction (the format has none).
/// - VTK legacy STRUCTURED_POINTS (.vtk): BINARY (always big-endian) or ASCII; the first
///   one-component SCALARS (or FIELD) array of POINT_DATA; identity direction.
/// - VTK XML ImageData (.vti): ascii, inline base64, appended raw or base64 data, optional
///   vtkZLibDataCompressor, UInt32 or UInt64 block headers, several pieces, Direction (VTK >= 9).
///
/// Readers refuse malformed files with Format_error (the message names the file and the
/// problem), missing files with Io_error, and absurd dimensions with Resource_error before
/// allocating anything. NaN/Inf voxels are refused by read_image() after reading, unless
/// Image_read_options::allow_non_finite is set (see find_non_finite()).
#pragma once

#include <cgal_vasc/image/any_image.h>

#include <cstddef>
#include <filesystem>
#include <string>

namespace cgal_vasc::io {

/// \brief Options of read_image().
struct Image_read_options {
  /// Accept NaN/Inf voxels (float images). Default false: read_image() throws Format_error with
  /// their count and the index of the first one. `vasc info` sets it to report the count.
  bool allow_non_finite = false;
};

/// \brief Encoding of the voxel data in a .vti file.
enum class Vti_encoding { ascii, inline_base64, appended_raw, appended_base64 };

/// \brief Options of write_image(). Geometry is always written exactly (shortest round-trip
/// decimal representation) except in NIfTI, whose header holds float32 numbers.
struct Image_write_options {
  /// .mha, .mhd, .vti: zlib-compress the voxel data. (.nii/.inr: compressed iff the name ends in .gz.)
  bool compress = true;
  /// zlib level, 1 (fastest) .. 9 (smallest); 6 is zlib's default.
  int compression_level = 6;
  /// .vtk: write ASCII values instead of big-endian binary.
  bool vtk_ascii = false;
  /// .vti: how the voxel data is stored.
  Vti_encoding vti_encoding = Vti_encoding::appended_raw;
  /// .vti: 64-bit block headers (VTK >= 6.2) instead of 32-bit ones.
  bool vti_header_uint64 = true;
  /// .vti: uncompressed size (bytes) of a zlib block; VTK uses 32768, larger blocks are faster.
  std::size_t vti_block_size = std::size_t(1) << 20;
};

/// \brief Reads an image.
/// \throw Io_error if the file cannot be read; Format_error if it is malformed (the message
/// names the file and the problem); Resource_error for absurd dimensions, before allocating.
image::Any_image read_image(const std::filesystem::path& path);

/// \brief Reads an image with options (e.g. accepting NaN/Inf voxels).
image::Any_image read_image(const std::filesystem::path& path, const Image_read_options& options);

/// \brief Writes an image (atomically: temporary name, then rename).
///
/// Formats other than NIfTI cannot store a rescale: an image with slope/intercept is written
/// there as float32 real values (slope * stored + intercept). INRIMAGE and VTK legacy cannot
/// store a direction matrix: a non-identity direction is refused (use .mha, .nii or .vti).
/// \throw Io_error, or Invalid_input if the format cannot hold the image (unknown extension,
/// direction matrix in .inr/.vtk, empty image).
void write_image(const std::filesystem::path& path, const image::Any_image& image,
                 const Image_write_options& options);
void write_image(const std::filesystem::path& path, const image::Any_image& image);

/// \brief Convenience: writes a typed image.
template <class T>
void write_image(const std::filesystem::path& path, const image::Image<T>& image,
                 const Image_write_options& options = {}) {
  image::Any_image any{image::Any_image::Variant(image)};
  write_image(path, any, options);
}

/// \brief Name of the format chosen for a file name ("NIfTI-1", "MetaImage", "INRIMAGE-4",
/// "VTK legacy", "VTK XML ImageData").
/// \throw Format_error if the extension is not one of the image formats.
std::string image_format_name(const std::filesystem::path& path);

/// \brief True if the file name has one of the image extensions above.
bool is_image_file_name(const std::filesystem::path& path);

/// \brief NaN/Inf voxels of an image (always zero for integer voxel types).
struct Non_finite_voxels {
  std::size_t count = 0;       ///< number of NaN or infinite stored values
  std::size_t first = 0;       ///< linear index of the first one (valid if count > 0)
};
Non_finite_voxels find_non_finite(const image::Any_image& image);

/// \brief Throws Format_error "<what>: N voxels are NaN or infinite, the first at (i, j, k)"
/// if the image has any.
void check_finite(const image::Any_image& image, const std::string& what);

} // namespace cgal_vasc::io

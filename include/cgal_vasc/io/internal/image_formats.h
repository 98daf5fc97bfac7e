/// \file image_formats.h
/// \brief Internal: the per-format readers and writers behind io::read_image()/write_image(),
/// and the helpers they share (checked geometry, allocation, number formatting, text parsing).
#pragma once

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/image/any_image.h>
#include <cgal_vasc/io/byte_order.h>
#include <cgal_vasc/io/image_io.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace cgal_vasc::io::internal {

using image::Any_image;
using image::Image_geometry;
using image::Mat3;
using image::Vec3;
using image::Voxel_type;

/// Bytes per voxel of a voxel type.
std::size_t voxel_size(Voxel_type t);
bool is_float_type(Voxel_type t);

/// Builds a geometry from header numbers and checks it: every dimension at least 1
/// (Format_error), the voxel count below image::max_voxel_count without overflow
/// (Resource_error), spacing positive and finite, origin and direction finite (Format_error).
/// Nothing is allocated. `what` (the file name) starts every message.
Image_geometry checked_geometry(const std::array<std::int64_t, 3>& dims, const Vec3& spacing, const Vec3& origin,
                                const Mat3& direction, const std::string& what);

/// Byte count of the voxel data of `g` in type `t` (fits: checked_geometry bounds the count).
std::uint64_t data_bytes(const Image_geometry& g, Voxel_type t);

/// Allocates an image of type `t` (values zero). The geometry must come from checked_geometry().
Any_image allocate_image(Voxel_type t, const Image_geometry& g);
void* voxel_data(Any_image& image);
const void* voxel_data(const Any_image& image);

/// Allocates and fills an image from `count*size` bytes stored in `order`.
Any_image image_from_bytes(Voxel_type t, const Image_geometry& g, std::string_view bytes, Endian order);

/// The image to write: as stored, or float32 real values when it has a rescale and the format
/// cannot store one.
Any_image without_rescale(const Any_image& image);

/// True if the direction matrix is the identity (exactly).
bool is_identity(const Mat3& m);

/// Shortest decimal text that reads back to exactly `v` (std::to_chars).
std::string format_number(double v);
std::string format_number(float v);

/// Parses a whole string as a number; throws Format_error "<what>: <field> ... is not a number".
double parse_double(std::string_view text, const std::string& what, const std::string& field);
std::int64_t parse_int(std::string_view text, const std::string& what, const std::string& field);
/// Splits on blanks (spaces, tabs, CR, LF).
std::vector<std::string_view> split_blanks(std::string_view text);
std::string_view trim(std::string_view text);
std::string lower(std::string_view text);

/// Parses `count` ASCII numbers from `text` starting at `pos` into voxels of type `t` at `out`;
/// integer types refuse non-integer or out-of-range values. Advances `pos`.
void parse_ascii_values(std::string_view text, std::size_t& pos, std::size_t count, Voxel_type t, void* out,
                        const std::string& what);
/// Appends `count` voxels of type `t` as ASCII text, `per_line` per line.
void append_ascii_values(std::string& out, const void* data, std::size_t count, Voxel_type t, int per_line);

/// Writes `data` converted to byte order `order` into `out` (in chunks, without a full copy).
void write_bytes(std::ostream& out, const void* data, std::size_t count, std::size_t element_size, Endian order);

// --- the formats -------------------------------------------------------------------------------
Any_image read_nifti(const std::filesystem::path& path);
void write_nifti(const std::filesystem::path& path, const Any_image& image, const Image_write_options& options);

Any_image read_metaimage(const std::filesystem::path& path);
void write_metaimage(const std::filesystem::path& path, const Any_image& image, const Image_write_options& options);

Any_image read_inrimage(const std::filesystem::path& path);
void write_inrimage(const std::filesystem::path& path, const Any_image& image, const Image_write_options& options);

Any_image read_vtk_legacy(const std::filesystem::path& path);
void write_vtk_legacy(const std::filesystem::path& path, const Any_image& image, const Image_write_options& options);

Any_image read_vti(const std::filesystem::path& path);
void write_vti(const std::filesystem::path& path, const Any_image& image, const Image_write_options& options);

} // namespace cgal_vasc::io::internal

/// \file compression.h
/// \brief Whole-buffer compression helpers used by the file readers and writers: gzip (RFC 1952,
/// .nii.gz, .inr.gz), raw zlib streams (RFC 1950: MetaImage CompressedData, VTK vtkZLibDataCompressor,
/// PNG IDAT) and base64 (RFC 4648: VTK XML binary data).
///
/// Buffers are `std::string` (bytes) in and out, as returned by read_file_bytes() (core/atomic_file.h).
/// Every decoder takes `what`, the name of the file or field being decoded, and throws
/// Format_error with a message that starts with it when the data is corrupt or truncated.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace cgal_vasc::io {

/// \brief Default ceiling (bytes) on the output of a decompression whose size is not known in
/// advance (a gzip file): 32 GiB, i.e. more than max_voxel_count float voxels would never fit in
/// memory anyway. Exceeding it raises Resource_error (protects against "zip bombs").
inline constexpr std::uint64_t default_max_inflated_size = std::uint64_t(1) << 35;

/// \brief True if `bytes` starts with the gzip magic 0x1f 0x8b.
bool is_gzip(std::string_view bytes);

/// \brief True if `bytes` starts with a valid zlib header (CMF/FLG check, deflate method).
bool is_zlib(std::string_view bytes);

/// \brief Inflates a whole gzip file (all members, as gzip(1) does when files were concatenated).
/// \throw Format_error naming `what` if the data is not gzip, is corrupt (bad CRC, bad deflate
/// data) or is truncated; Resource_error if the output would exceed `max_size` bytes.
std::string gzip_decompress(std::string_view data, const std::string& what,
                            std::uint64_t max_size = default_max_inflated_size);

/// \brief Deflates `data` into a gzip stream (one member). `level`: 0 (store) .. 9 (best), zlib's
/// default 6 is a good speed/size compromise for images.
std::string gzip_compress(std::string_view data, int level = 6);

/// \brief If `bytes` starts with the gzip magic, returns its inflated content, else returns
/// `bytes` unchanged (moved). Lets one reader handle "x.nii" and "x.nii.gz" alike.
std::string gunzip_if_needed(std::string bytes, const std::string& what,
                             std::uint64_t max_size = default_max_inflated_size);

/// \brief Inflates a zlib stream whose inflated size is known exactly (MetaImage, VTK blocks).
/// \throw Format_error naming `what` if the stream is corrupt, truncated (fewer than
/// `expected_size` bytes come out, or the stream does not end) or longer than `expected_size`.
std::string zlib_decompress(std::string_view data, std::size_t expected_size, const std::string& what);

/// \brief Same, into a caller-provided buffer of exactly `expected_size` bytes (no copy).
void zlib_decompress_into(std::string_view data, void* out, std::size_t expected_size, const std::string& what);

/// \brief Inflates a zlib stream of unknown inflated size.
/// \throw Format_error as above; Resource_error if the output would exceed `max_size` bytes.
std::string zlib_decompress(std::string_view data, const std::string& what,
                            std::uint64_t max_size = default_max_inflated_size);

/// \brief Deflates `data` into a zlib stream (RFC 1950). `level` as for gzip_compress().
std::string zlib_compress(std::string_view data, int level = 6);

/// \brief CRC-32 (the one of gzip, zip and PNG) of `data`, continuing from `crc` (start with 0).
std::uint32_t crc32(std::string_view data, std::uint32_t crc = 0);

/// \brief Standard base64 (RFC 4648 alphabet, '=' padding, no line breaks).
std::string base64_encode(std::string_view data);

/// \brief Decodes base64; whitespace anywhere is skipped; '=' padding is accepted at the end of
/// the text and also between concatenated padded blocks (as some VTK writers produce).
/// \throw Format_error naming `what` on a character outside the alphabet or a length that is not
/// a whole number of 4-character groups.
std::string base64_decode(std::string_view text, const std::string& what);

/// \brief Number of bytes base64_decode() returns for `text` if it has no whitespace and is
/// padded (a bound otherwise); lets a reader decode only a block header.
std::size_t base64_decoded_size(std::size_t encoded_length);

} // namespace cgal_vasc::io

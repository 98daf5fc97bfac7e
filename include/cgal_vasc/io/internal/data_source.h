/// \file data_source.h
/// \brief Internal: the bytes of an image file, read so that the voxel data goes straight into
/// the image's memory (no whole-file buffer, no second copy): a plain file is read with pread()
/// after its header; a gzip file is inflated in one streaming pass (header into a small buffer,
/// then the voxels directly into the image).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

namespace cgal_vasc::io::internal {

class Data_source {
public:
  /// \brief Opens `path`; its first `head_bytes` bytes (after inflating, for gzip files) are
  /// read into memory at once.
  /// \throw Io_error if the file cannot be opened or read; Format_error for corrupt gzip data.
  Data_source(const std::filesystem::path& path, std::size_t head_bytes = std::size_t(1) << 20);
  ~Data_source();
  Data_source(const Data_source&) = delete;
  Data_source& operator=(const Data_source&) = delete;

  /// \brief The first bytes of the (inflated) content: all of it if it is shorter than head_bytes.
  std::string_view head() const { return m_head; }
  /// \brief True if head() is the whole content.
  bool head_is_all() const { return m_head_is_all; }
  bool gzip() const { return m_gzip; }
  /// \brief Size of the content in bytes. For gzip files this is only known after reading to the
  /// end: size_known() tells (a plain file always knows).
  bool size_known() const { return m_size_known; }
  std::uint64_t size() const { return m_size; }
  /// \brief An upper bound of the content size: size() if known, else what the compressed bytes
  /// can inflate to at deflate's best ratio (about 1032:1). Readers check the voxel data fits in
  /// it before allocating, so a tiny file never makes them allocate gigabytes.
  std::uint64_t max_content_size() const;

  /// \brief Copies `n` bytes of content at `offset` into `out`. For gzip files, offsets must not
  /// go backwards past the end of head() between calls (the stream is inflated once).
  /// \throw Format_error "<what>: truncated ..." if the content ends before offset + n.
  void read(std::uint64_t offset, std::size_t n, void* out, const std::string& what);

  /// \brief For gzip files, inflates what remains after the last read() so that zlib checks the
  /// CRC-32 and length of every member (a flipped bit that still decodes is caught here).
  /// \throw Format_error on a bad CRC, truncation or trailing garbage.
  void finish(const std::string& what);

  /// \brief The whole content (reads the rest of the file; for the text formats).
  std::string all(const std::string& what);

private:
  struct Gz;
  std::filesystem::path m_path;
  int m_fd = -1;
  bool m_gzip = false;
  bool m_head_is_all = false;
  bool m_size_known = false;
  std::uint64_t m_size = 0;
  std::string m_head;
  std::unique_ptr<Gz> m_gz;
};

} // namespace cgal_vasc::io::internal

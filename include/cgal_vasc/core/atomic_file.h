/// \file atomic_file.h
/// \brief Write a file under a temporary name, rename it to its final name only on success.
///
/// Nothing half-written is ever left under the output name: if the writer throws, the temporary
/// file is removed by the destructor; `commit()` flushes, checks the stream and renames.
#pragma once

#include <cgal_vasc/core/exceptions.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace cgal_vasc {

class Atomic_output_file {
public:
  /// \brief Opens `<path>.partial-<pid>` for binary writing next to `path`.
  /// \throw Io_error if the temporary file cannot be created (missing directory, read-only path).
  explicit Atomic_output_file(const std::filesystem::path& path);
  Atomic_output_file(const Atomic_output_file&) = delete;
  Atomic_output_file& operator=(const Atomic_output_file&) = delete;
  /// \brief Removes the temporary file if `commit()` was not called.
  ~Atomic_output_file();

  std::ostream& stream() { return m_stream; }
  const std::filesystem::path& temporary_path() const { return m_temporary; }
  const std::filesystem::path& final_path() const { return m_final; }

  /// \brief Flushes, closes, checks that every write succeeded, renames to the final name.
  /// \throw Io_error if any write failed (e.g. disk full) or the rename failed.
  void commit();

private:
  std::filesystem::path m_final;
  std::filesystem::path m_temporary;
  std::ofstream m_stream;
  bool m_committed = false;
};

/// \brief Reads a whole file into memory.
/// \throw Io_error if the file cannot be opened or read.
std::string read_file_bytes(const std::filesystem::path& path);

/// \brief Lower-case extension of `path`, with a trailing ".gz" kept: "a/b.NII.GZ" -> ".nii.gz".
std::string full_extension(const std::filesystem::path& path);

} // namespace cgal_vasc

/// \file test_support.h
/// \brief Shared helpers of the test suite: paths to the real data and to the tool, temporary
/// folders, running `vasc` and capturing its output.
#pragma once

#include <catch2/catch.hpp>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

namespace cgal_vasc::test {

/// \brief A file of ../shared/data (the real images and surfaces), read in place.
/// The test fails (never skips silently) when the file is missing.
inline std::filesystem::path shared_data(const std::string& relative) {
  const char* env = std::getenv("CGAL_VASC_SHARED_DATA");
  std::filesystem::path root = env ? env : CGAL_VASC_SHARED_DATA;
  auto p = root / relative;
  INFO("real data file " << p.string() << " (set CGAL_VASC_SHARED_DATA to its folder)");
  REQUIRE(std::filesystem::exists(p));
  return p;
}

/// \brief A file of the project's own tree (data/, test/files/ ...).
inline std::filesystem::path source_file(const std::string& relative) {
  return std::filesystem::path(CGAL_VASC_SOURCE_DIR) / relative;
}

/// \brief A fresh empty folder under the system temporary directory, removed at scope exit.
class Temp_dir {
public:
  explicit Temp_dir(const std::string& tag = "test") {
    std::random_device rd;
    m_path = std::filesystem::temp_directory_path() /
             ("cgal_vasc_" + tag + "_" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(m_path);
  }
  ~Temp_dir() {
    if (std::getenv("CGAL_VASC_KEEP_TEMP") != nullptr) // keep the files of a failing run for inspection
      return;
    std::error_code ec;
    std::filesystem::remove_all(m_path, ec);
  }
  Temp_dir(const Temp_dir&) = delete;
  Temp_dir& operator=(const Temp_dir&) = delete;
  const std::filesystem::path& path() const { return m_path; }
  std::filesystem::path operator/(const std::string& name) const { return m_path / name; }

private:
  std::filesystem::path m_path;
};

/// \brief Result of running the vasc tool.
struct Tool_result {
  int exit_code = -1;
  std::string output; ///< stdout and stderr together
};

/// \brief Runs `vasc <arguments>` (a shell-quoted string) and captures its output and exit code.
inline Tool_result run_vasc(const std::string& arguments) {
  Tool_result r;
  const std::string command = std::string("\"") + CGAL_VASC_TOOL + "\" " + arguments + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  REQUIRE(pipe != nullptr);
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    r.output.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

} // namespace cgal_vasc::test

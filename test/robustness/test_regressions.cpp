// Replays, in the normal test suite, what the fuzz targets do (fuzz/fuzz_read.h):
// - every hand-made seed of fuzz/corpus/<format>/ is a valid file and must be read;
// - every file of test/robustness/regressions/<format>/ (inputs the fuzzer once crashed on, kept
//   after the fix) must be read or refused with a cgal_vasc::Error: no crash, no other exception.
#include "test_support.h"

#include "../../fuzz/fuzz_read.h"

#include <cgal_vasc/core/atomic_file.h>

#include <filesystem>
#include <string>

namespace fs = std::filesystem;
using namespace cgal_vasc;

namespace {
std::string bytes_of(const fs::path& p) { return read_file_bytes(p); }

} // namespace

TEST_CASE("fuzz seed corpus: every hand-made seed is read", "[robustness][fuzz]") {
  test::Temp_dir dir("seeds");
  for (const auto& format : fuzz::formats()) {
    const fs::path folder = test::source_file("fuzz/corpus/" + format);
    INFO("format " << format << ", folder " << folder.string());
    REQUIRE(fs::is_directory(folder));
    std::size_t n = 0;
    for (const auto& e : fs::directory_iterator(folder)) {
      INFO("seed " << e.path().string());
      const fs::path scratch = dir / ("seed" + fuzz::extension(format));
      CHECK_NOTHROW(fuzz::fuzz_read(format, scratch, bytes_of(e.path())));
      ++n;
    }
    CHECK(n >= 1);
  }
}

TEST_CASE("fuzz regressions: every kept input is read or refused with a typed error", "[robustness][fuzz]") {
  test::Temp_dir dir("regress");
  std::size_t n = 0;
  for (const auto& format : fuzz::formats()) {
    const fs::path folder = test::source_file("test/robustness/regressions/" + format);
    if (!fs::is_directory(folder))
      continue;
    for (const auto& e : fs::directory_iterator(folder)) {
      INFO("regression file " << e.path().string());
      const fs::path scratch = dir / ("r" + fuzz::extension(format));
      try {
        fuzz::fuzz_read(format, scratch, bytes_of(e.path()));
      } catch (const Error& error) {
        CHECK_THAT(std::string(error.what()), Catch::Contains(scratch.string()) || Catch::Contains("fuzz.paint") ||
                                                  Catch::Contains("config"));
      } catch (const std::exception& other) {
        FAIL("not a cgal_vasc::Error: " << other.what());
      }
      ++n;
    }
  }
  SUCCEED(n << " regression files replayed");
}

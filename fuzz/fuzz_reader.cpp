// The libFuzzer target of every reader (fuzz/CMakeLists.txt). The input bytes are written to a file with the format's extension (on /dev/shm
// when it exists) and read back (fuzz_read.h); a reader may accept the bytes or throw a
// cgal_vasc::Error, and anything else (a crash, a sanitizer report, another exception type, a
// failed invariant, a leak, a hang) is a finding. nii_gz and inr_gz gzip the bytes first, so the
// fuzzer explores the format behind a valid gzip stream instead of stopping at the CRC.
#include "fuzz_read.h"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

// The format: the environment variable CGAL_VASC_FUZZ_FORMAT (one binary for every reader keeps
// the build small; .ci/fuzz runs it once per format).
namespace {
std::string format;
std::filesystem::path scratch;
} // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* f = std::getenv("CGAL_VASC_FUZZ_FORMAT");
  bool known = false;
  for (const auto& name : cgal_vasc::fuzz::formats())
    known = known || (f && name == f);
  if (!known) {
    std::fprintf(stderr, "set CGAL_VASC_FUZZ_FORMAT to one of:");
    for (const auto& name : cgal_vasc::fuzz::formats())
      std::fprintf(stderr, " %s", name.c_str());
    std::fprintf(stderr, "\n");
    std::exit(2);
  }
  format = f;
  const std::filesystem::path dir = std::filesystem::exists("/dev/shm") ? std::filesystem::path("/dev/shm")
                                                                        : std::filesystem::temp_directory_path();
  // The pid at a fixed width: every path (and so every message that names it) has the same length
  // on every machine and run, one condition of a deterministic run (.ci/fuzz, doc/robustness.md).
  char pid[16];
  std::snprintf(pid, sizeof pid, "%010d", int(::getpid()));
  scratch = dir / ("cgal_vasc_fuzz_" + std::string(pid) + cgal_vasc::fuzz::extension(format));
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    cgal_vasc::fuzz::fuzz_read(format, scratch, std::string_view(reinterpret_cast<const char*>(data), size));
  } catch (const cgal_vasc::Error&) {
    // a typed refusal: the expected outcome for most inputs
  }
  return 0;
}

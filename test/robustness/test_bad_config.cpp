// Bad-input table rows of the pipeline configuration (`vasc run CONFIG`), in their own unit.
#include "bad_input_files.h"
#include "test_support.h"

#include <cgal_vasc/core/atomic_file.h>

#include <filesystem>
#include <string>

namespace fs = std::filesystem;
using namespace cgal_vasc::test;
using Catch::Matchers::Contains;

namespace {
void config_refuses(const std::string& json, const std::string& needle) {
  Temp_dir dir("badcfg");
  const fs::path cfg = dir / "c.json";
  write_bytes(cfg, json);
  const auto r = run_vasc("run '" + cfg.string() + "' -o '" + (dir / "out").string() + "'");
  INFO("vasc output:\n" << r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Contains("config '" + cfg.string() + "'") && Contains(needle));
  CHECK_THAT(r.output, !Contains("Sanitizer") && !Contains("runtime error"));
  CHECK_FALSE(fs::exists(dir / "out" / "mesh.vtu"));
}
} // namespace

TEST_CASE("B75 config: JSON syntax error", "[robustness][bad-input]") {
  config_refuses("{\"input\": \"x.nii\", ", "parse error at line 1, column 20");
}
TEST_CASE("B76 config: unknown key", "[robustness][bad-input]") {
  config_refuses("{\"bogus_key\": 1}", "unknown key 'bogus_key'");
}
TEST_CASE("B77 config: wrong type", "[robustness][bad-input]") {
  config_refuses("{\"segment\": {\"alpha\": \"abc\"}}", "segment.alpha: expected a number, got \"abc\"");
}
TEST_CASE("B82 config: a number that overflows a double (fuzz finding of a CI run)", "[robustness][bad-input]") {
  // nlohmann throws out_of_range (not parse_error) for it: it escaped the reader and terminated vasc.
  config_refuses(cgal_vasc::read_file_bytes(source_file("test/robustness/regressions/config/number-overflow-out-of-range.json")),
                 "number overflow");
}

// A small fixed subset of the corpus run (test/robustness/corpus.sh, doc/robustness.md): meshes of
// CGAL's data (Debian libcgal-demo, data/meshes in /usr/share/doc/libcgal-dev/data.tar.gz) through
// check, smooth, improve and cap; each output that a stage writes must pass `vasc check`, each
// refusal must be a clear one-line error.
#include "test_support.h"

#include <filesystem>
#include <string>

namespace fs = std::filesystem;
using namespace cgal_vasc::test;
using Catch::Matchers::Contains;

namespace {
const char* cgal_data = "/usr/share/doc/libcgal-dev/data.tar.gz";

fs::path extract(const Temp_dir& dir, const std::string& mesh) {
  INFO("CGAL's data (Debian libcgal-demo): " << cgal_data);
  REQUIRE(fs::exists(cgal_data));
  const std::string cmd = std::string("tar xzf ") + cgal_data + " -C '" + dir.path().string() + "' data/meshes/" + mesh;
  REQUIRE(std::system(cmd.c_str()) == 0);
  return dir.path() / "data" / "meshes" / mesh;
}

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

void ok_and_valid(const std::string& command, const fs::path& output, const std::string& check_flags = "") {
  const auto r = run_vasc(command);
  INFO(command << "\n" << r.output);
  REQUIRE(r.exit_code == 0);
  const auto c = run_vasc("check " + check_flags + " " + q(output));
  INFO("check of the output:\n" << c.output);
  CHECK(c.exit_code == 0);
}

void refused(const std::string& command, const std::string& needle) {
  const auto r = run_vasc(command);
  INFO(command << "\n" << r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Contains(needle));
  CHECK_THAT(r.output, !Contains("Sanitizer") && !Contains("runtime error"));
}
} // namespace

TEST_CASE("corpus subset: closed CGAL meshes through check, smooth, improve, cap", "[robustness][corpus]") {
  for (const std::string mesh : {"sphere.off", "elephant.off"}) {
    Temp_dir dir("corpus");
    const auto in = extract(dir, mesh);
    INFO("mesh " << mesh);
    ok_and_valid("check " + q(in), in);
    ok_and_valid("smooth " + q(in) + " " + q(dir / "s.ply"), dir / "s.ply");
    ok_and_valid("improve " + q(in) + " " + q(dir / "i.ply"), dir / "i.ply");
    ok_and_valid("cap " + q(in) + " " + q(dir / "c.ply"), dir / "c.ply"); // nothing to cap: unchanged
  }
}

TEST_CASE("corpus subset: CGAL meshes the stages must refuse clearly", "[robustness][corpus]") {
  Temp_dir dir("corpus");
  const auto holes = extract(dir, "elephant-with-holes.off");
  refused("check " + q(holes), "open boundary: border edge");
  // the elephant with holes also self-intersects (173 pairs): cap refuses it before capping
  refused("cap " + q(holes) + " " + q(dir / "c.ply"), "self-intersecting face pairs");
  CHECK_FALSE(fs::exists(dir / "c.ply"));
  const auto quads = extract(dir, "cube_quad.off");
  {
    // vasc check and smooth triangulate polygon faces on reading: the quad cube is a valid closed surface.
    const auto r = run_vasc("check " + q(quads));
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK_THAT(r.output, Contains("closed:                yes"));
  }
  // smooth triangulates the quad cube on reading; lambda|mu then folds its 12 coarse triangles
  // (6 self-intersecting pairs before the validity guard, 2026-12-15) and shrinks it by 86 %: the
  // guard keeps it valid, the volume check refuses the shrunken result, and with the check relaxed
  // the written cube is valid.
  refused("smooth " + q(quads) + " " + q(dir / "s.ply"), "too coarse for lambda|mu smoothing");
  CHECK_FALSE(fs::exists(dir / "s.ply"));
  ok_and_valid("smooth " + q(quads) + " " + q(dir / "s.ply") + " --max-volume-change 1", dir / "s.ply");
  // A self-intersecting input is refused by smooth and improve, not processed with its defects.
  const auto boeing = extract(dir, "boeing.off");
  refused("smooth " + q(boeing) + " " + q(dir / "b.ply"), "self-intersecting face pairs");
  refused("improve " + q(boeing) + " " + q(dir / "b.ply"), "self-intersecting face pairs");
  CHECK_FALSE(fs::exists(dir / "b.ply"));
}

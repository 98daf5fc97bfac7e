// Tool tests of the volume stage: `vasc volume` with every mesher, `vasc check` on volume meshes
// (good and broken), bad input, the refusal to leave an invalid mesh under the output name, and
// `vasc run --mesher mesh3|aft` on the bundled phantom.
#include "test_support.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/io/volume_io.h>
#include <cgal_vasc/volume/boundary.h>
#include <cgal_vasc/volume/check_volume_mesh.h>
#include <cgal_vasc/volume/test_surfaces.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <sstream>

using namespace cgal_vasc;
namespace fs = std::filesystem;

namespace {

std::string q(const fs::path& p) { return "\"" + p.string() + "\""; }

/// `vasc check MESH --surface S --json`: the parsed report (exit code in `code`).
nlohmann::json check_json(const fs::path& mesh, const std::string& extra, int& code) {
  const auto r = test::run_vasc("check " + q(mesh) + " --json " + extra);
  INFO(r.output);
  code = r.exit_code;
  const auto start = r.output.find('{');
  REQUIRE(start != std::string::npos);
  return nlohmann::json::parse(r.output.substr(start, r.output.rfind('}') - start + 1));
}

/// Surface with every triangle reversed.
Labelled_surface<> reversed(const Labelled_surface<>& s) {
  auto soup = io::soup_from_surface(s);
  for (auto& t : soup.triangles)
    std::swap(t[1], t[2]);
  return io::surface_from_soup(soup, "reversed");
}

} // namespace

TEST_CASE("tools: vasc volume with every mesher, each result passes vasc check", "[volume][tool]") {
  test::Temp_dir dir("volume_tool");
  const auto cylinder = volume::make_capped_cylinder(1.0, 4.0, 24);
  io::write_surface(dir / "cyl.vtp", cylinder);
  const double enclosed = volume::enclosed_volume(cylinder.mesh);
  struct Case {
    std::string mesher, file, conformity;
  };
  std::vector<Case> cases = {{"mesh3", "m3.msh", "approximating"}, {"aft", "aft.mesh", "identical"}};
#ifdef CGAL_VASC_HAVE_TETGEN
  cases.insert(cases.begin(), {"tetgen", "tg.vtu", "identical"});
  cases.push_back({"tetgen --split-surface", "tgs.ele", "split"});
#endif
  for (const auto& c : cases) {
    INFO(c.mesher);
    const auto out = dir / c.file;
    const auto r = test::run_vasc("volume " + q(dir / "cyl.vtp") + " " + q(out) + " --size 0.35 --mesher " + c.mesher);
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK(r.output.find("check: passed") != std::string::npos);
    const auto mesh = io::read_volume_mesh(out);
    CHECK(mesh.tetrahedra.size() > 500);
    int code = -1;
    const auto j = check_json(out, "--surface " + q(dir / "cyl.vtp"), code);
    CHECK(code == 0);
    CHECK(j["passed"] == true);
    CHECK(j["conformity"] == c.conformity);
    CHECK(j["inverted_tetrahedra"] == 0);
    CHECK(j["zero_volume_tetrahedra"] == 0);
    CHECK(j["faces_per_label"].size() == 3);
    CHECK(j["checks"]["volume_vs_surface"]["passed"] == true);
    if (c.conformity != "approximating")
      CHECK(j["cells_volume"].get<double>() == Approx(enclosed).epsilon(1e-9));
    else
      CHECK(j["cells_volume"].get<double>() == Approx(enclosed).epsilon(0.03));
    // The text form lists every check.
    const auto text = test::run_vasc("check " + q(out));
    INFO(text.output);
    CHECK(text.exit_code == 0);
    for (const char* name : {"orientation", "interior_faces", "boundary_faces", "labels", "volume"})
      CHECK(text.output.find(std::string("pass  ") + name) != std::string::npos);
  }

  // mesh3-image: a label image, boundary labels from the surface.
  io::write_image(dir / "cyl.nii.gz", volume::voxelize_surface(cylinder.mesh, 0.1));
  const auto r = test::run_vasc("volume " + q(dir / "cyl.nii.gz") + " " + q(dir / "img.vtu") +
                                " --mesher mesh3-image --size 0.35 --label-surface " + q(dir / "cyl.vtp") + " --json");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  CHECK(j["check"]["passed"] == true);
  CHECK(j["check"]["faces_per_label"].size() == 3);
  CHECK(j["check"]["cells_volume"].get<double>() == Approx(enclosed).epsilon(0.08)); // voxels of 0.1 mm on r = 1 mm
  CHECK(j["quality"]["dihedral_deg"]["min"].get<double>() > 0.0);
  CHECK(fs::exists(dir / "img_boundary.vtp"));
}

TEST_CASE("tools: vasc volume refuses bad input and never leaves an invalid mesh", "[volume][tool][bad-input]") {
  test::Temp_dir dir("volume_bad");
  const auto sphere = volume::make_sphere_surface(1.0, 2);
  // open
  {
    auto soup = io::soup_from_surface(sphere);
    soup.triangles.pop_back();
    soup.labels.pop_back();
    io::write_triangle_soup(dir / "open.off", soup);
    const auto r = test::run_vasc("volume " + q(dir / "open.off") + " " + q(dir / "o.vtu"));
    INFO(r.output);
    CHECK(r.exit_code != 0);
    CHECK(r.output.find("open.off: the surface is open") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "o.vtu"));
  }
  // self-intersecting: two overlapping spheres in one file
  {
    auto a = io::soup_from_surface(sphere);
    const auto b = io::soup_from_surface(volume::make_sphere_surface(1.0, 2, Point_3(0.5, 0.1, 0.2)));
    const auto offset = std::uint32_t(a.points.size());
    a.points.insert(a.points.end(), b.points.begin(), b.points.end());
    for (auto t : b.triangles)
      a.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
    a.labels.insert(a.labels.end(), b.labels.begin(), b.labels.end());
    io::write_triangle_soup(dir / "two.off", a);
    for (const char* mesher : {"mesh3", "aft"}) {
      const auto r = test::run_vasc("volume " + q(dir / "two.off") + " " + q(dir / "t.vtu") + " --mesher " + mesher);
      INFO(r.output);
      CHECK(r.exit_code != 0);
      CHECK(r.output.find("self-intersects") != std::string::npos);
    }
    CHECK_FALSE(fs::exists(dir / "t.vtu"));
  }
  // inward: refused, accepted with --reorient
  {
    io::write_surface(dir / "inward.off", reversed(sphere));
    auto r = test::run_vasc("volume " + q(dir / "inward.off") + " " + q(dir / "i.mesh") + " --mesher mesh3 --size 0.4");
    INFO(r.output);
    CHECK(r.exit_code != 0);
    CHECK(r.output.find("inward-oriented") != std::string::npos);
    r = test::run_vasc("volume " + q(dir / "inward.off") + " " + q(dir / "i.mesh") +
                       " --mesher mesh3 --size 0.4 --reorient");
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK(fs::exists(dir / "i.mesh"));
  }
  // bad options
  io::write_surface(dir / "s.off", sphere);
  for (const std::string args : {"--mesher gmsh", "--size -1", "--facet-angle 80 --mesher mesh3"}) {
    const auto r = test::run_vasc("volume " + q(dir / "s.off") + " " + q(dir / "x.vtu") + " " + args);
    INFO(args << ": " << r.output);
    CHECK(r.exit_code != 0);
  }
  {
    const auto r = test::run_vasc("volume " + q(dir / "s.off") + " " + q(dir / "x.stl"));
    CHECK(r.exit_code != 0);
    CHECK(r.output.find("unknown volume mesh format") != std::string::npos);
  }
  // A mesh that fails validation (Mesh_3 asked to stay within 1e-6 mm of the surface) is not
  // written under the output name; --keep-invalid puts it beside.
  {
    const auto r = test::run_vasc("volume " + q(dir / "s.off") + " " + q(dir / "v.vtu") +
                                  " --mesher mesh3 --size 0.4 --tolerance 1e-6 --keep-invalid");
    INFO(r.output);
    CHECK(r.exit_code != 0);
    CHECK(r.output.find("not written") != std::string::npos);
    CHECK(r.output.find("conformity") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "v.vtu"));
    CHECK(fs::exists(dir / "v.invalid.vtu"));
  }
  // A time limit far too short: the mesher is stopped and said so.
  {
    const auto r = test::run_vasc("volume " + q(dir / "s.off") + " " + q(dir / "slow.vtu") +
                                  " --mesher mesh3 --size 0.02 --time-limit 0.3");
    INFO(r.output);
    CHECK(r.exit_code != 0);
    CHECK(r.output.find("did not finish within") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "slow.vtu"));
  }
}

TEST_CASE("tools: vasc check fails a broken volume mesh and names the check", "[volume][tool][bad-input]") {
  test::Temp_dir dir("volume_check");
  volume::Volume_mesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  m.tetrahedra = {{0, 1, 2, 3}, {1, 2, 3, 4}};
  m.boundary_faces = volume::extract_boundary_faces(m.tetrahedra);
  m.boundary_labels.assign(m.boundary_faces.size(), 1);
  io::write_volume_mesh(dir / "good.mesh", m);
  int code = -1;
  auto j = check_json(dir / "good.mesh", "", code);
  CHECK(code == 0);
  CHECK(j["passed"] == true);
  // Invert the second tetrahedron: orientation fails, exit code non-zero.
  m.tetrahedra[1] = {2, 1, 3, 4};
  io::write_volume_mesh(dir / "bad.msh", m);
  j = check_json(dir / "bad.msh", "", code);
  CHECK(code != 0);
  CHECK(j["passed"] == false);
  CHECK(j["inverted_tetrahedra"] == 1);
  CHECK(j["checks"]["orientation"]["passed"] == false);
  const auto r = test::run_vasc("check " + q(dir / "bad.msh"));
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("FAIL  orientation") != std::string::npos);
  // A mesh file that is not one.
  std::ofstream(dir / "junk.vtu") << "not xml";
  CHECK(test::run_vasc("check " + q(dir / "junk.vtu")).exit_code != 0);
}

TEST_CASE("tools: vasc run --mesher mesh3 and --mesher aft on the bundled phantom", "[volume][tool][slow]") {
  test::Temp_dir dir("volume_run");
  const auto out = dir / "out";
  // up to the surface the volume mesher fills: the remeshed one (remesh is on by default)
  auto r = test::run_vasc("run --quiet --out " + q(out) + " --to remesh");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto capped = io::read_surface(out / "surface_remeshed.vtp");
  for (const char* mesher : {"mesh3", "aft"}) {
    INFO(mesher);
    fs::remove(out / "mesh.vtu");
    r = test::run_vasc("run --quiet --out " + q(out) + " --from volume --mesher " + mesher);
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    const auto mesh = io::read_volume_mesh(out / "mesh.vtu");
    volume::Check_volume_parameters cp;
    cp.conformity = std::string(mesher) == "aft" ? volume::Conformity_requirement::identical
                                                 : volume::Conformity_requirement::approximate;
    cp.approximation_tolerance = 1.0;
    const auto report = volume::check_volume_mesh(mesh, capped.mesh, cp);
    INFO(volume::to_text(report));
    CHECK(report.passed());
    CHECK(report.faces_per_label.size() >= 3);
  }
}

TEST_CASE("tools: vasc bench volume --coarsen runs every mesher on the same remeshed surface", "[volume][tool]") {
  test::Temp_dir dir("volume_bench_coarsen");
  const auto cylinder = volume::make_capped_cylinder(1.0, 4.0, 24);
  io::write_surface(dir / "cyl.vtp", cylinder);
  const std::string only = " --only \"mesh3 surface (parallel)\" \"mesh3 surface (serial)\"";
#ifdef CGAL_VASC_HAVE_TETGEN
  const std::string meshers = only + " tetgen";
#else
  const std::string meshers = only;
#endif
  const auto r = test::run_vasc("bench volume --no-phantoms --surface " + q(dir / "cyl.vtp") +
                                " --tets 2000 --max-runs 2 --coarsen --coarsen-size 0.5" + meshers);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  // The coarsened surface is named with its H, its triangle counts are printed, it has fewer
  // triangles than the input, and every mesher has a row on it beside the uncoarsened rows.
  const std::string name = "cyl.vtp remeshed H=0.5";
  const auto at = r.output.find(name + ": " + std::to_string(cylinder.mesh.number_of_faces()) + " -> ");
  REQUIRE(at != std::string::npos);
  const std::size_t after = std::stoul(r.output.substr(at + name.size() + 2 + std::to_string(cylinder.mesh.number_of_faces()).size() + 4));
  CHECK(after > 0);
  CHECK(after < cylinder.mesh.number_of_faces());
  std::size_t rows = 0, coarse_rows = 0;
  std::istringstream lines(r.output);
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("2000 | cyl.vtp", 0) == 0 && line.find(" mm: ") == std::string::npos) {
      ++rows;
      coarse_rows += line.find(name) != std::string::npos;
      CHECK(line.find("FAILED") == std::string::npos);
    }
  CHECK(coarse_rows >= 2);
  CHECK(rows == 2 * coarse_rows);
  // Bad values: one-line errors, non-zero exit.
  CHECK(test::run_vasc("bench volume --no-phantoms --surface " + q(dir / "cyl.vtp") + " --coarsen --coarsen-size -1")
            .exit_code != 0);
  CHECK(test::run_vasc("bench volume --no-phantoms --surface " + q(dir / "cyl.vtp") + " --coarsen --coarsen-factor 0")
            .exit_code != 0);
}

// Tests of the pipeline stage: strict configuration, the software rasteriser, the HTML report.
#include "test_support.h"

#include <cgal_vasc/pipeline/config_io.h>
#include <cgal_vasc/pipeline/html_report.h>
#include <cgal_vasc/pipeline/render.h>

using namespace cgal_vasc;
using namespace cgal_vasc::pipeline;

namespace {
struct Toy {
  int iterations = 10;
  double lambda = 0.6307;
  bool enabled = true;
  std::string method = "direct";
  std::vector<std::array<double, 3>> seeds;
};
template <class V>
void describe(V& v, Toy& t) {
  v("iterations", t.iterations, 0, 1000);
  v("lambda", t.lambda, 0.0, 1.0);
  v("enabled", t.enabled);
  v.choice("method", t.method, {"direct", "iso"});
  v("seeds", t.seeds);
}
Toy read_toy(const std::string& text) {
  Toy t;
  const auto j = nlohmann::json::parse(text);
  Config_reader r(j, "");
  r.section("stage", [&](auto& s) { describe(s, t); });
  r.finish();
  return t;
}
} // namespace

TEST_CASE("config: values are read, defaults kept, and written back", "[pipeline][config]") {
  const Toy t = read_toy(R"({"stage": {"iterations": 3, "seeds": [[1,2,3],[4,5,6]]}})");
  CHECK(t.iterations == 3);
  CHECK(t.lambda == 0.6307);
  REQUIRE(t.seeds.size() == 2);
  CHECK(t.seeds[1][2] == 6.0);
  Toy d;
  nlohmann::json out = nlohmann::json::object();
  Config_writer w(out);
  w.section("stage", [&](auto& s) { describe(s, d); });
  CHECK(out["stage"]["lambda"].get<double>() == 0.6307);
  const Toy back = read_toy(out.dump());
  CHECK(back.method == "direct");
}

TEST_CASE("config: unknown keys, wrong types, out-of-range values name the key", "[pipeline][config][bad-input]") {
  auto message = [](const std::string& text) {
    try {
      read_toy(text);
    } catch (const Invalid_input& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(message(R"({"stage": {"iteratons": 3}})").find("stage.iteratons") != std::string::npos);
  CHECK(message(R"({"stag": {}})").find("unknown key 'stag'") != std::string::npos);
  CHECK(message(R"({"stage": {"iterations": "3"}})").find("stage.iterations: expected an integer") !=
        std::string::npos);
  CHECK(message(R"({"stage": {"iterations": -3}})").find("out of range") != std::string::npos);
  CHECK(message(R"({"stage": {"lambda": 2.5}})").find("stage.lambda") != std::string::npos);
  CHECK(message(R"({"stage": {"method": "marching"}})").find("not one of direct, iso") != std::string::npos);
  CHECK(message(R"({"stage": {"seeds": [[1,2]]}})").find("stage.seeds[0]") != std::string::npos);
  CHECK(message(R"({"stage": 3})").find("stage: expected an object") != std::string::npos);
}

TEST_CASE("render: a tetrahedron covers pixels in its label colour, deterministically", "[pipeline][render]") {
  Render_mesh m;
  m.points = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  m.labels = {1, 1, 2, 1};
  for (View view : {View::anterior, View::lateral, View::superior}) {
    const Rgb_picture a = render_surface(m, view);
    const Rgb_picture b = render_surface(m, view);
    CHECK(a.rgb == b.rgb);
    REQUIRE(a.rgb.size() == std::size_t(3) * a.width * a.height);
    std::size_t covered = 0;
    for (std::size_t i = 0; i < a.rgb.size(); i += 3)
      covered += !(a.rgb[i] == 255 && a.rgb[i + 1] == 255 && a.rgb[i + 2] == 255);
    // the projected tetrahedron is a triangle of about half the square bounding box
    CHECK(covered > std::size_t(a.width * a.height / 5));
    CHECK(covered < std::size_t(a.width * a.height * 4 / 5));
  }
  const Rgb_picture row = side_by_side({render_surface(m, View::anterior), render_surface(m, View::superior)});
  CHECK(row.width > 2 * 300);
}

TEST_CASE("html report: self-contained, checks banner says pass or fail", "[pipeline][report]") {
  Html_report r("test report");
  r.checks({{"closed", true, ""}, {"no inverted tetrahedra", false, "3 inverted"}});
  r.svg(histogram_svg(make_histogram({1, 2, 2, 3, 50}, 0, 60, 12, "angles", "degrees")));
  const std::string html = r.html();
  CHECK(html.find("1 of 2 checks FAIL") != std::string::npos);
  CHECK(html.find("<svg") != std::string::npos);
  CHECK(html.find("http://") == html.find("http://www.w3.org")); // no external resources
  Html_report ok("ok");
  ok.checks({{"closed", true, ""}});
  CHECK(ok.html().find("All 1 checks pass") != std::string::npos);
}

// ---- the whole pipeline ---------------------------------------------------------------------------
#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/io/volume_io.h>
#include <cgal_vasc/phantom/phantom.h>
#include <cgal_vasc/phantom/rasterize.h>
#include <cgal_vasc/pipeline/pipeline.h>
#include <cgal_vasc/surface/check_surface.h>
#include <cgal_vasc/volume/check_volume_mesh.h>

#include "volume_mesher_binding.h"

#include <fstream>
#include <set>

namespace {
/// The message of the Invalid_input that config_from_json throws for {"<section>": <value>}, or
/// "no error".
std::string config_error(const std::string& section, const std::string& value) {
  try {
    (void)pipeline::config_from_json(nlohmann::json::parse("{\"" + section + "\": " + value + "}"), "/");
  } catch (const Invalid_input& e) {
    return std::string(e.what());
  }
  return std::string("no error");
}
} // namespace

namespace {
bool file_exists(const std::filesystem::path& p) { return std::filesystem::exists(p); }
} // namespace

TEST_CASE("vasc run: the bundled phantom gives a valid labelled tetrahedral mesh and a report",
          "[pipeline][tool][slow]") {
  test::Temp_dir dir("run");
  const auto out = dir / "out";
  const auto r = test::run_vasc("run --quiet --out \"" + out.string() + "\"");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  for (const char* f : {"labels.nii.gz", "surface_raw.vtp", "surface_smoothed.vtp", "surface_improved.vtp",
                        "surface_capped.vtp", "surface_capped.vtp.labels.json", "surface_remeshed.vtp",
                        "surface_remeshed.vtp.labels.json", "mesh.vtu", "mesh.msh", "report.html", "report.json"})
    CHECK(file_exists(out / f));
  // The mesh is checked again here, independently of the pipeline's own check.
  const auto mesh = io::read_volume_mesh(out / "mesh.vtu");
  const auto report = volume::check_volume_mesh(mesh);
  INFO(volume::to_text(report));
  CHECK(report.passed());
  CHECK(mesh.number_of_tetrahedra() > 1000);
  std::set<int> labels(mesh.boundary_labels.begin(), mesh.boundary_labels.end());
  CHECK(labels.count(1) == 1);   // wall
  CHECK(labels.size() >= 3);     // wall + inlet + at least one outlet (the phantom is a Y: 3 ends)
  const auto json = nlohmann::json::parse(read_file_bytes(out / "report.json"));
  CHECK(json["ok"].get<bool>());
  for (const auto& c : json["checks"])
    CHECK(c["pass"].get<bool>());
  const std::string html = read_file_bytes(out / "report.html");
  CHECK(html.find("checks pass") != std::string::npos);
  CHECK(html.find("data:image/png;base64,") != std::string::npos);
  // --from restarts from a kept file and gives the same mesh size.
  const auto again = test::run_vasc("run --quiet --out \"" + out.string() + "\" --from volume");
  INFO(again.output);
  CHECK(again.exit_code == 0);
  CHECK(io::read_volume_mesh(out / "mesh.vtu").number_of_tetrahedra() == mesh.number_of_tetrahedra());
}

TEST_CASE("vasc run: broken configs, a missing input, an empty segmentation stop with the stage and cause",
          "[pipeline][tool][bad-input]") {
  test::Temp_dir dir("runbad");
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  auto r = test::run_vasc("run \"" + write("a.json", R"({"smooth": {"iteratons": 3}})") + "\"");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("smooth.iteratons") != std::string::npos);
  r = test::run_vasc("run \"" + write("b.json", R"({"smooth": {"iterations": "many"}})") + "\"");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("smooth.iterations: expected an integer") != std::string::npos);
  r = test::run_vasc("run \"" + write("c.json", R"({"volume": {"mesher": "gmsh"}})") + "\"");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("volume.mesher") != std::string::npos);
  r = test::run_vasc("run \"" + write("d.json", "{ not json") + "\"");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("d.json") != std::string::npos);
  r = test::run_vasc("run \"" + write("e.json", R"({"input": "no_such_image.nii.gz"})") + "\"");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("no_such_image.nii.gz") != std::string::npos);

  // An image with no vessel: the segmentation is empty; nothing that looks like a mesh is left.
  image::Image_geometry g;
  g.dims = {16, 16, 16};
  io::write_image(dir / "blank.nii.gz", image::Label_image(g, 0));
  const auto out = dir / "out";
  r = test::run_vasc("run \"" +
                     write("f.json", R"({"input": "blank.nii.gz", "output": ")" + out.string() +
                                         R"(", "segment": {"input_is_labels": true}})") +
                     "\"");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("stage 'segment'") != std::string::npos);
  CHECK(r.output.find("empty") != std::string::npos);
  CHECK_FALSE(file_exists(out / "mesh.vtu"));
  CHECK_FALSE(file_exists(out / "mesh.msh"));
  CHECK_FALSE(file_exists(out / "surface_raw.vtp"));
}

TEST_CASE("vasc run --print-config writes a complete config that reads back", "[pipeline][tool]") {
  test::Temp_dir dir("printcfg");
  const auto r = test::run_vasc("run --print-config");
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.output);
  for (const char* key : {"input", "output", "segment", "tessellate", "smooth", "improve", "cap", "volume", "report"})
    CHECK(j.contains(key));
  CHECK(j["smooth"]["lambda"].get<double>() == Approx(0.6307));
  CHECK(j["segment"]["alpha"].get<double>() == Approx(0.9));
  const auto back = pipeline::config_from_json(j, dir.path());
  CHECK(back.improve.edge_ratio_tolerance == 10.0);
}

// ---- the real images of ../shared/data, end to end, with the configs of examples/ -------------------
namespace {
// Runs `vasc run examples/NAME.json` into a temporary folder and checks the mesh again here.
void run_example(const std::string& name, std::size_t min_caps) {
  const auto config_path = test::source_file("examples/" + name + ".json");
  REQUIRE(file_exists(config_path));
  const auto config = pipeline::read_pipeline_config(config_path);
  if (!file_exists(config.input)) {
    WARN("SKIPPED: the real image " << config.input << " of examples/" << name
                                     << ".json is absent (../shared/data is not next to the repository)");
    return;
  }
  test::Temp_dir dir("example");
  const auto out = dir / "out";
  const auto r = test::run_vasc("run \"" + config_path.string() + "\" --quiet --out \"" + out.string() + "\"");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto json = nlohmann::json::parse(read_file_bytes(out / "report.json"));
  CHECK(json["ok"].get<bool>());
  for (const auto& c : json["checks"]) {
    INFO(c.dump());
    CHECK(c["pass"].get<bool>());
  }
  // The mesh read back from its file passes the volume check against the surface it filled: the
  // remeshed one (remesh is on by default), else the capped one.
  const auto mesh = io::read_volume_mesh(out / "mesh.vtu");
  const auto filled = io::read_surface(out / (file_exists(out / "surface_remeshed.vtp") ? "surface_remeshed.vtp"
                                                                                        : "surface_capped.vtp"));
  volume::Check_volume_parameters cp;
  cp.conformity = volume::Conformity_requirement::identical; // TetGen -Y, the examples' mesher
  const auto report = volume::check_volume_mesh(mesh, filled.mesh, cp);
  INFO(volume::to_text(report));
  CHECK(report.passed());
  std::set<int> labels(mesh.boundary_labels.begin(), mesh.boundary_labels.end());
  CHECK(labels.count(1) == 1);              // the wall
  CHECK(labels.size() >= 1 + min_caps);     // and the caps: inlet and outlets
  double stage_seconds = 0;
  for (const auto& s : json["stages"])
    stage_seconds += s["seconds"].get<double>();
  WARN("examples/" << name << ".json: " << mesh.number_of_tetrahedra() << " tetrahedra, " << labels.size() - 1
                   << " caps, stages " << stage_seconds << " s");
}
} // namespace

TEST_CASE("vasc run examples/intracranial-carotid.json: PC-MRA speed image to a valid labelled mesh",
          "[pipeline][real-data][tool]") {
  run_example("intracranial-carotid", 3); // seeded: the ICA inlet, the MCA and ACA outlets
}

TEST_CASE("vasc run examples/vmtk-aorta.json: MR angiography of the aorta to a valid labelled mesh",
          "[pipeline][real-data][tool]") {
  run_example("vmtk-aorta", 3); // the aorta and the two iliacs
}

TEST_CASE("config: seeds as points or objects, window, binarize and grow options", "[pipeline][config]") {
  const auto c = pipeline::config_from_json(nlohmann::json::parse(R"({
    "input": "x.nii.gz",
    "segment": {"normalise": "window", "window": [-200, 800], "binarize": [0.4, 1.0], "opening": 1,
                "i_min": 0.45, "automatic": false,
                "seeds": [[1, 2, 3], {"voxel": [4, 5, 6], "i_min": 0.5, "opening": 2}, {"mm": [7, 8, 9]}]}})"),
                                            "/base");
  CHECK(c.input == "/base/x.nii.gz");
  CHECK(c.segment.window[0] == -200.0);
  REQUIRE(c.segment.binarize.has_value());
  CHECK((*c.segment.binarize)[0] == 0.4);
  CHECK(c.segment.opening == 1);
  REQUIRE(c.segment.i_min.has_value());
  REQUIRE(c.segment.seeds.size() == 3);
  CHECK_FALSE(c.segment.seeds[0].voxel);
  CHECK(c.segment.seeds[1].voxel);
  CHECK(c.segment.seeds[1].i_min.value() == 0.5);
  CHECK(c.segment.seeds[1].opening.value() == 2);
  CHECK(c.segment.seeds[2].position[2] == 9.0);
  // written back and read again: the same seeds
  const auto back = pipeline::config_from_json(pipeline::config_to_json(c), "/");
  REQUIRE(back.segment.seeds.size() == 3);
  CHECK(back.segment.seeds[1].voxel);
  CHECK(back.segment.seeds[1].opening.value() == 2);
  CHECK_FALSE(back.segment.seeds[2].i_min.has_value());

  auto message = [](const std::string& value) { return config_error("segment", value); };
  CHECK(message(R"({"seeds": [{"voxel": [1, 2, 3], "mm": [1, 2, 3]}]})").find("segment.seeds[0]") != std::string::npos);
  CHECK(message(R"({"seeds": [{"voxel": [1, 2, 3], "imin": 0.5}]})").find("segment.seeds[0].imin") != std::string::npos);
  CHECK(message(R"({"seeds": [[1, 2]]})").find("segment.seeds[0]") != std::string::npos);
  CHECK(message(R"({"seeds": [{"voxel": [1, 2, 3], "opening": 99}]})").find("segment.seeds[0].opening") != std::string::npos);
  CHECK(message(R"({"window": [800, -200]})").find("segment.window") != std::string::npos);
  CHECK(message(R"({"binarize": [0.5]})").find("segment.binarize") != std::string::npos);
  CHECK(message(R"({"i_min": 1.5})").find("segment.i_min") != std::string::npos);
}

TEST_CASE("config: the remesh keys are read with their defaults, written back, and a bad value names the key",
          "[pipeline][config][remesh][bad-input]") {
  const pipeline::Pipeline_config d;
  CHECK(d.remesh.enabled); // on by default since every example runs with it (doc/pipeline.md)
  CHECK(d.remesh.ridge_angle == 180.0); // label features: the tested path
  CHECK(d.remesh.curvature == 0.0);
  CHECK(d.remesh.across_diameter == 0.0);
  CHECK(d.remesh.gradation == 0.3);
  CHECK(d.remesh.min_size_rel == 0.25);
  const auto c = pipeline::config_from_json(nlohmann::json::parse(R"({"remesh": {"enabled": false, "size": 0.8,
      "placement": "linear", "ridge_angle": 40, "curvature": 0.5, "across_diameter": 8, "gradation": 0.2,
      "min_size_rel": 0.3}})"), "/");
  CHECK_FALSE(c.remesh.enabled);
  CHECK(c.remesh.size == 0.8);
  CHECK(c.remesh.placement == "linear");
  CHECK(c.remesh.ridge_angle == 40.0);
  CHECK(c.remesh.curvature == 0.5);
  CHECK(c.remesh.across_diameter == 8.0);
  CHECK(c.remesh.gradation == 0.2);
  CHECK(c.remesh.min_size_rel == 0.3);
  const auto j = pipeline::config_to_json(c);
  for (const char* key : {"enabled", "size", "placement", "ridge_angle", "curvature", "across_diameter", "gradation",
                          "min_size_rel"})
    CHECK(j["remesh"].contains(key));
  CHECK(pipeline::config_from_json(j, "/").remesh.across_diameter == 8.0);
  auto message = [](const std::string& value) { return config_error("remesh", value); };
  CHECK(message(R"({"ridge_angle": 200})").find("remesh.ridge_angle") != std::string::npos);
  CHECK(message(R"({"curvature": -1})").find("remesh.curvature") != std::string::npos);
  CHECK(message(R"({"across_diameter": "8"})").find("remesh.across_diameter") != std::string::npos);
  CHECK(message(R"({"gradation": 0})").find("remesh.gradation") != std::string::npos);
  CHECK(message(R"({"min_size_rel": 2})").find("remesh.min_size_rel") != std::string::npos);
  CHECK(message(R"({"size": -1})").find("remesh.size") != std::string::npos);
  CHECK(message(R"({"placement": "cubic"})").find("remesh.placement") != std::string::npos);
  CHECK(message(R"({"ridge": 30})").find("remesh.ridge") != std::string::npos);
}

TEST_CASE("vasc run with remesh.enabled: section 4 re-triangulation between capping and the volume mesh",
          "[pipeline][tool][remesh][slow]") {
  test::Temp_dir dir("runremesh");
  const auto out = dir / "out";
  {
    std::ofstream(dir / "r.json") << R"({"input": ")" << test::source_file("data/phantom_carotid.nii.gz").string()
                                  << R"(", "remesh": {"enabled": true, "curvature": 0.5, "gradation": 0.3}})";
  }
  const auto r = test::run_vasc("run \"" + (dir / "r.json").string() + "\" --quiet --out \"" + out.string() + "\"");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  REQUIRE(file_exists(out / "surface_remeshed.vtp"));
  {
    // the keys are honoured: the graded field was built, and the volume mesher was given it
    const auto json = nlohmann::json::parse(read_file_bytes(out / "report.json"));
    INFO(json.dump().substr(0, 4000));
    REQUIRE(json.contains("remesh"));
    REQUIRE(json["remesh"].contains("size_field"));
    CHECK(json["remesh"]["size_field"]["min_vertex_mm"].get<double>() <=
          json["remesh"]["size_field"]["max_vertex_mm"].get<double>());
    bool remesh_row = false, graded_volume = false;
    for (const auto& s : json["stages"]) {
      if (s["stage"] == "remesh")
        remesh_row = s["summary"].get<std::string>().find("size field") != std::string::npos;
      if (s["stage"] == "volume")
        graded_volume = s["summary"].get<std::string>().find("graded") != std::string::npos;
    }
    CHECK(remesh_row);
    CHECK(graded_volume);
  }
  const auto remeshed = io::read_surface(out / "surface_remeshed.vtp");
  const auto capped = io::read_surface(out / "surface_capped.vtp");
  CHECK(surface::check_surface(remeshed.mesh, {}).valid());
  // the caps survive as labels
  std::set<int> before, after;
  for (auto f : capped.mesh.faces())
    before.insert(capped.mesh.property_map<Surface_mesh::Face_index, int>(face_label_property).first[f]);
  for (auto f : remeshed.mesh.faces())
    after.insert(remeshed.mesh.property_map<Surface_mesh::Face_index, int>(face_label_property).first[f]);
  CHECK(before == after);
  // the volume mesh is made of (and checked against) the remeshed surface
  const auto mesh = io::read_volume_mesh(out / "mesh.vtu");
  volume::Check_volume_parameters cp;
  cp.conformity = volume::Conformity_requirement::identical;
  const auto report = volume::check_volume_mesh(mesh, remeshed.mesh, cp);
  INFO(volume::to_text(report));
  CHECK(report.passed());
  // --from volume reads the remeshed surface again
  const auto again = test::run_vasc("run \"" + (dir / "r.json").string() + "\" --quiet --out \"" + out.string() +
                                    "\" --from volume");
  INFO(again.output);
  CHECK(again.exit_code == 0);
  CHECK(io::read_volume_mesh(out / "mesh.vtu").number_of_tetrahedra() == mesh.number_of_tetrahedra());
}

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

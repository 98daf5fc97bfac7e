// Tests of the PNG writer, the MIP picture, the image summary and the io tools (vasc info, mip,
// convert).
#include "test_support.h"

#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/io/byte_order.h>
#include <cgal_vasc/io/compression.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/io/image_summary.h>
#include <cgal_vasc/io/mip.h>
#include <cgal_vasc/io/png.h>

#include <nlohmann/json.hpp>

#include <fstream>
#include <random>

using namespace cgal_vasc;
using namespace cgal_vasc::image;
namespace fs = std::filesystem;

namespace {
bool has_partial_files(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".partial") != std::string::npos)
      return true;
  return false;
}
} // namespace

TEST_CASE("png: encode/decode round trip for gray, RGB, RGBA; structure is valid", "[io][png]") {
  std::mt19937 rng(5);
  for (int channels : {1, 3, 4}) {
    io::Picture p(37, 23, channels);
    for (std::size_t n = 0; n < p.pixels.size(); ++n) // smooth gradients plus noise: every filter gets used
      p.pixels[n] = static_cast<std::uint8_t>((n % 97) * 2 + (rng() % 5));
    const std::string png = io::encode_png(p);
    CHECK(png.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0);
    CHECK(png.compare(12, 4, "IHDR") == 0);
    CHECK(io::read_be<std::uint32_t>(png, 16, "png") == 37u);
    CHECK(io::read_be<std::uint32_t>(png, 20, "png") == 23u);
    CHECK(png.compare(png.size() - 8, 4, "IEND") == 0);
    const io::Picture back = io::decode_png(png, "p.png");
    CHECK(back.width == 37);
    CHECK(back.height == 23);
    CHECK(back.channels == channels);
    CHECK(back.pixels == p.pixels);
  }
  // Bad input.
  CHECK_THROWS_AS(io::encode_png(io::Picture(0, 5, 3)), Invalid_input);
  io::Picture two(3, 3, 2);
  CHECK_THROWS_AS(io::encode_png(two), Invalid_input);
  std::string png = io::encode_png(io::Picture(4, 4, 3, 7));
  std::string bad = png;
  bad[30] ^= 1; // inside the IHDR data: CRC mismatch
  CHECK_THROWS_AS(io::decode_png(bad, "bad.png"), Format_error);
  CHECK_THROWS_AS(io::decode_png(png.substr(0, png.size() - 12), "cut.png"), Format_error);
  CHECK_THROWS_AS(io::decode_png("GIF89a", "x.gif"), Format_error);
}

TEST_CASE("mip: projections, physical aspect ratio, windows, label overlay", "[io][mip]") {
  // A 20 x 10 x 5 image with spacing 1 x 2 x 4 mm: every panel is 20 mm wide or tall.
  Image_geometry g;
  g.dims = {20, 10, 5};
  g.spacing = {1.0, 2.0, 4.0};
  Image<float> im(g, 0.0f);
  im(3, 4, 2) = 100.0f; // one bright voxel
  Label_image labels(g, 0);
  for (std::size_t k = 0; k < 5; ++k)
    for (std::size_t j = 0; j < 10; ++j)
      for (std::size_t i = 10; i < 20; ++i)
        labels(i, j, k) = 2;
  io::Mip_parameters p;
  p.pixel_mm = 1.0;
  p.gap_px = 2;
  p.window_min = 0;
  p.window_max = 100;
  const io::Picture pic = io::mip_picture(im, nullptr, p);
  // Panels: along k 20 x 20 px, along j 20 x 20, along i 20 x 20 (physical mm at 1 mm/px).
  CHECK(pic.width == 20 + 20 + 20 + 2 * 2);
  CHECK(pic.height == 20);
  // The bright voxel shows in each panel at its physical position: panel 0 at (i, j) = (3, 4)
  // -> pixels x 3, y 8..9; panel 1 at (i, k) = (3, 2) with k up -> y = 20 - 4*3 .. ; panel 2 at (j, k).
  CHECK(pic.at(3, 8)[0] == 255);
  CHECK(pic.at(3, 9)[0] == 255);
  CHECK(pic.at(10, 10)[0] == 0);
  CHECK(pic.at(22 + 3, 9)[0] == 255); // k = 2 spans y 8..11
  CHECK(pic.at(44 + 8, 9)[0] == 255); // j = 4 spans x 8..9
  // With labels (outline): the region i >= 10 is outlined in label 2's colour, its inside untouched.
  const io::Picture lab = io::mip_picture(im, &labels, p);
  const auto green = io::mip_label_colour(2);
  CHECK(std::equal(green.begin(), green.end(), lab.at(10, 5)));
  CHECK(lab.at(15, 10)[1] == 0);
  p.label_style = io::Label_style::fill;
  const io::Picture filled = io::mip_picture(im, &labels, p);
  CHECK(filled.at(15, 10)[1] > 0);
  CHECK(filled.at(15, 10)[1] < green[1]);
  CHECK(filled.at(5, 10)[1] == 0);
  // Negative rescale slope: the projection follows real values (a minimum of stored values).
  Image<std::int16_t> s(g, 10);
  s(3, 4, 2) = 0; // real = -1 * stored + 0: this voxel is the brightest
  Any_image any{Any_image::Variant(s), -1.0, 0.0};
  p.window_min = -10;
  p.window_max = 0;
  const io::Picture neg = io::mip_picture(any, nullptr, p);
  CHECK(neg.at(3, 8)[0] == 255);
  CHECK(neg.at(10, 10)[0] == 0);
  // Bad input.
  Label_image wrong(Image_geometry{{5, 5, 5}}, 0);
  CHECK_THROWS_AS(io::mip_picture(im, &wrong, p), Invalid_input);
  p.window_min = 5;
  p.window_max = 5;
  CHECK_THROWS_AS(io::mip_picture(im, nullptr, p), Invalid_input);
}

TEST_CASE("image summary: exact statistics on known images", "[io][info]") {
  Image_geometry g;
  g.dims = {10, 10, 1};
  Image<std::int16_t> s(g, 0);
  for (std::size_t v = 0; v < 100; ++v)
    s[v] = static_cast<std::int16_t>(v); // 0..99
  const io::Image_summary a = io::summarize_image(Any_image{Any_image::Variant(s), 2.0, 1.0}, 10);
  CHECK(a.min == 1.0);
  CHECK(a.max == 199.0);
  CHECK(a.mean == Approx(100.0));
  CHECK(a.percentiles[3].second == 2.0 * 50 + 1); // median: rank round(0.5 * 99) = 50
  CHECK(a.histogram == std::vector<std::size_t>(10, 10));
  Image<float> f(g, 1.0f);
  f[7] = std::nanf("");
  f[9] = -INFINITY;
  f[50] = 3.0f;
  const io::Image_summary b = io::summarize_image(Any_image{Any_image::Variant(f)}, 4);
  CHECK(b.non_finite == 2);
  CHECK(b.first_non_finite == 7);
  CHECK(b.max == 3.0);
  CHECK(b.percentiles.back().second == 1.0);
  Image<std::uint8_t> l(g, 0);
  l[3] = 5;
  const io::Image_summary c = io::summarize_image(Any_image{Any_image::Variant(l)});
  REQUIRE(c.distinct.size() == 2);
  CHECK(c.distinct[1] == std::pair<double, std::size_t>(5.0, 1));
}

TEST_CASE("vasc info: text and JSON on the real aorta", "[io][tool][real-data]") {
  const auto file = test::shared_data("vmtk-aorta-mra/aorta.mha").string();
  const auto text = test::run_vasc("info \"" + file + "\"");
  CHECK(text.exit_code == 0);
  CHECK(text.output.find("157 x 393 x 34") != std::string::npos);
  CHECK(text.output.find("MetaImage") != std::string::npos);
  const auto js = test::run_vasc("info --json \"" + file + "\"");
  REQUIRE(js.exit_code == 0);
  const auto j = nlohmann::json::parse(js.output);
  CHECK(j["dimensions"] == nlohmann::json::array({157, 393, 34}));
  CHECK(j["voxel_type"] == "float32");
  CHECK(j["max"].get<double>() == Approx(2570.204833984375));
  CHECK(j["non_finite"] == 0);
  CHECK(j["histogram"]["counts"].size() == 16);
}

TEST_CASE("vasc mip and convert: outputs, exit codes, nothing left on failure", "[io][tool]") {
  test::Temp_dir dir("imageio_tool");
  Image_geometry g;
  g.dims = {12, 9, 6};
  g.spacing = {0.5, 0.5, 1.0};
  g.direction = {-1, 0, 0, 0, -1, 0, 0, 0, 1};
  Image<float> im(g, 1.5f); // not integers: never taken for labels
  im(6, 4, 3) = 50.0f;
  io::write_image(dir / "in.mha", im);
  Label_image lab(g, 0);
  lab(6, 4, 3) = 1;
  io::write_image(dir / "lab.nii.gz", lab);

  auto r = test::run_vasc("mip \"" + (dir / "in.mha").string() + "\" \"" + (dir / "m.png").string() + "\" --labels \"" +
                          (dir / "lab.nii.gz").string() + "\" --window 0,50 --size 64");
  INFO(r.output);
  CHECK(r.exit_code == 0);
  const io::Picture pic = io::decode_png(read_file_bytes(dir / "m.png"), "m.png");
  CHECK(pic.height == 64);

  r = test::run_vasc("convert \"" + (dir / "in.mha").string() + "\" \"" + (dir / "out.nii.gz").string() + "\"");
  CHECK(r.exit_code == 0);
  const Any_image back = io::read_image(dir / "out.nii.gz");
  CHECK(std::get<Image<float>>(back.stored).values() == im.values());

  // Failures: exit code 1, a one-line error, and no output file.
  r = test::run_vasc("convert \"" + (dir / "missing.mha").string() + "\" \"" + (dir / "x.nii").string() + "\"");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("error") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "x.nii"));
  r = test::run_vasc("convert \"" + (dir / "in.mha").string() + "\" \"" + (dir / "x.inr").string() + "\"");
  CHECK(r.exit_code == 1); // INRIMAGE cannot hold the direction matrix
  CHECK_FALSE(fs::exists(dir / "x.inr"));
  r = test::run_vasc("convert \"" + (dir / "in.mha").string() + "\" \"" + (dir / "x.jpg").string() + "\"");
  CHECK(r.exit_code == 1);
  CHECK_FALSE(fs::exists(dir / "x.jpg"));
  r = test::run_vasc("mip \"" + (dir / "in.mha").string() + "\" \"" + (dir / "m2.png").string() + "\" --labels \"" +
                     (dir / "in.mha").string() + "\"");
  CHECK(r.exit_code == 1); // a gray image is not a label image
  CHECK_FALSE(fs::exists(dir / "m2.png"));
  r = test::run_vasc("mip \"" + (dir / "in.mha").string() + "\" \"" + (dir / "m3.png").string() + "\" --window 5");
  CHECK(r.exit_code == 1);
  CHECK_FALSE(fs::exists(dir / "m3.png"));
  // NaN input: refused by convert unless allowed; reported by info.
  im(1, 1, 1) = std::nanf("");
  io::write_image(dir / "nan.mha", im);
  r = test::run_vasc("convert \"" + (dir / "nan.mha").string() + "\" \"" + (dir / "nan.vti").string() + "\"");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("NaN") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "nan.vti"));
  r = test::run_vasc("convert --allow-non-finite \"" + (dir / "nan.mha").string() + "\" \"" + (dir / "nan.vti").string() + "\"");
  CHECK(r.exit_code == 0);
  r = test::run_vasc("info --json \"" + (dir / "nan.vti").string() + "\"");
  CHECK(r.exit_code == 0);
  CHECK(nlohmann::json::parse(r.output)["non_finite"] == 1);
  CHECK_FALSE(has_partial_files(dir.path()));
  // Truncated input gives exit 1 naming the file.
  const std::string bytes = read_file_bytes(dir / "in.mha");
  { std::ofstream(dir / "cut.mha", std::ios::binary) << bytes.substr(0, bytes.size() / 2); }
  r = test::run_vasc("info \"" + (dir / "cut.mha").string() + "\"");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("cut.mha") != std::string::npos);
}

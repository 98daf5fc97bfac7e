// Tests of the image readers and writers: every real image of ../shared/data, round trips of
// every writer, and bad input. Expected numbers were computed once, independently, with a
// python3 script using only struct/zlib/gzip/array (values read straight from the file bytes).
#include "test_support.h"

#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/io/byte_order.h>
#include <cgal_vasc/io/compression.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/io/vmtk_convention.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <random>

using namespace cgal_vasc;
using namespace cgal_vasc::image;
namespace fs = std::filesystem;

namespace {

struct Stats {
  double min = 0, max = 0, sum = 0;
  std::size_t count = 0;
};

template <class T>
Stats stats_of(const Image<T>& im) {
  Stats s;
  s.min = s.max = double(im[0]);
  for (std::size_t v = 0; v < im.size(); ++v) {
    const double x = double(im[v]);
    s.min = std::min(s.min, x);
    s.max = std::max(s.max, x);
    s.sum += x;
  }
  s.count = im.size();
  return s;
}

template <class T>
const Image<T>& as(const Any_image& any) {
  REQUIRE(std::holds_alternative<Image<T>>(any.stored));
  return std::get<Image<T>>(any.stored);
}

void write_text(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary);
  out << s;
}

std::string read_text(const fs::path& p) { return read_file_bytes(p); }

// `good` with its first `from` replaced by `to`, written to `path` (a bad-input variant of a good file).
fs::path write_variant(const fs::path& path, const std::string& good, const std::string& from, const std::string& to) {
  std::string b = good;
  const auto p = b.find(from);
  REQUIRE(p != std::string::npos);
  b.replace(p, from.size(), to);
  write_text(path, b);
  return path;
}

/// Checks that reading `file` throws exactly `E` with a message naming the file (and `part`).
template <class E>
void require_refused(const fs::path& file, const std::string& part = "") {
  INFO("file " << file.string());
  try {
    (void)io::read_image(file);
    FAIL("accepted bad input " << file.string());
  } catch (const E& e) {
    const std::string m = e.what();
    INFO("message: " << m);
    CHECK(m.find(file.filename().string()) != std::string::npos);
    if (!part.empty())
      CHECK(m.find(part) != std::string::npos);
  } catch (const std::exception& e) {
    FAIL("wrong exception type for " << file.string() << ": " << e.what());
  }
}

template <class T>
Image<T> random_image(const Image_geometry& g, unsigned seed) {
  Image<T> im(g);
  std::mt19937 rng(seed);
  for (std::size_t v = 0; v < im.size(); ++v) {
    if constexpr (std::is_floating_point_v<T>)
      im[v] = static_cast<T>(std::uniform_real_distribution<double>(-1e3, 1e3)(rng)) / T(3);
    else
      im[v] = static_cast<T>(std::uniform_int_distribution<long long>(std::numeric_limits<T>::lowest(),
                                                                    std::numeric_limits<T>::max())(rng));
  }
  // Extremes of the type survive too.
  im[0] = std::numeric_limits<T>::lowest();
  im[1] = std::numeric_limits<T>::max();
  return im;
}

Image_geometry test_geometry(bool rotated) {
  Image_geometry g;
  g.dims = {7, 5, 3};
  g.spacing = {0.5, 0.75, 1.25};
  g.origin = {-10.25, 3.5, 101.0};
  if (rotated) // 90 degrees about z then a flip of k: exactly representable, det = -1
    g.direction = {0, -1, 0, 1, 0, 0, 0, 0, -1};
  return g;
}

void check_same_geometry(const Image_geometry& a, const Image_geometry& b, double tolerance) {
  CHECK(a.dims == b.dims);
  for (int i = 0; i < 3; ++i) {
    CHECK(a.spacing[i] == Approx(b.spacing[i]).margin(tolerance).epsilon(0));
    CHECK(a.origin[i] == Approx(b.origin[i]).margin(tolerance).epsilon(0));
  }
  for (int i = 0; i < 9; ++i)
    CHECK(a.direction[i] == Approx(b.direction[i]).margin(tolerance).epsilon(0));
}

template <class T>
void check_round_trip(const fs::path& file, const Image<T>& im, const io::Image_write_options& options,
                      double geometry_tolerance) {
  INFO("round trip through " << file.filename().string());
  io::write_image(file, im, options);
  const Any_image back = io::read_image(file, io::Image_read_options{true});
  CHECK_FALSE(back.has_rescale());
  const Image<T>& b = as<T>(back);
  check_same_geometry(b.geometry(), im.geometry(), geometry_tolerance);
  CHECK(std::memcmp(b.data(), im.data(), im.size() * sizeof(T)) == 0);
}

} // namespace

// --------------------------------------------------------------------------------------- real data

TEST_CASE("real data: vmtk aorta.mha (zlib MetaImage, TransformMatrix, Offset)", "[io][real-data]") {
  const Any_image any = io::read_image(test::shared_data("vmtk-aorta-mra/aorta.mha"));
  const auto& im = as<float>(any);
  const auto& g = im.geometry();
  CHECK(g.dims == std::array<std::size_t, 3>{157, 393, 34});
  CHECK(g.spacing[0] == 0.878906);
  CHECK(g.spacing[1] == 0.878906);
  CHECK(g.spacing[2] == 1.50009);
  CHECK(g.origin == Vec3{-156.445, -24.6094, 0});
  CHECK(g.direction == Mat3{-1, 0, 0, 0, -1, 0, 0, 0, 1});
  CHECK_FALSE(any.has_rescale());
  const Stats s = stats_of(im);
  CHECK(s.min == 0.0);
  CHECK(s.max == 2570.204833984375);
  CHECK(s.sum / double(s.count) == Approx(282.72507464342067).epsilon(1e-9));
  CHECK(im(0, 0, 0) == 385.83599853515625f);
  CHECK(im(78, 196, 17) == 1846.1519775390625f);
  CHECK(im(156, 392, 33) == 28.082998275756836f);
  CHECK(im(75, 130, 16) == 2015.8709716796875f);
  // World of voxel (1, 2, 3): Offset + D diag(spacing) index.
  const Vec3 w = g.index_to_world(Index3{1, 2, 3});
  CHECK(w[0] == Approx(-156.445 - 0.878906));
  CHECK(w[1] == Approx(-24.6094 - 2 * 0.878906));
  CHECK(w[2] == Approx(3 * 1.50009));
}

TEST_CASE("real data: vmtk level set, and the VMTK surface convention", "[io][real-data]") {
  const Any_image any = io::read_image(test::shared_data("vmtk-aorta-mra/aorta-final-levelset.mha"));
  const auto& phi = as<float>(any);
  const Stats s = stats_of(phi);
  CHECK(s.min == -3.5156240463256836);
  CHECK(s.max == 3.5156240463256836);
  CHECK(s.sum / double(s.count) == Approx(3.4717339510934693).epsilon(1e-9));
  CHECK(phi(75, 130, 16) == -3.5156240463256836f);
  CHECK(phi(0, 0, 0) == 3.5156240463256836f);

  // aorta-surface.stl (binary STL) is VMTK's zero level set: under lps = vmtk_to_lps(g, p) its
  // vertices must sample the level set at ~0; read naively as LPS they fall outside the grid.
  const std::string stl = read_file_bytes(test::shared_data("vmtk-aorta-mra/aorta-surface.stl"));
  REQUIRE(stl.size() >= 84);
  const auto triangles = io::read_le<std::uint32_t>(stl, 80, "stl");
  REQUIRE(stl.size() == 84 + 50 * std::size_t(triangles));
  const auto& g = phi.geometry();
  auto sample = [&](const Vec3& c, double& out) {
    const double fi = std::floor(c[0]), fj = std::floor(c[1]), fk = std::floor(c[2]);
    if (fi < 0 || fj < 0 || fk < 0 || fi + 1 >= double(g.dims[0]) || fj + 1 >= double(g.dims[1]) ||
        fk + 1 >= double(g.dims[2]))
      return false;
    const double ti = c[0] - fi, tj = c[1] - fj, tk = c[2] - fk;
    out = 0;
    for (int d = 0; d < 8; ++d) {
      const int di = d & 1, dj = (d >> 1) & 1, dk = (d >> 2) & 1;
      const double w = (di ? ti : 1 - ti) * (dj ? tj : 1 - tj) * (dk ? tk : 1 - tk);
      out += w * phi(std::size_t(fi) + di, std::size_t(fj) + dj, std::size_t(fk) + dk);
    }
    return true;
  };
  double worst = 0;
  std::size_t naive_inside = 0, checked = 0;
  for (std::size_t t = 0; t < triangles; t += 3) {
    for (int v = 0; v < 3; ++v) {
      const std::size_t o = 84 + 50 * t + 12 + 12 * std::size_t(v);
      const Vec3 p{io::read_le<float>(stl, o, "stl"), io::read_le<float>(stl, o + 4, "stl"),
                   io::read_le<float>(stl, o + 8, "stl")};
      const Vec3 lps = io::vmtk_to_lps(g, p);
      const Vec3 back = io::lps_to_vmtk(g, lps);
      CHECK(back[0] == Approx(p[0]).margin(1e-9));
      double value = 0;
      REQUIRE(sample(g.world_to_index(lps), value));
      worst = std::max(worst, std::abs(value));
      ++checked;
      double naive = 0;
      if (sample(g.world_to_index(p), naive) && std::abs(naive) < 0.5)
        ++naive_inside;
    }
  }
  INFO("max |phi| at " << checked << " surface vertices: " << worst);
  CHECK(worst < 1e-3);
  CHECK(naive_inside == 0);
  // For aorta.mha the map is (x, y, z) -> (-x, -y, z).
  const Vec3 q = io::lps_to_vmtk(g, Vec3{-200.0, -100.0, 20.0});
  CHECK(q[0] == Approx(200.0));
  CHECK(q[1] == Approx(100.0));
  CHECK(q[2] == Approx(20.0));
}

TEST_CASE("real data: carotid.vtk (VTK legacy big-endian, scalars then vectors)", "[io][real-data]") {
  const Any_image any = io::read_image(test::shared_data("intracranial-pcmra/carotid.vtk"));
  const auto& im = as<float>(any);
  CHECK(im.geometry().dims == std::array<std::size_t, 3>{76, 49, 45});
  CHECK(im.geometry().spacing == Vec3{1, 1, 1});
  CHECK(im.geometry().origin == Vec3{100, 80, 1});
  const Stats s = stats_of(im);
  CHECK(s.min == 0.0);
  CHECK(s.max == 580.0);
  CHECK(s.sum == 16598647.0);
  CHECK(im(0, 0, 0) == 57.0f);
  CHECK(im(38, 24, 22) == 162.0f);
  CHECK(im(75, 48, 44) == 128.0f);
}

TEST_CASE("real data: AVM.nii.gz (uint8 with scl_slope, sform, RAS -> LPS)", "[io][real-data]") {
  const Any_image any = io::read_image(test::shared_data("cta-brain-avm/AVM.nii.gz"));
  const auto& im = as<std::uint8_t>(any);
  const auto& g = im.geometry();
  CHECK(g.dims == std::array<std::size_t, 3>{337, 319, 154});
  CHECK(g.spacing[0] == Approx(0.5468999743461609).epsilon(1e-12));
  CHECK(g.spacing[2] == 1.0);
  CHECK(any.slope == Approx(2.208627462387085).epsilon(1e-12));
  CHECK(any.intercept == 0.0);
  CHECK(g.origin[0] == Approx(73.39768981933594).epsilon(1e-12));
  CHECK(g.origin[1] == Approx(69.69419860839844).epsilon(1e-12));
  CHECK(g.origin[2] == Approx(-64.11000061035156).epsilon(1e-12));
  CHECK(g.direction == Mat3{-1, 0, 0, 0, -1, 0, 0, 0, 1});
  const Stats s = stats_of(im);
  CHECK(s.max == 255);
  CHECK(s.sum == 37963473.0);
  CHECK(im(92, 149, 7) == 255);
  CHECK(im(103, 149, 0) == 60);
  CHECK(im(102, 149, 0) == 0);
  CHECK(to_float(any)(103, 149, 0) == Approx(60 * 2.208627462387085));
}

TEST_CASE("real data: aortic dissection CT and labels (int16 HU, sform code 2, extensions)", "[io][real-data]") {
  const Any_image ct = io::read_image(test::shared_data("cta-aortic-dissection/ct_cropped.nii.gz"));
  const auto& im = as<std::int16_t>(ct);
  const auto& g = im.geometry();
  CHECK(g.dims == std::array<std::size_t, 3>{120, 126, 164});
  CHECK(g.spacing == Vec3{1.5, 1.5, 1.5});
  CHECK(g.direction == Mat3{1, 0, 0, 0, 1, 0, 0, 0, 1});
  CHECK(g.origin[0] == -71.658203125);
  CHECK(g.origin[1] == -255.658203125);
  CHECK(g.origin[2] == Approx(540.2000122070312).epsilon(1e-12));
  const Stats s = stats_of(im);
  CHECK(s.min == -1078);
  CHECK(s.max == 3343);
  CHECK(s.sum == -497705824.0);
  CHECK(im(0, 0, 0) == -108);
  CHECK(im(60, 63, 82) == 422);
  CHECK(im(119, 125, 163) == 66);
  CHECK(im(40, 7, 96) == 3343);

  const std::map<std::string, std::pair<double, double>> labels{{"T716_aorta_true_false_lumen.nii.gz", {2, 109935}},
                                                                {"aorta.nii.gz", {1, 72810}},
                                                                {"brachiocephalic_trunk.nii.gz", {1, 1720}}};
  for (const auto& [name, expected] : labels) {
    INFO(name);
    const Any_image lab = io::read_image(test::shared_data("cta-aortic-dissection/" + name));
    const auto& l = as<std::uint8_t>(lab);
    check_same_geometry(l.geometry(), g, 0.0);
    const Stats ls = stats_of(l);
    CHECK(ls.max == expected.first);
    CHECK(ls.sum == expected.second);
  }
  const Any_image t716_any = io::read_image(test::shared_data("cta-aortic-dissection/T716_aorta_true_false_lumen.nii.gz"));
    const auto& t716 = as<std::uint8_t>(t716_any);
  CHECK(t716(50, 71, 0) == 2);
  CHECK(t716(46, 67, 0) == 1);
}

TEST_CASE("real data: CGAL INRIMAGE skull_2.9.inr and liver.inr.gz", "[io][real-data]") {
  const Any_image skull = io::read_image(test::shared_data("cgal-images/skull_2.9.inr"));
  const auto& s = as<float>(skull);
  CHECK(s.geometry().dims == std::array<std::size_t, 3>{64, 64, 64});
  CHECK(s.geometry().spacing == Vec3{3.943050, 3.943050, 3.650790});
  const Stats ss = stats_of(s);
  CHECK(ss.min == 2.1714551543591115e-13);
  CHECK(ss.max == 5.428802490234375);
  CHECK(ss.sum / double(ss.count) == Approx(0.5962131742832393).epsilon(1e-9));
  CHECK(s(0, 0, 0) == 1.6116002976573895e-10f);
  CHECK(s(32, 32, 32) == 1.360255479812622f);
  CHECK(s(20, 40, 30) == 2.7659761905670166f);

  const Any_image liver = io::read_image(test::shared_data("cgal-images/liver.inr.gz"));
  const auto& l = as<std::uint8_t>(liver);
  CHECK(l.geometry().dims == std::array<std::size_t, 3>{438, 353, 165});
  CHECK(l.geometry().spacing == Vec3{0.617188, 0.617188, 1.33333});
  std::map<int, std::size_t> histogram;
  for (std::size_t v = 0; v < l.size(); ++v)
    ++histogram[l[v]];
  // The file has two stray voxels of value 84 besides the labels 0/85/127/255.
  CHECK(histogram == std::map<int, std::size_t>{{0, 22019024}, {84, 2}, {85, 17702}, {127, 314086}, {255, 3160496}});
  CHECK(l(219, 176, 82) == 255);
  CHECK(l(99, 165, 33) == 255);
  CHECK(l(153, 237, 11) == 127);
}

// --------------------------------------------------------------------------------------- round trips

TEMPLATE_TEST_CASE("round trip: every writer keeps values and geometry", "[io][round-trip]", std::uint8_t,
                   std::int8_t, std::uint16_t, std::int16_t, std::uint32_t, std::int32_t, float, double) {
  test::Temp_dir dir("imageio_rt");
  const auto straight = random_image<TestType>(test_geometry(false), 17);
  const auto rotated = random_image<TestType>(test_geometry(true), 23);
  io::Image_write_options plain;
  plain.compress = false;
  io::Image_write_options compressed;
  // NIfTI keeps geometry in float32 (our test numbers are exact in float); the rest is exact.
  for (const char* name : {"a.nii", "a.nii.gz"})
    check_round_trip(dir / name, rotated, plain, 1e-7);
  for (const char* name : {"a.mha", "a.mhd"}) {
    check_round_trip(dir / name, rotated, plain, 0.0);
    check_round_trip(dir / name, rotated, compressed, 0.0);
  }
  for (const char* name : {"a.inr", "a.inr.gz"})
    check_round_trip(dir / name, straight, plain, 0.0);
  check_round_trip(dir / "a.vtk", straight, plain, 0.0);
  io::Image_write_options ascii;
  ascii.vtk_ascii = true;
  check_round_trip(dir / "ascii.vtk", straight, ascii, 0.0);
  for (auto encoding : {io::Vti_encoding::ascii, io::Vti_encoding::inline_base64, io::Vti_encoding::appended_raw,
                        io::Vti_encoding::appended_base64})
    for (bool compress : {false, true})
      for (bool uint64 : {false, true}) {
        io::Image_write_options o;
        o.vti_encoding = encoding;
        o.compress = compress;
        o.vti_header_uint64 = uint64;
        o.vti_block_size = 64; // several zlib blocks, the last one partial
        check_round_trip(dir / "a.vti", rotated, o, 0.0);
      }
  // Nothing but the outputs is left behind (no temporary files).
  for (const auto& entry : fs::directory_iterator(dir.path()))
    CHECK(entry.path().filename().string().find(".partial") == std::string::npos);
}

TEST_CASE("round trip: files larger than the readers' first read (data fetched from the file)", "[io][round-trip]") {
  test::Temp_dir dir("imageio_big");
  Image_geometry g = test_geometry(true);
  g.dims = {128, 96, 40}; // 1.9 MB of float32: beyond the 1 MiB first read
  const auto im = random_image<float>(g, 41);
  for (bool compress : {false, true}) {
    io::Image_write_options o;
    o.compress = compress;
    o.vti_block_size = 1 << 18;
    for (const char* name : {"big.vti", "big.mha", "big.nii", "big.nii.gz"})
      check_round_trip(dir / name, im, o, std::string(name).find(".nii") != std::string::npos ? 1e-7 : 0.0);
    const std::string bytes = read_text(dir / "big.vti");
    write_text(dir / "big_cut.vti", bytes.substr(0, bytes.size() - 1000));
    require_refused<Format_error>(dir / "big_cut.vti", "truncated");
  }
  Image_geometry straight = test_geometry(false);
  straight.dims = g.dims;
  const auto im2 = random_image<std::int16_t>(straight, 43);
  for (const char* name : {"big.vtk", "big.inr", "big.inr.gz"})
    check_round_trip(dir / name, im2, {}, 0.0);
}

TEST_CASE("round trip: rescale, qform path, gz detection, multi-piece vti", "[io][round-trip]") {
  test::Temp_dir dir("imageio_rt2");
  Image_geometry g = test_geometry(true);
  Image<std::uint8_t> im(g, 0);
  for (std::size_t v = 0; v < im.size(); ++v)
    im[v] = static_cast<std::uint8_t>(v * 7);
  Any_image any{Any_image::Variant(im), 2.5, -10.0};
  io::write_image(dir / "r.nii.gz", any);
  const Any_image back = io::read_image(dir / "r.nii.gz");
  CHECK(back.slope == 2.5);
  CHECK(back.intercept == -10.0);
  CHECK(as<std::uint8_t>(back).values() == im.values());
  // Formats without a rescale get the real values as float32.
  io::write_image(dir / "r.mha", any);
  const Any_image real_any = io::read_image(dir / "r.mha");
    const auto& real = as<float>(real_any);
  CHECK(real[3] == float(2.5 * 21 - 10.0));

  // qform only: clear sform_code in the header, the geometry must come back from the quaternion.
  std::string bytes = read_text(dir / "r.nii.gz");
  bytes = io::gzip_decompress(bytes, "r");
  const std::int16_t zero = 0;
  std::memcpy(&bytes[254], &zero, 2);
  write_text(dir / "q.nii", bytes);
  check_same_geometry(io::read_image(dir / "q.nii").geometry(), g, 1e-6);
  // A non-orthonormal (sheared) direction has no qform: sform only.
  Image_geometry sheared = g;
  sheared.direction = {1, 0.6, 0, 0, 0.8, 0, 0, 0, 1};
  io::write_image(dir / "s.nii", Image<float>(sheared, 1.0f));
  check_same_geometry(io::read_image(dir / "s.nii").geometry(), sheared, 1e-6);

  // A .nii that is really gzip-compressed, and a .nii.gz that is not: the magic decides.
  fs::copy_file(dir / "r.nii.gz", dir / "gz_named_plain.nii");
  CHECK(as<std::uint8_t>(io::read_image(dir / "gz_named_plain.nii")).values() == im.values());

  // Big-endian NIfTI (swapped header and data) reads the same.
  {
    std::string be = io::gzip_decompress(read_text(dir / "r.nii.gz"), "r");
    auto swap_at = [&](std::size_t off, std::size_t size) { std::reverse(be.begin() + long(off), be.begin() + long(off + size)); };
    swap_at(0, 4);
    for (std::size_t o = 40; o < 40 + 16; o += 2) swap_at(o, 2);
    swap_at(70, 2); swap_at(72, 2);
    for (std::size_t o = 76; o < 76 + 32; o += 4) swap_at(o, 4);
    swap_at(108, 4); swap_at(112, 4); swap_at(116, 4);
    swap_at(252, 2); swap_at(254, 2);
    for (std::size_t o = 256; o < 328; o += 4) swap_at(o, 4);
    write_text(dir / "be.nii", be);
    const Any_image b = io::read_image(dir / "be.nii");
    CHECK(as<std::uint8_t>(b).values() == im.values());
    CHECK(b.slope == 2.5);
    check_same_geometry(b.geometry(), g, 1e-7);
  }

  // Big-endian MetaImage.
  {
    Image<std::int16_t> s(test_geometry(false));
    for (std::size_t v = 0; v < s.size(); ++v)
      s[v] = static_cast<std::int16_t>(int(v) * 300 - 20000);
    std::string raw(reinterpret_cast<const char*>(s.data()), s.size() * 2);
    io::byte_swap_in_place(raw.data(), s.size(), 2);
    write_text(dir / "be.mha", "ObjectType = Image\nNDims = 3\nBinaryData = True\nElementByteOrderMSB = True\n"
                               "DimSize = 7 5 3\nElementSpacing = 0.5 0.75 1.25\nOffset = -10.25 3.5 101\n"
                               "ElementType = MET_SHORT\nElementDataFile = LOCAL\n" + raw);
    const Any_image r_any = io::read_image(dir / "be.mha");
    const auto& r = as<std::int16_t>(r_any);
    CHECK(r.values() == s.values());
    check_same_geometry(r.geometry(), s.geometry(), 0.0);
    // ASCII MetaImage data in a separate file.
    std::string text;
    for (std::size_t v = 0; v < s.size(); ++v)
      text += std::to_string(s[v]) + (v % 7 == 6 ? "\n" : " ");
    write_text(dir / "ascii_data.txt", text);
    write_text(dir / "ascii.mhd", "ObjectType = Image\nNDims = 3\nBinaryData = False\nDimSize = 7 5 3\n"
                                  "ElementType = MET_SHORT\nElementDataFile = ascii_data.txt\n");
    CHECK(as<std::int16_t>(io::read_image(dir / "ascii.mhd")).values() == s.values());
  }

  // A .vti in two pieces (as parallel VTK writers produce: overlapping by one layer of points).
  {
    std::string x = "<?xml version=\"1.0\"?>\n<!-- two pieces -->\n<VTKFile type=\"ImageData\" version=\"0.1\">\n"
                    "<ImageData WholeExtent=\"0 2 0 1 0 3\" Origin=\"1 2 3\" Spacing=\"1 1 2\">\n";
    std::vector<float> expected(3 * 2 * 4);
    for (std::size_t v = 0; v < expected.size(); ++v)
      expected[v] = float(v) + 0.5f;
    for (int piece = 0; piece < 2; ++piece) {
      const int k0 = piece == 0 ? 0 : 1, k1 = piece == 0 ? 1 : 3;
      x += "<Piece Extent=\"0 2 0 1 " + std::to_string(k0) + " " + std::to_string(k1) + "\">\n<PointData Scalars=\"s\">\n";
      x += "<DataArray type=\"Float32\" Name=\"v\" NumberOfComponents=\"3\" format=\"ascii\">";
      for (int k = k0; k <= k1; ++k)
        for (int n = 0; n < 6 * 3; ++n)
          x += "9 ";
      x += "</DataArray>\n<DataArray type=\"Float32\" Name=\"s\" format=\"ascii\">\n";
      for (int k = k0; k <= k1; ++k)
        for (int n = 0; n < 6; ++n)
          x += std::to_string(expected[std::size_t(6 * k + n)]) + " ";
      x += "\n</DataArray>\n</PointData>\n<CellData></CellData>\n</Piece>\n";
    }
    x += "</ImageData>\n</VTKFile>\n";
    write_text(dir / "pieces.vti", x);
    const Any_image p_any = io::read_image(dir / "pieces.vti");
    const auto& p = as<float>(p_any);
    CHECK(p.values() == expected);
    CHECK(p.geometry().origin == Vec3{1, 2, 3});
    // A WholeExtent that does not start at 0 moves the origin: world = Origin + Spacing * extent index.
    write_text(dir / "shifted.vti", "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"2 3 0 0 5 5\" "
                                    "Origin=\"0 0 0\" Spacing=\"0.5 1 2\"><Piece Extent=\"2 3 0 0 5 5\">"
                                    "<PointData><DataArray type=\"Int16\" Name=\"a\" format=\"ascii\">-3 4"
                                    "</DataArray></PointData></Piece></ImageData></VTKFile>");
    const Any_image sh_any = io::read_image(dir / "shifted.vti");
    const auto& sh = as<std::int16_t>(sh_any);
    CHECK(sh.geometry().origin == Vec3{1.0, 0.0, 10.0});
    CHECK(sh.values() == std::vector<std::int16_t>{-3, 4});
  }
}

// --------------------------------------------------------------------------------------- bad input

TEST_CASE("bad input: missing files and unknown formats", "[io][bad-input]") {
  test::Temp_dir dir("imageio_bad0");
  require_refused<Io_error>(dir / "missing.nii", "no such file");
  write_text(dir / "x.png", "not an image");
  require_refused<Format_error>(dir / "x.png", "unknown image format");
  CHECK_THROWS_AS(io::write_image(dir / "y.txt", Image<float>(test_geometry(false))), Invalid_input);
  CHECK_FALSE(fs::exists(dir / "y.txt"));
}

TEST_CASE("bad input: NIfTI", "[io][bad-input]") {
  test::Temp_dir dir("imageio_bad1");
  const Image<std::int16_t> im(test_geometry(false), 5);
  io::write_image(dir / "good.nii", im);
  const std::string good = read_text(dir / "good.nii");
  auto variant = [&](const std::string& name, const std::function<void(std::string&)>& edit) {
    std::string b = good;
    edit(b);
    write_text(dir / name, b);
    return dir / name;
  };
  auto put16 = [](std::string& b, std::size_t o, std::int16_t v) { std::memcpy(&b[o], &v, 2); };
  auto putf = [](std::string& b, std::size_t o, float v) { std::memcpy(&b[o], &v, 4); };
  require_refused<Format_error>(variant("short_header.nii", [](std::string& b) { b.resize(100); }), "truncated");
  require_refused<Format_error>(variant("short_data.nii", [](std::string& b) { b.resize(b.size() - 7); }), "truncated");
  require_refused<Format_error>(variant("magic.nii", [](std::string& b) { b[344] = 'x'; }), "magic");
  require_refused<Format_error>(variant("sizeof.nii", [](std::string& b) { b[0] = 1; }), "sizeof_hdr");
  require_refused<Format_error>(variant("nifti2.nii", [](std::string& b) { b[0] = 0x1c; b[1] = 0x02; }), "NIfTI-2");
  require_refused<Format_error>(variant("offset.nii", [&](std::string& b) { putf(b, 108, 1e6f); }), "vox_offset");
  require_refused<Format_error>(variant("offset_frac.nii", [&](std::string& b) { putf(b, 108, 352.5f); }), "vox_offset");
  require_refused<Format_error>(variant("rgb.nii", [&](std::string& b) { put16(b, 70, 128); put16(b, 72, 24); }),
                                "unsupported");
  require_refused<Format_error>(variant("bitpix.nii", [&](std::string& b) { put16(b, 72, 32); }), "bitpix");
  require_refused<Format_error>(variant("4d.nii", [&](std::string& b) { put16(b, 40, 4); put16(b, 48, 3); }), "3D");
  require_refused<Format_error>(variant("negdim.nii", [&](std::string& b) { put16(b, 44, -5); }), "dim[2]");
  require_refused<Format_error>(variant("zerospacing.nii", [&](std::string& b) { putf(b, 280, 0.0f); }), "spacing");
  // 32767^3 voxels: refused before allocating.
  require_refused<Resource_error>(
      variant("huge.nii", [&](std::string& b) { put16(b, 42, 32767); put16(b, 44, 32767); put16(b, 46, 32767); }),
      "exceed");
  // 2000 x 2000 x 2000 int16 (16 GB) from a 600-byte file: truncated, refused before allocating.
  require_refused<Format_error>(
      variant("big.nii", [&](std::string& b) { put16(b, 42, 2000); put16(b, 44, 2000); put16(b, 46, 2000); }),
      "truncated");
  // Corrupt and truncated gzip.
  io::write_image(dir / "good.nii.gz", im);
  std::string gz = read_text(dir / "good.nii.gz");
  write_text(dir / "cut.nii.gz", gz.substr(0, gz.size() - 10));
  require_refused<Format_error>(dir / "cut.nii.gz", "truncated");
  {
    std::string crc = gz;
    crc[crc.size() - 6] ^= 0x01; // the CRC-32 in the trailer: the deflate data still decodes
    write_text(dir / "crc.nii.gz", crc);
    require_refused<Format_error>(dir / "crc.nii.gz");
    std::string garbage = gz + "JUNK";
    write_text(dir / "junk.nii.gz", garbage);
    require_refused<Format_error>(dir / "junk.nii.gz", "trailing garbage");
  }
  gz[gz.size() / 2] ^= 0x5a;
  write_text(dir / "flip.nii.gz", gz);
  require_refused<Format_error>(dir / "flip.nii.gz");
}

TEST_CASE("bad input: MetaImage", "[io][bad-input]") {
  test::Temp_dir dir("imageio_bad2");
  const std::string head = "ObjectType = Image\nNDims = 3\nBinaryData = True\n";
  auto mha = [&](const std::string& name, const std::string& header, const std::string& data) {
    write_text(dir / name, head + header + data);
    return dir / name;
  };
  const std::string raw(7 * 5 * 3 * 4, '\0');
  require_refused<Format_error>(mha("short.mha", "DimSize = 7 5 3\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n",
                                    raw.substr(0, raw.size() - 1)),
                                "truncated");
  require_refused<Format_error>(mha("nodata.mha", "DimSize = 7 5 3\nElementType = MET_FLOAT\n", ""), "ElementDataFile");
  require_refused<Format_error>(mha("type.mha", "DimSize = 7 5 3\nElementType = MET_LONG_LONG\nElementDataFile = LOCAL\n", raw),
                                "unsupported voxel type");
  require_refused<Format_error>(
      mha("channels.mha", "DimSize = 7 5 3\nElementNumberOfChannels = 3\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n", raw),
      "channels");
  require_refused<Format_error>(mha("dims.mha", "DimSize = 7 5\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n", raw), "DimSize");
  require_refused<Format_error>(mha("zero.mha", "DimSize = 7 0 3\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n", raw), "dimension 1");
  require_refused<Format_error>(mha("neg.mha", "DimSize = 7 -5 3\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n", raw), "dimension 1");
  require_refused<Format_error>(mha("text.mha", "DimSize = 7 five 3\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n", raw), "not an integer");
  // Overflowing size_t and absurd products: Resource_error before allocating.
  require_refused<Resource_error>(
      mha("overflow.mha", "DimSize = 4294967296 4294967296 4294967296\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n", raw),
      "exceed");
  require_refused<Resource_error>(
      mha("huge.mha", "DimSize = 100000 100000 100\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", raw), "exceed");
  require_refused<Resource_error>(
      mha("toolong.mha", "DimSize = 99999999999999999999999 1 1\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", raw),
      "absurdly large");
  // 8e9 floats (32 GB) claimed by a tiny file: refused as truncated, never allocated.
  require_refused<Format_error>(
      mha("big.mha", "DimSize = 2000 2000 2000\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n", raw), "truncated");
  // Compressed: the DimSize cannot fit in so few compressed bytes.
  const std::string z = io::zlib_compress(raw);
  require_refused<Format_error>(
      mha("bigz.mha", "CompressedData = True\nDimSize = 2000 2000 2000\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n", z),
      "inconsistent header");
  require_refused<Format_error>(
      mha("shortz.mha", "CompressedData = True\nDimSize = 7 5 4\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n", z),
      "truncated");
  require_refused<Format_error>(
      mha("cutz.mha", "CompressedData = True\nDimSize = 7 5 3\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n",
          z.substr(0, z.size() - 5)),
      "truncated");
  require_refused<Format_error>(
      mha("csize.mha", "CompressedData = True\nCompressedDataSize = 99999\nDimSize = 7 5 3\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n", z),
      "CompressedDataSize");
  write_text(dir / "magic.mha", std::string("\x89PNG\r\n\x1a\n", 8) + raw);
  require_refused<Format_error>(dir / "magic.mha", "not a MetaImage");
  // Missing raw file: Io_error naming the header and the data file.
  write_text(dir / "lonely.mhd", head + "DimSize = 7 5 3\nElementType = MET_FLOAT\nElementDataFile = lonely.raw\n");
  require_refused<Io_error>(dir / "lonely.mhd", "lonely.raw");
  // A raw file shorter than DimSize.
  write_text(dir / "short.raw", raw.substr(0, 17));
  write_text(dir / "shortraw.mhd", head + "DimSize = 7 5 3\nElementType = MET_FLOAT\nElementDataFile = short.raw\n");
  require_refused<Format_error>(dir / "shortraw.mhd", "truncated");
}

TEST_CASE("bad input: INRIMAGE", "[io][bad-input]") {
  test::Temp_dir dir("imageio_bad3");
  io::write_image(dir / "good.inr", Image<float>(test_geometry(false), 1.0f));
  const std::string good = read_text(dir / "good.inr");
  auto variant = [&](const std::string& name, const std::string& from, const std::string& to) {
    return write_variant(dir / name, good, from, to);
  };
  require_refused<Format_error>(variant("magic.inr", "#INRIMAGE-4#{", "#INRIMAGE-5#{"), "magic");
  require_refused<Format_error>(variant("end.inr", "##}", "###"), "truncated");
  require_refused<Format_error>(variant("type.inr", "TYPE=float", "TYPE=packed"), "unsupported voxel type");
  require_refused<Format_error>(variant("vdim.inr", "VDIM=1", "VDIM=3"), "VDIM");
  require_refused<Format_error>(variant("cpu.inr", "CPU=decm", "CPU=z80!"), "CPU");
  require_refused<Resource_error>(variant("huge.inr", "XDIM=7", "XDIM=9999999999"), "exceed");
  write_text(dir / "cut.inr", good.substr(0, good.size() - 4));
  require_refused<Format_error>(dir / "cut.inr", "truncated");
  write_text(dir / "cuthdr.inr", good.substr(0, 100));
  require_refused<Format_error>(dir / "cuthdr.inr", "truncated");
  // Direction matrices cannot be written to INRIMAGE or VTK legacy; nothing is left behind.
  CHECK_THROWS_AS(io::write_image(dir / "rot.inr", Image<float>(test_geometry(true))), Invalid_input);
  CHECK_THROWS_AS(io::write_image(dir / "rot.vtk", Image<float>(test_geometry(true))), Invalid_input);
  CHECK_FALSE(fs::exists(dir / "rot.inr"));
  CHECK_FALSE(fs::exists(dir / "rot.vtk"));
}

TEST_CASE("bad input and attribute skipping: VTK legacy", "[io][bad-input]") {
  test::Temp_dir dir("imageio_bad4");
  const std::string head = "# vtk DataFile Version 3.0\ntest\n";
  const std::string grid = "DATASET STRUCTURED_POINTS\nDIMENSIONS 3 2 1\nSPACING 1 2 3\nORIGIN 0 0 0\nPOINT_DATA 6\n";
  // ASCII: vectors and a 3-component SCALARS array come first and are skipped.
  write_text(dir / "multi.vtk", head + "ASCII\n" + grid +
                                    "VECTORS v float\n1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18\n"
                                    "SCALARS rgb float 3\nLOOKUP_TABLE default\n" + std::string(18 * 2, ' ') +
                                    "0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
                                    "SCALARS s short\nLOOKUP_TABLE default\n-1 2 -3 4 -5 6\n");
  CHECK(as<std::int16_t>(io::read_image(dir / "multi.vtk")).values() == std::vector<std::int16_t>{-1, 2, -3, 4, -5, 6});
  // Binary (big-endian): a FIELD array of 2 components, then the one-component one.
  {
    std::string b = head + "BINARY\n" + grid + "FIELD FieldData 2\npair 2 6 float\n";
    for (int i = 0; i < 12; ++i)
      io::append_value(b, float(i), io::Endian::big);
    b += "\nsingle 1 6 unsigned_short\n";
    for (int i = 0; i < 6; ++i)
      io::append_value(b, std::uint16_t(1000 + i), io::Endian::big);
    b += "\n";
    write_text(dir / "field.vtk", b);
    CHECK(as<std::uint16_t>(io::read_image(dir / "field.vtk")).values() ==
          std::vector<std::uint16_t>{1000, 1001, 1002, 1003, 1004, 1005});
    write_text(dir / "cut.vtk", b.substr(0, b.size() - 4));
    require_refused<Format_error>(dir / "cut.vtk", "truncated");
  }
  // A large binary file whose first array (vectors, 6 MB) does not fit in the reader's first
  // read: the reader falls back to the whole file and still finds the scalars after it.
  {
    std::string b = head + "BINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 100 100 50\nSPACING 1 1 1\n"
                           "ORIGIN 0 0 0\nPOINT_DATA 500000\nVECTORS v float\n";
    b.append(500000 * 12, '\x01');
    b += "\nSCALARS s short 1\nLOOKUP_TABLE default\n";
    for (int i = 0; i < 500000; ++i)
      io::append_value(b, std::int16_t(i % 1000 - 500), io::Endian::big);
    write_text(dir / "big.vtk", b);
    const Any_image big_any = io::read_image(dir / "big.vtk");
    const auto& big = as<std::int16_t>(big_any);
    CHECK(big[0] == -500);
    CHECK(big[499999] == 499);
    write_text(dir / "big_cut.vtk", b.substr(0, b.size() - 10));
    require_refused<Format_error>(dir / "big_cut.vtk", "truncated");
  }
  write_text(dir / "magic.vtk", "# not vtk\n" + grid);
  require_refused<Format_error>(dir / "magic.vtk", "magic");
  write_text(dir / "poly.vtk", head + "ASCII\nDATASET POLYDATA\nPOINTS 0 float\n");
  require_refused<Format_error>(dir / "poly.vtk", "not an image");
  write_text(dir / "count.vtk", head + "ASCII\n" + grid.substr(0, grid.size() - 2) + "7\nSCALARS s float\n1 2 3 4 5 6 7\n");
  require_refused<Format_error>(dir / "count.vtk", "inconsistent header");
  write_text(dir / "ascii_short.vtk", head + "ASCII\n" + grid + "SCALARS s float\nLOOKUP_TABLE default\n1 2 3\n");
  require_refused<Format_error>(dir / "ascii_short.vtk", "truncated");
  write_text(dir / "ascii_text.vtk", head + "ASCII\n" + grid + "SCALARS s float\nLOOKUP_TABLE default\n1 2 x 4 5 6\n");
  require_refused<Format_error>(dir / "ascii_text.vtk", "not a number");
  write_text(dir / "ascii_range.vtk", head + "ASCII\n" + grid + "SCALARS s unsigned_char\nLOOKUP_TABLE default\n1 2 300 4 5 6\n");
  require_refused<Format_error>(dir / "ascii_range.vtk", "does not fit");
  write_text(dir / "long.vtk", head + "ASCII\n" + grid + "SCALARS s vtktypeint64\nLOOKUP_TABLE default\n1 2 3 4 5 6\n");
  require_refused<Format_error>(dir / "long.vtk", "unsupported voxel type");
  write_text(dir / "vec_only.vtk", head + "ASCII\n" + grid + "VECTORS v float\n1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18\n");
  require_refused<Format_error>(dir / "vec_only.vtk", "no one-component");
  write_text(dir / "huge.vtk", head + "BINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 4000000 4000000 4000000\nPOINT_DATA 1\n");
  require_refused<Resource_error>(dir / "huge.vtk", "exceed");
}

TEST_CASE("bad input: VTK XML ImageData", "[io][bad-input]") {
  test::Temp_dir dir("imageio_bad5");
  const Image<float> im = random_image<float>(test_geometry(false), 3);
  io::Image_write_options o;
  o.vti_block_size = 100;
  io::write_image(dir / "good.vti", im, o);
  const std::string good = read_text(dir / "good.vti");
  auto variant = [&](const std::string& name, const std::string& from, const std::string& to) {
    return write_variant(dir / name, good, from, to);
  };
  require_refused<Format_error>(variant("magic.vti", "<VTKFile", "<VTKFool"), "magic");
  require_refused<Format_error>(variant("poly.vti", "type=\"ImageData\"", "type=\"PolyData\""), "not ImageData");
  require_refused<Format_error>(variant("lz4.vti", "vtkZLibDataCompressor", "vtkLZ4DataCompressor"), "compressor");
  require_refused<Format_error>(variant("int64.vti", "type=\"Float32\"", "type=\"Int64\""), "unsupported voxel type");
  require_refused<Format_error>(variant("extent.vti", "WholeExtent=\"0 6", "WholeExtent=\"0 7"), "WholeExtent");
  require_refused<Resource_error>(variant("huge.vti", "WholeExtent=\"0 6 0 4 0 2\"", "WholeExtent=\"0 9999999 0 9999999 0 9999999\""),
                                  "exceed");
  write_text(dir / "cut.vti", good.substr(0, good.size() - 60));
  require_refused<Format_error>(dir / "cut.vti", "truncated");
  {
    std::string b = good;
    b[b.find('_') + 60] ^= 0x33; // inside the compressed blocks (after the 16-block header)
    write_text(dir / "flip.vti", b);
    require_refused<Format_error>(dir / "flip.vti");
  }
  o.vti_encoding = io::Vti_encoding::inline_base64;
  io::write_image(dir / "b64.vti", im, o);
  std::string b = read_text(dir / "b64.vti");
  b.replace(b.find("format=\"binary\">") + 20, 1, "*");
  write_text(dir / "b64bad.vti", b);
  require_refused<Format_error>(dir / "b64bad.vti", "base64");
  write_text(dir / "xml.vti", "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1 0 1 0 1\"><Piece Extent=\"0 1 0 1 0 1\"><PointData><DataArray type=\"Float32\" Name=\"a");
  require_refused<Format_error>(dir / "xml.vti", "truncated");
}

TEST_CASE("NaN/Inf voxels are refused by default, counted, accepted on request", "[io][bad-input]") {
  test::Temp_dir dir("imageio_nan");
  Image<float> im(test_geometry(false), 1.0f);
  im(2, 3, 1) = std::numeric_limits<float>::quiet_NaN();
  im(4, 4, 2) = std::numeric_limits<float>::infinity();
  im(0, 0, 2) = -std::numeric_limits<float>::infinity();
  for (const char* name : {"nan.mha", "nan.nii", "nan.vti", "nan.vtk", "nan.inr"}) {
    io::write_image(dir / name, im);
    require_refused<Format_error>(dir / name, "3 voxels are NaN or infinite, the first at (2, 3, 1)");
    const Any_image ok = io::read_image(dir / name, io::Image_read_options{true});
    const auto nf = io::find_non_finite(ok);
    CHECK(nf.count == 3);
    CHECK(nf.first == im.geometry().linear(2, 3, 1));
  }
  io::Image_write_options ascii;
  ascii.vtk_ascii = true;
  io::write_image(dir / "nan_ascii.vtk", im, ascii);
  require_refused<Format_error>(dir / "nan_ascii.vtk", "NaN or infinite");
  CHECK(io::find_non_finite(Any_image{Any_image::Variant(Image<std::int16_t>(test_geometry(false)))}).count == 0);
}

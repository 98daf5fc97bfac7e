// Tests of the section-2 image operators: hand-computed answers on small images, phantoms,
// bad input. Real-data tests are in test_segment_real.cpp.
#include "test_support.h"

#include <cgal_vasc/phantom/phantom.h>
#include <cgal_vasc/phantom/rasterize.h>
#include <cgal_vasc/segment/segment.h>

#include <cmath>
#include <fstream>

using namespace cgal_vasc;
using namespace cgal_vasc::segment;
using image::Image_f;
using image::Image_geometry;
using image::Index3;
using image::Label_image;

namespace {
Image_geometry grid(std::size_t nx, std::size_t ny, std::size_t nz) {
  Image_geometry g;
  g.dims = {nx, ny, nz};
  return g;
}
std::size_t count(const Label_image& l) {
  std::size_t n = 0;
  for (std::size_t v = 0; v < l.size(); ++v)
    n += l[v] != 0;
  return n;
}
} // namespace

TEST_CASE("normalise: data range, window, percentiles, type range", "[segment]") {
  Image_f im(grid(4, 1, 1));
  im[0] = -10;
  im[1] = 0;
  im[2] = 10;
  im[3] = 30;
  auto n = normalize(im);
  CHECK(n[0] == 0.0f);
  CHECK(n[1] == Approx(0.25));
  CHECK(n[2] == Approx(0.5));
  CHECK(n[3] == 1.0f);
  Normalize_parameters w;
  w.mode = Normalize_mode::window;
  w.low = 0;
  w.high = 20;
  n = normalize(im, w);
  CHECK(n[0] == 0.0f); // clamped
  CHECK(n[2] == Approx(0.5));
  CHECK(n[3] == 1.0f);
  Normalize_parameters pc;
  pc.mode = Normalize_mode::percentiles;
  pc.low_percentile = 0;
  pc.high_percentile = 50; // position 1.5 of the sorted values: 5
  const auto win = normalize_window(im, pc);
  CHECK(win.first == Approx(-10));
  CHECK(win.second == Approx(5));
  // type range on a uint8 image: I / 255
  image::Image_u8 u(grid(2, 1, 1));
  u[0] = 51;
  u[1] = 255;
  image::Any_image any{image::Any_image::Variant(u)};
  Normalize_parameters tr;
  tr.mode = Normalize_mode::type_range;
  n = normalize(any, tr);
  CHECK(n[0] == Approx(0.2));
  CHECK(n[1] == Approx(1.0));
  CHECK_THROWS_AS(normalize(im, tr), Invalid_input);
  im[1] = std::nanf("");
  CHECK_THROWS_WITH(normalize(im), Catch::Contains("voxel 1 is NaN"));
  w.high = -1;
  CHECK_THROWS_AS(normalize(Image_f(grid(2, 2, 2), 1.0f), w), Invalid_input);
  // a constant image maps to 0
  CHECK(normalize(Image_f(grid(2, 2, 2), 3.0f))[5] == 0.0f);
}

TEST_CASE("crop (eq. 1): a real crop keeps world coordinates", "[segment]") {
  Image_geometry g = grid(10, 8, 6);
  g.spacing = {0.5, 0.7, 2.0};
  g.origin = {-3, 4, 10};
  g.direction = {-1, 0, 0, 0, -1, 0, 0, 0, 1};
  Image_f im(g);
  for (std::size_t v = 0; v < im.size(); ++v)
    im[v] = float(v);
  Crop_parameters p;
  p.box.low = {2, 3, 1};
  p.box.high = {5, 7, 4};
  const auto c = crop(im, p);
  CHECK(c.dims() == std::array<std::size_t, 3>{4, 5, 4});
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t j = 0; j < 5; ++j)
      for (std::size_t i = 0; i < 4; ++i) {
        CHECK(c(i, j, k) == im(i + 2, j + 3, k + 1));
        const auto a = c.geometry().index_to_world(Index3{std::int64_t(i), std::int64_t(j), std::int64_t(k)});
        const auto b = g.index_to_world(Index3{std::int64_t(i + 2), std::int64_t(j + 3), std::int64_t(k + 1)});
        for (int d = 0; d < 3; ++d)
          CHECK(a[std::size_t(d)] == Approx(b[std::size_t(d)]));
      }
  // the same box in world mm gives the same crop
  Crop_parameters pw;
  pw.box.units = Crop_box::Units::mm;
  pw.box.low = g.index_to_world(image::Vec3{1.6, 2.6, 0.6});
  pw.box.high = g.index_to_world(image::Vec3{5.4, 7.4, 4.4});
  const auto cw = crop(im, pw);
  CHECK(cw.dims() == c.dims());
  CHECK(cw.values() == c.values());
  // eq. 1 literally: same grid, 0 outside
  p.shrink = false;
  const auto z = crop(im, p);
  CHECK(z.dims() == im.dims());
  CHECK(z(0, 0, 0) == 0.0f);
  CHECK(z(3, 4, 2) == im(3, 4, 2));
  // a box larger than the image is clipped; one that misses it is refused
  p.shrink = true;
  p.box.low = {-5, -5, -5};
  p.box.high = {100, 100, 100};
  CHECK(crop(im, p).dims() == im.dims());
  p.box.low = {20, 0, 0};
  p.box.high = {30, 5, 5};
  CHECK_THROWS_AS(crop(im, p), Invalid_input);
  p.box.low = {5, 0, 0};
  p.box.high = {2, 5, 5};
  CHECK_THROWS_AS(crop(im, p), Invalid_input);
}

TEST_CASE("contrast (eq. 2): hand values, fixed points, repetition", "[segment]") {
  // I = 0.25: theta = -pi/4, I* = 0.25 + 0.5 (0.5 (1 - sqrt(2)/2) - 0.25) = 0.198223
  CHECK(contrast_value(0.25) == Approx(0.25 + 0.5 * (0.5 * (1 - std::sqrt(2.0) / 2) - 0.25)));
  CHECK(contrast_value(0.25) == Approx(0.198223).margin(1e-6));
  CHECK(contrast_value(0.75) == Approx(1 - 0.198223).margin(1e-6));
  CHECK(contrast_value(0.0) == 0.0);
  CHECK(contrast_value(0.5) == Approx(0.5));
  CHECK(contrast_value(1.0) == Approx(1.0));
  Image_f im(grid(101, 1, 1));
  for (std::size_t i = 0; i < 101; ++i)
    im[i] = float(i) / 100.0f;
  Image_f twice = im;
  contrast(im);
  Contrast_parameters p2;
  p2.iterations = 2;
  contrast(twice, p2);
  for (std::size_t i = 0; i < 101; ++i) {
    const double x = double(i) / 100.0;
    CHECK(im[i] == Approx(contrast_value(x)).margin(1e-6));
    CHECK(twice[i] == Approx(contrast_value(contrast_value(x))).margin(1e-6));
    if (i < 50)
      CHECK(im[i] <= x + 1e-7); // darker below 1/2
    if (i > 50)
      CHECK(im[i] >= x - 1e-7); // lighter above
  }
  Contrast_parameters bad;
  bad.iterations = -1;
  CHECK_THROWS_AS(contrast(im, bad), Invalid_input);
}

TEST_CASE("region growing: 6-connectivity, alpha rule, several seeds", "[segment]") {
  // 5x5x1: a bright L connected by faces, a bright voxel touching it only diagonally, a second blob
  Image_f im(grid(5, 5, 1), 0.1f);
  im(0, 0, 0) = 1.0f;
  im(1, 0, 0) = 0.95f;
  im(2, 0, 0) = 0.92f; // >= 0.9 * 1.0: in
  im(2, 1, 0) = 0.85f; // < 0.9: out
  im(3, 1, 0) = 1.0f;  // touches (2,0) only diagonally: out
  im(0, 1, 0) = 0.91f;
  im(4, 4, 0) = 0.6f;
  im(4, 3, 0) = 0.55f;
  Region_grow_parameters p;
  p.seeds = {Seed{{0, 0, 0}, Seed::Units::voxels}};
  auto r = region_grow(im, p);
  CHECK(r.voxels == 4);
  CHECK(r.region(0, 0, 0) == 1);
  CHECK(r.region(2, 0, 0) == 1);
  CHECK(r.region(0, 1, 0) == 1);
  CHECK(r.region(2, 1, 0) == 0);
  CHECK(r.region(3, 1, 0) == 0);
  CHECK(r.seeds[0].i_min == Approx(0.9));
  // a seed at a low-intensity voxel of the artery (the paper's advice) widens the range
  p.seeds = {Seed{{2, 0, 0}, Seed::Units::voxels}};
  r = region_grow(im, p);
  CHECK(r.seeds[0].i_min == Approx(0.828));
  CHECK(r.voxels == 6); // now (2,1) at 0.85 and (3,1) through it
  // two seeds, each with its own range; the second blob [0.54, 1] holds (4,4) and (4,3)
  p.seeds = {Seed{{0, 0, 0}, Seed::Units::voxels}, Seed{{4, 4, 0}, Seed::Units::voxels}};
  r = region_grow(im, p);
  CHECK(r.voxels == 6);
  CHECK(r.seeds[1].voxels == 2);
  CHECK(r.min_i_min == Approx(0.54));
  // a seed inside an earlier region adds nothing
  p.seeds = {Seed{{0, 0, 0}, Seed::Units::voxels}, Seed{{1, 0, 0}, Seed::Units::voxels}};
  r = region_grow(im, p);
  CHECK(r.seeds[1].voxels == 0);
  CHECK(r.voxels == 4);
  // I2 = I1 inside, 0 outside
  const auto i2 = masked(im, r.region);
  CHECK(i2(1, 0, 0) == 0.95f);
  CHECK(i2(4, 4, 0) == 0.0f);
  // world seeds go to the nearest voxel centre
  Image_f w = im;
  Image_geometry g = im.geometry();
  w.set_placement({2, 2, 2}, {100, 0, 0}, g.direction);
  p.seeds = {Seed{{100.4, 0.7, 0.2}, Seed::Units::mm}};
  CHECK(region_grow(w, p).voxels == 4);
}

TEST_CASE("region growing: bad seeds and ranges are refused with clear messages", "[segment][bad-input]") {
  Image_f im(grid(4, 4, 4), 0.5f);
  Region_grow_parameters p;
  CHECK_THROWS_WITH(region_grow(im, p), Catch::Contains("no seed"));
  p.seeds = {Seed{{4, 0, 0}, Seed::Units::voxels}};
  CHECK_THROWS_WITH(region_grow(im, p), Catch::Contains("outside the image of 4x4x4"));
  p.seeds = {Seed{{0, 0, 0}, Seed::Units::mm}, Seed{{-7, 0, 0}, Seed::Units::mm}};
  CHECK_THROWS_WITH(region_grow(im, p), Catch::Contains("seed 2"));
  p.seeds = {Seed{{1, 1, 1}, Seed::Units::voxels}};
  p.i_min = 0.6; // the seed (0.5) is outside its own range
  CHECK_THROWS_WITH(region_grow(im, p), Catch::Contains("outside its range"));
  p.i_min.reset();
  p.i_max = 0.4;
  CHECK_THROWS_AS(region_grow(im, p), Invalid_input);
  p.i_max = 1.0;
  im(1, 1, 1) = 0.0f; // background seed: alpha * 0 = 0 would take everything
  CHECK_THROWS_WITH(region_grow(im, p), Catch::Contains("background"));
  p.seeds = {Seed{{std::nan(""), 0, 0}, Seed::Units::voxels}};
  CHECK_THROWS_AS(region_grow(im, p), Invalid_input);
}

TEST_CASE("region growing: scan-line fill agrees with a plain 6-connected BFS", "[segment][random]") {
  phantom::Normal_generator rnd(11);
  Image_f im(grid(23, 17, 13));
  for (std::size_t v = 0; v < im.size(); ++v)
    im[v] = float(0.5 + 0.25 * rnd());
  const auto& g = im.geometry();
  Region_grow_parameters p;
  p.seeds = {Seed{{11, 8, 6}, Seed::Units::voxels}};
  im(11, 8, 6) = 0.55f;
  p.alpha = 0.9;
  const auto r = region_grow(im, p);
  // reference BFS
  Label_image ref(g, 0);
  std::vector<Index3> q{Index3{11, 8, 6}};
  ref.at(q[0]) = 1;
  const float lo = 0.9f * 0.55f;
  while (!q.empty()) {
    const Index3 x = q.back();
    q.pop_back();
    const Index3 nb[6] = {{x.i - 1, x.j, x.k}, {x.i + 1, x.j, x.k}, {x.i, x.j - 1, x.k},
                          {x.i, x.j + 1, x.k}, {x.i, x.j, x.k - 1}, {x.i, x.j, x.k + 1}};
    for (const auto& y : nb)
      if (g.contains(y) && !ref.at(y) && im.at(y) >= lo && im.at(y) <= 1.0f) {
        ref.at(y) = 1;
        q.push_back(y);
      }
  }
  CHECK(count(ref) > 100);
  CHECK(r.region.values() == ref.values());
}

TEST_CASE("binarize (eq. 3)", "[segment]") {
  Image_f im(grid(5, 1, 1));
  const float v[5] = {0.0f, 0.3f, 0.5f, 0.9f, 1.0f};
  for (int i = 0; i < 5; ++i)
    im[std::size_t(i)] = v[i];
  Binarize_parameters p{0.3, 0.9};
  const auto b = binarize(im, p);
  CHECK(b.values() == std::vector<std::uint8_t>{0, 1, 1, 1, 0});
  CHECK_THROWS_AS(binarize(im, Binarize_parameters{0.9, 0.3}), Invalid_input);
}

TEST_CASE("blur (eq. 4, normalised weights): constants kept, impulse response", "[segment]") {
  Image_f c(grid(6, 5, 4), 0.37f);
  const auto bc = blur(c);
  for (std::size_t v = 0; v < bc.size(); ++v)
    CHECK(bc[v] == Approx(0.37f).margin(1e-6));
  Image_f im(grid(5, 5, 5), 0.0f);
  im(2, 2, 2) = 1.0f;
  for (double centre : {4.0, 0.0, 10.0}) {
    Blur_parameters p;
    p.centre_weight = centre;
    const auto b = blur(im, p);
    const double t = 32 + centre;
    CHECK(b(2, 2, 2) == Approx(centre / t));
    CHECK(b(1, 2, 2) == Approx(2 / t)); // face
    CHECK(b(2, 3, 2) == Approx(2 / t));
    CHECK(b(2, 2, 1) == Approx(2 / t));
    CHECK(b(1, 1, 2) == Approx(1 / t)); // edge
    CHECK(b(3, 1, 3) == Approx(1 / t)); // corner
    CHECK(b(0, 2, 2) == 0.0f);
    double sum = 0;
    for (std::size_t v = 0; v < b.size(); ++v)
      sum += b[v];
    CHECK(sum == Approx(1.0));
  }
  // a flat 0/1 boundary keeps its 0.5 level half way between the two voxel layers
  Label_image half(grid(6, 4, 4), 0);
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t j = 0; j < 4; ++j)
      for (std::size_t i = 3; i < 6; ++i)
        half(i, j, k) = 1;
  const auto bh = blur(half);
  CHECK(bh(2, 1, 1) + bh(3, 1, 1) == Approx(1.0));
  Blur_parameters bad;
  bad.centre_weight = -32;
  CHECK_THROWS_AS(blur(im, bad), Invalid_input);
}

TEST_CASE("statistical filter: the three steps of Fig. 3", "[segment]") {
  // step 1: a black hole inside a white block has 6 white neighbours -> white
  Label_image a(grid(5, 5, 5), 0);
  for (std::size_t k = 1; k < 4; ++k)
    for (std::size_t j = 1; j < 4; ++j)
      for (std::size_t i = 1; i < 4; ++i)
        a(i, j, k) = 1;
  a(2, 2, 2) = 0;
  Statistical_filter_parameters only1;
  only1.step2 = only1.step3 = false;
  auto st = statistical_filter(a, only1);
  CHECK(a(2, 2, 2) == 1);
  CHECK(st.filled == 1);
  // step 2: an isolated white voxel and a one-voxel spike are removed
  Label_image b(grid(7, 7, 7), 0);
  b(1, 1, 1) = 1; // 0 neighbours
  for (std::size_t k = 2; k < 5; ++k)
    for (std::size_t j = 2; j < 5; ++j)
      for (std::size_t i = 2; i < 5; ++i)
        b(i, j, k) = 1;
  b(5, 3, 3) = 1; // spike: 1 white neighbour
  Statistical_filter_parameters only2;
  only2.step1 = only2.step3 = false;
  st = statistical_filter(b, only2);
  CHECK(b(1, 1, 1) == 0);
  CHECK(b(5, 3, 3) == 0);
  CHECK(b(3, 3, 3) == 1);
  CHECK(b(2, 2, 2) == 1); // a cube corner has 3 white neighbours: kept
  CHECK(st.removed == 2);
  // step 3: a black voxel in a concave corner (2 white neighbours) becomes white; one on a flat face (1) does not
  Label_image c(grid(4, 4, 1), 0);
  c(1, 1, 0) = 1;
  c(2, 1, 0) = 1;
  c(1, 2, 0) = 1;
  Statistical_filter_parameters only3;
  only3.step1 = only3.step2 = false;
  st = statistical_filter(c, only3);
  CHECK(c(2, 2, 0) == 1); // neighbour of (2,1) and (1,2)
  CHECK(c(0, 1, 0) == 0); // neighbour of (1,1) only
  CHECK(st.bridged == 1);
  // counts of white neighbours with the outside black
  Label_image full(grid(3, 3, 3), 1);
  const auto n = count_white_neighbours(full);
  CHECK(n(1, 1, 1) == 6);
  CHECK(n(0, 0, 0) == 3);
  CHECK(n(1, 0, 0) == 4);
  Statistical_filter_parameters bad;
  bad.fill_more_than = 9;
  CHECK_THROWS_AS(statistical_filter(full, bad), Invalid_input);
}

TEST_CASE("statistical filter: the one-sweep pipeline equals the steps applied to the whole image in turn", "[segment][random]") {
  // reference: each step from counts of the whole image taken before it (count_white_neighbours)
  auto reference = [](Label_image im, const Statistical_filter_parameters& p) {
    Statistical_filter_statistics st;
    for (int it = 0; it < p.iterations; ++it)
      for (int step = 1; step <= 3; ++step) {
        if ((step == 1 && !p.step1) || (step == 2 && !p.step2) || (step == 3 && !p.step3))
          continue;
        const Label_image c = count_white_neighbours(im);
        for (std::size_t v = 0; v < im.size(); ++v) {
          const bool white = im[v] != 0;
          if (step == 1 && !white && c[v] > p.fill_more_than) {
            im[v] = 1;
            ++st.filled;
          } else if (step == 2 && white && c[v] < p.remove_fewer_than) {
            im[v] = 0;
            ++st.removed;
          } else if (step == 3 && !white && c[v] >= p.bridge_at_least) {
            im[v] = 1;
            ++st.bridged;
          }
        }
      }
    return std::make_pair(im, st);
  };
  phantom::Normal_generator rnd(2001);
  const std::array<std::array<std::size_t, 3>, 5> dims{{{1, 1, 1}, {1, 7, 5}, {9, 1, 4}, {13, 11, 9}, {32, 5, 17}}};
  int cases = 0;
  for (const auto& d : dims)
    for (int mask = 1; mask < 8; ++mask)
      for (int iterations : {1, 2}) {
        Label_image im(grid(d[0], d[1], d[2]), 0);
        for (std::size_t v = 0; v < im.size(); ++v)
          im[v] = rnd() > 0.1 ? 1 : 0; // about 46 % white
        Statistical_filter_parameters p;
        p.step1 = mask & 1;
        p.step2 = mask & 2;
        p.step3 = mask & 4;
        p.iterations = iterations;
        const auto [want, want_st] = reference(im, p);
        std::vector<std::uint8_t> ws;
        const auto st = statistical_filter(im, p, cases % 2 ? &ws : nullptr);
        INFO("dims " << d[0] << "x" << d[1] << "x" << d[2] << ", steps mask " << mask << ", iterations " << iterations);
        CHECK(im.values() == want.values());
        CHECK(st.filled == want_st.filled);
        CHECK(st.removed == want_st.removed);
        CHECK(st.bridged == want_st.bridged);
        ++cases;
      }
  CHECK(cases == 70);
}

TEST_CASE("keep_components_containing and the seeds' components after the filter", "[segment]") {
  Label_image im(grid(10, 4, 4), 0);
  for (std::size_t i = 0; i < 4; ++i)
    im(i, 1, 1) = 1;
  for (std::size_t i = 6; i < 10; ++i)
    im(i, 1, 1) = 7; // another component, nonzero values other than 1
  im(5, 2, 2) = 1;   // touches (6, 1, 1) only diagonally: a third component
  Label_image a = im;
  CHECK(keep_components_containing(a, {Index3{2, 1, 1}}) == 5);
  CHECK(count(a) == 4);
  CHECK(a(0, 1, 1) == 1);
  CHECK(a(6, 1, 1) == 0);
  // a voxel that is 0 takes the components of its nonzero 26-neighbours
  Label_image b = im;
  CHECK(keep_components_containing(b, {Index3{5, 1, 1}}) == 4);
  CHECK(b(7, 1, 1) == 1);
  CHECK(b(5, 2, 2) == 1);
  Label_image c = im;
  CHECK_THROWS_AS(keep_components_containing(c, {Index3{10, 0, 0}}), Invalid_input);
  // in run_segmentation: step 2 cuts a one-voxel neck (2 white neighbours), the far piece is dropped
  Image_f g(grid(12, 5, 5), 0.0f);
  for (std::size_t k = 1; k < 4; ++k)
    for (std::size_t j = 1; j < 4; ++j)
      for (std::size_t i = 1; i < 11; ++i)
        if (i < 4 || i > 7)
          g(i, j, k) = 1.0f;
  for (std::size_t i = 4; i < 8; ++i)
    g(i, 2, 2) = 1.0f; // the neck: each of its voxels has 2 white neighbours
  Segment_parameters p;
  p.operations = {Operation::grow, Operation::binarize, Operation::filter};
  p.filter.step1 = p.filter.step3 = false;
  p.grow.seeds = {Seed{{2, 2, 2}, Seed::Units::voxels, {}, {}}};
  const image::Any_image any{image::Any_image::Variant(g)};
  const auto kept = run_segmentation(any, p);
  CHECK(kept.grow->voxels == 2 * 27 + 4);
  CHECK(kept.filter.removed == 4); // the neck (block corners have 3 white neighbours: kept)
  CHECK(kept.dropped == 27);
  CHECK(count(kept.labels) == 27);
  CHECK(kept.labels(2, 2, 2) == 1);
  CHECK(kept.labels(9, 2, 2) == 0);
  p.keep_seed_components = false;
  const auto all = run_segmentation(any, p);
  CHECK(all.dropped == 0);
  CHECK(count(all.labels) == 2 * 27);
}

TEST_CASE("paint: scripts in mm and voxels, errors name the line", "[segment]") {
  Image_geometry g = grid(20, 20, 20);
  g.spacing = {0.5, 0.5, 0.5};
  Label_image l(g, 0);
  const auto shapes = parse_paint_script("# a test\n"
                                         "sphere 1 mm  5 5 5  2   # centre voxel (10,10,10)\n"
                                         "\n"
                                         "box 0 voxels 0 0 0  19 19 9\n"
                                         "cylinder 1 voxels 2 2 15  2 2 18  1.0\n",
                                         "test script");
  REQUIRE(shapes.size() == 3);
  CHECK(shapes[1].line == 4);
  paint(l, {shapes[0]});
  // voxels with |(i,j,k) - (10,10,10)| <= 4 (2 mm = 4 voxels)
  std::size_t expected = 0;
  for (int k = 0; k < 20; ++k)
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 20; ++i)
        expected += (i - 10) * (i - 10) + (j - 10) * (j - 10) + (k - 10) * (k - 10) <= 16;
  CHECK(count(l) == expected);
  const std::size_t changed = paint(l, {shapes[1], shapes[2]});
  CHECK(l(10, 10, 9) == 0);  // cut by the box
  CHECK(l(10, 10, 10) == 1); // above the box
  CHECK(l(2, 2, 15) == 1);
  CHECK(l(3, 2, 16) == 1);
  CHECK(l(3, 3, 16) == 0); // sqrt(2) > 1
  CHECK(l(2, 2, 19) == 0);
  CHECK(changed > 0);
  // on a gray image the value itself is written
  Image_f gray(g, 0.7f);
  paint(gray, {shapes[1]});
  CHECK(gray(5, 5, 5) == 0.0f);
  CHECK(gray(5, 5, 15) == 0.7f);

  CHECK_THROWS_WITH(parse_paint_script("sphere 1 mm 1 2 3 4\nblob 1 mm 1 2 3\n", "f.paint"),
                    Catch::Contains("f.paint, line 2") && Catch::Contains("unknown shape 'blob'"));
  CHECK_THROWS_WITH(parse_paint_script("box 1 mm 1 2 3 4 5\n", "f"), Catch::Contains("line 1") &&
                                                                         Catch::Contains("needs 6 numbers"));
  CHECK_THROWS_WITH(parse_paint_script("sphere 1 inches 1 2 3 4\n", "f"), Catch::Contains("inches"));
  CHECK_THROWS_WITH(parse_paint_script("\n\nsphere 1 mm 1 2 3 -4\n", "f"), Catch::Contains("line 3"));
  CHECK_THROWS_WITH(parse_paint_script("sphere 300 mm 1 2 3 4\n", "f"), Catch::Contains("0..255"));
  CHECK_THROWS_WITH(parse_paint_script("cylinder 1 mm 1 2 x 4 5 6 1\n", "f"), Catch::Contains("'x'"));
  CHECK_THROWS_AS(read_paint_file("/nonexistent/cuts.paint"), Io_error);
}

TEST_CASE("operations list and pipeline order", "[segment][bad-input]") {
  const auto ops = parse_operations("normalise,contrast,grow,binarize,filter");
  CHECK(ops.size() == 5);
  CHECK(ops[2] == Operation::grow);
  CHECK_THROWS_WITH(parse_operations("normalise,sharpen2"), Catch::Contains("sharpen2"));
  Image_f im(grid(8, 8, 8), 0.5f);
  image::Any_image any{image::Any_image::Variant(im)};
  Segment_parameters p;
  p.operations = {Operation::filter};
  CHECK_THROWS_WITH(run_segmentation(any, p), Catch::Contains("binarize"));
  p.operations = {Operation::normalise, Operation::grow};
  CHECK_THROWS_WITH(run_segmentation(any, p), Catch::Contains("seed"));
}

TEST_CASE("segmenting noisy phantoms: Dice against the analytic mask", "[segment][phantom]") {
  using namespace cgal_vasc::phantom;
  Y_bifurcation y;
  const auto g = grid_around(y, {0.4, 0.4, 0.6}, 3.0);
  Raster_parameters rp;
  rp.background = 0.15;
  rp.vessel = 0.75;
  rp.blur_sigma = 0.3;
  rp.bias_amplitude = 0.1;
  rp.noise_sigma = 0.05;
  rp.seed = 3;
  const Image_f gray = rasterize_gray(y, g, rp);
  const Label_image truth = rasterize_labels(y, g);
  image::Any_image any{image::Any_image::Variant(gray)};

  SECTION("the paper's sequence from a seed in the common carotid") {
    Segment_parameters p;
    // a seed at the inlet, at a low-intensity voxel in the lumen as the paper advises: alpha 0.9 of
    // the normalised value would be too strict for 8 % noise, so the range is given explicitly
    p.grow.seeds = {Seed{{0, 0, -20}, Seed::Units::mm}};
    p.grow.i_min = 0.5;
    const auto r = run_segmentation(any, p);
    const double d = dice(r.labels, truth);
    INFO("Dice " << d);
    CHECK(d > 0.90);
  }
  SECTION("the automatic mode") {
    Segment_parameters p;
    p.automatic = true;
    const auto r = run_segmentation(any, p);
    REQUIRE(r.automatic);
    CHECK(y.inside(g.index_to_world(r.automatic->seed)));
    const double d = dice(r.labels, truth);
    INFO("Dice " << d << ", range [" << r.automatic->i_min << ", " << r.automatic->i_max << "]");
    CHECK(d > 0.85);
  }
}

TEST_CASE("automatic seed picks a bright tube, not a bright blob or noise", "[segment]") {
  using namespace cgal_vasc::phantom;
  Straight_tube t({0, -15, 0}, {0, 15, 0}, 2.0);
  Image_geometry g = grid_around(t, {0.5, 0.5, 0.5}, 6.0);
  Raster_parameters rp;
  rp.noise_sigma = 0.03;
  Image_f im = rasterize_gray(t, g, rp);
  // a bright ball beside the tube (a blob: vesselness low)
  Sphere ball({5.5, 8, 0}, 2.5);
  const auto bl = rasterize_fraction(ball, g, 2);
  for (std::size_t v = 0; v < im.size(); ++v)
    im[v] += 0.3f * bl[v];
  const auto a = auto_seed(normalize(im));
  CHECK(t.inside(g.index_to_world(a.seed)));
  CHECK(a.i_min > 0.2);
  CHECK(a.i_min < 0.8);
  CHECK_THROWS_AS(auto_seed(Image_f(grid(3, 3, 3), 0.5f)), Invalid_input);
  CHECK_THROWS_AS(auto_seed(Image_f(grid(12, 12, 12), 0.5f)), Algorithm_failure);
}

TEST_CASE("Dice coefficient", "[segment]") {
  Label_image a(grid(4, 1, 1), 0), b(grid(4, 1, 1), 0);
  CHECK(dice(a, b) == 1.0);
  a[0] = a[1] = 1;
  b[1] = b[2] = 1;
  CHECK(dice(a, b) == Approx(0.5));
  CHECK_THROWS_AS(dice(a, Label_image(grid(2, 2, 1), 0)), Invalid_input);
}

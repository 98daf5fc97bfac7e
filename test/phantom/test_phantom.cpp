// Tests of the analytic phantoms and their rasterisers.
#include "test_support.h"

#include <cgal_vasc/phantom/phantom.h>
#include <cgal_vasc/phantom/rasterize.h>

#include <cmath>
#include <random>

using namespace cgal_vasc;
using namespace cgal_vasc::phantom;
using image::Vec3;

namespace {
constexpr double pi = 3.14159265358979323846;

Vec3 lerp_box(const Box& b, std::mt19937_64& rng, double pad) {
  std::uniform_real_distribution<double> u(0, 1);
  Vec3 p;
  for (int c = 0; c < 3; ++c)
    p[c] = b.min[c] - pad + u(rng) * (b.max[c] - b.min[c] + 2 * pad);
  return p;
}

// The sign of signed_distance agrees with inside(), and a ball of radius |d| about p never holds a
// point of the other side (|d| is never more than the true distance).
void check_distance_bound(const Phantom& ph, int samples, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  int sign_errors = 0, bound_errors = 0;
  for (int s = 0; s < samples; ++s) {
    const Vec3 p = lerp_box(ph.bounds(), rng, 3.0);
    const double d = ph.signed_distance(p);
    const bool in = ph.inside(p);
    if (std::abs(d) > 1e-9 && (d < 0) != in)
      ++sign_errors;
    for (int t = 0; t < 20; ++t) {
      Vec3 q{u(rng), u(rng), u(rng)};
      const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
      if (n < 1e-3)
        continue;
      const double r = std::abs(d) * 0.999 * std::abs(u(rng));
      for (int c = 0; c < 3; ++c)
        q[c] = p[c] + q[c] / n * r;
      if (std::abs(d) > 1e-6 && ph.inside(q) != in)
        ++bound_errors;
    }
  }
  INFO(ph.name());
  CHECK(sign_errors == 0);
  CHECK(bound_errors == 0);
}

// For an exact distance: stepping |d| along the negative gradient lands on the boundary.
void check_distance_exact(const Phantom& ph, int samples, std::uint64_t seed) {
  REQUIRE(ph.distance_accuracy() == Distance_accuracy::exact);
  std::mt19937_64 rng(seed);
  int errors = 0;
  for (int s = 0; s < samples; ++s) {
    const Vec3 p = lerp_box(ph.bounds(), rng, 3.0);
    const double d = ph.signed_distance(p);
    const double h = 1e-5;
    Vec3 grad;
    for (int c = 0; c < 3; ++c) {
      Vec3 a = p, b = p;
      a[c] += h;
      b[c] -= h;
      grad[c] = (ph.signed_distance(a) - ph.signed_distance(b)) / (2 * h);
    }
    const double gn = std::sqrt(grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2]);
    if (gn < 0.5)
      continue; // on a medial surface: the gradient is not defined
    Vec3 foot;
    for (int c = 0; c < 3; ++c)
      foot[c] = p[c] - d * grad[c] / gn;
    if (std::abs(ph.signed_distance(foot)) > 1e-3 + 1e-3 * std::abs(d))
      ++errors;
  }
  INFO(ph.name());
  CHECK(errors <= samples / 100); // points near medial surfaces may step wrong
}

double raster_volume(const Phantom& ph, double spacing) {
  const auto g = grid_around(ph, {spacing, spacing, spacing}, 1.0);
  const auto f = rasterize_fraction(ph, g, 4);
  double s = 0;
  for (std::size_t v = 0; v < f.size(); ++v)
    s += f[v];
  return s * g.voxel_volume();
}
} // namespace

TEST_CASE("phantom sphere: exact distance, volume, area", "[phantom]") {
  Sphere s({1, 2, 3}, 4.0);
  CHECK(s.volume() == Approx(4.0 / 3.0 * pi * 64));
  CHECK(s.surface_area() == Approx(4 * pi * 16));
  CHECK(s.signed_distance({1, 2, 3}) == Approx(-4));
  CHECK(s.signed_distance({1, 2, 10}) == Approx(3));
  CHECK(s.inside({1, 2, 7}));
  CHECK_FALSE(s.inside({1, 2, 7.0001}));
  check_distance_bound(s, 500, 1);
  check_distance_exact(s, 500, 2);
  CHECK(raster_volume(s, 0.5) == Approx(s.volume()).epsilon(0.005));
  CHECK(s.branches().empty());
  CHECK_THROWS_AS(Sphere({0, 0, 0}, -1), Invalid_input);
}

TEST_CASE("phantom straight tube: exact distance, ends, volume", "[phantom]") {
  Straight_tube t({0, 0, 0}, {0, 0, 20}, 2.0);
  CHECK(t.volume() == Approx(pi * 4 * 20));
  CHECK(t.signed_distance({0, 0, 10}) == Approx(-2));
  CHECK(t.signed_distance({5, 0, 10}) == Approx(3));
  CHECK(t.signed_distance({0, 0, -3}) == Approx(3));
  CHECK(t.signed_distance({5, 0, -4}) == Approx(5)); // corner: hypot(3, 4)
  check_distance_bound(t, 500, 3);
  check_distance_exact(t, 500, 4);
  CHECK(raster_volume(t, 0.4) == Approx(t.volume()).epsilon(0.01));
  const auto br = t.branches();
  REQUIRE(br.size() == 1);
  CHECK(br[0].length == Approx(20));
  CHECK(br[0].start.direction[2] == Approx(-1));
  CHECK(br[0].end.direction[2] == Approx(1));
  CHECK(br[0].end.radius == Approx(2));
  CHECK(t.cross_section_area(0, 5) == Approx(pi * 4));
  CHECK(t.ends().size() == 2);
  CHECK_THROWS_AS(Straight_tube({0, 0, 0}, {0, 0, 0}, 1.0), Invalid_input);
}

TEST_CASE("phantom stenosed tube: radius profile, analytic volume, distance bound", "[phantom]") {
  Straight_tube::Stenosis st;
  st.severity = 0.6;
  st.centre = 15;
  st.half_length = 5;
  Straight_tube t({0, 0, 0}, {0, 0, 30}, 2.0, st);
  CHECK(t.radius_at(15) == Approx(2.0 * 0.4));
  CHECK(t.radius_at(5) == Approx(2.0));
  CHECK(t.cross_section_area(0, 15) == Approx(pi * 0.8 * 0.8));
  // int_10^20 pi r(s)^2 ds by the trapezoid rule vs the analytic volume
  double num = 0;
  const int n = 20000;
  for (int s = 0; s <= n; ++s) {
    const double z = 30.0 * s / n;
    const double a = t.cross_section_area(0, z);
    num += (s == 0 || s == n ? 0.5 : 1.0) * a * 30.0 / n;
  }
  CHECK(t.volume() == Approx(num).epsilon(1e-6));
  CHECK(t.distance_accuracy() == Distance_accuracy::lower_bound);
  check_distance_bound(t, 800, 5);
  CHECK(raster_volume(t, 0.3) == Approx(t.volume()).epsilon(0.01));
  Straight_tube::Stenosis bad = st;
  bad.centre = 28;
  CHECK_THROWS_AS(Straight_tube({0, 0, 0}, {0, 0, 30}, 2.0, bad), Invalid_input);
}

TEST_CASE("phantom curved tube: exact distance, Pappus volume, end directions", "[phantom]") {
  Curved_tube c({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 10.0, 2.0, 90.0);
  CHECK(c.volume() == Approx(pi * 4 * 10 * pi / 2));
  CHECK(c.signed_distance({10 * std::sqrt(0.5), 10 * std::sqrt(0.5), 0}) == Approx(-2));
  CHECK(c.signed_distance({10, 0.0001, 0}) == Approx(-0.0001)); // next to the start disk
  CHECK(c.signed_distance({14, 1, 0}) == Approx(std::hypot(14, 1) - 12));
  CHECK(c.signed_distance({10, -3, 0}) == Approx(3)); // behind the start disk
  CHECK(c.inside({0.2, 10, 0}));
  CHECK_FALSE(c.inside({-0.2, 10, 0})); // just past the 90 degree end
  check_distance_bound(c, 600, 6);
  check_distance_exact(c, 600, 7);
  CHECK(raster_volume(c, 0.4) == Approx(c.volume()).epsilon(0.01));
  const auto br = c.branches();
  REQUIRE(br.size() == 1);
  CHECK(br[0].length == Approx(10 * pi / 2));
  CHECK(br[0].start.direction[1] == Approx(-1));
  CHECK(br[0].end.direction[0] == Approx(-1));
  CHECK(br[0].end.point[1] == Approx(10));
  CHECK_THROWS_AS(Curved_tube({0, 0, 0}, {1, 0, 0}, {1, 1, 0}, 10.0, 2.0, 90.0), Invalid_input);
  CHECK_THROWS_AS(Curved_tube({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2.0, 2.0, 90.0), Invalid_input);
}

TEST_CASE("phantom Y-bifurcation: volume, branches, stenosis", "[phantom]") {
  Y_bifurcation y;
  const auto& p = y.parameters();
  const auto br = y.branches();
  REQUIRE(br.size() == 3);
  CHECK(br[0].start.name == "inlet");
  CHECK(br[1].end.name == "outlet_internal");
  CHECK(br[2].end.name == "outlet_external");
  CHECK(br[1].end.radius == Approx(p.internal_radius));
  CHECK(br[1].end.direction[0] == Approx(std::sin(p.internal_angle * pi / 180)));
  CHECK(br[2].end.direction[0] == Approx(-std::sin(p.external_angle * pi / 180)));
  // the volume lies between the largest part and the sum of the parts
  const double sum = y.common().volume() + y.internal().volume() + y.external().volume();
  CHECK(y.volume() < sum);
  CHECK(y.volume() > sum - 3 * Sphere({0, 0, 0}, y.junction_radius()).volume());
  // and agrees with the partial-volume raster on a 0.2 mm grid
  CHECK(raster_volume(y, 0.2) == Approx(y.volume()).epsilon(0.003));
  check_distance_bound(y, 800, 8);
  CHECK(y.inside(p.bifurcation));

  Y_bifurcation::Parameters q;
  q.stenosis_severity = 0.7;
  Y_bifurcation s(q);
  CHECK(s.volume() < y.volume());
  CHECK(y.volume() - s.volume() == Approx(y.internal().volume() - s.internal().volume()).epsilon(1e-3));
  CHECK(s.cross_section_area(1, q.stenosis_position) == Approx(pi * std::pow(q.internal_radius * 0.3, 2)));
  CHECK(raster_volume(s, 0.2) == Approx(s.volume()).epsilon(0.003));
  q.stenosis_position = 3; // inside the junction ball
  CHECK_THROWS_AS(Y_bifurcation(q), Invalid_input);
  Y_bifurcation::Parameters r;
  r.internal_angle = 95;
  CHECK_THROWS_AS(Y_bifurcation(r), Invalid_input);
}

TEST_CASE("phantom parallel tubes: gap below a voxel", "[phantom]") {
  Parallel_tubes t({0, 0, 0}, {0, 0, 1}, 1.5, 20.0, 0.3);
  CHECK(t.volume() == Approx(2 * pi * 1.5 * 1.5 * 20));
  CHECK_FALSE(t.inside({0, 0, 0}));
  CHECK(t.signed_distance({0, 0, 0}) == Approx(0.15));
  CHECK(t.inside({1.65, 0, 0}));
  CHECK(t.inside({-1.65, 0, 0}));
  check_distance_bound(t, 500, 9);
  check_distance_exact(t, 500, 10);
  // at 0.5 mm spacing the gap is below a voxel: the voxel-centre labels may merge, the volume does not
  CHECK(raster_volume(t, 0.5) == Approx(t.volume()).epsilon(0.01));
  CHECK(t.branches().size() == 2);
}

TEST_CASE("phantom factory: kinds and bad names", "[phantom][bad-input]") {
  for (const auto& k : phantom_kinds()) {
    auto p = make_phantom(k);
    INFO(k);
    CHECK(p->volume() > 0);
    if (k == "sphere")
      CHECK(p->inside(Vec3{0, 0, 0}));
    for (const auto& br : p->branches()) {
      CHECK(p->inside(br.centre_line[br.centre_line.size() / 2]));
      CHECK(p->inside(br.start.point));
      CHECK(p->inside(br.end.point));
    }
  }
  CHECK(make_phantom("carotid")->name() == "y_bifurcation");
  CHECK_THROWS_WITH(make_phantom("torus"), Catch::Contains("unknown kind 'torus'"));
}

TEST_CASE("phantom raster: labels, intensities, anisotropy", "[phantom]") {
  Sphere s({0, 0, 0}, 5.0);
  const auto g = grid_around(s, {0.5, 0.5, 1.5}, 2.0);
  CHECK(g.spacing[2] == 1.5);
  const auto labels = rasterize_labels(s, g);
  std::size_t n = 0;
  for (std::size_t v = 0; v < labels.size(); ++v)
    n += labels[v];
  CHECK(double(n) * g.voxel_volume() == Approx(s.volume()).epsilon(0.03));
  Raster_parameters rp;
  rp.background = 0.2;
  rp.vessel = 0.9;
  const auto gray = rasterize_gray(s, g, rp);
  const auto c = g.nearest_index({0, 0, 0});
  CHECK(gray.at(c) == Approx(0.9));
  CHECK(gray[0] == Approx(0.2));
  // partial volume: boundary voxels between the two levels
  bool partial = false;
  for (std::size_t v = 0; v < gray.size(); ++v)
    partial = partial || (gray[v] > 0.25f && gray[v] < 0.85f);
  CHECK(partial);
  rp.supersampling = 0;
  CHECK_THROWS_AS(rasterize_gray(s, g, rp), Invalid_input);
}

TEST_CASE("phantom raster: noise is seeded and reproducible, blur keeps the mean, bias is smooth", "[phantom][random]") {
  Straight_tube t({0, 0, -10}, {0, 0, 10}, 3.0);
  const auto g = grid_around(t, {0.5, 0.5, 0.5}, 3.0);
  Raster_parameters rp;
  rp.noise_sigma = 0.05;
  rp.seed = 42;
  const auto a = rasterize_gray(t, g, rp);
  const auto b = rasterize_gray(t, g, rp);
  CHECK(a.values() == b.values());
  rp.seed = 43;
  const auto c = rasterize_gray(t, g, rp);
  CHECK(a.values() != c.values());
  rp.noise_sigma = 0;
  const auto clean = rasterize_gray(t, g, rp);
  double s = 0, s2 = 0;
  for (std::size_t v = 0; v < a.size(); ++v) {
    const double d = a[v] - clean[v];
    s += d;
    s2 += d * d;
  }
  const double mean = s / double(a.size()), sd = std::sqrt(s2 / double(a.size()) - mean * mean);
  CHECK(std::abs(mean) < 0.002);
  CHECK(sd == Approx(0.05).epsilon(0.03));

  rp.blur_sigma = 1.0;
  const auto blurred = rasterize_gray(t, g, rp);
  double m0 = 0, m1 = 0;
  for (std::size_t v = 0; v < clean.size(); ++v) {
    m0 += clean[v];
    m1 += blurred[v];
  }
  CHECK(m1 == Approx(m0).epsilon(1e-3));
  rp.blur_sigma = 0;
  rp.bias_amplitude = 0.2;
  const auto biased = rasterize_gray(t, g, rp);
  double lo = 1e9, hi = -1e9;
  for (std::size_t v = 0; v < clean.size(); ++v) {
    const double r = biased[v] / clean[v];
    lo = std::min(lo, r);
    hi = std::max(hi, r);
  }
  CHECK(lo >= 0.8 - 1e-6);
  CHECK(hi <= 1.2 + 1e-6);
  CHECK(hi - lo > 0.01);

  Normal_generator n1(7), n2(7);
  double sum = 0, sq = 0;
  int mismatches = 0;
  for (int i = 0; i < 100000; ++i) {
    const double x = n1();
    mismatches += x != n2();
    sum += x;
    sq += x * x;
  }
  CHECK(mismatches == 0);
  CHECK(std::abs(sum / 1e5) < 0.02);
  CHECK(sq / 1e5 == Approx(1.0).epsilon(0.02));
}

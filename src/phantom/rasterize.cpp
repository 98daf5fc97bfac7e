// Rasterising phantoms: partial volume, blur, bias field, reproducible noise.
#include <cgal_vasc/phantom/rasterize.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace cgal_vasc::phantom {

using image::Image_f;
using image::Image_geometry;
using image::Label_image;

namespace {
constexpr double pi = 3.14159265358979323846;

void require(bool ok, const std::string& message) {
  if (!ok)
    throw Invalid_input("phantom raster: " + message);
}
} // namespace

Image_geometry grid_around(const Phantom& phantom, const image::Vec3& spacing, double margin) {
  require(std::isfinite(margin) && margin >= 0, "margin must be >= 0 mm");
  const Box b = phantom.bounds();
  Image_geometry g;
  for (int c = 0; c < 3; ++c) {
    require(std::isfinite(spacing[c]) && spacing[c] > 0, "spacing must be positive");
    const double lo = b.min[c] - margin, hi = b.max[c] + margin;
    const std::size_t n = std::size_t(std::ceil((hi - lo) / spacing[c])) + 1;
    g.dims[c] = n;
    g.spacing[c] = spacing[c];
    g.origin[c] = 0.5 * (lo + hi) - 0.5 * double(n - 1) * spacing[c];
  }
  g.validate("phantom grid");
  return g;
}

Image_geometry grid_centred(const Phantom& phantom, const image::Vec3& spacing, const std::array<std::size_t, 3>& dims) {
  const Box b = phantom.bounds();
  Image_geometry g;
  for (int c = 0; c < 3; ++c) {
    require(std::isfinite(spacing[c]) && spacing[c] > 0, "spacing must be positive");
    require(dims[std::size_t(c)] > 0, "dimensions must be positive");
    g.dims[std::size_t(c)] = dims[std::size_t(c)];
    g.spacing[std::size_t(c)] = spacing[c];
    g.origin[std::size_t(c)] = 0.5 * (b.min[c] + b.max[c]) - 0.5 * double(dims[std::size_t(c)] - 1) * spacing[c];
  }
  g.validate("phantom grid");
  return g;
}

Image_f rasterize_fraction(const Phantom& phantom, const Image_geometry& g, int ss) {
  require(ss >= 1 && ss <= 16, "supersampling must be in 1..16");
  g.validate("phantom grid");
  Image_f out(g, 0.0f);
  const image::Mat3 m = g.index_to_world_matrix();
  // half of the voxel's diagonal: a centre deeper than that decides the whole voxel
  double diag2 = 0;
  for (int c = 0; c < 3; ++c) {
    const double col = std::sqrt(m[c] * m[c] + m[3 + c] * m[3 + c] + m[6 + c] * m[6 + c]);
    diag2 += col * col;
  }
  const double half_diag = 0.5 * std::sqrt(diag2);
  const Box bb = phantom.bounds();
  std::vector<double> offs(static_cast<std::size_t>(ss));
  for (int s = 0; s < ss; ++s)
    offs[std::size_t(s)] = (s + 0.5) / ss - 0.5;
  const double inv = 1.0 / (double(ss) * ss * ss);
  for (std::size_t k = 0; k < g.nz(); ++k)
    for (std::size_t j = 0; j < g.ny(); ++j)
      for (std::size_t i = 0; i < g.nx(); ++i) {
        const image::Vec3 p = g.index_to_world(image::Vec3{double(i), double(j), double(k)});
        bool outside_box = false;
        for (int c = 0; c < 3; ++c)
          outside_box = outside_box || p[c] < bb.min[c] - half_diag || p[c] > bb.max[c] + half_diag;
        if (outside_box)
          continue;
        const double d = phantom.signed_distance(p);
        float f;
        if (d > half_diag)
          f = 0.0f;
        else if (d < -half_diag)
          f = 1.0f;
        else if (ss == 1)
          f = phantom.inside(p) ? 1.0f : 0.0f;
        else {
          int count = 0;
          for (double a : offs)
            for (double b : offs)
              for (double c : offs)
                count += phantom.inside(g.index_to_world(image::Vec3{i + c, j + b, k + a})) ? 1 : 0;
          f = float(count * inv);
        }
        out(i, j, k) = f;
      }
  return out;
}

Label_image rasterize_labels(const Phantom& phantom, const Image_geometry& g) {
  g.validate("phantom grid");
  Label_image out(g, 0);
  for (std::size_t k = 0; k < g.nz(); ++k)
    for (std::size_t j = 0; j < g.ny(); ++j)
      for (std::size_t i = 0; i < g.nx(); ++i)
        out(i, j, k) = phantom.inside(g.index_to_world(image::Vec3{double(i), double(j), double(k)})) ? 1 : 0;
  return out;
}

void gaussian_blur(Image_f& im, double sigma) {
  require(std::isfinite(sigma) && sigma >= 0, "blur sigma must be >= 0 mm");
  if (sigma == 0 || im.empty())
    return;
  const auto& g = im.geometry();
  const std::size_t n[3] = {g.nx(), g.ny(), g.nz()};
  const std::size_t stride[3] = {1, g.nx(), g.nx() * g.ny()};
  std::vector<float> line;
  for (int axis = 0; axis < 3; ++axis) {
    const double s = sigma / g.spacing[std::size_t(axis)];
    const int radius = int(std::ceil(3 * s));
    if (radius < 1)
      continue;
    std::vector<double> w(std::size_t(2 * radius + 1));
    double sum = 0;
    for (int t = -radius; t <= radius; ++t)
      sum += w[std::size_t(t + radius)] = std::exp(-0.5 * t * t / (s * s));
    for (auto& x : w)
      x /= sum;
    const std::size_t len = n[axis];
    line.resize(len);
    // iterate over all lines along `axis`
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    for (std::size_t u = 0; u < n[a1]; ++u)
      for (std::size_t v = 0; v < n[a2]; ++v) {
        float* base = im.data() + u * stride[a1] + v * stride[a2];
        for (std::size_t t = 0; t < len; ++t)
          line[t] = base[t * stride[axis]];
        for (std::size_t t = 0; t < len; ++t) {
          double acc = 0;
          for (int q = -radius; q <= radius; ++q) {
            const std::ptrdiff_t idx = std::clamp<std::ptrdiff_t>(std::ptrdiff_t(t) + q, 0, std::ptrdiff_t(len) - 1);
            acc += w[std::size_t(q + radius)] * line[std::size_t(idx)];
          }
          base[t * stride[axis]] = float(acc);
        }
      }
  }
}

Image_f rasterize_gray(const Phantom& phantom, const Image_geometry& g, const Raster_parameters& p) {
  require(std::isfinite(p.background) && std::isfinite(p.vessel), "intensities must be finite");
  require(std::isfinite(p.noise_sigma) && p.noise_sigma >= 0, "noise sigma must be >= 0");
  require(std::isfinite(p.bias_amplitude) && p.bias_amplitude >= 0 && p.bias_amplitude < 1,
          "bias amplitude must be in [0, 1)");
  require(std::isfinite(p.bias_period) && p.bias_period > 0, "bias period must be > 0 mm");
  Image_f im = rasterize_fraction(phantom, g, p.supersampling);
  const float bg = float(p.background), dv = float(p.vessel - p.background);
  for (std::size_t v = 0; v < im.size(); ++v)
    im[v] = bg + dv * im[v];
  gaussian_blur(im, p.blur_sigma);
  Normal_generator normal(p.seed);
  if (p.bias_amplitude > 0) {
    double phase[3];
    for (double& ph : phase)
      ph = normal() * pi;
    for (std::size_t k = 0; k < g.nz(); ++k)
      for (std::size_t j = 0; j < g.ny(); ++j)
        for (std::size_t i = 0; i < g.nx(); ++i) {
          const image::Vec3 x = g.index_to_world(image::Vec3{double(i), double(j), double(k)});
          double f = 1;
          for (int c = 0; c < 3; ++c)
            f *= std::cos(pi * (x[c] - g.origin[c]) / p.bias_period + phase[c]);
          im(i, j, k) = float(im(i, j, k) * (1.0 + p.bias_amplitude * f));
        }
  }
  if (p.noise_sigma > 0)
    for (std::size_t v = 0; v < im.size(); ++v)
      im[v] = float(im[v] + p.noise_sigma * normal());
  return im;
}

// --- reproducible normal numbers: mt19937_64 + Box-Muller ---------------------------------------------
double Normal_generator::operator()() {
  if (m_has_spare) {
    m_has_spare = false;
    return m_spare;
  }
  // uniform in (0, 1]: 53 random bits
  const double u1 = (double(m_engine() >> 11) + 1.0) * (1.0 / 9007199254740992.0);
  const double u2 = double(m_engine() >> 11) * (1.0 / 9007199254740992.0);
  const double r = std::sqrt(-2.0 * std::log(u1));
  m_spare = r * std::sin(2 * pi * u2);
  m_has_spare = true;
  return r * std::cos(2 * pi * u2);
}

} // namespace cgal_vasc::phantom

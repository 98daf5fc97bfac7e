// Automatic seed (Frangi vesselness x intensity) and range (local Otsu threshold).
#include <cgal_vasc/phantom/rasterize.h>
#include <cgal_vasc/segment/auto_seed.h>

#include <algorithm>
#include <cmath>

namespace cgal_vasc::segment {

using image::Image_f;
using image::Index3;

namespace {
// Eigenvalues of a symmetric 3x3 matrix (a00 a11 a22 a01 a02 a12), sorted by absolute value.
void sym_eigenvalues(double a00, double a11, double a22, double a01, double a02, double a12, double out[3]) {
  const double p1 = a01 * a01 + a02 * a02 + a12 * a12;
  double e[3];
  if (p1 <= 1e-30 * (a00 * a00 + a11 * a11 + a22 * a22) || p1 == 0) {
    e[0] = a00;
    e[1] = a11;
    e[2] = a22;
  } else {
    const double q = (a00 + a11 + a22) / 3;
    const double p2 = (a00 - q) * (a00 - q) + (a11 - q) * (a11 - q) + (a22 - q) * (a22 - q) + 2 * p1;
    const double p = std::sqrt(p2 / 6);
    const double b00 = (a00 - q) / p, b11 = (a11 - q) / p, b22 = (a22 - q) / p, b01 = a01 / p, b02 = a02 / p,
                 b12 = a12 / p;
    const double r =
        0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02));
    const double phi = r <= -1 ? M_PI / 3 : (r >= 1 ? 0 : std::acos(r) / 3);
    e[0] = q + 2 * p * std::cos(phi);
    e[2] = q + 2 * p * std::cos(phi + 2 * M_PI / 3);
    e[1] = 3 * q - e[0] - e[2];
  }
  std::sort(e, e + 3, [](double x, double y) { return std::abs(x) < std::abs(y); });
  out[0] = e[0];
  out[1] = e[1];
  out[2] = e[2];
}
} // namespace

Image_f vesselness(const Image_f& im, const Auto_seed_parameters& p, Image_f* best_scale) {
  if (im.empty())
    throw Invalid_input("vesselness: the image is empty");
  if (p.scales.empty())
    throw Invalid_input("vesselness: no scale given");
  for (double s : p.scales)
    if (!(s > 0) || !std::isfinite(s))
      throw Invalid_input("vesselness: scales must be positive (mm)");
  if (!(p.alpha > 0) || !(p.beta > 0))
    throw Invalid_input("vesselness: alpha and beta must be positive");
  const auto& g = im.geometry();
  const std::size_t nx = g.nx(), ny = g.ny(), nz = g.nz();
  const std::ptrdiff_t sx = 1, sy = std::ptrdiff_t(nx), sz = std::ptrdiff_t(nx * ny);
  Image_f V(g, 0.0f);
  if (best_scale)
    *best_scale = Image_f(g, 0.0f);
  std::vector<float> S(im.size()), L2(im.size()), L3(im.size()), Rb(im.size());
  const double hx = g.spacing[0], hy = g.spacing[1], hz = g.spacing[2];
  for (double sigma : p.scales) {
    Image_f sm = im;
    phantom::gaussian_blur(sm, sigma);
    const float* f = sm.data();
    float smax = 0;
    std::fill(S.begin(), S.end(), 0.0f);
    for (std::size_t k = 1; k + 1 < nz; ++k)
      for (std::size_t j = 1; j + 1 < ny; ++j)
        for (std::size_t i = 1; i + 1 < nx; ++i) {
          const std::size_t v = g.linear(i, j, k);
          const double c = f[v];
          const double s2 = sigma * sigma;
          const double dxx = (f[v + sx] - 2 * c + f[v - sx]) / (hx * hx) * s2;
          const double dyy = (f[v + sy] - 2 * c + f[v - sy]) / (hy * hy) * s2;
          const double dzz = (f[v + sz] - 2 * c + f[v - sz]) / (hz * hz) * s2;
          const double dxy = (f[v + sx + sy] - f[v + sx - sy] - f[v - sx + sy] + f[v - sx - sy]) / (4 * hx * hy) * s2;
          const double dxz = (f[v + sx + sz] - f[v + sx - sz] - f[v - sx + sz] + f[v - sx - sz]) / (4 * hx * hz) * s2;
          const double dyz = (f[v + sy + sz] - f[v + sy - sz] - f[v - sy + sz] + f[v - sy - sz]) / (4 * hy * hz) * s2;
          double e[3];
          sym_eigenvalues(dxx, dyy, dzz, dxy, dxz, dyz, e);
          L2[v] = float(e[1]);
          L3[v] = float(e[2]);
          const double fro = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
          S[v] = float(fro);
          Rb[v] = float(std::abs(e[0]) / std::sqrt(std::max(1e-30, std::abs(e[1] * e[2]))));
          smax = std::max(smax, float(fro));
        }
    const double cc = std::max(1e-12, 0.5 * double(smax));
    for (std::size_t k = 1; k + 1 < nz; ++k)
      for (std::size_t j = 1; j + 1 < ny; ++j)
        for (std::size_t i = 1; i + 1 < nx; ++i) {
          const std::size_t v = g.linear(i, j, k);
          if (!(L2[v] < 0 && L3[v] < 0))
            continue;
          const double ra = std::abs(double(L2[v]) / double(L3[v]));
          const double rb = Rb[v];
          const double s = S[v];
          const double val = (1 - std::exp(-ra * ra / (2 * p.alpha * p.alpha))) *
                             std::exp(-rb * rb / (2 * p.beta * p.beta)) * (1 - std::exp(-s * s / (2 * cc * cc)));
          if (val > V[v]) {
            V[v] = float(val);
            if (best_scale)
              (*best_scale)[v] = float(sigma);
          }
        }
  }
  return V;
}

double otsu_threshold(const std::vector<float>& values) {
  if (values.empty())
    throw Invalid_input("otsu: no values");
  const auto [mn, mx] = std::minmax_element(values.begin(), values.end());
  const double lo = *mn, hi = *mx;
  if (!(hi > lo))
    return lo;
  constexpr int bins = 256;
  std::vector<double> h(bins, 0.0);
  for (float x : values)
    h[std::size_t(std::min(bins - 1, int((x - lo) / (hi - lo) * bins)))] += 1;
  const double total = double(values.size());
  double sum_all = 0;
  for (int b = 0; b < bins; ++b)
    sum_all += b * h[std::size_t(b)];
  double w0 = 0, sum0 = 0, best = -1;
  int best_b = 0;
  for (int b = 0; b < bins - 1; ++b) {
    w0 += h[std::size_t(b)];
    sum0 += b * h[std::size_t(b)];
    const double w1 = total - w0;
    if (w0 == 0 || w1 == 0)
      continue;
    const double m0 = sum0 / w0, m1 = (sum_all - sum0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
    if (between > best) {
      best = between;
      best_b = b;
    }
  }
  return lo + (best_b + 1) * (hi - lo) / bins; // upper edge of the last background bin
}

Auto_seed_result auto_seed(const Image_f& im, const Auto_seed_parameters& p) {
  if (im.empty())
    throw Invalid_input("automatic seed: the image is empty");
  const auto& g = im.geometry();
  const int m = std::max(1, p.margin);
  for (int c = 0; c < 3; ++c)
    if (g.dims[std::size_t(c)] <= std::size_t(2 * m))
      throw Invalid_input("automatic seed: the image is too small (" + std::to_string(g.dims[std::size_t(c)]) +
                          " voxels along axis " + std::to_string(c) + ") for a margin of " + std::to_string(m));
  Image_f scale_of;
  const Image_f V = vesselness(im, p, &scale_of);
  // score = V * (image smoothed at the smallest scale): bright and tubular
  Image_f sm = im;
  phantom::gaussian_blur(sm, *std::min_element(p.scales.begin(), p.scales.end()));
  double best = 0;
  std::size_t best_v = 0;
  for (std::size_t k = std::size_t(m); k + std::size_t(m) < g.nz(); ++k)
    for (std::size_t j = std::size_t(m); j + std::size_t(m) < g.ny(); ++j)
      for (std::size_t i = std::size_t(m); i + std::size_t(m) < g.nx(); ++i) {
        const std::size_t v = g.linear(i, j, k);
        const double s = double(V[v]) * double(sm[v]);
        if (s > best) {
          best = s;
          best_v = v;
        }
      }
  if (!(best > 0))
    throw Algorithm_failure("automatic seed: no voxel looks like a bright tube (vesselness is 0 everywhere)");
  Auto_seed_result r;
  r.seed = g.index_of(best_v);
  r.vesselness = V[best_v];
  r.scale = scale_of[best_v];
  // statistics window about the seed
  std::int64_t lo[3], hi[3];
  const std::int64_t c[3] = {r.seed.i, r.seed.j, r.seed.k};
  for (int a = 0; a < 3; ++a) {
    const std::int64_t h = std::max<std::int64_t>(4, std::int64_t(std::ceil(p.window * r.scale / g.spacing[std::size_t(a)])));
    lo[a] = std::max<std::int64_t>(0, c[a] - h);
    hi[a] = std::min<std::int64_t>(std::int64_t(g.dims[std::size_t(a)]) - 1, c[a] + h);
  }
  std::vector<float> values;
  for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
    for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
      for (std::int64_t i = lo[0]; i <= hi[0]; ++i)
        values.push_back(im(std::size_t(i), std::size_t(j), std::size_t(k)));
  r.i_min = otsu_threshold(values);
  double s0 = 0, s1 = 0;
  std::size_t n0 = 0, n1 = 0;
  for (float x : values) {
    if (x >= r.i_min) {
      s1 += x;
      ++n1;
    } else {
      s0 += x;
      ++n0;
    }
  }
  r.vessel_mean = n1 ? s1 / double(n1) : 0;
  r.background_mean = n0 ? s0 / double(n0) : 0;
  r.i_max = std::max(1.0, double(*std::max_element(values.begin(), values.end())));
  // a noisy seed voxel below the threshold: move to the brightest voxel of its 3x3x3 neighbourhood
  if (im[best_v] < r.i_min) {
    double bv = -1;
    Index3 bi = r.seed;
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const Index3 q{r.seed.i + di, r.seed.j + dj, r.seed.k + dk};
          if (g.contains(q) && im.at(q) > bv) {
            bv = im.at(q);
            bi = q;
          }
        }
    r.seed = bi;
  }
  r.value = im.at(r.seed);
  return r;
}

} // namespace cgal_vasc::segment

// The point and 3x3x3 operators of section 2: normalise, crop range, contrast (eq. 2),
// binarize (eq. 3), blur (eq. 4, normalised), statistical filter; Dice.
#include <cgal_vasc/segment/binarize.h>
#include <cgal_vasc/segment/blur.h>
#include <cgal_vasc/segment/contrast.h>
#include <cgal_vasc/segment/crop.h>
#include <cgal_vasc/segment/normalize.h>
#include <cgal_vasc/segment/segment.h>
#include <cgal_vasc/segment/statistical_filter.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <vector>

namespace cgal_vasc::segment {

using image::Image_f;
using image::Image_geometry;
using image::Index3;
using image::Label_image;

namespace {
constexpr double pi = 3.14159265358979323846;

// The hot point-operator loops are compiled twice: for the x86-64 baseline (SSE2) and for AVX2,
// chosen at run time. AVX2 alone (no FMA) changes no result: the same operations in the same order.
#if defined(__GNUC__) && defined(__x86_64__)
#define CGAL_VASC_X86_DISPATCH 1
#define CGAL_VASC_HOT_INLINE static inline __attribute__((always_inline))
bool have_avx2() {
  static const bool yes = __builtin_cpu_supports("avx2");
  return yes;
}
#else
#define CGAL_VASC_X86_DISPATCH 0
#define CGAL_VASC_HOT_INLINE static inline
#endif

void check_finite_values(const Image_f& im, const char* what) {
  const float* d = im.data();
  const std::size_t n = im.size();
  bool ok = true;
  for (std::size_t v = 0; v < n; ++v)
    ok &= std::isfinite(d[v]);
  if (!ok)
    for (std::size_t v = 0; v < n; ++v)
      if (!std::isfinite(d[v]))
        throw Invalid_input(std::string(what) + ": voxel " + std::to_string(v) + " is NaN or infinite");
}

double percentile_of(const Image_f& im, double pct) {
  // exact order statistic on a copy (nth_element, linear time)
  std::vector<float> v(im.values());
  const double pos = std::clamp(pct, 0.0, 100.0) / 100.0 * double(v.size() - 1);
  const std::size_t k = std::size_t(pos);
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  const double lo = v[k];
  if (k + 1 >= v.size())
    return lo;
  const double hi = *std::min_element(v.begin() + std::ptrdiff_t(k) + 1, v.end());
  return lo + (pos - double(k)) * (hi - lo);
}

CGAL_VASC_HOT_INLINE void window_body(const float* s, float* d, std::size_t n, float a, float scale) {
  for (std::size_t v = 0; v < n; ++v) {
    const float x = (s[v] - a) * scale;
    d[v] = x < 0.0f ? 0.0f : (x > 1.0f ? 1.0f : x);
  }
}
void window_default(const float* s, float* d, std::size_t n, float a, float scale) { window_body(s, d, n, a, scale); }
#if CGAL_VASC_X86_DISPATCH
__attribute__((target("avx2"))) void window_avx2(const float* s, float* d, std::size_t n, float a, float scale) {
  window_body(s, d, n, a, scale);
}
#endif

// min, max, and whether a value is not finite (x - x is NaN for them); eight lanes (vectorises)
CGAL_VASC_HOT_INLINE void min_max_body(const float* d, std::size_t n, float& lo_out, float& hi_out, bool& bad_out) {
  float lo8[8], hi8[8];
  std::uint32_t bad8[8];
  for (int l = 0; l < 8; ++l) {
    lo8[l] = hi8[l] = d[0];
    bad8[l] = 0;
  }
  std::size_t v = 0;
  for (; v + 8 <= n; v += 8)
    for (int l = 0; l < 8; ++l) {
      const float x = d[v + std::size_t(l)];
      lo8[l] = x < lo8[l] ? x : lo8[l];
      hi8[l] = x > hi8[l] ? x : hi8[l];
      bad8[l] |= std::uint32_t(!(x - x == 0.0f));
    }
  for (; v < n; ++v) {
    const float x = d[v];
    lo8[0] = x < lo8[0] ? x : lo8[0];
    hi8[0] = x > hi8[0] ? x : hi8[0];
    bad8[0] |= std::uint32_t(!(x - x == 0.0f));
  }
  float lo = lo8[0], hi = hi8[0];
  std::uint32_t bad = 0;
  for (int l = 0; l < 8; ++l) {
    lo = std::min(lo, lo8[l]);
    hi = std::max(hi, hi8[l]);
    bad |= bad8[l];
  }
  lo_out = lo;
  hi_out = hi;
  bad_out = bad != 0;
}
void min_max_default(const float* d, std::size_t n, float& lo, float& hi, bool& bad) { min_max_body(d, n, lo, hi, bad); }
#if CGAL_VASC_X86_DISPATCH
__attribute__((target("avx2"))) void min_max_avx2(const float* d, std::size_t n, float& lo, float& hi, bool& bad) {
  min_max_body(d, n, lo, hi, bad);
}
#endif
void min_max(const float* d, std::size_t n, float& lo, float& hi, bool& bad) {
#if CGAL_VASC_X86_DISPATCH
  if (have_avx2())
    return min_max_avx2(d, n, lo, hi, bad);
#endif
  min_max_default(d, n, lo, hi, bad);
}

void apply_window(const Image_f& im, double lo, double hi, Image_f& out) {
  if (out.dims() != im.dims())
    out = Image_f(im.geometry());
  else
    out.set_placement(im.geometry().spacing, im.geometry().origin, im.geometry().direction);
  const float* s = im.data();
  float* d = out.data();
  const std::size_t n = im.size();
  if (!(hi > lo)) { // constant image: all zero
    std::fill(d, d + n, 0.0f);
    return;
  }
  const float a = float(lo), scale = float(1.0 / (hi - lo));
#if CGAL_VASC_X86_DISPATCH
  if (have_avx2())
    return window_avx2(s, d, n, a, scale);
#endif
  window_default(s, d, n, a, scale);
}
Image_f apply_window(const Image_f& im, double lo, double hi) {
  Image_f out;
  apply_window(im, lo, hi, out);
  return out;
}
} // namespace

// --- normalise -------------------------------------------------------------------------------------------
std::pair<double, double> normalize_window(const Image_f& im, const Normalize_parameters& p) {
  if (im.empty())
    throw Invalid_input("normalise: the image is empty");
  if (p.mode != Normalize_mode::data_range)
    check_finite_values(im, "normalise");
  switch (p.mode) {
  case Normalize_mode::data_range: {
    float lo = 0, hi = 0;
    bool bad = false;
    min_max(im.data(), im.size(), lo, hi, bad);
    if (bad)
      check_finite_values(im, "normalise"); // throws, naming the voxel
    return {lo, hi};
  }
  case Normalize_mode::window:
    if (!(std::isfinite(p.low) && std::isfinite(p.high) && p.high > p.low))
      throw Invalid_input("normalise: window needs finite low < high, got [" + std::to_string(p.low) + ", " +
                          std::to_string(p.high) + "]");
    return {p.low, p.high};
  case Normalize_mode::percentiles:
    if (!(p.low_percentile >= 0 && p.high_percentile <= 100 && p.low_percentile < p.high_percentile))
      throw Invalid_input("normalise: percentiles need 0 <= low < high <= 100");
    return {percentile_of(im, p.low_percentile), percentile_of(im, p.high_percentile)};
  case Normalize_mode::type_range:
    throw Invalid_input("normalise: the type range needs the stored voxel type (read the image as Any_image)");
  }
  return {0, 1};
}

Image_f normalize(const Image_f& im, const Normalize_parameters& p) {
  const auto [lo, hi] = normalize_window(im, p);
  return apply_window(im, lo, hi);
}

void normalize(const Image_f& im, Image_f& out, const Normalize_parameters& p) {
  const auto [lo, hi] = normalize_window(im, p);
  apply_window(im, lo, hi, out);
}

Image_f normalize(const image::Any_image& any, const Normalize_parameters& p) {
  Image_f real = image::to_float(any);
  if (p.mode != Normalize_mode::type_range)
    return normalize(real, p);
  check_finite_values(real, "normalise");
  double tmin = 0, tmax = 1;
  std::visit(
      [&](const auto& im) {
        using T = typename std::decay_t<decltype(im)>::value_type;
        if constexpr (std::is_floating_point_v<T>) {
          tmin = 0;
          tmax = 1; // a float image's "type range" is taken to be [0, 1]
        } else {
          tmin = double(std::numeric_limits<T>::min());
          tmax = double(std::numeric_limits<T>::max());
        }
      },
      any.stored);
  double lo = any.slope * tmin + any.intercept, hi = any.slope * tmax + any.intercept;
  if (lo > hi)
    std::swap(lo, hi);
  return apply_window(real, lo, hi);
}

// --- crop ----------------------------------------------------------------------------------------------
void crop_index_range(const Image_geometry& g, const Crop_box& box, Index3& lo, Index3& hi) {
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(box.low[c]) || !std::isfinite(box.high[c]))
      throw Invalid_input("crop: the box is not finite");
  double l[3], h[3];
  if (box.units == Crop_box::Units::voxels) {
    for (int c = 0; c < 3; ++c) {
      if (box.low[c] > box.high[c])
        throw Invalid_input("crop: voxel box low > high along axis " + std::to_string(c));
      l[c] = std::ceil(box.low[c] - 1e-9);
      h[c] = std::floor(box.high[c] + 1e-9);
    }
  } else {
    for (int c = 0; c < 3; ++c) {
      l[c] = std::numeric_limits<double>::infinity();
      h[c] = -l[c];
    }
    for (int corner = 0; corner < 8; ++corner) {
      const image::Vec3 w{(corner & 1) ? box.high[0] : box.low[0], (corner & 2) ? box.high[1] : box.low[1],
                          (corner & 4) ? box.high[2] : box.low[2]};
      const image::Vec3 ijk = g.world_to_index(w);
      for (int c = 0; c < 3; ++c) {
        l[c] = std::min(l[c], ijk[c]);
        h[c] = std::max(h[c], ijk[c]);
      }
    }
    for (int c = 0; c < 3; ++c) {
      l[c] = std::ceil(l[c] - 1e-9);
      h[c] = std::floor(h[c] + 1e-9);
    }
  }
  std::int64_t L[3], H[3];
  for (int c = 0; c < 3; ++c) {
    const double n = double(g.dims[std::size_t(c)]);
    const double a = std::max(l[c], 0.0), b = std::min(h[c], n - 1);
    if (a > b)
      throw Invalid_input("crop: the box [" + std::to_string(l[c]) + ", " + std::to_string(h[c]) +
                          "] (voxels) misses the image along axis " + std::to_string(c) + " (0.." +
                          std::to_string(g.dims[std::size_t(c)] - 1) + ")");
    L[c] = std::int64_t(a);
    H[c] = std::int64_t(b);
  }
  lo = {L[0], L[1], L[2]};
  hi = {H[0], H[1], H[2]};
}

// --- contrast (eq. 2) ----------------------------------------------------------------------------------
double contrast_value(double i0) {
  const double theta = (i0 - 0.5) * pi;
  const double s = i0 + 0.5 * (0.5 * (std::sin(theta) + 1.0) - i0);
  return std::clamp(s, 0.0, 1.0);
}

namespace {
// eq. 2 on n values, `iters` times, after clamping the input to [0, 1].
CGAL_VASC_HOT_INLINE void contrast_body(float* d, std::size_t n, int iters) {
  const float c1 = 1.0f, c3 = -1.0f / 6, c5 = 1.0f / 120, c7 = -1.0f / 5040, c9 = 1.0f / 362880,
              c11 = -1.0f / 39916800;
  const float fpi = float(pi);
  for (std::size_t v = 0; v < n; ++v) {
    const float x = d[v];
    d[v] = x < 0.0f ? 0.0f : (x > 1.0f ? 1.0f : x);
  }
  for (int t = 0; t < iters; ++t)
    for (std::size_t v = 0; v < n; ++v) {
      const float x = d[v];
      const float th = (x - 0.5f) * fpi;
      const float t2 = th * th;
      const float s = th * (c1 + t2 * (c3 + t2 * (c5 + t2 * (c7 + t2 * (c9 + t2 * c11)))));
      // I* = I0 + 1/2 (1/2 (sin + 1) - I0) = I0 / 2 + (sin + 1) / 4
      const float y = 0.5f * x + 0.25f * (s + 1.0f);
      d[v] = y < 0.0f ? 0.0f : (y > 1.0f ? 1.0f : y);
    }
}
void contrast_default(float* d, std::size_t n, int iters) { contrast_body(d, n, iters); }
#if CGAL_VASC_X86_DISPATCH
__attribute__((target("avx2"))) void contrast_avx2(float* d, std::size_t n, int iters) { contrast_body(d, n, iters); }
#endif
} // namespace

void contrast(Image_f& im, const Contrast_parameters& p) {
  if (p.iterations < 0)
    throw Invalid_input("contrast: iterations must be >= 0, got " + std::to_string(p.iterations));
#if CGAL_VASC_X86_DISPATCH
  if (have_avx2()) {
    contrast_avx2(im.data(), im.size(), p.iterations);
    return;
  }
#endif
  contrast_default(im.data(), im.size(), p.iterations);
}

// --- binarize (eq. 3) ----------------------------------------------------------------------------------
Label_image binarize(const Image_f& im, const Binarize_parameters& p) {
  Label_image out;
  binarize(im, out, p);
  return out;
}

void binarize(const Image_f& im, Label_image& out, const Binarize_parameters& p) {
  if (std::isnan(p.i_min) || std::isnan(p.i_max) || p.i_min > p.i_max)
    throw Invalid_input("binarize: needs I_min <= I_max, got [" + std::to_string(p.i_min) + ", " +
                        std::to_string(p.i_max) + "]");
  if (out.dims() != im.dims())
    out = Label_image(im.geometry());
  else
    out.set_placement(im.geometry().spacing, im.geometry().origin, im.geometry().direction);
  const float lo = float(p.i_min), hi = float(p.i_max);
  const float* s = im.data();
  std::uint8_t* d = out.data();
  const std::size_t n = im.size();
  for (std::size_t v = 0; v < n; ++v)
    d[v] = std::uint8_t((s[v] >= lo) & (s[v] <= hi));
}

// --- blur (eq. 4, normalised) ---------------------------------------------------------------------------
namespace {
// out = (box27 + faces6 + (c - 1) I) / (32 + c), replicated borders. Row-wise passes:
// A = 3-tap sum along i; B = 3-row sum of A along j; out row = 3-plane sum of B along k + faces.
void blur_impl(const Image_f& im, double centre, Image_f& out, Blur_workspace& ws) {
  const double total = 32.0 + centre;
  if (!(total > 0) || !std::isfinite(centre))
    throw Invalid_input("blur: centre weight must be finite and > -32, got " + std::to_string(centre));
  const auto& g = im.geometry();
  const std::size_t nx = g.nx(), ny = g.ny(), nz = g.nz(), plane = nx * ny;
  if (out.dims() != im.dims())
    out = Image_f(g);
  else
    out.set_placement(g.spacing, g.origin, g.direction);
  if (im.empty())
    return;
  ws.a.resize(im.size());
  ws.b.resize(im.size());
  std::vector<float>& A = ws.a;
  std::vector<float>& B = ws.b;
  const float* I = im.data();
  for (std::size_t r = 0; r < ny * nz; ++r) {
    const float* s = I + r * nx;
    float* a = A.data() + r * nx;
    if (nx == 1) {
      a[0] = 3 * s[0];
      continue;
    }
    a[0] = 2 * s[0] + s[1];
    for (std::size_t i = 1; i + 1 < nx; ++i)
      a[i] = s[i - 1] + s[i] + s[i + 1];
    a[nx - 1] = s[nx - 2] + 2 * s[nx - 1];
  }
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j) {
      const float* am = A.data() + k * plane + (j > 0 ? j - 1 : 0) * nx;
      const float* a0 = A.data() + k * plane + j * nx;
      const float* ap = A.data() + k * plane + (j + 1 < ny ? j + 1 : j) * nx;
      float* b = B.data() + k * plane + j * nx;
      for (std::size_t i = 0; i < nx; ++i)
        b[i] = am[i] + a0[i] + ap[i];
    }
  const float w = float(1.0 / total), cm1 = float(centre - 1.0);
  std::vector<float> faces_i(nx);
  for (std::size_t k = 0; k < nz; ++k) {
    const std::size_t km = k > 0 ? k - 1 : 0, kp = k + 1 < nz ? k + 1 : k;
    for (std::size_t j = 0; j < ny; ++j) {
      const std::size_t jm = j > 0 ? j - 1 : 0, jp = j + 1 < ny ? j + 1 : j;
      const float* bm = B.data() + km * plane + j * nx;
      const float* b0 = B.data() + k * plane + j * nx;
      const float* bp = B.data() + kp * plane + j * nx;
      const float* s = I + k * plane + j * nx;
      const float* sjm = I + k * plane + jm * nx;
      const float* sjp = I + k * plane + jp * nx;
      const float* skm = I + km * plane + j * nx;
      const float* skp = I + kp * plane + j * nx;
      float* o = out.data() + k * plane + j * nx;
      // i-neighbours with replicated borders
      if (nx == 1)
        faces_i[0] = 2 * s[0];
      else {
        faces_i[0] = s[0] + s[1];
        for (std::size_t i = 1; i + 1 < nx; ++i)
          faces_i[i] = s[i - 1] + s[i + 1];
        faces_i[nx - 1] = s[nx - 2] + s[nx - 1];
      }
      for (std::size_t i = 0; i < nx; ++i)
        o[i] = (bm[i] + b0[i] + bp[i] + faces_i[i] + sjm[i] + sjp[i] + skm[i] + skp[i] + cm1 * s[i]) * w;
    }
  }
}
Image_f blur_impl(const Image_f& im, double centre) {
  Image_f out;
  Blur_workspace ws;
  blur_impl(im, centre, out, ws);
  return out;
}
} // namespace

Image_f blur(const Image_f& im, const Blur_parameters& p) { return blur_impl(im, p.centre_weight); }

void blur(const Image_f& im, Image_f& out, const Blur_parameters& p, Blur_workspace& ws) {
  blur_impl(im, p.centre_weight, out, ws);
}

Image_f blur(const Label_image& labels, const Blur_parameters& p) {
  Image_f f(labels.geometry());
  for (std::size_t v = 0; v < labels.size(); ++v)
    f[v] = labels[v] ? 1.0f : 0.0f;
  return blur_impl(f, p.centre_weight);
}

// --- statistical filter --------------------------------------------------------------------------------
namespace {
// One row of 6-neighbour counts: c[i] = the 0/1 values at i of the four neighbour rows (-j, +j, -k,
// +k) plus s[i - 1] + s[i + 1] along the row itself (outside the row = 0).
inline void count6_row(std::uint8_t* c, const std::uint8_t* s, const std::uint8_t* sjm, const std::uint8_t* sjp,
                       const std::uint8_t* skm, const std::uint8_t* skp, std::size_t nx) {
  for (std::size_t i = 0; i < nx; ++i)
    c[i] = std::uint8_t(sjm[i] + sjp[i] + skm[i] + skp[i]);
  if (nx > 1) {
    c[0] = std::uint8_t(c[0] + s[1]);
    for (std::size_t i = 1; i + 1 < nx; ++i)
      c[i] = std::uint8_t(c[i] + s[i - 1] + s[i + 1]);
    c[nx - 1] = std::uint8_t(c[nx - 1] + s[nx - 2]);
  }
}

// cnt = number of nonzero 6-neighbours of each voxel of the 0/1 image `b` (outside = 0).
void count6(const std::uint8_t* b, std::uint8_t* cnt, std::size_t nx, std::size_t ny, std::size_t nz,
            const std::uint8_t* zero_row) {
  const std::size_t plane = nx * ny;
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j) {
      const std::uint8_t* s = b + k * plane + j * nx;
      const std::uint8_t* sjm = j > 0 ? s - nx : zero_row;
      const std::uint8_t* sjp = j + 1 < ny ? s + nx : zero_row;
      const std::uint8_t* skm = k > 0 ? s - plane : zero_row;
      const std::uint8_t* skp = k + 1 < nz ? s + plane : zero_row;
      count6_row(cnt + k * plane + j * nx, s, sjm, sjp, skm, skp, nx);
    }
}
} // namespace

Label_image count_white_neighbours(const Label_image& labels) {
  const auto& g = labels.geometry();
  Label_image b(g), cnt(g);
  for (std::size_t v = 0; v < labels.size(); ++v)
    b[v] = labels[v] ? 1 : 0;
  std::vector<std::uint8_t> zero(g.nx(), 0);
  count6(b.data(), cnt.data(), g.nx(), g.ny(), g.nz(), zero.data());
  return cnt;
}

namespace {
// One step of the filter on one plane: `out` (the plane in the image) from the step's input planes
// below (pm), at (p0, a copy) and above (pp); nullptr = outside the image = black. mode 0: black
// voxels with more than t white 6-neighbours turn white (step 1); 1: white voxels with fewer than t
// turn black (step 2); 2: black voxels with at least t turn white (step 3). Returns the changes.
std::size_t filter_plane(std::uint8_t* out, const std::uint8_t* pm, const std::uint8_t* p0, const std::uint8_t* pp,
                         std::size_t nx, std::size_t ny, const std::uint8_t* zero_row, int mode, std::uint8_t t,
                         std::uint8_t* c) {
  std::size_t changed = 0;
  for (std::size_t j = 0; j < ny; ++j) {
    const std::uint8_t* s = p0 + j * nx;
    const std::uint8_t* sjm = j > 0 ? s - nx : zero_row;
    const std::uint8_t* sjp = j + 1 < ny ? s + nx : zero_row;
    const std::uint8_t* skm = pm ? pm + j * nx : zero_row;
    const std::uint8_t* skp = pp ? pp + j * nx : zero_row;
    count6_row(c, s, sjm, sjp, skm, skp, nx);
    std::uint8_t* o = out + j * nx;
    unsigned row_changed = 0; // at most nx per row: counted in 32 bits, vectorises
    if (mode == 0)
      for (std::size_t i = 0; i < nx; ++i) {
        const std::uint8_t turn = std::uint8_t((s[i] == 0) & (c[i] > t));
        row_changed += turn;
        o[i] = std::uint8_t(s[i] | turn);
      }
    else if (mode == 1)
      for (std::size_t i = 0; i < nx; ++i) {
        const std::uint8_t turn = std::uint8_t((s[i] != 0) & (c[i] < t));
        row_changed += turn;
        o[i] = std::uint8_t(s[i] & (turn ^ 1u));
      }
    else
      for (std::size_t i = 0; i < nx; ++i) {
        const std::uint8_t turn = std::uint8_t((s[i] == 0) & (c[i] >= t));
        row_changed += turn;
        o[i] = std::uint8_t(s[i] | turn);
      }
    changed += row_changed;
  }
  return changed;
}
} // namespace

Statistical_filter_statistics statistical_filter(Label_image& labels, const Statistical_filter_parameters& p,
                                                 std::vector<std::uint8_t>* workspace) {
  auto check = [](int t, const char* name) {
    if (t < 0 || t > 7)
      throw Invalid_input(std::string("statistical filter: ") + name + " must be in 0..7, got " + std::to_string(t));
  };
  check(p.fill_more_than, "fill threshold");
  check(p.remove_fewer_than, "remove threshold");
  check(p.bridge_at_least, "bridge threshold");
  if (p.iterations < 0)
    throw Invalid_input("statistical filter: iterations must be >= 0");
  Statistical_filter_statistics st;
  if (labels.empty())
    return st;
  const auto& g = labels.geometry();
  const std::size_t n = labels.size(), nx = g.nx(), ny = g.ny(), nz = g.nz(), plane = nx * ny;
  std::uint8_t* b = labels.data();
  for (std::size_t v = 0; v < n; ++v)
    b[v] = b[v] ? 1 : 0;
  // The enabled steps run as a pipeline over the planes, in one sweep per iteration: at sweep
  // position k, step s updates plane k - s, whose input (step s - 1's output) is complete on planes
  // k - s - 1 .. k - s + 1 by then. Each step keeps copies of its own input planes k - s - 1 and k - s
  // (its output overwrites them in the image), so every step still sees only counts taken before it,
  // as if applied to the whole image at once, while the image is read and written once per sweep.
  struct Step {
    int mode;
    std::uint8_t t;
    std::size_t* count;
  };
  std::vector<Step> steps;
  if (p.step1)
    steps.push_back({0, std::uint8_t(p.fill_more_than), &st.filled});
  if (p.step2)
    steps.push_back({1, std::uint8_t(p.remove_fewer_than), &st.removed});
  if (p.step3)
    steps.push_back({2, std::uint8_t(p.bridge_at_least), &st.bridged});
  if (steps.empty())
    return st;
  const std::size_t ns = steps.size();
  std::vector<std::uint8_t> own, zero(nx, 0);
  std::vector<std::uint8_t>& ws = workspace ? *workspace : own;
  ws.resize(2 * ns * plane + nx); // per step: previous and current input plane; one count row
  std::uint8_t* crow = ws.data() + 2 * ns * plane;
  for (int it = 0; it < p.iterations; ++it) {
    std::vector<std::uint8_t*> prev(ns), cur(ns);
    for (std::size_t s = 0; s < ns; ++s) {
      prev[s] = ws.data() + 2 * s * plane;
      cur[s] = prev[s] + plane;
    }
    for (std::size_t k = 0; k < nz + ns - 1; ++k)
      for (std::size_t s = 0; s < ns; ++s) {
        if (k < s || k - s >= nz)
          continue;
        const std::size_t kk = k - s;
        std::uint8_t* out = b + kk * plane;
        std::memcpy(cur[s], out, plane);
        *steps[s].count += filter_plane(out, kk > 0 ? prev[s] : nullptr, cur[s], kk + 1 < nz ? out + plane : nullptr,
                                        nx, ny, zero.data(), steps[s].mode, steps[s].t, crow);
        std::swap(prev[s], cur[s]);
      }
  }
  return st;
}

// --- Dice ------------------------------------------------------------------------------------------------
double dice(const Label_image& a, const Label_image& b) {
  if (a.dims() != b.dims())
    throw Invalid_input("dice: the label images have different dimensions");
  std::size_t na = 0, nb = 0, both = 0;
  for (std::size_t v = 0; v < a.size(); ++v) {
    const bool x = a[v] != 0, y = b[v] != 0;
    na += x;
    nb += y;
    both += x && y;
  }
  if (na + nb == 0)
    return 1.0;
  return 2.0 * double(both) / double(na + nb);
}

} // namespace cgal_vasc::segment

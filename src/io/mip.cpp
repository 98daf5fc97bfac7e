// Maximum-intensity projections laid side by side, with physical aspect ratio and label overlay.
#include <cgal_vasc/io/mip.h>

#include <cgal_vasc/core/exceptions.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace cgal_vasc::io {

namespace {

using image::Image_geometry;

/// One projection: a w x h grid of values (row-major, y down), its pixel spacing in mm.
struct Panel {
  std::size_t w = 0, h = 0;
  double sx = 1, sy = 1; // mm per grid cell along x and y
  std::vector<float> value;
  std::vector<std::uint8_t> label;
};

/// The three projections of the stored values in one pass (max; min when the rescale slope is
/// negative, since real = slope * stored + intercept then reverses the order).
template <class T>
std::array<Panel, 3> project(const image::Image<T>& im, const image::Label_image* labels, double slope,
                             double intercept) {
  const Image_geometry& g = im.geometry();
  const std::size_t nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  const bool reverse = slope < 0;
  const T low = std::numeric_limits<T>::lowest(), high = std::numeric_limits<T>::max();
  std::vector<T> pk(nx * ny, reverse ? high : low), pj(nx * nz, reverse ? high : low), pi(ny * nz, reverse ? high : low);
  std::vector<std::uint8_t> lk, lj, li;
  if (labels) {
    lk.assign(nx * ny, 0);
    lj.assign(nx * nz, 0);
    li.assign(ny * nz, 0);
  }
  const T* d = im.data();
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j) {
      const T* row = d + nx * (j + ny * k);
      T* rk = pk.data() + nx * j;
      T* rj = pj.data() + nx * k;
      T m = reverse ? high : low;
      if (!reverse) {
        for (std::size_t i = 0; i < nx; ++i) {
          const T v = row[i];
          // NaN never wins a comparison, so it never enters a projection.
          rk[i] = v > rk[i] ? v : rk[i];
          rj[i] = v > rj[i] ? v : rj[i];
          m = v > m ? v : m;
        }
      } else {
        for (std::size_t i = 0; i < nx; ++i) {
          const T v = row[i];
          rk[i] = v < rk[i] ? v : rk[i];
          rj[i] = v < rj[i] ? v : rj[i];
          m = v < m ? v : m;
        }
      }
      pi[j + ny * k] = m;
      if (labels) {
        const std::uint8_t* lr = labels->data() + nx * (j + ny * k);
        std::uint8_t* a = lk.data() + nx * j;
        std::uint8_t* b = lj.data() + nx * k;
        std::uint8_t c = li[j + ny * k];
        for (std::size_t i = 0; i < nx; ++i) {
          const std::uint8_t v = lr[i];
          a[i] = std::max(a[i], v);
          b[i] = std::max(b[i], v);
          c = std::max(c, v);
        }
        li[j + ny * k] = c;
      }
    }
  auto real = [&](T v) { return static_cast<float>(slope * static_cast<double>(v) + intercept); };
  std::array<Panel, 3> panels;
  // Panel 0: along k, x = i, y = j (down).
  panels[0].w = nx;
  panels[0].h = ny;
  panels[0].sx = g.spacing[0];
  panels[0].sy = g.spacing[1];
  panels[0].value.resize(nx * ny);
  for (std::size_t n = 0; n < nx * ny; ++n)
    panels[0].value[n] = real(pk[n]);
  if (labels)
    panels[0].label = lk;
  // Panel 1: along j, x = i, y = k (up: row 0 is k = nz - 1).
  panels[1].w = nx;
  panels[1].h = nz;
  panels[1].sx = g.spacing[0];
  panels[1].sy = g.spacing[2];
  panels[1].value.resize(nx * nz);
  if (labels)
    panels[1].label.resize(nx * nz);
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t i = 0; i < nx; ++i) {
      panels[1].value[i + nx * (nz - 1 - k)] = real(pj[i + nx * k]);
      if (labels)
        panels[1].label[i + nx * (nz - 1 - k)] = lj[i + nx * k];
    }
  // Panel 2: along i, x = j, y = k (up).
  panels[2].w = ny;
  panels[2].h = nz;
  panels[2].sx = g.spacing[1];
  panels[2].sy = g.spacing[2];
  panels[2].value.resize(ny * nz);
  if (labels)
    panels[2].label.resize(ny * nz);
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j) {
      panels[2].value[j + ny * (nz - 1 - k)] = real(pi[j + ny * k]);
      if (labels)
        panels[2].label[j + ny * (nz - 1 - k)] = li[j + ny * k];
    }
  return panels;
}

/// Percentile of the finite values of the panels (q in [0, 1]).
double panel_percentile(const std::array<Panel, 3>& panels, double q) {
  std::vector<float> all;
  for (const auto& p : panels)
    for (float v : p.value)
      if (std::isfinite(v))
        all.push_back(v);
  if (all.empty())
    return 0.0;
  const std::size_t n = std::min(all.size() - 1, static_cast<std::size_t>(q * double(all.size() - 1) + 0.5));
  std::nth_element(all.begin(), all.begin() + std::ptrdiff_t(n), all.end());
  return all[n];
}

template <class T>
Picture mip_typed(const image::Image<T>& im, const image::Label_image* labels, const Mip_parameters& p, double slope,
                  double intercept) {
  const Image_geometry& g = im.geometry();
  if (g.empty())
    throw Invalid_input("mip: the image is empty");
  if (labels && labels->geometry().dims != g.dims)
    throw Invalid_input("mip: the label image has dimensions " + std::to_string(labels->dims()[0]) + "x" +
                        std::to_string(labels->dims()[1]) + "x" + std::to_string(labels->dims()[2]) +
                        ", the image " + std::to_string(g.dims[0]) + "x" + std::to_string(g.dims[1]) + "x" +
                        std::to_string(g.dims[2]));
  if (p.size_px < 8 || p.size_px > 16384)
    throw Invalid_input("mip: size_px " + std::to_string(p.size_px) + " is not in 8..16384");
  if (p.gap_px < 0 || p.gap_px > 1000)
    throw Invalid_input("mip: gap_px " + std::to_string(p.gap_px) + " is not in 0..1000");
  if (!(p.fill_opacity >= 0 && p.fill_opacity <= 1))
    throw Invalid_input("mip: fill_opacity must be in [0, 1]");
  const std::array<Panel, 3> panels = project(im, labels, slope, intercept);

  double lo = p.window_min, hi = p.window_max;
  if (std::isnan(lo))
    lo = panel_percentile(panels, 0.01);
  if (std::isnan(hi))
    hi = panel_percentile(panels, 0.995);
  if (!std::isfinite(lo) || !std::isfinite(hi))
    throw Invalid_input("mip: the intensity window is not finite");
  if (!(hi > lo)) {
    if (!std::isnan(p.window_min) && !std::isnan(p.window_max))
      throw Invalid_input("mip: the window maximum must exceed its minimum");
    hi = lo + 1.0; // constant image: everything at the bottom of the window
  }

  // Pixel size: the largest physical extent over size_px, unless given.
  double extent = 0;
  for (const auto& q : panels)
    extent = std::max({extent, double(q.w) * q.sx, double(q.h) * q.sy});
  const double pixel = p.pixel_mm > 0 ? p.pixel_mm : extent / p.size_px;
  if (!(pixel > 0) || !std::isfinite(pixel))
    throw Invalid_input("mip: bad pixel size");
  std::array<int, 3> pw{}, ph{};
  for (int n = 0; n < 3; ++n) {
    const double w = std::round(double(panels[std::size_t(n)].w) * panels[std::size_t(n)].sx / pixel);
    const double h = std::round(double(panels[std::size_t(n)].h) * panels[std::size_t(n)].sy / pixel);
    if (w > 16384 || h > 16384)
      throw Invalid_input("mip: pixel_mm " + std::to_string(pixel) + " makes a panel larger than 16384 pixels");
    pw[std::size_t(n)] = std::max(1, int(w));
    ph[std::size_t(n)] = std::max(1, int(h));
  }
  const int width = pw[0] + pw[1] + pw[2] + 2 * p.gap_px;
  const int height = std::max({ph[0], ph[1], ph[2]});
  Picture out(width, height, 3);
  for (std::size_t n = 0; n < out.pixels.size(); n += 3) {
    out.pixels[n] = p.background[0];
    out.pixels[n + 1] = p.background[1];
    out.pixels[n + 2] = p.background[2];
  }
  const double scale = 255.0 / (hi - lo);
  int x0 = 0;
  for (int n = 0; n < 3; ++n) {
    const Panel& q = panels[std::size_t(n)];
    const int w = pw[std::size_t(n)], h = ph[std::size_t(n)];
    // Each pixel shows the maximum over the grid cells its footprint overlaps (the cell under
    // its centre when upsampling): like the projection itself, so that a vessel thinner than a
    // pixel never disappears when a large image is shown small. Labels likewise (largest label).
    auto cell_range = [](int p_, int pixels, std::size_t cells) {
      const double a_ = double(p_) * double(cells) / pixels, b_ = double(p_ + 1) * double(cells) / pixels;
      std::size_t c0 = std::min(cells - 1, std::size_t(std::floor(a_)));
      std::size_t c1 = std::min(cells - 1, std::size_t(std::max(0.0, std::ceil(b_) - 1)));
      if (b_ - a_ < 1.0) // upsampling: the cell under the centre
        c0 = c1 = std::min(cells - 1, std::size_t(0.5 * (a_ + b_)));
      return std::pair<std::size_t, std::size_t>(c0, std::max(c0, c1));
    };
    std::vector<std::pair<std::size_t, std::size_t>> xr(static_cast<std::size_t>(w)), yr(static_cast<std::size_t>(h));
    for (int x = 0; x < w; ++x)
      xr[std::size_t(x)] = cell_range(x, w, q.w);
    for (int y = 0; y < h; ++y)
      yr[std::size_t(y)] = cell_range(y, h, q.h);
    std::vector<std::uint8_t> lab(labels ? std::size_t(w) * std::size_t(h) : 0);
    for (int y = 0; y < h; ++y) {
      const auto [y0, y1] = yr[std::size_t(y)];
      for (int x = 0; x < w; ++x) {
        const auto [xa, xb] = xr[std::size_t(x)];
        float v = -std::numeric_limits<float>::infinity();
        std::uint8_t l = 0;
        for (std::size_t gy = y0; gy <= y1; ++gy)
          for (std::size_t gx = xa; gx <= xb; ++gx) {
            const float c = q.value[gx + q.w * gy];
            v = c > v ? c : v;
            if (labels)
              l = std::max(l, q.label[gx + q.w * gy]);
          }
        const double sv = std::isfinite(v) ? std::clamp((double(v) - lo) * scale, 0.0, 255.0) : 0.0;
        std::uint8_t* px = out.at(x0 + x, y);
        px[0] = px[1] = px[2] = static_cast<std::uint8_t>(std::lround(sv));
        if (labels)
          lab[std::size_t(x) + std::size_t(w) * std::size_t(y)] = l;
      }
    }
    if (labels) {
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const std::uint8_t l = lab[std::size_t(x) + std::size_t(w) * std::size_t(y)];
          if (l == 0)
            continue;
          bool draw = true;
          double alpha = 1.0;
          if (p.label_style == Label_style::outline) {
            // Boundary pixel: a 4-neighbour (or the panel border) has another label.
            auto other = [&](int xx, int yy) {
              return xx < 0 || yy < 0 || xx >= w || yy >= h || lab[std::size_t(xx) + std::size_t(w) * std::size_t(yy)] != l;
            };
            draw = other(x - 1, y) || other(x + 1, y) || other(x, y - 1) || other(x, y + 1);
          } else {
            alpha = p.fill_opacity;
          }
          if (!draw)
            continue;
          const auto c = mip_label_colour(l);
          std::uint8_t* px = out.at(x0 + x, y);
          for (int ch = 0; ch < 3; ++ch)
            px[ch] = static_cast<std::uint8_t>(std::lround((1 - alpha) * px[ch] + alpha * c[std::size_t(ch)]));
        }
    }
    x0 += w + p.gap_px;
  }
  return out;
}

} // namespace

std::array<std::uint8_t, 3> mip_label_colour(int label) {
  static const std::array<std::uint8_t, 3> base[] = {{255, 40, 40},  {40, 220, 40},  {60, 110, 255},
                                                     {255, 230, 0},  {255, 0, 255},  {0, 230, 230}};
  if (label >= 1 && label <= 6)
    return base[label - 1];
  // A fixed hash for the others: bright, distinct, deterministic.
  std::uint32_t h = std::uint32_t(label) * 2654435761u;
  return {std::uint8_t(96 + (h >> 24) % 160), std::uint8_t(96 + (h >> 16) % 160), std::uint8_t(96 + (h >> 8) % 160)};
}

Picture mip_picture(const image::Any_image& image, const image::Label_image* labels, const Mip_parameters& p) {
  return std::visit([&](const auto& im) { return mip_typed(im, labels, p, image.slope, image.intercept); }, image.stored);
}
Picture mip_picture(const image::Image<float>& image, const image::Label_image* labels, const Mip_parameters& p) {
  return mip_typed(image, labels, p, 1.0, 0.0);
}
Picture mip_picture(const image::Image<std::int16_t>& image, const image::Label_image* labels, const Mip_parameters& p) {
  return mip_typed(image, labels, p, 1.0, 0.0);
}
Picture mip_picture(const image::Image<std::uint8_t>& image, const image::Label_image* labels, const Mip_parameters& p) {
  return mip_typed(image, labels, p, 1.0, 0.0);
}

} // namespace cgal_vasc::io

#include <cgal_vasc/pipeline/render.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cgal_vasc::pipeline {

std::array<std::uint8_t, 3> label_colour(int label) {
  static const std::array<std::array<std::uint8_t, 3>, 8> palette{{{66, 133, 244},
                                                                   {52, 168, 83},
                                                                   {251, 188, 5},
                                                                   {171, 71, 188},
                                                                   {0, 172, 193},
                                                                   {255, 112, 67},
                                                                   {124, 179, 66},
                                                                   {92, 107, 192}}};
  if (label == 1)
    return {214, 96, 96};
  if (label <= 0)
    return {170, 170, 170};
  return palette[static_cast<std::size_t>(label - 2) % palette.size()];
}

namespace {
struct Projection {
  int u, v, w;       // world axes mapped to picture x (u), picture y up (v), depth toward viewer (w)
  double su, sv, sw; // signs
};
Projection projection_of(View view) {
  switch (view) {
  case View::anterior: // look along +y (from anterior, y = posterior is away): picture x = -x (patient right on the left), up = +z
    return {0, 2, 1, -1.0, 1.0, -1.0};
  case View::lateral: // from the patient's left (+x): look along -x; picture x = -y? use anterior to the left
    return {1, 2, 0, -1.0, 1.0, 1.0};
  case View::superior: // from above (+z): picture x = -x, up = -y (anterior up)
    return {0, 1, 2, -1.0, -1.0, 1.0};
  }
  return {0, 1, 2, 1.0, 1.0, 1.0};
}
} // namespace

Rgb_picture render_surface(const Render_mesh& mesh, View view, const Render_parameters& parameters) {
  const Projection pr = projection_of(view);
  double lo[3] = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                  std::numeric_limits<double>::max()};
  double hi[3] = {-lo[0], -lo[1], -lo[2]};
  std::vector<std::array<double, 3>> q(mesh.points.size());
  for (std::size_t i = 0; i < mesh.points.size(); ++i) {
    const auto& p = mesh.points[i];
    q[i] = {pr.su * p[pr.u], pr.sv * p[pr.v], pr.sw * p[pr.w]};
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], q[i][a]);
      hi[a] = std::max(hi[a], q[i][a]);
    }
  }
  Rgb_picture pic;
  const int size = std::max(16, parameters.size_px);
  if (mesh.points.empty() || mesh.triangles.empty()) {
    pic.width = pic.height = size;
    pic.rgb.assign(std::size_t(3) * size * size, parameters.background[0]);
    return pic;
  }
  const double extent_u = std::max(hi[0] - lo[0], 1e-12), extent_v = std::max(hi[1] - lo[1], 1e-12);
  const double margin = 0.04;
  const double scale = (size * (1.0 - 2 * margin)) / std::max(extent_u, extent_v);
  pic.width = std::max(16, static_cast<int>(std::ceil(extent_u * scale + 2 * margin * size)));
  pic.height = std::max(16, static_cast<int>(std::ceil(extent_v * scale + 2 * margin * size)));
  pic.rgb.resize(std::size_t(3) * pic.width * pic.height);
  for (std::size_t i = 0; i < pic.rgb.size(); i += 3)
    for (int c = 0; c < 3; ++c)
      pic.rgb[i + c] = parameters.background[c];
  std::vector<float> depth(std::size_t(pic.width) * pic.height, -std::numeric_limits<float>::max());
  const double off = margin * size;
  auto to_px = [&](const std::array<double, 3>& p) {
    return std::array<double, 3>{off + (p[0] - lo[0]) * scale, pic.height - 1 - (off + (p[1] - lo[1]) * scale), p[2]};
  };
  const double light[3] = {-0.3, 0.4, 0.866}; // toward the viewer, from the upper left
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    if (tri[0] >= q.size() || tri[1] >= q.size() || tri[2] >= q.size())
      continue;
    const auto& a = q[tri[0]];
    const auto& b = q[tri[1]];
    const auto& c = q[tri[2]];
    // Normal in view space (right-handed u, v, w; the projection signs may flip handedness).
    double n[3] = {(b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]),
                   (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2]),
                   (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])};
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(len > 0))
      continue;
    for (double& x : n)
      x /= len;
    // Two-sided lighting: inner walls seen through a cut are shaded too, darker.
    double lambert = std::abs(n[0] * light[0] + n[1] * light[1] + n[2] * light[2]);
    const double shade = 0.25 + 0.75 * lambert;
    auto col = label_colour(mesh.labels.size() == mesh.triangles.size() ? mesh.labels[t] : 1);
    std::array<std::uint8_t, 3> rgb{};
    for (int k = 0; k < 3; ++k)
      rgb[k] = static_cast<std::uint8_t>(std::min(255.0, col[k] * shade));
    const auto pa = to_px(a), pb = to_px(b), pc = to_px(c);
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({pa[0], pb[0], pc[0]}))));
    const int x1 = std::min(pic.width - 1, static_cast<int>(std::ceil(std::max({pa[0], pb[0], pc[0]}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({pa[1], pb[1], pc[1]}))));
    const int y1 = std::min(pic.height - 1, static_cast<int>(std::ceil(std::max({pa[1], pb[1], pc[1]}))));
    const double area = (pb[0] - pa[0]) * (pc[1] - pa[1]) - (pb[1] - pa[1]) * (pc[0] - pa[0]);
    if (std::abs(area) < 1e-12)
      continue;
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        double w0 = ((pb[0] - px) * (pc[1] - py) - (pb[1] - py) * (pc[0] - px)) / area;
        double w1 = ((pc[0] - px) * (pa[1] - py) - (pc[1] - py) * (pa[0] - px)) / area;
        double w2 = 1.0 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0)
          continue;
        const float z = static_cast<float>(w0 * pa[2] + w1 * pb[2] + w2 * pc[2]);
        const std::size_t idx = std::size_t(y) * pic.width + x;
        if (z <= depth[idx])
          continue;
        depth[idx] = z;
        const bool edge = parameters.draw_edges && std::min({w0, w1, w2}) < 0.04;
        for (int k = 0; k < 3; ++k)
          pic.rgb[3 * idx + k] = edge ? static_cast<std::uint8_t>(rgb[k] * 0.55) : rgb[k];
      }
  }
  return pic;
}

Rgb_picture side_by_side(const std::vector<Rgb_picture>& pictures, int gap_px, std::array<std::uint8_t, 3> background) {
  Rgb_picture out;
  for (const auto& p : pictures) {
    out.width += p.width;
    out.height = std::max(out.height, p.height);
  }
  if (!pictures.empty())
    out.width += gap_px * static_cast<int>(pictures.size() - 1);
  out.rgb.resize(std::size_t(3) * out.width * out.height);
  for (std::size_t i = 0; i < out.rgb.size(); i += 3)
    for (int c = 0; c < 3; ++c)
      out.rgb[i + c] = background[c];
  int x0 = 0;
  for (const auto& p : pictures) {
    for (int y = 0; y < p.height; ++y)
      std::copy_n(p.rgb.begin() + std::size_t(3) * y * p.width, 3 * p.width,
                  out.rgb.begin() + 3 * (std::size_t(y) * out.width + x0));
    x0 += p.width + gap_px;
  }
  return out;
}

} // namespace cgal_vasc::pipeline

// Scriptable voxel painting: parse a paint file, paint boxes, spheres and cylinders.
#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/segment/paint.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace cgal_vasc::segment {

using image::Vec3;

std::vector<Paint_shape> parse_paint_script(const std::string& text, const std::string& source) {
  std::vector<Paint_shape> shapes;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos)
      line.erase(hash);
    std::istringstream ls(line);
    std::string word;
    if (!(ls >> word))
      continue;
    const std::string where = source + ", line " + std::to_string(number) + ": ";
    Paint_shape s;
    s.line = number;
    int count = 0;
    if (word == "box") {
      s.kind = Paint_shape::Kind::box;
      count = 6;
    } else if (word == "sphere") {
      s.kind = Paint_shape::Kind::sphere;
      count = 4;
    } else if (word == "cylinder") {
      s.kind = Paint_shape::Kind::cylinder;
      count = 7;
    } else
      throw Format_error(where + "unknown shape '" + word + "' (expected box, sphere or cylinder)");
    std::string value_text, units;
    if (!(ls >> value_text))
      throw Format_error(where + "missing the value after '" + word + "'");
    {
      std::istringstream vs(value_text);
      std::string rest;
      if (!(vs >> s.value) || (vs >> rest) || !std::isfinite(s.value))
        throw Format_error(where + "value '" + value_text + "' is not a number");
      if (s.value < 0 || s.value > 255)
        throw Format_error(where + "value " + value_text + " is outside 0..255");
    }
    if (!(ls >> units))
      throw Format_error(where + "missing the units (mm or voxels)");
    if (units == "mm")
      s.units = Paint_shape::Units::mm;
    else if (units == "voxels" || units == "voxel")
      s.units = Paint_shape::Units::voxels;
    else
      throw Format_error(where + "units '" + units + "' are neither mm nor voxels");
    std::vector<double> x;
    std::string tok;
    while (ls >> tok) {
      std::istringstream ts(tok);
      double d;
      std::string rest;
      if (!(ts >> d) || (ts >> rest) || !std::isfinite(d))
        throw Format_error(where + "'" + tok + "' is not a number");
      x.push_back(d);
    }
    if (int(x.size()) != count)
      throw Format_error(where + word + " needs " + std::to_string(count) + " numbers after the units, got " +
                         std::to_string(x.size()));
    s.a = {x[0], x[1], x[2]};
    if (s.kind == Paint_shape::Kind::sphere)
      s.radius = x[3];
    else {
      s.b = {x[3], x[4], x[5]};
      if (s.kind == Paint_shape::Kind::cylinder)
        s.radius = x[6];
    }
    if (s.kind != Paint_shape::Kind::box && !(s.radius > 0))
      throw Format_error(where + "the radius must be positive");
    if (s.kind == Paint_shape::Kind::cylinder && s.a == s.b)
      throw Format_error(where + "the cylinder's axis end points coincide");
    shapes.push_back(s);
  }
  return shapes;
}

std::vector<Paint_shape> read_paint_file(const std::filesystem::path& path) {
  return parse_paint_script(read_file_bytes(path), "paint file " + path.string());
}

namespace {
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Calls f(linear index) for every voxel whose centre is inside the shape.
template <class F>
void for_each_voxel_in(const image::Image_geometry& g, const Paint_shape& s, F&& f) {
  // Work in the shape's space: world (mm) or continuous index (voxels).
  const bool mm = s.units == Paint_shape::Units::mm;
  // bounding box of the shape in its own space
  Vec3 lo{0, 0, 0}, hi{0, 0, 0};
  for (int c = 0; c < 3; ++c) {
    switch (s.kind) {
    case Paint_shape::Kind::box:
      lo[c] = std::min(s.a[c], s.b[c]);
      hi[c] = std::max(s.a[c], s.b[c]);
      break;
    case Paint_shape::Kind::sphere:
      lo[c] = s.a[c] - s.radius;
      hi[c] = s.a[c] + s.radius;
      break;
    case Paint_shape::Kind::cylinder:
      lo[c] = std::min(s.a[c], s.b[c]) - s.radius;
      hi[c] = std::max(s.a[c], s.b[c]) + s.radius;
      break;
    }
  }
  // index range to visit
  double il[3], ih[3];
  if (mm) {
    for (int c = 0; c < 3; ++c) {
      il[c] = std::numeric_limits<double>::infinity();
      ih[c] = -il[c];
    }
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 w{(corner & 1) ? hi[0] : lo[0], (corner & 2) ? hi[1] : lo[1], (corner & 4) ? hi[2] : lo[2]};
      const Vec3 ijk = g.world_to_index(w);
      for (int c = 0; c < 3; ++c) {
        il[c] = std::min(il[c], ijk[c]);
        ih[c] = std::max(ih[c], ijk[c]);
      }
    }
  } else
    for (int c = 0; c < 3; ++c) {
      il[c] = lo[c];
      ih[c] = hi[c];
    }
  std::int64_t L[3], H[3];
  for (int c = 0; c < 3; ++c) {
    L[c] = std::max<std::int64_t>(0, std::int64_t(std::ceil(il[c] - 1e-9)));
    H[c] = std::min<std::int64_t>(std::int64_t(g.dims[std::size_t(c)]) - 1, std::int64_t(std::floor(ih[c] + 1e-9)));
    if (L[c] > H[c])
      return;
  }
  const Vec3 axis{s.b[0] - s.a[0], s.b[1] - s.a[1], s.b[2] - s.a[2]};
  const double axis2 = dot(axis, axis);
  const double eps = 1e-9;
  for (std::int64_t k = L[2]; k <= H[2]; ++k)
    for (std::int64_t j = L[1]; j <= H[1]; ++j)
      for (std::int64_t i = L[0]; i <= H[0]; ++i) {
        const Vec3 ijk{double(i), double(j), double(k)};
        const Vec3 p = mm ? g.index_to_world(ijk) : ijk;
        bool in = false;
        switch (s.kind) {
        case Paint_shape::Kind::box:
          in = p[0] >= lo[0] - eps && p[0] <= hi[0] + eps && p[1] >= lo[1] - eps && p[1] <= hi[1] + eps &&
               p[2] >= lo[2] - eps && p[2] <= hi[2] + eps;
          break;
        case Paint_shape::Kind::sphere: {
          const Vec3 d{p[0] - s.a[0], p[1] - s.a[1], p[2] - s.a[2]};
          in = dot(d, d) <= s.radius * s.radius * (1 + eps);
          break;
        }
        case Paint_shape::Kind::cylinder: {
          const Vec3 d{p[0] - s.a[0], p[1] - s.a[1], p[2] - s.a[2]};
          const double t = dot(d, axis);
          if (t >= -eps && t <= axis2 + eps) {
            const double rho2 = dot(d, d) - t * t / axis2;
            in = rho2 <= s.radius * s.radius * (1 + eps);
          }
          break;
        }
        }
        if (in)
          f(g.linear(std::size_t(i), std::size_t(j), std::size_t(k)));
      }
}
} // namespace

std::size_t paint(image::Label_image& labels, const std::vector<Paint_shape>& shapes) {
  std::size_t changed = 0;
  for (const auto& s : shapes) {
    if (!(s.value >= 0 && s.value <= 255) || s.value != std::floor(s.value))
      throw Invalid_input("paint" + (s.line ? " (line " + std::to_string(s.line) + ")" : std::string()) +
                          ": value " + std::to_string(s.value) + " is not a label in 0..255");
    const auto v = std::uint8_t(s.value);
    for_each_voxel_in(labels.geometry(), s, [&](std::size_t n) {
      changed += labels[n] != v;
      labels[n] = v;
    });
  }
  return changed;
}

std::size_t paint(image::Image_f& im, const std::vector<Paint_shape>& shapes) {
  std::size_t changed = 0;
  for (const auto& s : shapes) {
    const auto v = float(s.value);
    for_each_voxel_in(im.geometry(), s, [&](std::size_t n) {
      changed += im[n] != v;
      im[n] = v;
    });
  }
  return changed;
}

} // namespace cgal_vasc::segment

// Closed labelled test surfaces for the advancing-front mesher.
#include <cgal_vasc/aft/test_surfaces.h>
#include <cgal_vasc/core/exceptions.h>

#include <array>
#include <cmath>
#include <map>
#include <random>
#include <vector>

namespace cgal_vasc::aft {

namespace {
constexpr double pi = 3.14159265358979323846;
using Tri = std::array<std::size_t, 3>;

Surface_mesh build(const std::vector<Point_3>& pts, const std::vector<Tri>& tris, const std::vector<int>& labels) {
  Surface_mesh m;
  std::vector<Surface_mesh::Vertex_index> vs;
  for (const auto& p : pts) vs.push_back(m.add_vertex(p));
  auto lab = face_labels(m);
  for (std::size_t i = 0; i < tris.size(); ++i) {
    const auto f = m.add_face(vs[tris[i][0]], vs[tris[i][1]], vs[tris[i][2]]);
    if (f == Surface_mesh::null_face()) throw Algorithm_failure("test surface: non-manifold face");
    lab[f] = labels[i];
  }
  return m;
}

void icosphere_unit(int subdivisions, std::vector<Vector_3>& dirs, std::vector<Tri>& tris) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  dirs = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
          {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  tris = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
          {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
          {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (auto& d : dirs) d = d / std::sqrt(d.squared_length());
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<std::size_t, std::size_t>, std::size_t> mid;
    auto midpoint = [&](std::size_t a, std::size_t b) {
      const auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      Vector_3 m = dirs[a] + dirs[b];
      dirs.push_back(m / std::sqrt(m.squared_length()));
      mid[key] = dirs.size() - 1;
      return dirs.size() - 1;
    };
    std::vector<Tri> next;
    for (const Tri& f : tris) {
      const std::size_t a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      next.push_back({f[0], a, c});
      next.push_back({f[1], b, a});
      next.push_back({f[2], c, b});
      next.push_back({a, b, c});
    }
    tris.swap(next);
  }
}

// Ring strip between ring A (na points, indices a0..) and ring B, both counter-clockwise seen from +z
// at angles offset; `flip` reverses the orientation of the triangles.
void zip_rings(const std::vector<std::size_t>& A, const std::vector<double>& angA, const std::vector<std::size_t>& B,
               const std::vector<double>& angB, bool flip, std::vector<Tri>& tris, std::vector<int>& labels,
               int label) {
  // Merge by angle: walk both rings once around.
  const std::size_t na = A.size(), nb = B.size();
  std::size_t i = 0, j = 0;
  auto ang = [](const std::vector<double>& a, std::size_t k) {
    const std::size_t n = a.size();
    return a[k % n] + 2 * pi * static_cast<double>(k / n);
  };
  while (i < na || j < nb) {
    bool advance_a;
    if (i == na) advance_a = false;
    else if (j == nb) advance_a = true;
    else advance_a = ang(angA, i + 1) < ang(angB, j + 1);
    Tri t;
    if (advance_a) {
      t = {A[i % na], A[(i + 1) % na], B[j % nb]};
      ++i;
    } else {
      t = {A[i % na], B[(j + 1) % nb], B[j % nb]};
      ++j;
    }
    if (flip) std::swap(t[1], t[2]);
    tris.push_back(t);
    labels.push_back(label);
  }
}
} // namespace

Surface_mesh make_icosphere(double radius, int subdivisions, const Point_3& centre) {
  if (!(radius > 0) || subdivisions < 0 || subdivisions > 8) throw Invalid_input("make_icosphere: bad radius or subdivisions");
  std::vector<Vector_3> dirs;
  std::vector<Tri> tris;
  icosphere_unit(subdivisions, dirs, tris);
  std::vector<Point_3> pts;
  for (const auto& d : dirs) pts.push_back(centre + radius * d);
  return build(pts, tris, std::vector<int>(tris.size(), wall_label));
}

namespace {
// Rings of n points at ring spacing ~0.866 x the edge 2 pi r / n; `staggered` offsets every other
// ring by half a step (else the rings' points share their angles: the wall's quads are planar when
// the radius is linear in z).
Surface_mesh capped_cylinder_impl(double r, double length, int n, const Point_3& base,
                                  const std::function<double(double, double)>& radius_of, bool staggered = true) {
  const double h = 2 * pi * r / n;
  const int n_rings = std::max(2, static_cast<int>(std::round(length / (h * 0.866))) + 1);
  std::vector<Point_3> pts;
  std::vector<Tri> tris;
  std::vector<int> labels;
  std::vector<std::vector<std::size_t>> rings;
  std::vector<std::vector<double>> angles;
  for (int k = 0; k < n_rings; ++k) {
    const double z = length * k / (n_rings - 1);
    std::vector<std::size_t> ring;
    std::vector<double> ang;
    const double offset = staggered ? (k % 2) * pi / n : 0.0;
    for (int i = 0; i < n; ++i) {
      const double a = offset + 2 * pi * i / n;
      const double rr = radius_of(a, z);
      ring.push_back(pts.size());
      ang.push_back(a);
      pts.push_back(base + Vector_3(rr * std::cos(a), rr * std::sin(a), z));
    }
    rings.push_back(ring);
    angles.push_back(ang);
  }
  for (int k = 0; k + 1 < n_rings; ++k) zip_rings(rings[k], angles[k], rings[k + 1], angles[k + 1], false, tris, labels, wall_label);
  // Caps: concentric rings inward, each with about 2 pi r_k / h points.
  for (int cap = 0; cap < 2; ++cap) {
    const int kr = cap == 0 ? 0 : n_rings - 1;
    const double z = cap == 0 ? 0.0 : length;
    std::vector<std::size_t> outer = rings[kr];
    std::vector<double> outer_ang = angles[kr];
    const int n_inner = std::max(0, static_cast<int>(std::floor(r / (h * 0.866))) - 1);
    for (int m = 1; m <= n_inner + 1; ++m) {
      const double rad = r * (1.0 - static_cast<double>(m) / (n_inner + 1));
      std::vector<std::size_t> inner;
      std::vector<double> inner_ang;
      if (rad < 0.3 * h) {
        inner.push_back(pts.size());
        inner_ang.push_back(0);
        pts.push_back(base + Vector_3(0, 0, z));
        // fan
        for (std::size_t i = 0; i < outer.size(); ++i) {
          Tri t{outer[i], outer[(i + 1) % outer.size()], inner[0]};
          if (cap == 0) std::swap(t[1], t[2]);
          tris.push_back(t);
          labels.push_back(2 + cap);
        }
        break;
      }
      const int cnt = std::max(3, static_cast<int>(std::round(2 * pi * rad / h)));
      const double offset = outer_ang[0] + pi / cnt;
      for (int i = 0; i < cnt; ++i) {
        const double a = offset + 2 * pi * i / cnt;
        inner.push_back(pts.size());
        inner_ang.push_back(a);
        const double rr = radius_of(a, z) * rad / r;
        pts.push_back(base + Vector_3(rr * std::cos(a), rr * std::sin(a), z));
      }
      // Outer ring CCW from +z; the strip outer -> inner. For the top cap (normal +z) the zip with
      // (outer, inner) gives triangles (o_i, o_i+1, in_j): CCW from +z means normal +z: correct.
      zip_rings(outer, outer_ang, inner, inner_ang, cap == 0, tris, labels, 2 + cap);
      outer = inner;
      outer_ang = inner_ang;
    }
  }
  return build(pts, tris, labels);
}
} // namespace

Surface_mesh make_capped_cylinder(double r, double length, int n, const Point_3& base) {
  if (!(r > 0) || !(length > 0) || n < 6) throw Invalid_input("make_capped_cylinder: bad radius, length or n_around");
  return capped_cylinder_impl(r, length, n, base, [r](double, double) { return r; });
}

Surface_mesh make_capped_cone_frustum(double r0, double r1, double length, int n, const Point_3& base) {
  if (!(r0 > 0) || !(r1 > 0) || !(length > 0) || n < 6)
    throw Invalid_input("make_capped_cone_frustum: bad radii, length or n_around");
  return capped_cylinder_impl(
      r0, length, n, base, [=](double, double z) { return r0 + (r1 - r0) * z / length; }, false);
}

void append_surface(Surface_mesh& into, const Surface_mesh& from) {
  auto lin = face_labels(into);
  auto [lfrom, has] = from.property_map<Surface_mesh::Face_index, int>(face_label_property);
  std::map<Surface_mesh::Vertex_index, Surface_mesh::Vertex_index> vm;
  for (auto v : from.vertices()) vm[v] = into.add_vertex(from.point(v));
  for (auto f : from.faces()) {
    std::vector<Surface_mesh::Vertex_index> vs;
    for (auto v : CGAL::vertices_around_face(from.halfedge(f), from)) vs.push_back(vm[v]);
    const auto nf = into.add_face(vs);
    lin[nf] = has ? lfrom[f] : wall_label;
  }
}

const char* to_string(Random_surface_kind kind) {
  switch (kind) {
  case Random_surface_kind::perturbed_sphere: return "perturbed_sphere";
  case Random_surface_kind::blob: return "blob";
  case Random_surface_kind::thin_tube: return "thin_tube";
  case Random_surface_kind::parallel_tubes: return "parallel_tubes";
  default: return "?";
  }
}

Surface_mesh make_random_surface(Random_surface_kind kind, std::uint32_t seed, int size_level) {
  std::mt19937 rng(seed * 2654435761u + static_cast<std::uint32_t>(kind) * 97u + 12345u);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double scale = std::pow(10.0, 4.0 * U(rng) - 2.0); // 0.01 .. 100 mm
  switch (kind) {
  case Random_surface_kind::perturbed_sphere:
  case Random_surface_kind::blob: {
    std::vector<Vector_3> dirs;
    std::vector<Tri> tris;
    icosphere_unit(2 + size_level, dirs, tris);
    // Radial graph r(d) = 1 + sum a_i exp(-|d - c_i|^2 / w_i^2): star-shaped, never self-intersecting.
    const int bumps = kind == Random_surface_kind::blob ? 6 : 3;
    const double amp = kind == Random_surface_kind::blob ? 0.6 : 0.15;
    std::vector<Vector_3> c;
    std::vector<double> a, w;
    for (int i = 0; i < bumps; ++i) {
      Vector_3 v(2 * U(rng) - 1, 2 * U(rng) - 1, 2 * U(rng) - 1);
      const double l = std::sqrt(v.squared_length());
      c.push_back(l > 1e-6 ? v / l : Vector_3(0, 0, 1));
      a.push_back(amp * (2 * U(rng) - 1));
      w.push_back(0.4 + 0.6 * U(rng));
    }
    std::vector<Point_3> pts;
    for (const auto& d : dirs) {
      double r = 1;
      for (int i = 0; i < bumps; ++i) r += a[i] * std::exp(-(d - c[i]).squared_length() / (w[i] * w[i]));
      r = std::max(r, 0.3);
      pts.push_back(CGAL::ORIGIN + (scale * r) * d);
    }
    return build(pts, tris, std::vector<int>(tris.size(), wall_label));
  }
  case Random_surface_kind::thin_tube: {
    const double ratio = 3 + 9 * U(rng); // length / radius
    const int n = 10 + static_cast<int>(6 * U(rng)) + 4 * size_level;
    const double wobble = 0.15 * U(rng);
    const double phase = 2 * pi * U(rng);
    const double length = ratio * scale;
    return capped_cylinder_impl(scale, length, n, Point_3(0, 0, 0), [&](double ang, double z) {
      return scale * (1 + wobble * std::sin(3 * ang + phase) * std::sin(pi * z / length));
    });
  }
  case Random_surface_kind::parallel_tubes: {
    const double gap = 0.15 + 0.5 * U(rng); // relative to the radius
    const int n = 10 + static_cast<int>(6 * U(rng)) + 4 * size_level;
    const double length = (2 + 4 * U(rng)) * scale;
    Surface_mesh m = make_capped_cylinder(scale, length, n);
    append_surface(m, make_capped_cylinder(scale, length * (0.7 + 0.3 * U(rng)), n,
                                           Point_3((2 + gap) * scale, 0, 0.1 * scale * U(rng))));
    return m;
  }
  default: throw Invalid_input("make_random_surface: bad kind");
  }
}

} // namespace cgal_vasc::aft

// Marching tetrahedra (paper 3.1, Figure 4a-b) on the Kuhn triangulation of the voxel-centre grid.
#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/surface/internal/lattice_map.h>
#include <cgal_vasc/surface/marching_tetrahedra.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cgal_vasc::surface {

namespace {

class Marching_tetrahedra {
public:
  Marching_tetrahedra(const image::Image_f& image, const Marching_tetrahedra_parameters& p) : m_image(image), m_p(p) {
    const auto& g = image.geometry();
    m_n[0] = std::int64_t(g.nx());
    m_n[1] = std::int64_t(g.ny());
    m_n[2] = std::int64_t(g.nz());
    m_map = internal::Lattice_map(g);
    m_lx = m_n[0] + 2;
    m_ly = m_n[1] + 2;
    for (auto& plane : m_planes)
      plane.edge.assign(std::size_t(m_lx * m_ly * 7), -1);
  }

  Indexed_triangles run(Marching_tetrahedra_statistics& stats) {
    const double sign = m_p.inside_above ? 1.0 : -1.0;
    double gmin = std::numeric_limits<double>::infinity(), gmax = -gmin;
    const auto& v = m_image.values();
    for (std::size_t n = 0; n < v.size(); ++n) {
      if (!std::isfinite(v[n])) {
        const auto idx = m_image.geometry().index_of(n);
        throw Invalid_input("marching tetrahedra: voxel (" + std::to_string(idx.i) + ", " + std::to_string(idx.j) + ", " +
                            std::to_string(idx.k) + ") is not a finite number");
      }
      const double g = sign * (double(v[n]) - m_p.iso_value);
      gmin = std::min(gmin, g);
      gmax = std::max(gmax, g);
      if (g == 0.0)
        ++stats.values_on_iso;
    }
    const double range = std::max(gmax - gmin, 1e-30);
    m_eta = 1e-6 * range;
    m_outside = std::min(gmin, -0.5 * range);
    m_sign = sign;
    for (std::int64_t K = -1; K < m_n[2]; ++K) {
      reset_plane(K + 1);
      for (std::int64_t J = -1; J < m_n[1]; ++J)
        for (std::int64_t I = -1; I < m_n[0]; ++I)
          cell(I, J, K, stats);
    }
    if (m_map.reverse_index_space_triangles(m_p.orientation == Orientation::toward_increasing_label))
      m_out.reverse_orientation();
    // toward_increasing_label with inside below: increasing values point outward
    if (m_p.orientation == Orientation::toward_increasing_label && !m_p.inside_above)
      m_out.reverse_orientation();
    m_out.labels.assign(m_out.triangles.size(), m_p.face_label);
    return std::move(m_out);
  }

private:
  struct Plane {
    std::vector<std::int64_t> edge;
    std::vector<std::uint32_t> touched;
  };

  double g(std::int64_t i, std::int64_t j, std::int64_t k) const {
    if (i < 0 || j < 0 || k < 0 || i >= m_n[0] || j >= m_n[1] || k >= m_n[2])
      return m_outside;
    const double x = m_sign * (double(m_image.data()[std::size_t(i) + std::size_t(m_n[0]) * std::size_t(j + m_n[1] * k)]) -
                               m_p.iso_value);
    return x == 0.0 ? m_eta : x;
  }

  void reset_plane(std::int64_t K) {
    Plane& pl = m_planes[K & 1];
    for (std::uint32_t idx : pl.touched)
      pl.edge[idx] = -1;
    pl.touched.clear();
  }

  std::uint32_t point_on_edge(std::int64_t I, std::int64_t J, std::int64_t K, int x, int y, const double* gv) {
    // x is the lower corner (its bits are a subset of y's)
    const int dir = x ^ y;
    const std::int64_t li = I + (x & 1), lj = J + ((x >> 1) & 1), lk = K + ((x >> 2) & 1);
    Plane& pl = m_planes[lk & 1];
    const std::size_t idx = std::size_t(((li + 1) + m_lx * (lj + 1)) * 7 + (dir - 1));
    if (pl.edge[idx] >= 0)
      return std::uint32_t(pl.edge[idx]);
    const double t = gv[x] / (gv[x] - gv[y]);
    const double p[3] = {double(li) + t * double(dir & 1), double(lj) + t * double((dir >> 1) & 1),
                         double(lk) + t * double((dir >> 2) & 1)};
    if (m_out.points.size() >= std::numeric_limits<std::uint32_t>::max())
      throw Resource_error("marching tetrahedra: more than 2^32 points");
    m_out.points.push_back(m_map(p[0], p[1], p[2]));
    const auto id = std::uint32_t(m_out.points.size() - 1);
    pl.edge[idx] = id;
    pl.touched.push_back(std::uint32_t(idx));
    return id;
  }

  static void corner(int b, double* c) {
    c[0] = b & 1;
    c[1] = (b >> 1) & 1;
    c[2] = (b >> 2) & 1;
  }
  /// True when the triangle of edge midpoints (e0, e1, e2) has its normal along `ref`.
  static bool along(const int e0[2], const int e1[2], const int e2[2], const double ref[3]) {
    double m[3][3];
    const int* e[3] = {e0, e1, e2};
    for (int q = 0; q < 3; ++q) {
      double a[3], b[3];
      corner(e[q][0], a);
      corner(e[q][1], b);
      for (int d = 0; d < 3; ++d)
        m[q][d] = 0.5 * (a[d] + b[d]);
    }
    const double u[3] = {m[1][0] - m[0][0], m[1][1] - m[0][1], m[1][2] - m[0][2]};
    const double w[3] = {m[2][0] - m[0][0], m[2][1] - m[0][1], m[2][2] - m[0][2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    return n[0] * ref[0] + n[1] * ref[1] + n[2] * ref[2] > 0;
  }

  void cell(std::int64_t I, std::int64_t J, std::int64_t K, Marching_tetrahedra_statistics& stats) {
    double gv[8];
    int mask = 0;
    for (int b = 0; b < 8; ++b) {
      gv[b] = g(I + (b & 1), J + ((b >> 1) & 1), K + ((b >> 2) & 1));
      if (gv[b] > 0)
        mask |= 1 << b;
    }
    if (mask == 0 || mask == 255)
      return;
    ++stats.cells_crossed;
    static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (const auto& pm : perms) {
      const int tv[4] = {0, 1 << pm[0], (1 << pm[0]) | (1 << pm[1]), 7};
      int in[4], out[4], ni = 0, no = 0;
      for (int q = 0; q < 4; ++q) {
        if ((mask >> tv[q]) & 1)
          in[ni++] = tv[q];
        else
          out[no++] = tv[q];
      }
      if (ni == 0 || no == 0)
        continue;
      // reference direction: from the inside vertices' centroid to the outside vertices' centroid
      double ref[3] = {0, 0, 0};
      for (int q = 0; q < ni; ++q) {
        double c[3];
        corner(in[q], c);
        for (int d = 0; d < 3; ++d)
          ref[d] -= c[d] / ni;
      }
      for (int q = 0; q < no; ++q) {
        double c[3];
        corner(out[q], c);
        for (int d = 0; d < 3; ++d)
          ref[d] += c[d] / no;
      }
      auto edge = [](int a, int b, int* e) {
        e[0] = std::min(a, b);
        e[1] = std::max(a, b);
      };
      auto pt = [&](const int* e) { return point_on_edge(I, J, K, e[0], e[1], gv); };
      if (ni == 1 || no == 1) {
        const int lone = ni == 1 ? in[0] : out[0];
        const int* others = ni == 1 ? out : in;
        int e[3][2];
        for (int q = 0; q < 3; ++q)
          edge(lone, others[q], e[q]);
        if (along(e[0], e[1], e[2], ref))
          m_out.triangles.push_back({pt(e[0]), pt(e[1]), pt(e[2])});
        else
          m_out.triangles.push_back({pt(e[0]), pt(e[2]), pt(e[1])});
      } else {
        int e[4][2];
        edge(in[0], out[0], e[0]);
        edge(in[0], out[1], e[1]);
        edge(in[1], out[1], e[2]);
        edge(in[1], out[0], e[3]);
        const std::uint32_t p0 = pt(e[0]), p1 = pt(e[1]), p2 = pt(e[2]), p3 = pt(e[3]);
        if (along(e[0], e[1], e[2], ref)) {
          m_out.triangles.push_back({p0, p1, p2});
          m_out.triangles.push_back({p0, p2, p3});
        } else {
          m_out.triangles.push_back({p0, p2, p1});
          m_out.triangles.push_back({p0, p3, p2});
        }
      }
    }
  }

  const image::Image_f& m_image;
  const Marching_tetrahedra_parameters& m_p;
  std::int64_t m_n[3] = {0, 0, 0};
  std::int64_t m_lx = 0, m_ly = 0;
  internal::Lattice_map m_map;
  Plane m_planes[2];
  double m_eta = 0.0, m_outside = -1.0, m_sign = 1.0;
  Indexed_triangles m_out;
};

} // namespace

Indexed_triangles marching_tetrahedra(const image::Image_f& image, const Marching_tetrahedra_parameters& parameters,
                                      Marching_tetrahedra_statistics* statistics) {
  if (image.empty())
    throw Invalid_input("marching tetrahedra: the image is empty");
  image.geometry().validate("marching tetrahedra input");
  (void)image.geometry().inverse_index_to_world_matrix();
  if (!std::isfinite(parameters.iso_value))
    throw Invalid_input("marching tetrahedra: the iso-value is not a finite number");
  Stopwatch clock;
  Marching_tetrahedra_statistics local;
  Marching_tetrahedra_statistics& stats = statistics ? *statistics : local;
  stats = {};
  Marching_tetrahedra mt(image, parameters);
  Indexed_triangles out = mt.run(stats);
  stats.seconds = clock.seconds();
  return out;
}

Indexed_triangles marching_tetrahedra(const image::Label_image& image, const Marching_tetrahedra_parameters& parameters,
                                      Marching_tetrahedra_statistics* statistics) {
  if (image.empty())
    throw Invalid_input("marching tetrahedra: the image is empty");
  image::Image_f f(image.geometry(), 0.0f);
  for (std::size_t n = 0; n < image.size(); ++n)
    f[n] = float(image[n]);
  return marching_tetrahedra(f, parameters, statistics);
}

} // namespace cgal_vasc::surface

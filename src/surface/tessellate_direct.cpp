// Direct tessellation of boundary voxel faces (paper 3.1, Figure 4c) with a voxel-level rule for
// non-manifold configurations (label 6-connected, rest 18-connected); see tessellate_direct.h and
// doc/surface.md.
#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/surface/tessellate_direct.h>
#include <cgal_vasc/surface/internal/lattice_map.h>
#include <cgal_vasc/surface/internal/lattice_tables.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <set>
#include <unordered_map>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace cgal_vasc::surface {

namespace internal {

const Lattice_vertex_tables& lattice_vertex_tables() {
  static const Lattice_vertex_tables tables = [] {
    Lattice_vertex_tables t{};
    for (int c = 0; c < 256; ++c) {
      auto inside = [c](int b) { return ((c >> b) & 1) != 0; };
      int parent[24];
      for (int s = 0; s < 24; ++s)
        parent[s] = s;
      auto find = [&parent](int s) {
        while (parent[s] != s)
          s = parent[s] = parent[parent[s]];
        return s;
      };
      auto unite = [&](int a, int b) { parent[find(a)] = find(b); };
      bool boundary[24] = {};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 8; ++b)
          if (((b >> a) & 1) == 0)
            boundary[a * 8 + b] = inside(b) != inside(b | (1 << a));
      for (int a = 0; a < 3; ++a) {
        const int u = (a + 1) % 3, w = (a + 2) % 3;
        for (int d = 0; d < 2; ++d) {
          // The 4 voxels around the half-axis (a, d), in cyclic order, and the faces between them.
          const int cyc[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
          int vox[4];
          for (int q = 0; q < 4; ++q)
            vox[q] = (d << a) | (cyc[q][0] << u) | (cyc[q][1] << w);
          // face q is between vox[q] and vox[q+1]
          int face[4];
          for (int q = 0; q < 4; ++q) {
            const int v0 = vox[q], v1 = vox[(q + 1) % 4];
            const int diff = v0 ^ v1;
            const int axis = diff == (1 << u) ? u : w;
            face[q] = axis * 8 + std::min(v0, v1);
          }
          int nb = 0;
          for (int q = 0; q < 4; ++q)
            nb += boundary[face[q]] ? 1 : 0;
          if (nb == 2) {
            int f[2], m = 0;
            for (int q = 0; q < 4; ++q)
              if (boundary[face[q]])
                f[m++] = face[q];
            unite(f[0], f[1]);
          } else if (nb == 4) {
            t.diagonal[c][a * 2 + d] = 1;
            for (int q = 0; q < 4; ++q)
              if (inside(vox[q]))
                unite(face[(q + 3) % 4], face[q]); // the two faces of the inside voxel
          }
        }
      }
      int id_of_root[24];
      for (int s = 0; s < 24; ++s)
        id_of_root[s] = -1;
      int n = 0;
      for (int s = 0; s < 24; ++s) {
        t.circuit[c][s] = -1;
        if (!boundary[s])
          continue;
        const int r = find(s);
        if (id_of_root[r] < 0)
          id_of_root[r] = n++;
        t.circuit[c][s] = static_cast<std::int8_t>(id_of_root[r]);
      }
      t.circuits[c] = static_cast<std::uint8_t>(n);
      for (int s = 0; s < 24; ++s) {
        if (t.circuit[c][s] < 0)
          continue;
        const int axis = s / 8, b = s % 8;
        for (int e = 0; e < 3; ++e)
          if (e != axis)
            t.direction[c][t.circuit[c][s]][e] += ((b >> e) & 1) - 0.5;
      }
      for (int q = 0; q < n; ++q) {
        double* dir = t.direction[c][q];
        const double len = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
        for (int e = 0; e < 3; ++e)
          dir[e] = len > 0 ? dir[e] / len : 0.0;
      }
    }
    return t;
  }();
  return tables;
}

} // namespace internal

namespace {

/// Maps the reserved storage of `v` in one system call (Linux MADV_POPULATE_WRITE) instead of one page
/// fault per 4 KiB page on first write: the faults cost about 70 % of the tessellation of a
/// 256x256x128 image on the benchmark machine (doc/surface.md). A hint: ignored where unsupported.
/// Maps the first `count` elements of the capacity (all of it by default).
template <class Vector>
void prefault(Vector& v, std::size_t count = std::size_t(-1)) {
#if defined(__linux__) && defined(MADV_POPULATE_WRITE)
  const std::size_t page = 4096;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(v.data()) + page - 1) / page * page;
  const std::uintptr_t end = reinterpret_cast<std::uintptr_t>(v.data() + std::min(count, v.capacity())) / page * page;
  if (end > begin + 16 * page)
    (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_POPULATE_WRITE);
#else
  (void)v;
  (void)count;
#endif
}

class Direct_tessellator {
public:
  Direct_tessellator(const image::Label_image& image, const Direct_tessellation_parameters& p)
      : m_image(image), m_p(p), m_t(internal::lattice_vertex_tables()) {
    const auto& g = image.geometry();
    m_nx = std::int64_t(g.nx());
    m_ny = std::int64_t(g.ny());
    m_nz = std::int64_t(g.nz());
    m_map = internal::Lattice_map(g);
    m_lx = m_nx + 1;
    m_ly = m_ny + 1;
    m_zero_row.assign(std::size_t(m_nx + 16), 0);
    m_label = p.label;
  }

  Indexed_triangles run(Direct_tessellation_statistics& stats) {
    m_stats = &stats;
    const std::uint8_t* data = m_image.data();
    const std::uint8_t* zero = m_zero_row.data();
    const std::int64_t nx = m_nx;
    // Rows of one value (most of an angiogram): when a row and its -j and -k neighbour rows are each
    // of one value that is not inside, they have no face between them, so the row is skipped without
    // a voxel loop. One min/max pass per row (vectorised by the compiler) finds them.
    // The same pass counts the value changes along the rows: about a third of the boundary faces on a
    // vessel image, so the output is reserved once instead of being grown (and copied) by doubling.
    std::vector<std::int16_t> row_value(std::size_t(m_ny * m_nz));
    std::size_t changes = 0;
    std::int64_t jmin = m_ny, jmax = -1; // the rows j that may hold inside voxels
    for (std::size_t r = 0; r < row_value.size(); ++r) {
      const std::uint8_t* row = data + std::size_t(nx) * r;
      std::uint8_t lo = 255, hi = 0;
      for (std::int64_t i = 0; i < nx; ++i) {
        lo = std::min(lo, row[i]);
        hi = std::max(hi, row[i]);
      }
      row_value[r] = lo == hi ? std::int16_t(lo) : std::int16_t(-1);
      if (lo != hi || inside(lo)) { // the row may have inside voxels
        const std::int64_t j = std::int64_t(r % std::size_t(m_ny));
        jmin = std::min(jmin, j);
        jmax = std::max(jmax, j);
      }
      if (lo != hi) {
        std::uint32_t n = 0;
        for (std::int64_t i = 1; i < nx; ++i)
          n += row[i] != row[i - 1] ? 1u : 0u;
        changes += n + (row[0] != 0 ? 1u : 0u) + (row[nx - 1] != 0 ? 1u : 0u); // + faces at the row ends
      }
    }
    // The lattice planes cover the lattice rows j in [jmin, jmax + 1] only: every face has an inside
    // voxel, and its lattice vertices are at that voxel's j or j + 1.
    m_j0 = jmax >= jmin ? jmin : 0;
    const std::size_t plane_size = std::size_t(m_lx) * std::size_t(jmax >= jmin ? jmax - jmin + 2 : 1);
    for (auto& plane : m_planes) {
      plane.base.reserve(plane_size);
      prefault(plane.base, plane_size);
      plane.base.assign(plane_size, -1);
      plane.config.assign(plane_size, 0);
    }
    const std::size_t expected_faces = 3 * changes + 64;
    m_out.triangles.reserve(2 * expected_faces + expected_faces / 8);
    m_out.points.reserve(expected_faces + expected_faces / 8);
    // Only the estimate is mapped ahead: the margin's pages are touched only if they are used.
    prefault(m_out.triangles, 2 * expected_faces);
    prefault(m_out.points, expected_faces);
    auto row_outside = [&](std::int64_t j, std::int64_t k) {
      if (j < 0 || k < 0 || j >= m_ny || k >= m_nz)
        return true; // outside the image: the zero row
      const int v = row_value[std::size_t(j + m_ny * k)];
      return v >= 0 && !inside(std::uint8_t(v));
    };
    for (std::int64_t k = 0; k <= m_nz; ++k) {
      if (k >= 1)
        reset_plane(k + 1); // the buffer of plane k-1 becomes plane k+1
      for (std::int64_t j = 0; j <= m_ny; ++j) {
        const bool real = j < m_ny && k < m_nz;
        const std::uint8_t* cur = real ? data + std::size_t(nx) * std::size_t(j + m_ny * k) : zero;
        const bool do_x = real;
        const bool do_y = k < m_nz;
        const bool do_z = j < m_ny;
        const std::uint8_t* py = (do_y && j > 0) ? data + std::size_t(nx) * std::size_t(j - 1 + m_ny * k) : zero;
        const std::uint8_t* pz = (do_z && k > 0 && j < m_ny) ? data + std::size_t(nx) * std::size_t(j + m_ny * (k - 1)) : zero;
        if (row_outside(j, k) && (!do_y || row_outside(j - 1, k)) && (!do_z || row_outside(j, k - 1)))
          continue; // no voxel of the row or of its -j / -k neighbour rows is inside: no face
        std::int64_t i = 0;
        while (i < nx) {
          if (i + 8 <= nx) {
            std::uint64_t wc, wy, wz;
            std::memcpy(&wc, cur + i, 8);
            std::memcpy(&wy, py + i, 8);
            std::memcpy(&wz, pz + i, 8);
            const std::uint8_t b = std::uint8_t(wc & 0xFF);
            const std::uint8_t left = i > 0 ? cur[i - 1] : 0;
            if (wc == wy && wc == wz && wc == std::uint64_t(b) * 0x0101010101010101ull && left == b) {
              if (real && inside(b))
                stats.inside_voxels += 8;
              i += 8;
              continue;
            }
          }
          const std::int64_t end = std::min(nx, i + 8);
          for (; i < end; ++i) {
            const std::uint8_t vc = cur[i];
            const bool ci = inside(vc);
            if (real && ci)
              ++stats.inside_voxels;
            if (do_x) {
              const std::uint8_t vl = i > 0 ? cur[i - 1] : 0;
              const bool li = inside(vl);
              if (li != ci && wanted(li ? vc : vl))
                face(0, {i - 1, j, k}, li);
            }
            if (do_y) {
              const std::uint8_t vy = py[i];
              const bool yi = inside(vy);
              if (yi != ci && wanted(yi ? vc : vy))
                face(1, {i, j - 1, k}, yi);
            }
            if (do_z) {
              const std::uint8_t vz = pz[i];
              const bool zi = inside(vz);
              if (zi != ci && wanted(zi ? vc : vz))
                face(2, {i, j, k - 1}, zi);
            }
          }
        }
        if (do_x && nx > 0 && inside(cur[nx - 1]) && wanted(0))
          face(0, {nx - 1, j, k}, true);
      }
    }
    if (m_map.reverse_index_space_triangles(m_p.orientation == Orientation::toward_increasing_label))
      m_out.reverse_orientation();
    // An estimate far above the result (rows with many changes along x, few across) is given back.
    if (m_out.triangles.capacity() > 2 * m_out.triangles.size() + 1024) {
      m_out.triangles.shrink_to_fit();
      m_out.points.shrink_to_fit();
    }
    m_out.labels.reserve(m_out.triangles.size());
    prefault(m_out.labels);
    m_out.labels.assign(m_out.triangles.size(), m_p.face_label);
    return std::move(m_out);
  }

private:
  struct Plane {
    std::vector<std::int32_t> base;
    std::vector<std::uint8_t> config;
    std::vector<std::uint32_t> touched;
  };

  bool inside(std::uint8_t v) const { return m_label == 0 ? v != 0 : v == m_label; }
  bool wanted(std::uint8_t outside_value) const {
    return m_p.outside_label < 0 || outside_value == m_p.outside_label;
  }
  bool voxel_inside(std::int64_t i, std::int64_t j, std::int64_t k) const {
    if (i < 0 || j < 0 || k < 0 || i >= m_nx || j >= m_ny || k >= m_nz)
      return false;
    return inside(m_image.data()[std::size_t(i) + std::size_t(m_nx) * std::size_t(j + m_ny * k)]);
  }

  /// The 8 voxels around lattice vertex V, bit b = voxel V - (1,1,1) + (b & 1, b >> 1 & 1, b >> 2 & 1)
  /// inside. Away from the image border the 8 values are read from 4 rows without bounds checks.
  int configuration(const std::array<std::int64_t, 3>& V) const {
    int c = 0;
    if (V[0] >= 1 && V[1] >= 1 && V[2] >= 1 && V[0] < m_nx && V[1] < m_ny && V[2] < m_nz) {
      const std::size_t sx = std::size_t(m_nx), sxy = std::size_t(m_nx) * std::size_t(m_ny);
      const std::uint8_t* p =
          m_image.data() + std::size_t(V[0] - 1) + sx * (std::size_t(V[1] - 1) + std::size_t(m_ny) * std::size_t(V[2] - 1));
      const std::uint8_t* rows[4] = {p, p + sx, p + sxy, p + sxy + sx};
      for (int r = 0; r < 4; ++r)
        c |= (int(inside(rows[r][0])) | int(inside(rows[r][1])) << 1) << (2 * r);
      return c;
    }
    for (int b = 0; b < 8; ++b)
      if (voxel_inside(V[0] - 1 + (b & 1), V[1] - 1 + ((b >> 1) & 1), V[2] - 1 + ((b >> 2) & 1)))
        c |= 1 << b;
    return c;
  }

  void reset_plane(std::int64_t K) {
    Plane& pl = m_planes[K & 1];
    for (std::uint32_t idx : pl.touched)
      pl.base[idx] = -1;
    pl.touched.clear();
  }

  std::uint32_t add_point(double x, double y, double z) {
    if (m_out.points.size() >= std::numeric_limits<std::uint32_t>::max())
      throw Resource_error("direct tessellation: more than 2^32 points");
    m_out.points.push_back(m_map(x, y, z));
    return std::uint32_t(m_out.points.size() - 1);
  }

  /// Allocates (once) the copies of lattice vertex V; returns its plane slot.
  std::size_t vertex(const std::array<std::int64_t, 3>& V) {
    Plane& pl = m_planes[V[2] & 1];
    CGAL_assertion(V[1] >= m_j0 && std::size_t(V[0] + m_lx * (V[1] - m_j0)) < pl.base.size());
    const std::size_t idx = std::size_t(V[0] + m_lx * (V[1] - m_j0));
    if (pl.base[idx] >= 0)
      return idx;
    const int c = configuration(V);
    const int n = m_t.circuits[c];
    CGAL_assertion(n >= 1);
    pl.config[idx] = std::uint8_t(c);
    pl.touched.push_back(std::uint32_t(idx));
    const double x = double(V[0]) - 0.5, y = double(V[1]) - 0.5, z = double(V[2]) - 0.5;
    std::uint32_t base = 0;
    if (n == 1) {
      base = add_point(x, y, z);
    } else {
      ++m_stats->split_vertices;
      m_stats->vertex_copies += std::size_t(n - 1);
      const double s = m_p.vertex_shift_voxels;
      for (int q = 0; q < n; ++q) {
        const double* d = m_t.direction[c][q];
        const std::uint32_t id = add_point(x + s * d[0], y + s * d[1], z + s * d[2]);
        if (q == 0)
          base = id;
      }
    }
    pl.base[idx] = std::int32_t(base); // points never exceed 2^31 per two planes in practice
    if (m_out.points.size() > std::size_t(std::numeric_limits<std::int32_t>::max()))
      throw Resource_error("direct tessellation: more than 2^31 points");
    return idx;
  }

  /// Midpoint copy of the lattice edge from L along +e, on the side of inside voxel q.
  std::uint32_t edge_midpoint(const std::array<std::int64_t, 3>& L, int e, const std::array<std::int64_t, 3>& q) {
    const int f = (e + 1) % 3, g = (e + 2) % 3;
    const int df = int(q[f] - (L[f] - 1)), dg = int(q[g] - (L[g] - 1));
    const std::uint64_t lin = std::uint64_t(L[0]) + std::uint64_t(m_lx) * (std::uint64_t(L[1]) + std::uint64_t(m_ly) * std::uint64_t(L[2]));
    const std::uint64_t key = ((lin * 3 + std::uint64_t(e)) << 1) | std::uint64_t(df);
    auto it = m_midpoints.find(key);
    if (it != m_midpoints.end())
      return it->second;
    if (df == 0)
      ++m_stats->split_edges; // count each split edge once (its df = 0 copy)
    std::array<double, 3> c{double(L[0]) - 0.5, double(L[1]) - 0.5, double(L[2]) - 0.5};
    c[e] += 0.5;
    const double s = m_p.edge_shift_voxels * std::sqrt(2.0);
    c[f] += s * (df - 0.5);
    c[g] += s * (dg - 0.5);
    const std::uint32_t id = add_point(c[0], c[1], c[2]);
    m_midpoints.emplace(key, id);
    return id;
  }

  /// The face between voxel p and p + e_a; `inside_lower`: p is the inside voxel.
  void face(int a, const std::array<std::int64_t, 3>& p, bool inside_lower) {
    ++m_stats->voxel_faces;
    const int u = (a + 1) % 3, w = (a + 2) % 3;
    std::array<std::int64_t, 3> V[4];
    V[0] = p;
    V[0][a] += 1;
    V[1] = V[0];
    V[1][u] += 1;
    V[2] = V[1];
    V[2][w] += 1;
    V[3] = V[0];
    V[3][w] += 1;
    std::uint32_t corner[4];
    std::uint8_t config[4];
    bool fan = m_p.four_triangles;
    for (int c = 0; c < 4; ++c) {
      const std::size_t idx = vertex(V[c]);
      const Plane& pl = m_planes[V[c][2] & 1];
      config[c] = pl.config[idx];
      int b_low = 0;
      for (int e = 0; e < 3; ++e)
        b_low |= int(p[e] - (V[c][e] - 1)) << e;
      const int circ = m_t.circuit[config[c]][a * 8 + b_low];
      CGAL_assertion(circ >= 0);
      corner[c] = std::uint32_t(pl.base[idx] + circ);
      if (m_t.circuits[config[c]] > 1)
        fan = true;
    }
    // Sides: 0: V0->V1 (+u from V0), 1: V1->V2 (+w from V1), 2: V3->V2 (+u from V3), 3: V0->V3 (+w from V0).
    const int side_from[4] = {0, 1, 3, 0};
    const int side_axis[4] = {u, w, u, w};
    bool split[4];
    for (int s = 0; s < 4; ++s) {
      split[s] = m_t.diagonal[config[side_from[s]]][side_axis[s] * 2 + 1] != 0;
      fan = fan || split[s];
    }
    if (!fan) {
      emit_oriented(corner[0], corner[1], corner[2], inside_lower);
      emit_oriented(corner[0], corner[2], corner[3], inside_lower);
      return;
    }
    ++m_stats->fanned_faces;
    std::array<std::int64_t, 3> q = p;
    if (!inside_lower)
      q[a] += 1;
    std::uint32_t poly[8];
    int n = 0;
    for (int s = 0; s < 4; ++s) {
      poly[n++] = corner[s];
      if (split[s])
        poly[n++] = edge_midpoint(V[side_from[s]], side_axis[s], q);
    }
    std::array<double, 3> centre{double(p[0]), double(p[1]), double(p[2])};
    centre[a] += 0.5;
    const std::uint32_t cid = add_point(centre[0], centre[1], centre[2]);
    for (int s = 0; s < n; ++s)
      emit_oriented(cid, poly[s], poly[(s + 1) % n], inside_lower);
  }
  // The polygon order V0..V3 has normal +e_a: right when the lower voxel is inside.
  void emit_oriented(std::uint32_t a, std::uint32_t b, std::uint32_t c, bool inside_lower) {
    if (inside_lower)
      m_out.triangles.push_back({a, b, c});
    else
      m_out.triangles.push_back({a, c, b});
  }

  const image::Label_image& m_image;
  const Direct_tessellation_parameters& m_p;
  const internal::Lattice_vertex_tables& m_t;
  std::int64_t m_nx = 0, m_ny = 0, m_nz = 0, m_lx = 0, m_ly = 0;
  std::int64_t m_j0 = 0; ///< the first lattice row j of the planes
  int m_label = 0;
  internal::Lattice_map m_map;
  Plane m_planes[2];
  std::vector<std::uint8_t> m_zero_row;
  std::unordered_map<std::uint64_t, std::uint32_t> m_midpoints;
  Indexed_triangles m_out;
  Direct_tessellation_statistics* m_stats = nullptr;
};

void validate(const image::Label_image& image, const Direct_tessellation_parameters& p) {
  if (image.empty())
    throw Invalid_input("direct tessellation: the image is empty");
  image.geometry().validate("direct tessellation input");
  (void)image.geometry().inverse_index_to_world_matrix(); // throws when singular
  if (p.label < 0 || p.label > 255)
    throw Invalid_input("direct tessellation: label " + std::to_string(p.label) + " is outside [0, 255]");
  if (p.outside_label > 255)
    throw Invalid_input("direct tessellation: outside label " + std::to_string(p.outside_label) + " is above 255");
  if (p.outside_label >= 0 && (p.label == 0 ? p.outside_label != 0 : p.outside_label == p.label))
    throw Invalid_input("direct tessellation: outside label " + std::to_string(p.outside_label) +
                        " cannot be told apart from the inside label " + std::to_string(p.label));
  for (double s : {p.vertex_shift_voxels, p.edge_shift_voxels})
    if (!(s >= 0.01 && s <= 0.45))
      throw Invalid_input("direct tessellation: vertex/edge shift " + std::to_string(s) +
                          " voxel is outside [0.01, 0.45]");
}

} // namespace

Indexed_triangles tessellate_direct(const image::Label_image& image, const Direct_tessellation_parameters& parameters,
                                    Direct_tessellation_statistics* statistics) {
  validate(image, parameters);
  Stopwatch clock;
  Direct_tessellation_statistics local;
  Direct_tessellation_statistics& stats = statistics ? *statistics : local;
  stats = {};
  Direct_tessellator t(image, parameters);
  Indexed_triangles out = t.run(stats);
  stats.seconds = clock.seconds();
  return out;
}

std::map<std::pair<int, int>, Indexed_triangles>
tessellate_label_pairs(const image::Label_image& image, const Direct_tessellation_parameters& parameters) {
  if (image.empty())
    throw Invalid_input("label-pair tessellation: the image is empty");
  // Which pairs touch: scan the faces once.
  std::set<std::pair<int, int>> pairs;
  const auto& g = image.geometry();
  const std::int64_t n[3] = {std::int64_t(g.nx()), std::int64_t(g.ny()), std::int64_t(g.nz())};
  for (std::int64_t k = -1; k < n[2]; ++k)
    for (std::int64_t j = -1; j < n[1]; ++j)
      for (std::int64_t i = -1; i < n[0]; ++i) {
        const int a = image.value_or({i, j, k}, 0);
        const int nb[3] = {image.value_or({i + 1, j, k}, 0), image.value_or({i, j + 1, k}, 0),
                           image.value_or({i, j, k + 1}, 0)};
        for (int b : nb)
          if (a != b)
            pairs.emplace(std::min(a, b), std::max(a, b));
      }
  std::map<std::pair<int, int>, Indexed_triangles> out;
  for (const auto& [a, b] : pairs) {
    if (a == 0)
      continue; // every pair has a non-zero first label except (0, x): then x is the inside
    Direct_tessellation_parameters p = parameters;
    p.label = a;
    p.outside_label = b;
    out.emplace(std::make_pair(a, b), tessellate_direct(image, p));
  }
  for (const auto& [a, b] : pairs) {
    if (a != 0)
      continue;
    Direct_tessellation_parameters p = parameters;
    p.label = b;
    p.outside_label = 0;
    Indexed_triangles t = tessellate_direct(image, p);
    t.reverse_orientation(); // outward from a = 0, toward b
    out.emplace(std::make_pair(0, b), std::move(t));
  }
  return out;
}

} // namespace cgal_vasc::surface

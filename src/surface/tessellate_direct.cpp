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
#include <algorithm>
#include <unordered_map>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

/// Reserves `n` elements; maps the first `mapped` ahead (prefault) only when the storage is new: reused
/// storage was touched by an earlier call.
template <class Vector>
void reserve_mapped(Vector& v, std::size_t n, std::size_t mapped) {
  const auto* before = v.data();
  v.reserve(n);
  if (v.data() != before)
    prefault(v, mapped);
}

struct Plane {
  std::vector<std::int32_t> base;
  std::vector<std::uint8_t> config;
  std::vector<std::uint32_t> touched;
};

/// The tessellator's working memory, kept per thread between calls (at most about
/// 10 (nx + 1)(ny + 1) + 50 nx ny / 64 + 2 ny nz bytes): fresh pages cost more than the
/// tessellation's own work on the benchmark machine (doc/surface.md).
struct Direct_scratch {
  Plane planes[2];
  std::vector<std::uint64_t> in[3], out_mask[3];
  std::vector<std::int16_t> row_value;
};

class Direct_tessellator {
public:
  Direct_tessellator(const image::Label_image& image, const Direct_tessellation_parameters& p, Direct_scratch& scratch,
                     Indexed_triangles& out)
      : m_image(image), m_p(p), m_t(internal::lattice_vertex_tables()), m_planes(scratch.planes), m_in(scratch.in),
        m_out_mask(scratch.out_mask), m_row_value(scratch.row_value), m_out(out) {
    const auto& g = image.geometry();
    m_nx = std::int64_t(g.nx());
    m_ny = std::int64_t(g.ny());
    m_nz = std::int64_t(g.nz());
    m_map = internal::Lattice_map(g);
    m_lx = m_nx + 1;
    m_ly = m_ny + 1;
    m_label = p.label;
  }

  void run(Direct_tessellation_statistics& stats) {
    m_stats = &stats;
    const std::uint8_t* data = m_image.data();
    const std::int64_t nx = m_nx;
    // Rows of one value (most of an angiogram): when a row and its -j and -k neighbour rows are each
    // of one value that is not inside, they have no face between them, so the row is skipped without
    // a voxel loop. One min/max pass per row (vectorised by the compiler) finds them.
    // The same pass counts the value changes along the rows: about a third of the boundary faces on a
    // vessel image, so the output is reserved once instead of being grown (and copied) by doubling.
    std::vector<std::int16_t>& row_value = m_row_value;
    row_value.resize(std::size_t(m_ny * m_nz));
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
    for (int q = 0; q < 2; ++q) {
      Plane& plane = m_planes[q];
      reserve_mapped(plane.base, plane_size, plane_size);
      plane.base.assign(plane_size, -1);
      plane.config.assign(plane_size, 0);
      plane.touched.clear();
    }
    const std::size_t expected_faces = 3 * changes + 64;
    m_out.points.clear();
    m_out.triangles.clear();
    m_out.labels.clear();
    // Only the estimate is mapped ahead: the margin's pages are touched only if they are used.
    reserve_mapped(m_out.triangles, 2 * expected_faces + expected_faces / 8, 2 * expected_faces);
    reserve_mapped(m_out.points, expected_faces + expected_faces / 8, expected_faces);
    // The main loop works on bit masks of the rows, one bit per voxel, 64 voxels a word: `in` (the
    // voxel is inside) and `out` (outside and of a wanted label, see wanted()). The faces of a row are
    // then a few word operations (a face along x is a change between neighbour bits, along y or z
    // between the masks of two rows) and the set bits are visited in increasing i, so the faces are
    // emitted in the order of a voxel-by-voxel loop (x, y, z at each voxel, the row end last).
    // Masks are made for one slice at a time, three kept (k - 1, k, k + 1: the 8 voxels around every
    // lattice vertex of the faces of slice k, so that a new vertex reads its configuration from the
    // masks, 30 times smaller than the image, instead of the image); a row of one value gets a
    // constant mask without reading its voxels again. Each row has one zero word of padding.
    m_words = std::size_t(nx + 63) / 64;
    m_stride = m_words + 1;
    const std::size_t words = m_words, stride = m_stride;
    const std::uint64_t last_word = (nx % 64) == 0 ? ~std::uint64_t(0) : (std::uint64_t(1) << (nx % 64)) - 1;
    const std::uint64_t out_of_grid = wanted(0) ? ~std::uint64_t(0) : 0; // the grid's outside is label 0
    for (int s = 0; s < 3; ++s) {
      m_in[s].assign(stride * std::size_t(m_ny), 0);
      m_out_mask[s].assign(stride * std::size_t(m_ny), 0);
    }
    std::vector<std::uint64_t> zero_in(words, 0), zero_out(words, out_of_grid);
    zero_out[words - 1] &= last_word;
    for (std::int64_t k = 0; k <= m_nz; ++k) {
      if (k >= 1)
        reset_plane(k + 1); // the buffer of plane k-1 becomes plane k+1
      if (k == 0 && m_nz > 0)
        slice_masks(0, row_value, last_word);
      if (k + 1 < m_nz)
        slice_masks(k + 1, row_value, last_word);
      const std::uint64_t* in_k = m_in[k % 3].data();
      const std::uint64_t* out_k = m_out_mask[k % 3].data();
      const std::uint64_t* in_km = m_in[(k + 2) % 3].data(); // slice k - 1
      const std::uint64_t* out_km = m_out_mask[(k + 2) % 3].data();
      for (std::int64_t j = 0; j <= m_ny; ++j) {
        const bool real = j < m_ny && k < m_nz;
        const bool do_x = real;
        const bool do_y = k < m_nz;
        const bool do_z = j < m_ny;
        const std::size_t row = std::size_t(j) * stride;
        const std::uint64_t* ci = real ? in_k + row : zero_in.data();
        const std::uint64_t* co = real ? out_k + row : zero_out.data();
        const std::uint64_t* yi = (do_y && j > 0) ? in_k + row - stride : zero_in.data();
        const std::uint64_t* yo = (do_y && j > 0) ? out_k + row - stride : zero_out.data();
        const std::uint64_t* zi = (do_z && k > 0) ? in_km + row : zero_in.data();
        const std::uint64_t* zo = (do_z && k > 0) ? out_km + row : zero_out.data();
        std::uint64_t carry_in = 0, carry_out = out_of_grid & 1; // the voxel left of i = 0
        for (std::size_t w = 0; w < words; ++w) {
          const std::uint64_t cin = ci[w], cout = co[w];
          if (real)
            stats.inside_voxels += popcount(cin);
          // x: lower voxel i - 1 (the left neighbour bits), upper voxel i
          const std::uint64_t lin = (cin << 1) | carry_in, lout = (cout << 1) | carry_out;
          carry_in = cin >> 63;
          carry_out = cout >> 63;
          const std::uint64_t x_low = do_x ? lin & cout : 0, x_up = do_x ? lout & cin : 0;
          const std::uint64_t y_low = do_y ? yi[w] & cout : 0, y_up = do_y ? yo[w] & cin : 0;
          const std::uint64_t z_low = do_z ? zi[w] & cout : 0, z_up = do_z ? zo[w] & cin : 0;
          const std::uint64_t xf = x_low | x_up, yf = y_low | y_up, zf = z_low | z_up;
          std::uint64_t any = xf | yf | zf;
          while (any != 0) {
            const int b = __builtin_ctzll(any);
            any &= any - 1;
            const std::uint64_t bit = std::uint64_t(1) << b;
            const std::int64_t i = std::int64_t(w * 64) + b;
            if (xf & bit)
              face(0, {i - 1, j, k}, (x_low & bit) != 0);
            if (yf & bit)
              face(1, {i, j - 1, k}, (y_low & bit) != 0);
            if (zf & bit)
              face(2, {i, j, k - 1}, (z_low & bit) != 0);
          }
        }
        if (do_x && nx > 0 && (ci[words - 1] >> ((nx - 1) % 64) & 1) != 0 && wanted(0))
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
    reserve_mapped(m_out.labels, m_out.triangles.size(), m_out.triangles.size());
    m_out.labels.assign(m_out.triangles.size(), m_p.face_label);
  }

private:

  bool inside(std::uint8_t v) const { return m_label == 0 ? v != 0 : v == m_label; }
  bool wanted(std::uint8_t outside_value) const {
    return m_p.outside_label < 0 || outside_value == m_p.outside_label;
  }

  /// The 8 voxels around lattice vertex V, bit b = voxel V - (1,1,1) + (b & 1, b >> 1 & 1, b >> 2 & 1)
  /// inside, read from the row masks of slices V[2] - 1 and V[2] (both among the three kept).
  int configuration(const std::array<std::int64_t, 3>& V) const {
    int c = 0;
    for (int dz = 0; dz < 2; ++dz) {
      const std::int64_t s = V[2] - 1 + dz;
      if (s < 0 || s >= m_nz)
        continue;
      const std::uint64_t* slice = m_in[s % 3].data();
      for (int dy = 0; dy < 2; ++dy) {
        const std::int64_t j = V[1] - 1 + dy;
        if (j < 0 || j >= m_ny)
          continue;
        const std::uint64_t* row = slice + std::size_t(j) * m_stride;
        const std::int64_t i0 = V[0] - 1; // in [-1, nx - 1]; bits past nx and the padding word are 0
        std::uint64_t two;
        if (i0 < 0) {
          two = (row[0] & 1) << 1;
        } else {
          const std::size_t w = std::size_t(i0) >> 6;
          const int b = int(i0 & 63);
          two = row[w] >> b;
          if (b == 63)
            two |= (row[w + 1] & 1) << 1;
        }
        c |= int(two & 3) << (2 * (dy + 2 * dz));
      }
    }
    return c;
  }

  static std::size_t popcount(std::uint64_t x) { // no popcnt instruction in the x86-64 baseline
    x = x - ((x >> 1) & 0x5555555555555555ull);
    x = (x & 0x3333333333333333ull) + ((x >> 2) & 0x3333333333333333ull);
    x = (x + (x >> 4)) & 0x0F0F0F0F0F0F0F0Full;
    return std::size_t((x * 0x0101010101010101ull) >> 56);
  }

  /// The `in` / `out` masks of every row of slice k (see run()); bits past nx stay 0.
  void slice_masks(std::int64_t k, const std::vector<std::int16_t>& row_value, std::uint64_t last_word) {
    const std::size_t words = m_words;
    std::uint64_t* in = m_in[k % 3].data();
    std::uint64_t* out = m_out_mask[k % 3].data();
    const std::size_t nx = std::size_t(m_nx);
    for (std::int64_t j = 0; j < m_ny; ++j) {
      const std::size_t r = std::size_t(j + m_ny * k);
      std::uint64_t* ri = in + std::size_t(j) * m_stride;
      std::uint64_t* ro = out + std::size_t(j) * m_stride;
      const int v = row_value[r];
      if (v >= 0) { // a row of one value
        const bool vi = inside(std::uint8_t(v));
        const std::uint64_t fi = vi ? ~std::uint64_t(0) : 0, fo = !vi && wanted(std::uint8_t(v)) ? ~std::uint64_t(0) : 0;
        for (std::size_t w = 0; w < words; ++w) {
          ri[w] = fi;
          ro[w] = fo;
        }
        ri[words - 1] &= last_word;
        ro[words - 1] &= last_word;
        continue;
      }
      const std::uint8_t* d = m_image.data() + nx * r;
      for (std::size_t w = 0; w < words; ++w) {
        const std::size_t i0 = w * 64, n = std::min<std::size_t>(64, nx - i0);
        std::uint64_t mi = 0, mo = 0;
        std::size_t q = 0;
#if defined(__SSE2__)
        const __m128i label = _mm_set1_epi8(char(m_label)), outside = _mm_set1_epi8(char(m_p.outside_label));
        for (; q + 16 <= n; q += 16) {
          const __m128i x = _mm_loadu_si128(reinterpret_cast<const __m128i*>(d + i0 + q));
          const std::uint64_t eq = std::uint64_t(unsigned(_mm_movemask_epi8(_mm_cmpeq_epi8(x, label))));
          const std::uint64_t bi = m_label == 0 ? (~eq & 0xFFFFu) : eq; // label 0: every non-zero voxel
          mi |= bi << q;
          const std::uint64_t bo = m_p.outside_label < 0
                                       ? (~bi & 0xFFFFu)
                                       : std::uint64_t(unsigned(_mm_movemask_epi8(_mm_cmpeq_epi8(x, outside))));
          mo |= bo << q;
        }
#endif
        for (; q < n; ++q) {
          const std::uint8_t x = d[i0 + q];
          const bool xi = inside(x);
          mi |= std::uint64_t(xi) << q;
          mo |= std::uint64_t(!xi && wanted(x)) << q;
        }
        ri[w] = mi;
        ro[w] = mo;
      }
    }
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
  Plane* m_planes;                 ///< two, in the scratch
  std::size_t m_words = 0, m_stride = 0;   ///< 64-bit words per row mask, and per row with its padding
  std::vector<std::uint64_t>* m_in;       ///< three, in the scratch: slice k at k % 3, inside bits of each row
  std::vector<std::uint64_t>* m_out_mask; ///< three: wanted outside bits of each row
  std::vector<std::int16_t>& m_row_value; ///< per row: its one value, or -1
  std::unordered_map<std::uint64_t, std::uint32_t> m_midpoints;
  Indexed_triangles& m_out;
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

void tessellate_direct(const image::Label_image& image, Indexed_triangles& out,
                       const Direct_tessellation_parameters& parameters, Direct_tessellation_statistics* statistics) {
  Stopwatch clock;
  Direct_tessellation_statistics local;
  Direct_tessellation_statistics& stats = statistics ? *statistics : local;
  stats = {};
  static thread_local Direct_scratch scratch;
  try {
    validate(image, parameters);
    Direct_tessellator t(image, parameters, scratch, out);
    t.run(stats);
  } catch (...) {
    out = Indexed_triangles{}; // no partial result
    throw;
  }
  stats.seconds = clock.seconds();
}

Indexed_triangles tessellate_direct(const image::Label_image& image, const Direct_tessellation_parameters& parameters,
                                    Direct_tessellation_statistics* statistics) {
  Indexed_triangles out;
  tessellate_direct(image, out, parameters, statistics);
  return out;
}

std::map<std::pair<int, int>, Indexed_triangles>
tessellate_label_pairs(const image::Label_image& image, const Direct_tessellation_parameters& parameters) {
  if (image.empty())
    throw Invalid_input("label-pair tessellation: the image is empty");
  // Which pairs touch: one pass over the voxels in memory order, each compared with its +x, +y
  // and +z neighbour, plus the grid's six sides (label 0 outside); a 256 x 256 table of seen pairs.
  const auto& g = image.geometry();
  const std::size_t nx = g.nx(), ny = g.ny(), nz = g.nz();
  const std::uint8_t* v = image.values().data();
  std::vector<char> touch(256 * 256, 0);
  auto note = [&](int a, int b) {
    if (a != b)
      touch[std::size_t(std::min(a, b)) * 256 + std::size_t(std::max(a, b))] = 1;
  };
  const std::size_t sx = 1, sy = nx, sz = nx * ny;
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j) {
      const std::uint8_t* row = v + k * sz + j * sy;
      const bool last_y = j + 1 == ny, last_z = k + 1 == nz;
      const bool side = j == 0 || k == 0 || last_y || last_z;
      note(row[0], 0); // -x side
      note(row[nx - 1], 0); // +x side
      for (std::size_t i = 0; i < nx; ++i) {
        const int a = row[i];
        if (i + 1 < nx)
          note(a, row[i + sx]);
        if (!last_y)
          note(a, row[i + sy]);
        if (!last_z)
          note(a, row[i + sz]);
        if (side) // the -y, +y, -z, +z sides
          note(a, 0);
      }
    }
  std::vector<std::pair<int, int>> pairs;
  for (int a = 0; a < 256; ++a)
    for (int b = a + 1; b < 256; ++b)
      if (touch[std::size_t(a) * 256 + std::size_t(b)])
        pairs.emplace_back(a, b);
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

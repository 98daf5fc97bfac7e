// A subdivided icosahedron for tests and benchmarks (see icosphere.h).
#include <cgal_vasc/smooth/internal/icosphere.h>


#include <array>
#include <cmath>
#include <map>

namespace cgal_vasc::smooth::internal {

Surface_mesh make_icosphere(int level, double r) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<std::array<double, 3>> p = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                          {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<std::size_t, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                               {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                               {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                               {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<std::size_t, std::size_t>, std::size_t> mid;
    auto m = [&](std::size_t a, std::size_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end())
        return it->second;
      p.push_back({(p[a][0] + p[b][0]) / 2, (p[a][1] + p[b][1]) / 2, (p[a][2] + p[b][2]) / 2});
      mid[key] = p.size() - 1;
      return p.size() - 1;
    };
    std::vector<std::array<std::size_t, 3>> g;
    g.reserve(4 * f.size());
    for (const auto& tr : f) {
      const auto ab = m(tr[0], tr[1]), bc = m(tr[1], tr[2]), ca = m(tr[2], tr[0]);
      g.push_back({tr[0], ab, ca});
      g.push_back({tr[1], bc, ab});
      g.push_back({tr[2], ca, bc});
      g.push_back({ab, bc, ca});
    }
    f.swap(g);
  }
  Surface_mesh mesh;
  std::vector<Surface_mesh::Vertex_index> v;
  for (auto& q : p) {
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    v.push_back(mesh.add_vertex(Point_3(r * q[0] / n, r * q[1] / n, r * q[2] / n)));
  }
  for (const auto& tr : f)
    mesh.add_face(v[tr[0]], v[tr[1]], v[tr[2]]);
  return mesh;
}

} // namespace cgal_vasc::smooth::internal

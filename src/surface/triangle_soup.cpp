// Tolerance weld of general triangle soups (spatial hash) and mesh -> soup conversion.
#include <cgal_vasc/surface/triangle_soup.h>

#include <cgal_vasc/io/surface_io.h>

#include <cmath>
#include <unordered_map>

namespace cgal_vasc::surface {

Weld_statistics weld_points(Indexed_triangles& soup, const Weld_parameters& parameters) {
  const double tol = parameters.tolerance;
  if (!(tol >= 0.0) || !std::isfinite(tol))
    throw Invalid_input("weld: tolerance " + std::to_string(tol) + " is not a finite non-negative number");
  Weld_statistics stats;
  const std::size_t n = soup.points.size();
  for (std::size_t i = 0; i < n; ++i)
    for (double c : soup.points[i])
      if (!std::isfinite(c))
        throw Invalid_input("weld: point " + std::to_string(i) + " has a non-finite coordinate");
  const double cell = tol > 0 ? tol : 1.0;
  struct Cell_key {
    std::int64_t x, y, z;
    bool operator==(const Cell_key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct Hash {
    std::size_t operator()(const Cell_key& c) const {
      return std::size_t(std::uint64_t(c.x) * 0x9E3779B97F4A7C15ull ^ std::uint64_t(c.y) * 0xC2B2AE3D27D4EB4Full ^
                         std::uint64_t(c.z) * 0x165667B19E3779F9ull);
    }
  };
  std::unordered_multimap<Cell_key, std::uint32_t, Hash> grid;
  grid.reserve(n);
  std::vector<std::uint32_t> remap(n);
  std::vector<std::array<double, 3>> kept;
  kept.reserve(n);
  const double tol2 = tol * tol;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& p = soup.points[i];
    const Cell_key c{std::int64_t(std::floor(p[0] / cell)), std::int64_t(std::floor(p[1] / cell)),
                     std::int64_t(std::floor(p[2] / cell))};
    std::int64_t found = -1;
    for (int dx = -1; dx <= 1 && found < 0; ++dx)
      for (int dy = -1; dy <= 1 && found < 0; ++dy)
        for (int dz = -1; dz <= 1 && found < 0; ++dz) {
          auto range = grid.equal_range(Cell_key{c.x + dx, c.y + dy, c.z + dz});
          for (auto it = range.first; it != range.second; ++it) {
            const auto& q = kept[it->second];
            const double d2 = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]);
            if (d2 <= tol2) {
              found = it->second;
              break;
            }
          }
        }
    if (found >= 0) {
      remap[i] = std::uint32_t(found);
      ++stats.points_merged;
    } else {
      remap[i] = std::uint32_t(kept.size());
      grid.emplace(c, std::uint32_t(kept.size()));
      kept.push_back(p);
    }
  }
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<int> labels;
  triangles.reserve(soup.triangles.size());
  for (std::size_t t = 0; t < soup.triangles.size(); ++t) {
    std::array<std::uint32_t, 3> tr{remap[soup.triangles[t][0]], remap[soup.triangles[t][1]], remap[soup.triangles[t][2]]};
    if (parameters.remove_degenerate && (tr[0] == tr[1] || tr[1] == tr[2] || tr[0] == tr[2])) {
      ++stats.triangles_removed;
      continue;
    }
    triangles.push_back(tr);
    if (!soup.labels.empty())
      labels.push_back(soup.labels[t]);
  }
  // drop unused points
  std::vector<std::int64_t> used(kept.size(), -1);
  Indexed_triangles out;
  for (auto& tr : triangles)
    for (auto& v : tr) {
      if (used[v] < 0) {
        used[v] = std::int64_t(out.points.size());
        out.points.push_back(kept[v]);
      }
      v = std::uint32_t(used[v]);
    }
  out.triangles = std::move(triangles);
  out.labels = std::move(labels);
  soup = std::move(out);
  return stats;
}

Indexed_triangles read_triangle_soup(const std::filesystem::path& path) {
  // io::read_triangle_soup (engineer "surfaceio"): OFF, STL, PLY, OBJ, VTP with labels, no repair.
  io::Triangle_soup in = io::read_triangle_soup(path);
  Indexed_triangles soup;
  soup.points = std::move(in.points);
  soup.triangles = std::move(in.triangles);
  soup.labels = std::move(in.labels);
  if (soup.labels.empty())
    soup.labels.assign(soup.triangles.size(), wall_label);
  for (std::size_t v = 0; v < soup.points.size(); ++v)
    for (double c : soup.points[v])
      if (!std::isfinite(c))
        throw Format_error(path.string() + ": vertex " + std::to_string(v) + " has a non-finite coordinate");
  for (std::size_t f = 0; f < soup.triangles.size(); ++f)
    for (auto v : soup.triangles[f])
      if (v >= soup.points.size())
        throw Format_error(path.string() + ": face " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                           " of " + std::to_string(soup.points.size()));
  return soup;
}

void write_triangle_soup(const std::filesystem::path& path, const Indexed_triangles& soup) {
  io::Triangle_soup out;
  out.points = soup.points;
  out.triangles = soup.triangles;
  out.labels = soup.labels;
  out.names[wall_label] = "wall";
  io::write_triangle_soup(path, out);
}

Indexed_triangles from_mesh(const Surface_mesh& mesh) {
  Indexed_triangles out;
  std::vector<std::uint32_t> index(mesh.number_of_vertices() + mesh.number_of_removed_vertices(), 0);
  for (auto v : mesh.vertices()) {
    index[v] = std::uint32_t(out.points.size());
    const auto& p = mesh.point(v);
    out.points.push_back({p.x(), p.y(), p.z()});
  }
  auto pm = mesh.property_map<Surface_mesh::Face_index, int>(face_label_property);
  for (auto f : mesh.faces()) {
    std::array<std::uint32_t, 3> t{};
    int c = 0;
    for (auto v : mesh.vertices_around_face(mesh.halfedge(f))) {
      if (c >= 3)
        throw Invalid_input("from_mesh: face " + std::to_string(std::size_t(f)) + " is not a triangle");
      t[c++] = index[v];
    }
    if (c != 3)
      throw Invalid_input("from_mesh: face " + std::to_string(std::size_t(f)) + " is not a triangle");
    out.triangles.push_back(t);
    out.labels.push_back(pm.second ? pm.first[f] : wall_label);
  }
  return out;
}

} // namespace cgal_vasc::surface

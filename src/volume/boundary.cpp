// Boundary faces of tetrahedra, boundary surface of a Volume_mesh.
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/volume/boundary.h>
#include <cgal_vasc/volume/internal/volume_utils.h>

#include <algorithm>

namespace cgal_vasc::volume {

std::vector<std::array<std::uint32_t, 3>> extract_boundary_faces(
    const std::vector<std::array<std::uint32_t, 4>>& tetrahedra) {
  struct Record {
    std::array<std::uint32_t, 3> key;
    std::array<std::uint32_t, 3> oriented;
  };
  std::vector<Record> records;
  records.reserve(4 * tetrahedra.size());
  for (const auto& t : tetrahedra)
    for (const auto& f : outward_faces(t)) {
      auto k = f;
      internal::sort3(k);
      records.push_back(Record{k, f});
    }
  std::sort(records.begin(), records.end(), [](const Record& a, const Record& b) { return a.key < b.key; });
  std::vector<std::array<std::uint32_t, 3>> out;
  for (std::size_t i = 0; i < records.size();) {
    std::size_t j = i;
    while (j < records.size() && records[j].key == records[i].key)
      ++j;
    if (j - i == 1)
      out.push_back(records[i].oriented);
    i = j;
  }
  return out;
}

Labelled_surface<> boundary_surface(const Volume_mesh& mesh) {
  Labelled_surface<> out;
  out.names = mesh.label_names;
  auto labels = face_labels(out.mesh, 0);
  std::vector<Surface_mesh::Vertex_index> map(mesh.points.size());
  std::vector<char> seen(mesh.points.size(), 0);
  const bool has_labels = mesh.boundary_labels.size() == mesh.boundary_faces.size();
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    std::array<Surface_mesh::Vertex_index, 3> v;
    for (int i = 0; i < 3; ++i) {
      const auto p = mesh.boundary_faces[f][i];
      if (p >= mesh.points.size())
        throw Invalid_input("boundary_surface: boundary face " + std::to_string(f) + " has vertex " +
                            std::to_string(p) + " out of range (" + std::to_string(mesh.points.size()) + " points)");
      if (!seen[p]) {
        seen[p] = 1;
        map[p] = out.mesh.add_vertex(Point_3(mesh.points[p][0], mesh.points[p][1], mesh.points[p][2]));
      }
      v[i] = map[p];
    }
    const auto face = out.mesh.add_face(v[0], v[1], v[2]);
    if (face == Surface_mesh::null_face())
      throw Invalid_input("boundary_surface: boundary face " + std::to_string(f) +
                          " makes the boundary non-manifold or inconsistently oriented");
    labels[face] = has_labels ? mesh.boundary_labels[f] : 0;
  }
  return out;
}

void remove_unused_points(Volume_mesh& mesh) {
  constexpr std::uint32_t none = std::uint32_t(-1);
  std::vector<std::uint32_t> map(mesh.points.size(), none);
  std::vector<std::array<double, 3>> points;
  for (auto& t : mesh.tetrahedra)
    for (auto& v : t) {
      if (v >= map.size())
        throw Invalid_input("remove_unused_points: tetrahedron vertex " + std::to_string(v) + " out of range");
      if (map[v] == none) {
        map[v] = std::uint32_t(points.size());
        points.push_back(mesh.points[v]);
      }
      v = map[v];
    }
  for (auto& f : mesh.boundary_faces)
    for (auto& v : f) {
      if (v >= map.size() || map[v] == none)
        throw Invalid_input("remove_unused_points: boundary face vertex " + std::to_string(v) +
                            " is on no tetrahedron");
      v = map[v];
    }
  mesh.points = std::move(points);
}

} // namespace cgal_vasc::volume

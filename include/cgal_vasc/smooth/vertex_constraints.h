/// \file vertex_constraints.h
/// \brief How each vertex of a labelled surface may move, from the face labels ("f:label").
///
/// Shared by the smoothing (smooth_surface, centroid_smoothing) and the improvement operations
/// (improve::collapse_short_edges, improve::swap_diagonals) so that boundary labels survive
/// (issue 5 depends on it):
/// - a vertex on an open boundary (a border halfedge) is `border`: fixed;
/// - a vertex where faces of exactly two labels meet and that has exactly two label-boundary edges
///   (a cap rim) is `rim`: fixed, or sliding along the rim line;
/// - a vertex where three or more labels meet, or with another number of label-boundary edges, is
///   `junction`: fixed;
/// - a vertex whose faces all carry one non-wall label (the inside of a cap) is `cap_interior`: it
///   moves only within the least-squares plane of that cap;
/// - every other vertex is `free`.
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <CGAL/boost/graph/helpers.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <vector>

namespace cgal_vasc::smooth {

/// \brief What a vertex may do (see the file comment).
enum class Vertex_kind : std::uint8_t { free, border, rim, junction, cap_interior };

/// \brief A plane through `point` with unit `normal` (a cap's plane).
struct Cap_plane {
  std::array<double, 3> point{0, 0, 0};
  std::array<double, 3> normal{0, 0, 1};
};

/// \brief Per-vertex kinds (indexed by the vertex index map of the mesh), the cap label of each
/// cap_interior or rim vertex (its one non-wall label; 0 if none), the rim neighbours of rim
/// vertices, and the plane of each non-wall label.
struct Vertex_classification {
  std::vector<Vertex_kind> kind;
  std::vector<int> cap_label;
  std::vector<std::array<std::uint32_t, 2>> rim_neighbours; ///< valid for kind == rim only
  std::map<int, Cap_plane> cap_planes;
  std::size_t count(Vertex_kind k) const {
    std::size_t n = 0;
    for (auto x : kind)
      n += (x == k);
    return n;
  }
};

/// \brief The label of every face: the "f:label" property if the mesh has it, else `wall_label`.
/// Faces are indexed by the face index map of the mesh.
template <class Mesh>
std::vector<int> face_label_vector(const Mesh& mesh) {
  std::vector<int> labels(num_faces(mesh), wall_label);
  auto fim = CGAL::get_initialized_face_index_map(mesh);
  auto found = mesh.template property_map<typename Mesh::Face_index, int>(face_label_property);
  if (found.second)
    for (auto f : faces(mesh))
      labels[get(fim, f)] = get(found.first, f);
  return labels;
}

/// \brief Classifies every vertex of `mesh` (see the file comment).
/// \pre `mesh` is a triangle mesh.
template <class Mesh>
Vertex_classification classify_vertices(const Mesh& mesh) {
  const auto labels = face_label_vector(mesh);
  auto vim = CGAL::get_initialized_vertex_index_map(mesh);
  auto fim = CGAL::get_initialized_face_index_map(mesh);
  const std::size_t nv = num_vertices(mesh);
  Vertex_classification c;
  c.kind.assign(nv, Vertex_kind::free);
  c.cap_label.assign(nv, 0);
  c.rim_neighbours.assign(nv, {0, 0});

  // Cap planes: area-weighted centroid and normal of the faces of each non-wall label.
  struct Accumulator {
    double area = 0, cx = 0, cy = 0, cz = 0, nx = 0, ny = 0, nz = 0;
  };
  std::map<int, Accumulator> acc;
  for (auto f : faces(mesh)) {
    const int l = labels[get(fim, f)];
    if (l == wall_label || l == 0)
      continue;
    auto h = halfedge(f, mesh);
    const auto& p = mesh.point(source(h, mesh));
    const auto& q = mesh.point(target(h, mesh));
    const auto& r = mesh.point(target(next(h, mesh), mesh));
    const auto n = CGAL::cross_product(q - p, r - p);
    const double a = 0.5 * std::sqrt(CGAL::to_double(n.squared_length()));
    auto& A = acc[l];
    A.area += a;
    A.cx += a * CGAL::to_double(p.x() + q.x() + r.x()) / 3;
    A.cy += a * CGAL::to_double(p.y() + q.y() + r.y()) / 3;
    A.cz += a * CGAL::to_double(p.z() + q.z() + r.z()) / 3;
    A.nx += CGAL::to_double(n.x());
    A.ny += CGAL::to_double(n.y());
    A.nz += CGAL::to_double(n.z());
  }
  for (const auto& [l, A] : acc) {
    Cap_plane plane;
    if (A.area > 0)
      plane.point = {A.cx / A.area, A.cy / A.area, A.cz / A.area};
    const double len = std::sqrt(A.nx * A.nx + A.ny * A.ny + A.nz * A.nz);
    if (len > 0)
      plane.normal = {A.nx / len, A.ny / len, A.nz / len};
    c.cap_planes[l] = plane;
  }

  for (auto v : vertices(mesh)) {
    const auto vi = get(vim, v);
    bool on_border = false;
    int l0 = 0, l1 = 0, n_labels = 0;
    std::uint32_t n_label_edges = 0;
    std::array<std::uint32_t, 2> rim{0, 0};
    if (halfedge(v, mesh) == boost::graph_traits<Mesh>::null_halfedge()) {
      c.kind[vi] = Vertex_kind::junction; // isolated vertex: never moved
      continue;
    }
    for (auto h : CGAL::halfedges_around_target(v, mesh)) {
      if (is_border_edge(h, mesh))
        on_border = true;
      if (is_border(h, mesh))
        continue;
      const int l = labels[get(fim, face(h, mesh))];
      if (n_labels == 0) {
        l0 = l;
        n_labels = 1;
      } else if (l != l0 && (n_labels == 1 || l != l1)) {
        if (n_labels == 1)
          l1 = l;
        ++n_labels;
      }
      const auto o = opposite(h, mesh);
      if (!is_border(o, mesh) && labels[get(fim, face(o, mesh))] != l) {
        if (n_label_edges < 2)
          rim[n_label_edges] = static_cast<std::uint32_t>(get(vim, source(h, mesh)));
        ++n_label_edges;
      }
    }
    if (on_border)
      c.kind[vi] = Vertex_kind::border;
    else if (n_labels >= 3 || (n_labels == 2 && n_label_edges != 2))
      c.kind[vi] = Vertex_kind::junction;
    else if (n_labels == 2) {
      c.kind[vi] = Vertex_kind::rim;
      c.rim_neighbours[vi] = rim;
      c.cap_label[vi] = (l0 != wall_label && l0 != 0) ? l0 : l1;
    } else if (l0 != wall_label && l0 != 0) {
      c.kind[vi] = Vertex_kind::cap_interior;
      c.cap_label[vi] = l0;
    }
  }
  return c;
}

} // namespace cgal_vasc::smooth

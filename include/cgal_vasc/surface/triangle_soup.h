/// \file triangle_soup.h
/// \brief The indexed triangle set the tessellators produce, the tolerance weld for general
/// triangle soups, and the conversion into a CGAL face graph (Surface_mesh by default).
///
/// The tessellators (tessellate_direct.h, marching_tetrahedra.h) are non-template code over the
/// image and write an Indexed_triangles: points already welded (exact lattice or edge keys),
/// triangles as index triples, one label per triangle. `to_mesh()` turns it into any mesh type
/// modelling MutableFaceGraph with a point property map.
#pragma once

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/core/mesh_types.h>

#include <CGAL/boost/graph/Euler_operations.h>
#include <CGAL/boost/graph/helpers.h>
#include <CGAL/Kernel_traits.h>

#include <array>
#include <filesystem>
#include <cstdint>
#include <string>
#include <vector>

namespace cgal_vasc::surface {

/// \brief Triangles over a shared, welded point array (world coordinates, mm).
struct Indexed_triangles {
  std::vector<std::array<double, 3>> points;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<int> labels; ///< one per triangle (wall_label unless the producer says otherwise)

  std::size_t size() const { return triangles.size(); }
  /// \brief Reverses every triangle (swaps the orientation of the whole set).
  void reverse_orientation() {
    for (auto& t : triangles)
      std::swap(t[1], t[2]);
  }
};

/// \brief Parameters of the tolerance weld of a general soup (paper 3.1).
struct Weld_parameters {
  /// Points closer than this are merged (mm). Paper 3.1: "10^-8 units of length".
  double tolerance = 1e-8;
  /// Remove triangles that have a repeated vertex after the weld (paper 3.5 "degenerate elements").
  bool remove_degenerate = true;
};

struct Weld_statistics {
  std::size_t points_merged = 0;
  std::size_t triangles_removed = 0; ///< with a repeated vertex after the weld
};

/// \brief Merges points closer than `tolerance`, in O(n) expected time with a spatial hash of
/// cell size `tolerance` (each point is compared with the points of the 27 cells around it; the
/// first point of a cluster represents it). Unused points are dropped, indices renumbered.
/// \throw Invalid_input if the tolerance is negative or not finite, or a point is not finite.
Weld_statistics weld_points(Indexed_triangles& soup, const Weld_parameters& parameters = {});

/// \brief Builds `mesh` (cleared first) from the triangles, with face labels in "f:label".
/// \pre the triangles form an oriented 2-manifold (with or without boundary): the tessellators
/// guarantee it; for other soups, use `repair_soup_to_mesh()` (topology.h).
/// \throw Invalid_input if a triangle cannot be added (non-manifold edge or vertex, bad orientation).
template <class Mesh>
void to_mesh(const Indexed_triangles& soup, Mesh& mesh) {
  using VD = typename boost::graph_traits<Mesh>::vertex_descriptor;
  using FD = typename boost::graph_traits<Mesh>::face_descriptor;
  using Point = typename boost::property_traits<
      typename boost::property_map<Mesh, CGAL::vertex_point_t>::type>::value_type;
  clear(mesh);
  mesh.reserve(soup.points.size(), soup.triangles.size() * 3 / 2 + 3, soup.triangles.size());
  auto vpm = get(CGAL::vertex_point, mesh);
  std::vector<VD> vertices;
  vertices.reserve(soup.points.size());
  for (const auto& p : soup.points) {
    VD v = add_vertex(mesh);
    put(vpm, v, Point(p[0], p[1], p[2]));
    vertices.push_back(v);
  }
  auto labels = face_labels(mesh);
  std::array<VD, 3> corners;
  for (std::size_t t = 0; t < soup.triangles.size(); ++t) {
    for (int c = 0; c < 3; ++c)
      corners[c] = vertices[soup.triangles[t][c]];
    FD f = CGAL::Euler::add_face(corners, mesh);
    if (f == boost::graph_traits<Mesh>::null_face())
      throw Invalid_input("triangle " + std::to_string(t) + " (" + std::to_string(soup.triangles[t][0]) + ", " +
                          std::to_string(soup.triangles[t][1]) + ", " + std::to_string(soup.triangles[t][2]) +
                          ") cannot be added: non-manifold edge or vertex, or inconsistent orientation");
    labels[f] = soup.labels.empty() ? wall_label : soup.labels[t];
  }
}

/// \brief Reads a triangle surface file (.off, .stl, .ply, .obj, .vtp, with face labels; through
/// io::read_triangle_soup) as it is, without repairing anything (check_soup sees its defects).
/// \throw Io_error if the file is missing; Format_error if it cannot be parsed, a face is not a
/// triangle or refers to a missing vertex.
Indexed_triangles read_triangle_soup(const std::filesystem::path& path);

/// \brief Writes the triangles and their labels (atomically, io::write_triangle_soup; format from
/// the extension). \throw Io_error, Invalid_input as io::write_triangle_soup.
void write_triangle_soup(const std::filesystem::path& path, const Indexed_triangles& soup);

/// \brief The triangles of `mesh` as an Indexed_triangles (vertex order = index order).
Indexed_triangles from_mesh(const Surface_mesh& mesh);

} // namespace cgal_vasc::surface

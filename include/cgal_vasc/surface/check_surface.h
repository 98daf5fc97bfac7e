/// \file check_surface.h
/// \brief Validity report of a triangle surface: closed, 2-manifold, oriented (outward), components,
/// boundary loops, genus, self-intersections (exact predicates), degenerate faces, area, volume,
/// angles, edge lengths, label counts. What `vasc check` prints and what tests assert.
///
/// Two levels: `check_soup()` looks at an indexed triangle set as read from a file (it can see
/// non-manifold edges and inconsistent orientations that a halfedge mesh cannot hold);
/// `check_surface()` looks at a mesh (any FaceListGraph with a point map; Surface_mesh is
/// instantiated once in src/surface/check_surface.cpp).
///
/// Outward orientation of a closed component: its signed volume is positive when it is the outer
/// boundary of a solid (nesting depth even: not inside any other closed component) and negative
/// when it bounds a cavity (depth odd), the nesting being decided by the winding number of one of
/// its vertices with respect to every other closed component.
#pragma once

#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/surface/triangle_soup.h>

#include <array>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace cgal_vasc::surface {

struct Check_parameters {
  /// Look for self-intersecting pairs (exact predicates: CGAL PMP self_intersections with Epick).
  bool self_intersections = true;
  /// Accept open boundaries in valid(): the surface must still be 2-manifold, oriented and free of
  /// self-intersections.
  bool allow_open = false;
  /// How many defects of each kind are listed with their location in `problems`.
  std::size_t max_listed = 10;
};

struct Component_report {
  std::size_t faces = 0, vertices = 0, edges = 0;
  std::size_t boundary_loops = 0;
  long euler_characteristic = 0; ///< V - E + F
  long genus = 0;                ///< (2 - chi - boundary loops) / 2
  double area = 0.0;             ///< mm^2
  double signed_volume = 0.0;    ///< mm^3 (meaningful when closed)
  bool closed = false;
  int nesting_depth = 0;         ///< number of other closed components enclosing it
  bool outward = true;           ///< sign of the volume agrees with the nesting depth
};

struct Surface_report {
  std::size_t vertices = 0, edges = 0, faces = 0;
  std::size_t border_edges = 0;
  std::size_t boundary_loops = 0;
  std::size_t non_manifold_edges = 0;      ///< edges of more than 2 triangles (soup level)
  std::size_t non_manifold_vertices = 0;   ///< vertices whose faces form more than one fan
  std::size_t inconsistent_edges = 0;      ///< edges used twice in the same direction (soup level)
  std::size_t components = 0;
  std::vector<Component_report> component_reports; ///< largest first
  std::size_t inward_components = 0;      ///< closed components whose orientation disagrees with their nesting
  /// Open components that face inward once their boundary loops are closed by fans (check_soup
  /// only, surface::orient_outward's rule; not part of valid(): the rule is a heuristic for open
  /// surfaces, reported so that `vasc check` says it and `--fix` / `--orient outward` can mend it).
  std::size_t inward_open_components = 0;
  bool self_intersections_checked = false;
  std::size_t self_intersecting_pairs = 0;
  std::size_t degenerate_faces = 0;       ///< collinear vertices (exact predicate) or repeated vertices
  double area = 0.0;                      ///< mm^2
  double volume = 0.0;                    ///< mm^3, sum of signed component volumes (closed surfaces)
  double min_angle_deg = 0.0, max_angle_deg = 0.0;
  double min_edge_length = 0.0, max_edge_length = 0.0; ///< mm
  std::map<int, std::size_t> label_counts; ///< faces per "f:label" value (empty without labels)
  std::vector<std::string> problems;       ///< where and why, at most max_listed per kind

  bool closed() const { return border_edges == 0; }
  bool manifold() const { return non_manifold_edges == 0 && non_manifold_vertices == 0; }
  bool oriented() const { return inconsistent_edges == 0 && inward_components == 0; }
  /// \brief closed (unless allowed open), 2-manifold, oriented outward, no self-intersection, no
  /// degenerate face, not empty.
  bool valid(bool allow_open = false) const {
    return faces > 0 && (allow_open || closed()) && manifold() && oriented() && self_intersecting_pairs == 0 &&
           degenerate_faces == 0;
  }
};

/// \brief Checks a mesh (see the file comment).
template <class Mesh>
Surface_report check_surface(const Mesh& mesh, const Check_parameters& parameters = {});

/// \brief Checks an indexed triangle set: soup-level defects (non-manifold edges and vertices,
/// inconsistent orientation, repeated vertices), then, on a mesh built from it (CGAL
/// orient_polygon_soup duplicates what cannot be held), everything else.
Surface_report check_soup(const Indexed_triangles& soup, const Check_parameters& parameters = {});

/// \brief The report as JSON (nlohmann), for `vasc check --json`.
std::string to_json(const Surface_report& report, int indent = 2);
/// \brief The report as readable text, one item a line.
std::string to_text(const Surface_report& report, bool allow_open = false);

/// \brief Generalised winding number of point q with respect to the triangles (1 inside a closed
/// outward surface, 0 outside; solid angles summed in double precision).
double winding_number(const Indexed_triangles& soup, const std::array<double, 3>& q,
                      const std::vector<std::size_t>* triangle_subset = nullptr);

extern template Surface_report check_surface<Surface_mesh>(const Surface_mesh&, const Check_parameters&);

} // namespace cgal_vasc::surface

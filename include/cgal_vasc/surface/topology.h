/// \file topology.h
/// \brief Topology of tessellated surfaces (paper 3.3 and 3.5): connected components by edge
/// adjacency (list, keep the largest, keep the one enclosing or closest to a point, drop the small
/// ones), degenerate elements, and repair of general triangle soups (weld, non-manifold edges and
/// vertices, orientation) with CGAL's repair functions.
///
/// The tessellators of this stage never need the repair: their output is manifold by
/// construction (tessellate_direct.h explains the voxel-level rule). `repair_soup_to_mesh()` is
/// for soups from elsewhere (files, the paper's naive "all faces + 1e-8 weld" tessellation).
#pragma once

#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/surface/triangle_soup.h>

#include <array>
#include <optional>
#include <vector>

namespace cgal_vasc::surface {

/// \brief One connected component (triangles joined through shared edges, paper 3.3).
struct Component_info {
  std::vector<std::size_t> triangles; ///< indices into the soup
  double area = 0.0;                  ///< mm^2
  double signed_volume = 0.0;         ///< mm^3 (meaningful when closed)
  std::array<double, 6> bbox{};       ///< min x, y, z, max x, y, z (mm)
};

/// \brief Components of a soup by edge adjacency (union-find over shared edges, O(n) expected;
/// the paper's advancing-front grouping gives the same partition), largest (most triangles) first.
std::vector<Component_info> connected_components(const Indexed_triangles& soup);

struct Component_selection {
  /// Keep the `keep_largest` largest components (by triangle count); 0 keeps all. Unit: count.
  std::size_t keep_largest = 0;
  /// Keep only the component that encloses this point (the innermost one if nested; winding
  /// number > 1/2), or else the one closest to it (mm, world). Applied before keep_largest.
  std::optional<std::array<double, 3>> keep_point;
  /// Drop components with fewer triangles than this. Unit: triangles. 0: keep all.
  std::size_t min_triangles = 0;
};

struct Component_selection_statistics {
  std::size_t components_before = 0;
  std::size_t components_after = 0;
  std::size_t triangles_removed = 0;
  bool point_enclosed = false; ///< keep_point was inside the kept component (else: the closest one)
};

/// \brief Keeps the selected components; unused points are dropped.
/// \throw Invalid_input if keep_point is not finite.
Component_selection_statistics select_components(Indexed_triangles& soup, const Component_selection& selection);

/// \brief Removes triangles with a repeated vertex (paper 3.5 "degenerated elements") and
/// returns how many were removed. Zero-area triangles with distinct vertices cannot be removed
/// from a soup without opening it: use `CGAL::Polygon_mesh_processing::remove_degenerate_faces`
/// on a mesh (repair_soup_to_mesh does).
std::size_t remove_repeated_vertex_triangles(Indexed_triangles& soup);

/// \brief What orient_outward() did.
struct Orientation_statistics {
  std::size_t components = 0;       ///< connected components looked at
  std::size_t open_components = 0;  ///< of which with boundary loops (decided with fan-closed loops)
  std::size_t reversed = 0;         ///< components whose triangles were reversed
  std::size_t reversed_open = 0;    ///< of which open
  std::size_t undecided = 0;        ///< not consistently oriented (an edge used twice in one direction): left as they were
};

/// \brief Orients every component outward (normals from inside the vessel to outside), leaving the
/// points and the triangle order as they are. A closed component is outward when its signed volume
/// is positive at an even nesting depth and negative at an odd one (the rule of check_soup; depth
/// by the winding number of one of its points with respect to every other closed component). An
/// open component (VMTK's surfaces open at the vessel ends, a cut vessel) is decided by the signed
/// volume it bounds once each boundary loop is closed by a fan to the loop's centroid (depth 0).
/// A component that is not consistently oriented is left alone (`undecided`).
Orientation_statistics orient_outward(Indexed_triangles& soup);

struct Repair_parameters {
  /// Weld tolerance (mm). Paper 3.1: 1e-8.
  double weld_tolerance = 1e-8;
  /// Each copy of a non-manifold vertex moves this fraction of the way to the centroid of its
  /// circuit (the average of its one-ring). Paper 3.5 moves it all the way (1.0); 0.2 keeps the
  /// copies apart without folding the neighbouring triangles. Unit: fraction.
  double vertex_move_fraction = 0.2;
  /// Orient every closed component outward (CGAL orient_to_bound_a_volume).
  bool orient_outward = true;
};

struct Repair_statistics {
  std::size_t points_merged = 0;
  std::size_t repeated_vertex_triangles = 0;
  std::size_t degenerate_faces_removed = 0;
  std::size_t points_duplicated_by_orientation = 0; ///< CGAL orient_polygon_soup (non-manifold edges)
  std::size_t non_manifold_vertex_copies = 0;       ///< CGAL duplicate_non_manifold_vertices
  bool oriented_to_bound_volume = false;
};

/// \brief General soup -> valid mesh where possible: tolerance weld (spatial hash), triangles with
/// repeated vertices removed, CGAL `orient_polygon_soup` (consistent orientation; it duplicates the
/// points of non-manifold edges), `polygon_soup_to_polygon_mesh`, `remove_degenerate_faces`,
/// `duplicate_non_manifold_vertices` with each copy moved toward its circuit centroid, and
/// `orient_to_bound_a_volume` when every component is closed. The caller checks the result with
/// check_surface (self-intersections are not repaired here).
Repair_statistics repair_soup_to_mesh(Indexed_triangles soup, Surface_mesh& mesh, const Repair_parameters& parameters = {});

} // namespace cgal_vasc::surface

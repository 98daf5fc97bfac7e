/// \file size_field.h
/// \brief The element size field (paper section 4): a background grid with interpolation, a
/// uniform size, point and line sources (Löhner), curvature adaptation and the vessel's local radius,
/// under a gradation limit. The same field drives the surface re-triangulation (remesh), our
/// advancing-front volume mesher (aft::Size_function) and TetGen (Tetgen_parameters::size_function).
///
/// The field at a point x (mm) is
///
///     h(x) = min( h_background,  min_s h_s(x),  G(x) )
///
/// - h_background: the uniform size (`background_size_mm`);
/// - h_s(x): a point or line source s, evaluated exactly (not sampled): h0 within distance r0 of the
///   source, growing linearly beyond: h0 + growth_rate (d - r0) (Löhner 1996's sources with a linear
///   law; the paper's ref. [30,31]);
/// - G(x): the background grid, trilinearly interpolated: a Cartesian grid of nodes over the
///   surface's bounding box. Its node values come from the surface: at every vertex v a size
///   h_v = min(curvature_fraction * R_v, D_v / elements_across_diameter) where R_v is the radius of
///   curvature (paper 4: from the change of normals between adjacent faces) and D_v the local vessel
///   diameter (inward-normal ray to the opposite wall), raised to h_min = min_size_rel * h_background
///   (sources are never clamped); h_v is written to the 8 nodes of the grid
///   cell holding v (min), then the gradation limit |grad h| <= `gradation` is imposed on the grid
///   (h(n) <= h(m) + gradation |n - m| for the 26 neighbours m: one Dijkstra pass from the splatted
///   nodes; the graph distance overestimates the Euclidean one by at most 8 %).
///   Curvature adaptation follows the paper: where R_v is smaller than the size asked there, the
///   background grid is refined (here: the whole grid spacing follows the smallest surface size, up
///   to `max_grid_nodes`) and the size reduced to a fraction of the radius.
///
/// Evaluation is const and thread-safe (TetGen's callback may call it from anywhere). Outside the
/// grid, G is taken at the nearest point of the grid.
#pragma once

#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/image/image.h>

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace cgal_vasc::sizing {

/// \brief A size function: target edge length (mm) at a point. Same type as aft::Size_function and
/// Tetgen_parameters::size_function.
using Size_function = std::function<double(const Point_3&)>;

/// \brief A point source (Löhner): size `h0_mm` within `r0_mm` of `centre`, then growing by
/// `growth_rate` mm per mm of distance.
struct Point_source {
  Point_3 centre = Point_3(0, 0, 0);
  double h0_mm = 1.0;        ///< mm, > 0
  double r0_mm = 0.0;        ///< mm, >= 0: radius of the core of constant size
  double growth_rate = 0.3;  ///< mm/mm, >= 0 (0: constant h0 everywhere); 0.3 = the default gradation
};

/// \brief A line source: like a point source around the segment [a, b].
struct Line_source {
  Point_3 a = Point_3(0, 0, 0), b = Point_3(0, 0, 0);
  double h0_mm = 1.0;        ///< mm, > 0
  double r0_mm = 0.0;        ///< mm, >= 0
  double growth_rate = 0.3;  ///< mm/mm, >= 0
};

/// \brief Parameters of build_size_field.
struct Size_field_parameters {
  /// mm; the uniform background size (paper 4: "background grids"); 0 = the mean edge length of
  /// the surface. Must be >= 0 and finite.
  double background_size_mm = 0.0;
  /// Point and line sources (paper 4 "and sources", Löhner's sources).
  std::vector<Point_source> point_sources;
  std::vector<Line_source> line_sources;
  /// Curvature adaptation (paper 4): size = fraction * radius of curvature where that is smaller
  /// than the size asked otherwise. 0 = off. Default 0.5 rad per element, i.e. about 12.6 elements
  /// around a circle (project choice; the paper gives no value).
  double curvature_fraction = 0.5;
  /// Degrees; an edge whose face normals differ by more than this (a crease: cap rim, ridge) or that
  /// separates two labels gives no curvature estimate: creases are kept by the feature lines, not by
  /// refinement (project choice).
  double curvature_crease_angle_deg = 45.0;
  /// Passes of a median filter over each vertex and its neighbours applied to the radius of
  /// curvature (0 = the paper's raw per-edge estimate). Project choice: on marching-tetrahedra and
  /// VMTK surfaces the raw estimate has isolated outliers 100 times below the true radius.
  int curvature_median_passes = 2;
  /// Vessel's local radius as a source (issue 8, CFD practice: N elements across the diameter):
  /// size = local diameter / elements_across_diameter. 0 = off. The diameter at a vertex is the
  /// distance along the inward vertex normal to the opposite wall (AABB tree ray, first hit).
  double elements_across_diameter = 0.0;
  /// Gradation limit: the field grows by at most this many mm per mm (|grad h| <= g) away from the
  /// surface sizes. 0.3 = MMG's default hgrad 1.3 (the size of neighbouring elements differs by at
  /// most 30 %). Must be > 0.
  double gradation = 0.3;
  /// Smallest size, relative to the background size (guards against noisy curvature estimates).
  double min_size_rel = 0.02;
  /// mm; spacing of the background grid; 0 = automatic: the smallest surface size (curvature and
  /// local radius, after the minimum size) or the background size, enlarged until the grid has at
  /// most `max_grid_nodes` nodes.
  double grid_spacing_mm = 0.0;
  /// Largest number of grid nodes (4 bytes each). An explicit `grid_spacing_mm` needing more is a
  /// Resource_error.
  std::size_t max_grid_nodes = std::size_t(1) << 23;
  /// Grid margin around the surface's bounding box, in grid cells.
  int margin_cells = 2;
};

/// \brief What build_size_field computed.
struct Size_field_statistics {
  std::size_t vertices = 0;               ///< surface vertices visited
  std::size_t curvature_vertices = 0;     ///< vertices whose size was set by curvature
  std::size_t radius_vertices = 0;        ///< vertices whose size was set by the local radius
  std::size_t radius_rays_missed = 0;     ///< inward rays that hit nothing (open surface, inverted normal)
  std::size_t clamped_vertices = 0;       ///< vertex sizes raised to the minimum size
  std::size_t gradation_nodes = 0;        ///< grid nodes settled by the gradation pass
  double min_radius_of_curvature = 0.0;   ///< mm, over vertices with an estimate (inf if none)
  double min_local_diameter = 0.0;        ///< mm, over vertices with a hit (inf if none)
  double max_local_diameter = 0.0;        ///< mm
  double min_vertex_size = 0.0;           ///< mm, the field at the vertices: min
  double max_vertex_size = 0.0;           ///< mm, max
  double mean_vertex_size = 0.0;          ///< mm, mean
  double seconds = 0.0;                   ///< wall-clock time of build_size_field
};

/// \brief The size field: background grid + sources (see the file comment).
class Size_field {
public:
  /// \brief A uniform field of size `h` (mm) with optional sources and no grid.
  /// \throw Invalid_input if h is not a positive finite number or a source is invalid.
  explicit Size_field(double h = 1.0, std::vector<Point_source> points = {}, std::vector<Line_source> lines = {});

  /// \brief The size at p (mm), > 0.
  double operator()(const Point_3& p) const;
  /// \brief The size asked by the sources alone at p (+inf without source).
  double source_size(const Point_3& p) const;
  /// \brief The interpolated grid at p (the background size without grid).
  double grid_size(const Point_3& p) const;

  /// \brief A copy of this field as a Size_function (shares the grid; thread-safe).
  Size_function function() const;

  double background_size() const { return m_background; }
  double min_size() const { return m_min_size; }
  bool has_grid() const { return bool(m_grid); }
  /// \brief The grid's geometry (nodes = voxel centres; identity direction).
  const image::Image_geometry& grid_geometry() const { return m_geometry; }
  /// \brief The grid node values (mm), i fastest.
  const std::vector<float>& grid_values() const;

  /// \brief The field sampled at the nodes of a grid (sources included), for viewing
  /// (io::write_image writes it as .vti/.vtk/.mha). Without grid: a grid of `spacing_mm` (0 = the
  /// background size) over `box_min`..`box_max`.
  /// \throw Resource_error for more than `max_voxels` nodes.
  image::Image_f sample(const image::Vec3& box_min, const image::Vec3& box_max, double spacing_mm,
                        std::size_t max_voxels = std::size_t(1) << 26) const;
  /// \brief The field at the grid nodes (sources included). \throw Invalid_input without grid.
  image::Image_f sample_grid() const;

  Size_field_statistics statistics;

private:
  friend Size_field build_size_field(const Labelled_surface<Surface_mesh>&, const Size_field_parameters&);
  double m_background = 1.0;
  double m_min_size = 0.0;
  std::vector<Point_source> m_points;
  std::vector<Line_source> m_lines;
  image::Image_geometry m_geometry;
  std::shared_ptr<const std::vector<float>> m_grid; ///< node values (mm), shared by copies
  double m_inv_spacing = 1.0;
};

/// \brief Builds the size field of a closed (or open) triangle surface.
/// \throw Invalid_input: empty or non-triangle mesh, removed elements, a non-finite coordinate, or
/// a parameter out of range (negative or NaN sizes, a source with h0 <= 0, r0 < 0, growth < 0, a
/// gradation <= 0, a fraction < 0); Resource_error if the grid would need more than
/// `max_grid_nodes` nodes.
Size_field build_size_field(const Labelled_surface<Surface_mesh>& surface, const Size_field_parameters& parameters = {});

/// \brief Checks a point or line source. \throw Invalid_input naming `what`.
void check_source(const Point_source& s, const std::string& what);
void check_source(const Line_source& s, const std::string& what);

/// \brief Radius of curvature per vertex (mm, +inf on flat regions or where no edge qualifies),
/// from the change of normals across each edge (paper 4): R_e = |c1 - c0| / (2 sin(theta / 2)), c
/// the face centroids, theta the angle between the face normals; R_v = min over the edges at v
/// whose angle is below `crease_angle_deg` and whose faces have the same label.
/// Then `median_passes` passes of a median over the vertex and its neighbours.
std::vector<double> vertex_radius_of_curvature(const Labelled_surface<Surface_mesh>& surface,
                                               double crease_angle_deg = 45.0, int median_passes = 0);

/// \brief Local vessel diameter per vertex (mm, +inf where the ray misses): distance from the
/// vertex along its inward normal (area-weighted face normals, outward orientation assumed; the
/// surface's orientation is taken from the sign of its enclosed volume) to the first other face hit.
std::vector<double> vertex_local_diameter(const Surface_mesh& mesh);

} // namespace cgal_vasc::sizing

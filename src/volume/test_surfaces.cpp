// Procedural closed, labelled test surfaces (see include/cgal_vasc/volume/test_surfaces.h).
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/volume/internal/volume_utils.h>
#include <cgal_vasc/volume/test_surfaces.h>

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Aff_transformation_3.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/transform.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Subdivision_method_3/subdivision_methods_3.h>
#include <CGAL/boost/graph/generators.h>
#include <CGAL/boost/graph/helpers.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace cgal_vasc::volume {

namespace {
constexpr double pi = 3.14159265358979323846;

struct Soup {
  std::vector<Point_3> points;
  std::vector<std::array<std::size_t, 3>> faces;
  std::vector<int> labels;
  /// Adds a triangle, flipped if needed so that its normal points along `outward`.
  void add(std::size_t a, std::size_t b, std::size_t c, const Vector_3& outward, int label) {
    const Vector_3 n = CGAL::cross_product(points[b] - points[a], points[c] - points[a]);
    if (n * outward < 0.0)
      std::swap(b, c);
    faces.push_back({a, b, c});
    labels.push_back(label);
  }
  Labelled_surface<> build(const Label_table& names) const {
    Labelled_surface<> out;
    out.names = names;
    std::vector<Surface_mesh::Vertex_index> v;
    for (const auto& p : points)
      v.push_back(out.mesh.add_vertex(p));
    auto label = face_labels(out.mesh, 0);
    for (std::size_t f = 0; f < faces.size(); ++f) {
      const auto face = out.mesh.add_face(v[faces[f][0]], v[faces[f][1]], v[faces[f][2]]);
      if (face == Surface_mesh::null_face())
        throw Algorithm_failure("test surface: face " + std::to_string(f) + " could not be added (non-manifold)");
      label[face] = labels[f];
    }
    return out;
  }
};

/// Triangles between two closed rings of points (indices into soup.points, ordered by
/// increasing angle `angle_a`, `angle_b` in [0, 2 pi)), advancing on the ring whose next
/// point comes first.
void stitch(Soup& soup, const std::vector<std::size_t>& a, const std::vector<double>& angle_a,
            const std::vector<std::size_t>& b, const std::vector<double>& angle_b, const Vector_3& outward, int label,
            bool radial_outward, const Point_3& axis_point, const Vector_3& axis) {
  const std::size_t na = a.size(), nb = b.size();
  auto next_angle = [](const std::vector<double>& angle, std::size_t i) {
    const std::size_t n = angle.size();
    return i + 1 < n ? angle[i + 1] : angle[(i + 1) % n] + 2.0 * pi;
  };
  std::size_t i = 0, j = 0;
  auto direction = [&](std::size_t p) {
    if (!radial_outward)
      return outward;
    const Vector_3 d = soup.points[p] - axis_point;
    return d - (d * axis) * axis; // radial direction of point p
  };
  while (i < na || j < nb) {
    const bool advance_a = j == nb || (i < na && next_angle(angle_a, i) <= next_angle(angle_b, j));
    if (advance_a) {
      const std::size_t p = a[i], q = a[(i + 1) % na], r = b[j % nb];
      soup.add(p, q, r, direction(p), label);
      ++i;
    } else {
      const std::size_t p = b[j], q = b[(j + 1) % nb], r = a[i % na];
      soup.add(p, q, r, direction(p), label);
      ++j;
    }
  }
}

/// Cap of radius `radius` at height z (outward normal `outward` = +z or -z), outer ring given,
/// inner rings with fewer points, a centre point.
void cap(Soup& soup, const std::vector<std::size_t>& rim, const std::vector<double>& rim_angles, double radius,
         double z, double edge, const Vector_3& outward, int label) {
  const int rings = std::max(1, int(std::lround(radius / edge)));
  std::vector<std::size_t> outer = rim;
  std::vector<double> outer_angles = rim_angles;
  for (int k = 1; k < rings; ++k) {
    const double r = radius * double(rings - k) / rings;
    const int n = std::max(6, int(std::lround(double(rim.size()) * (rings - k) / rings)));
    std::vector<std::size_t> ring;
    std::vector<double> angles;
    const double offset = (k % 2) * pi / n;
    for (int s = 0; s < n; ++s) {
      const double t = offset + 2.0 * pi * s / n;
      ring.push_back(soup.points.size());
      angles.push_back(t);
      soup.points.emplace_back(r * std::cos(t), r * std::sin(t), z);
    }
    stitch(soup, outer, outer_angles, ring, angles, outward, label, false, Point_3(0, 0, 0), Vector_3(0, 0, 1));
    outer = ring;
    outer_angles = angles;
  }
  const std::size_t centre = soup.points.size();
  soup.points.emplace_back(0.0, 0.0, z);
  for (std::size_t s = 0; s < outer.size(); ++s)
    soup.add(outer[s], outer[(s + 1) % outer.size()], centre, outward, label);
}

Soup cylinder_soup(double radius, double length, int segments, int bottom_label, int top_label) {
  Soup soup;
  const double edge = 2.0 * pi * radius / segments;
  const int rows = std::max(1, int(std::lround(length / (edge * std::sqrt(3.0) / 2.0))));
  std::vector<std::vector<std::size_t>> ring(std::size_t(rows) + 1);
  std::vector<std::vector<double>> angle(std::size_t(rows) + 1);
  for (int row = 0; row <= rows; ++row) {
    const double z = row == rows ? length : length * row / rows;
    const double offset = (row % 2) * pi / segments;
    for (int s = 0; s < segments; ++s) {
      const double t = offset + 2.0 * pi * s / segments;
      ring[std::size_t(row)].push_back(soup.points.size());
      angle[std::size_t(row)].push_back(t);
      soup.points.emplace_back(radius * std::cos(t), radius * std::sin(t), z);
    }
  }
  for (int row = 0; row < rows; ++row)
    stitch(soup, ring[std::size_t(row)], angle[std::size_t(row)], ring[std::size_t(row) + 1],
           angle[std::size_t(row) + 1], Vector_3(0, 0, 0), wall_label, true, Point_3(0, 0, 0), Vector_3(0, 0, 1));
  cap(soup, ring.front(), angle.front(), radius, 0.0, edge, Vector_3(0, 0, -1), bottom_label);
  cap(soup, ring.back(), angle.back(), radius, length, edge, Vector_3(0, 0, 1), top_label);
  return soup;
}

} // namespace

Labelled_surface<> make_sphere_surface(double radius, int subdivisions, const Point_3& centre) {
  if (!(radius > 0.0) || !std::isfinite(radius))
    throw Invalid_input("make_sphere_surface: radius must be positive, got " + std::to_string(radius));
  if (subdivisions < 0 || subdivisions > 7)
    throw Invalid_input("make_sphere_surface: subdivisions must be in [0, 7], got " + std::to_string(subdivisions));
  Labelled_surface<> out;
  CGAL::make_icosahedron(out.mesh, centre, radius);
  if (subdivisions > 0)
    CGAL::Subdivision_method_3::Loop_subdivision(out.mesh, CGAL::parameters::number_of_iterations(subdivisions));
  for (auto v : out.mesh.vertices()) {
    const Vector_3 d = out.mesh.point(v) - centre;
    out.mesh.point(v) = centre + d * (radius / std::sqrt(d.squared_length()));
  }
  face_labels(out.mesh, wall_label);
  out.names = {{wall_label, "wall"}};
  return out;
}

Labelled_surface<> make_capped_cylinder(double radius, double length, int segments) {
  if (!(radius > 0.0) || !(length > 0.0) || !std::isfinite(radius) || !std::isfinite(length))
    throw Invalid_input("make_capped_cylinder: radius and length must be positive");
  if (segments < 6 || segments > 100000)
    throw Invalid_input("make_capped_cylinder: segments must be in [6, 100000], got " + std::to_string(segments));
  return cylinder_soup(radius, length, segments, 2, 3).build({{1, "wall"}, {2, "inlet"}, {3, "outlet_1"}});
}

Labelled_surface<> make_capped_y_bifurcation(double radius, double daughter_radius, double length,
                                             double half_angle_degrees, int segments) {
  if (!(radius > 0.0) || !(daughter_radius > 0.0) || daughter_radius > radius || !(length > 2.0 * radius))
    throw Invalid_input("make_capped_y_bifurcation: need radius > 0, 0 < daughter_radius <= radius, length > 2 radius");
  if (!(half_angle_degrees >= 15.0 && half_angle_degrees <= 75.0))
    throw Invalid_input("make_capped_y_bifurcation: half_angle_degrees must be in [15, 75]");
  if (segments < 12 || segments > 2000)
    throw Invalid_input("make_capped_y_bifurcation: segments must be in [12, 2000]");
  namespace PMP = CGAL::Polygon_mesh_processing;
  // Parent along -z from z = -length to z = 0.3 radius (inner cap label 9: inside the union,
  // discarded); daughters start 0.3 radius along their axis. The inner caps overlap the bulb only,
  // never each other at one point (a degenerate configuration for corefinement).
  const double lead = 0.3 * radius;
  Surface_mesh parent = cylinder_soup(radius, length + lead, segments, 2, 9).build({}).mesh;
  PMP::transform(CGAL::Aff_transformation_3<Kernel>(CGAL::TRANSLATION, Vector_3(0, 0, -length)), parent);
  std::vector<Surface_mesh> parts;
  parts.push_back(parent);
  const double a = half_angle_degrees * pi / 180.0;
  const int daughter_segments = std::max(12, int(std::lround(segments * daughter_radius / radius)));
  for (int side : {-1, 1}) {
    Surface_mesh d = cylinder_soup(daughter_radius, length, daughter_segments, 9, side < 0 ? 3 : 4).build({}).mesh;
    PMP::transform(CGAL::Aff_transformation_3<Kernel>(CGAL::TRANSLATION, Vector_3(0, 0, lead)), d);
    const double c = std::cos(a), s = side * std::sin(a);
    // Rotation about y by side * a: +z goes to (s, 0, c).
    PMP::transform(CGAL::Aff_transformation_3<Kernel>(c, 0, s, 0, 0, 1, 0, 0, -s, 0, c, 0), d);
    parts.push_back(d);
  }
  // A bulb at the junction (radius 1.3 parent radii) swallows the three inner caps.
  // Corefinement with Epick rounds each intersection point as it goes; where the daughters graze
  // the bulb this can leave self-intersecting slivers (16 pairs at radius 2, 48 segments; exact
  // constructions (Epeck) rounded at the end fail too, at radius 1, 32 segments). The result is
  // therefore checked (exact predicates) and, if it self-intersects, the union is recomputed with
  // the bulb turned about a generic axis (a sphere: the same shape, other triangles).
  const Labelled_surface<> bulb = make_sphere_surface(1.3 * radius, 4);
  Surface_mesh result, turned;
  bool clean = false;
  int attempt = 0;
  for (; attempt < 12 && !clean; ++attempt) {
    turned = bulb.mesh;
    if (attempt > 0) {
      const double angle = 0.7371 * attempt, c = std::cos(angle), s = std::sin(angle), t = 1.0 - c;
      const double x = 0.3, y = 0.5, z = std::sqrt(1.0 - 0.34); // unit axis
      PMP::transform(CGAL::Aff_transformation_3<Kernel>(t * x * x + c, t * x * y - s * z, t * x * z + s * y,
                                                        t * x * y + s * z, t * y * y + c, t * y * z - s * x,
                                                        t * x * z - s * y, t * y * z + s * x, t * z * z + c),
                     turned);
    }
    result = parts[0];
    for (std::size_t i = 1; i <= parts.size(); ++i) {
      Surface_mesh a_copy = result, b_copy = i < parts.size() ? parts[i] : turned, out;
      if (!PMP::corefine_and_compute_union(a_copy, b_copy, out))
        throw Algorithm_failure("make_capped_y_bifurcation: the union of the branches could not be computed");
      result = std::move(out);
    }
    clean = !PMP::does_self_intersect(result);
  }
  if (!clean)
    throw Algorithm_failure("make_capped_y_bifurcation: the union self-intersects for every bulb orientation tried (" +
                            std::to_string(attempt) + ")");
  parts.push_back(turned); // for the labels below (all wall)
  // Labels: the union's faces lie in faces of the parts; take the label of the nearest one.
  using Primitive = CGAL::AABB_face_graph_triangle_primitive<Surface_mesh>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
  std::vector<std::unique_ptr<Tree>> trees;
  for (auto& part : parts) {
    trees.push_back(std::make_unique<Tree>(faces(part).first, faces(part).second, part));
    trees.back()->accelerate_distance_queries();
  }
  auto labels = face_labels(result, 0);
  for (auto f : result.faces()) {
    const auto h = result.halfedge(f);
    const Point_3 c = CGAL::centroid(result.point(result.source(h)), result.point(result.target(h)),
                                     result.point(result.target(result.next(h))));
    double best = HUGE_VAL;
    int label = wall_label;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const auto hit = trees[i]->closest_point_and_primitive(c);
      const double d2 = CGAL::squared_distance(c, hit.first);
      if (d2 < best) {
        best = d2;
        const auto part_labels = parts[i].property_map<Surface_mesh::Face_index, int>(face_label_property);
        label = part_labels.second ? part_labels.first[hit.second] : wall_label;
      }
    }
    if (label == 9)
      throw Algorithm_failure("make_capped_y_bifurcation: an inner cap is on the union's boundary");
    labels[f] = label;
  }
  result.collect_garbage();
  // A canonical numbering (session 13): the corefinement numbers the union's points and faces in
  // the order it meets the intersections, which follows the memory layout (ties broken by address),
  // so the same call gave other numberings in other processes (e.g. the test binary started by
  // another path) and the meshers other meshes. Points sorted by coordinates, faces by their points
  // (each face from its smallest point on: the orientation is kept). The geometry is the same.
  Labelled_surface<> out;
  {
    std::vector<Surface_mesh::Vertex_index> order(result.vertices().begin(), result.vertices().end());
    std::sort(order.begin(), order.end(), [&](Surface_mesh::Vertex_index u, Surface_mesh::Vertex_index v) {
      return result.point(u) < result.point(v);
    });
    std::vector<std::uint32_t> rank(result.number_of_vertices());
    for (std::size_t i = 0; i < order.size(); ++i) rank[order[i].idx()] = static_cast<std::uint32_t>(i);
    std::vector<std::pair<std::array<std::uint32_t, 3>, int>> faces_sorted;
    faces_sorted.reserve(result.number_of_faces());
    for (auto f : result.faces()) {
      std::array<std::uint32_t, 3> t{};
      int k = 0;
      for (auto v : CGAL::vertices_around_face(result.halfedge(f), result)) t[k++] = rank[v.idx()];
      std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
      faces_sorted.push_back({t, labels[f]});
    }
    std::sort(faces_sorted.begin(), faces_sorted.end());
    Surface_mesh& m = out.mesh;
    std::vector<Surface_mesh::Vertex_index> vid;
    vid.reserve(order.size());
    for (auto v : order) vid.push_back(m.add_vertex(result.point(v)));
    auto out_labels = face_labels(m, 0);
    for (const auto& [t, label] : faces_sorted) {
      const auto f = m.add_face(vid[t[0]], vid[t[1]], vid[t[2]]);
      if (f == Surface_mesh::null_face())
        throw Algorithm_failure("make_capped_y_bifurcation: the union is not a 2-manifold surface");
      out_labels[f] = label;
    }
  }
  out.names = {{1, "wall"}, {2, "inlet"}, {3, "outlet_1"}, {4, "outlet_2"}};
  return out;
}

image::Label_image voxelize_surface(const Surface_mesh& surface, double spacing, int margin_voxels,
                                    std::uint8_t label) {
  if (!(spacing > 0.0) || !std::isfinite(spacing))
    throw Invalid_input("voxelize_surface: spacing must be positive");
  if (margin_voxels < 0)
    throw Invalid_input("voxelize_surface: margin_voxels must be >= 0");
  if (!CGAL::is_closed(surface) || !CGAL::is_triangle_mesh(surface) || surface.number_of_faces() == 0)
    throw Invalid_input("voxelize_surface: the surface must be a closed triangle mesh");
  CGAL::Bbox_3 box;
  for (auto v : surface.vertices())
    box += surface.point(v).bbox();
  image::Image_geometry g;
  const double lo[3] = {box.xmin(), box.ymin(), box.zmin()}, hi[3] = {box.xmax(), box.ymax(), box.zmax()};
  for (int a = 0; a < 3; ++a) {
    const double extent = hi[a] - lo[a];
    const double n = std::ceil(extent / spacing) + 1.0 + 2.0 * margin_voxels;
    if (!(n < 1e6))
      throw Resource_error("voxelize_surface: " + std::to_string(n) + " voxels along axis " + std::to_string(a));
    g.dims[std::size_t(a)] = std::size_t(n);
    g.origin[std::size_t(a)] = 0.5 * (lo[a] + hi[a]) - 0.5 * (n - 1.0) * spacing;
    g.spacing[std::size_t(a)] = spacing;
  }
  image::Label_image out(g, 0);
  CGAL::Side_of_triangle_mesh<Surface_mesh, Kernel> inside(surface);
  for (std::size_t k = 0; k < g.nz(); ++k)
    for (std::size_t j = 0; j < g.ny(); ++j)
      for (std::size_t i = 0; i < g.nx(); ++i) {
        const auto w = g.index_to_world(image::Index3{std::int64_t(i), std::int64_t(j), std::int64_t(k)});
        if (inside(Point_3(w[0], w[1], w[2])) == CGAL::ON_BOUNDED_SIDE)
          out(i, j, k) = label;
      }
  return out;
}

double enclosed_volume(const Surface_mesh& surface) {
  internal::Neumaier_sum sum;
  CGAL::Bbox_3 box;
  for (auto v : surface.vertices())
    box += surface.point(v).bbox();
  const std::array<double, 3> o{0.5 * (box.xmin() + box.xmax()), 0.5 * (box.ymin() + box.ymax()),
                                0.5 * (box.zmin() + box.zmax())};
  for (auto f : surface.faces()) {
    std::array<std::array<double, 3>, 3> p{};
    int i = 0;
    for (auto v : CGAL::vertices_around_face(surface.halfedge(f), surface)) {
      if (i == 3)
        break;
      const auto& q = surface.point(v);
      p[std::size_t(i++)] = {q.x() - o[0], q.y() - o[1], q.z() - o[2]};
    }
    sum.add(internal::signed_volume({0, 0, 0}, p[0], p[1], p[2]));
  }
  return double(sum.value());
}

} // namespace cgal_vasc::volume

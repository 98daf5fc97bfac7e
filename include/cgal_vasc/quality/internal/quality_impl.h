/// \file quality_impl.h
/// \brief Definitions of the templates of quality.h (include for a mesh type other than
/// Surface_mesh; src/quality/quality.cpp instantiates the default).
#pragma once

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/quality/quality.h>

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Kernel_traits.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/boost/graph/helpers.h>

#include <algorithm>
#include <cmath>

namespace cgal_vasc::quality {

namespace internal {
inline double angle_deg(double ax, double ay, double az, double bx, double by, double bz) {
  const double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
  return std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz) * 180.0 /
         3.14159265358979323846;
}
} // namespace internal

template <class Mesh>
Surface_quality measure_quality(const Mesh& mesh, const Quality_parameters& parameters) {
  namespace PMP = CGAL::Polygon_mesh_processing;
  if (!CGAL::is_triangle_mesh(mesh))
    throw Invalid_input("measure_quality: the mesh has non-triangle faces");
  Surface_quality q;
  q.vertices = num_vertices(mesh);
  q.faces = num_faces(mesh);
  q.edges = num_edges(mesh);
  q.max_angle_histogram.lo = 60;
  q.max_angle_histogram.bin_width = parameters.max_angle_bin_degrees;
  q.max_angle_histogram.counts.assign(std::size_t(std::ceil(120.0 / parameters.max_angle_bin_degrees)), 0);
  q.min_angle_histogram.lo = 0;
  q.min_angle_histogram.bin_width = parameters.min_angle_bin_degrees;
  q.min_angle_histogram.counts.assign(std::size_t(std::ceil(60.0 / parameters.min_angle_bin_degrees)), 0);
  std::vector<double> max_a, min_a, dev, ar;
  max_a.reserve(q.faces);
  min_a.reserve(q.faces);
  ar.reserve(q.faces);
  double sum_edge = 0, min_edge = std::numeric_limits<double>::max(), max_edge = 0;
  for (auto e : edges(mesh)) {
    const auto h = halfedge(e, mesh);
    if (is_border_edge(h, mesh))
      ++q.border_edges;
    const auto& p = get(CGAL::vertex_point, mesh, source(h, mesh));
    const auto& r = get(CGAL::vertex_point, mesh, target(h, mesh));
    const double l = std::sqrt(CGAL::to_double(CGAL::squared_distance(p, r)));
    sum_edge += l;
    min_edge = std::min(min_edge, l);
    max_edge = std::max(max_edge, l);
  }
  if (q.edges) {
    q.mean_edge = sum_edge / double(q.edges);
    q.min_edge = min_edge;
    q.max_edge = max_edge;
  }
  for (auto f : faces(mesh)) {
    const auto h = halfedge(f, mesh);
    const auto& pa = get(CGAL::vertex_point, mesh, source(h, mesh));
    const auto& pb = get(CGAL::vertex_point, mesh, target(h, mesh));
    const auto& pc = get(CGAL::vertex_point, mesh, target(next(h, mesh), mesh));
    const double a[3] = {CGAL::to_double(pa.x()), CGAL::to_double(pa.y()), CGAL::to_double(pa.z())};
    const double b[3] = {CGAL::to_double(pb.x()), CGAL::to_double(pb.y()), CGAL::to_double(pb.z())};
    const double c[3] = {CGAL::to_double(pc.x()), CGAL::to_double(pc.y()), CGAL::to_double(pc.z())};
    if (CGAL::collinear(pa, pb, pc)) {
      ++q.degenerate;
      continue;
    }
    const double A = internal::angle_deg(b[0] - a[0], b[1] - a[1], b[2] - a[2], c[0] - a[0], c[1] - a[1], c[2] - a[2]);
    const double B = internal::angle_deg(c[0] - b[0], c[1] - b[1], c[2] - b[2], a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    const double C = 180.0 - A - B;
    const double mx = std::max({A, B, C}), mn = std::min({A, B, C});
    max_a.push_back(mx);
    min_a.push_back(mn);
    q.max_angle_histogram.add(mx);
    q.min_angle_histogram.add(mn);
    auto len = [](const double* u, const double* v) {
      return std::sqrt((u[0] - v[0]) * (u[0] - v[0]) + (u[1] - v[1]) * (u[1] - v[1]) + (u[2] - v[2]) * (u[2] - v[2]));
    };
    const double la = len(b, c), lb = len(c, a), lc = len(a, b);
    const double s = 0.5 * (la + lb + lc);
    const double area = std::sqrt(std::max(0.0, s * (s - la) * (s - lb) * (s - lc)));
    const double inradius = area / s;
    ar.push_back(inradius > 0 ? std::max({la, lb, lc}) / (2.0 * std::sqrt(3.0) * inradius)
                              : std::numeric_limits<double>::infinity());
  }
  dev = max_a;
  for (auto& d : dev)
    d -= 60.0;
  q.max_angle = summarize(max_a);
  q.min_angle = summarize(min_a);
  q.max_angle_deviation = summarize(dev);
  q.aspect_ratio = summarize(ar);
  q.closed = CGAL::is_closed(mesh);
  q.area = CGAL::to_double(PMP::area(mesh));
  if (q.closed && q.faces > 0)
    q.volume = CGAL::to_double(PMP::volume(mesh));
  {
    // Components by edge adjacency (section 3.3), breadth first over faces.
    auto fim = CGAL::get_initialized_face_index_map(mesh);
    std::vector<char> seen(q.faces, 0);
    std::vector<typename boost::graph_traits<Mesh>::face_descriptor> queue;
    for (auto f0 : faces(mesh)) {
      if (seen[get(fim, f0)])
        continue;
      ++q.connected_components;
      seen[get(fim, f0)] = 1;
      queue.assign(1, f0);
      while (!queue.empty()) {
        const auto f = queue.back();
        queue.pop_back();
        for (auto h : CGAL::halfedges_around_face(halfedge(f, mesh), mesh)) {
          const auto o = opposite(h, mesh);
          if (is_border(o, mesh))
            continue;
          const auto g = face(o, mesh);
          if (!seen[get(fim, g)]) {
            seen[get(fim, g)] = 1;
            queue.push_back(g);
          }
        }
      }
    }
  }
  {
    // A vertex is manifold when the halfedges around it (one circulation) are all the halfedges
    // that end at it.
    auto vim = CGAL::get_initialized_vertex_index_map(mesh);
    std::vector<std::size_t> incoming(q.vertices, 0), around(q.vertices, 0);
    for (auto h : halfedges(mesh))
      ++incoming[get(vim, target(h, mesh))];
    for (auto v : vertices(mesh))
      if (halfedge(v, mesh) != boost::graph_traits<Mesh>::null_halfedge())
        around[get(vim, v)] = degree(v, mesh);
    for (std::size_t i = 0; i < q.vertices; ++i)
      q.non_manifold_vertices += (incoming[i] != around[i]);
  }
  if (parameters.check_self_intersections) {
    q.self_intersections_checked = true;
    q.self_intersecting = PMP::does_self_intersect(mesh);
  }
  return q;
}

namespace internal {
template <class Mesh>
std::vector<typename Mesh::Point> sample_points(const Mesh& mesh) {
  using Point = typename Mesh::Point;
  std::vector<Point> s;
  s.reserve(num_vertices(mesh) + 4 * num_faces(mesh));
  for (auto v : vertices(mesh))
    s.push_back(get(CGAL::vertex_point, mesh, v));
  static const double w[4][3] = {{1.0 / 3, 1.0 / 3, 1.0 / 3}, {2.0 / 3, 1.0 / 6, 1.0 / 6},
                                 {1.0 / 6, 2.0 / 3, 1.0 / 6}, {1.0 / 6, 1.0 / 6, 2.0 / 3}};
  for (auto f : faces(mesh)) {
    const auto h = halfedge(f, mesh);
    const auto& a = get(CGAL::vertex_point, mesh, source(h, mesh));
    const auto& b = get(CGAL::vertex_point, mesh, target(h, mesh));
    const auto& c = get(CGAL::vertex_point, mesh, target(next(h, mesh), mesh));
    for (const auto& k : w)
      s.emplace_back(k[0] * a.x() + k[1] * b.x() + k[2] * c.x(), k[0] * a.y() + k[1] * b.y() + k[2] * c.y(),
                     k[0] * a.z() + k[1] * b.z() + k[2] * c.z());
  }
  return s;
}

inline Distance_summary summarize_distances(std::vector<double>& d) {
  Distance_summary s;
  s.samples = d.size();
  if (d.empty())
    return s;
  double sum = 0, sum2 = 0;
  for (double x : d) {
    sum += x;
    sum2 += x * x;
  }
  s.mean = sum / double(d.size());
  s.rms = std::sqrt(sum2 / double(d.size()));
  std::sort(d.begin(), d.end());
  s.max = d.back();
  s.p95 = d[std::min(d.size() - 1, std::size_t(0.95 * double(d.size())))];
  return s;
}
} // namespace internal

template <class Mesh>
std::vector<double> distances_to_mesh(const std::vector<typename Mesh::Point>& points, const Mesh& mesh) {
  using K = typename CGAL::Kernel_traits<typename Mesh::Point>::Kernel;
  using Primitive = CGAL::AABB_face_graph_triangle_primitive<Mesh>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;
  if (num_faces(mesh) == 0)
    throw Invalid_input("distances_to_mesh: the reference mesh has no face");
  Tree tree(faces(mesh).first, faces(mesh).second, mesh);
  tree.accelerate_distance_queries();
  std::vector<double> d(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    d[i] = std::sqrt(CGAL::to_double(tree.squared_distance(points[i])));
  return d;
}

template <class Mesh>
Fidelity measure_fidelity(const Mesh& a, const Mesh& b, const Fidelity_parameters& parameters) {
  namespace PMP = CGAL::Polygon_mesh_processing;
  if (num_faces(a) == 0 || num_faces(b) == 0)
    throw Invalid_input("measure_fidelity: a surface has no face");
  if (!CGAL::is_triangle_mesh(a) || !CGAL::is_triangle_mesh(b))
    throw Invalid_input("measure_fidelity: a surface has non-triangle faces");
  if (!(parameters.voxel_size > 0) || !std::isfinite(parameters.voxel_size))
    throw Invalid_input("measure_fidelity: voxel_size must be positive");
  Fidelity f;
  f.voxel_size = parameters.voxel_size;
  auto dab = distances_to_mesh(internal::sample_points(a), b);
  auto dba = distances_to_mesh(internal::sample_points(b), a);
  f.a_to_b = internal::summarize_distances(dab);
  f.b_to_a = internal::summarize_distances(dba);
  f.hausdorff = std::max(f.a_to_b.max, f.b_to_a.max);
  if (CGAL::is_closed(a))
    f.volume_a = CGAL::to_double(PMP::volume(a));
  if (CGAL::is_closed(b))
    f.volume_b = CGAL::to_double(PMP::volume(b));
  f.volume_change_percent = f.volume_b != 0 ? 100.0 * (f.volume_a - f.volume_b) / f.volume_b : 0.0;
  return f;
}

} // namespace cgal_vasc::quality

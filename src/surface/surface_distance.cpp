// Vertex-to-surface distances with a CGAL AABB tree.
#include <cgal_vasc/surface/surface_distance.h>

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>

#include <algorithm>
#include <cmath>

namespace cgal_vasc::surface {

Distance_statistics vertex_to_surface_distance(const Indexed_triangles& from, const Indexed_triangles& to) {
  if (to.triangles.empty())
    throw Invalid_input("surface distance: the target surface has no triangle");
  using Triangle = Kernel::Triangle_3;
  using Iterator = std::vector<Triangle>::const_iterator;
  using Primitive = CGAL::AABB_triangle_primitive<Kernel, Iterator>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
  std::vector<Triangle> triangles;
  triangles.reserve(to.triangles.size());
  auto P = [](const std::array<double, 3>& p) { return Point_3(p[0], p[1], p[2]); };
  for (const auto& t : to.triangles)
    triangles.emplace_back(P(to.points[t[0]]), P(to.points[t[1]]), P(to.points[t[2]]));
  Tree tree(triangles.begin(), triangles.end());
  tree.accelerate_distance_queries();
  std::vector<double> d;
  d.reserve(from.points.size());
  for (const auto& p : from.points)
    d.push_back(std::sqrt(CGAL::to_double(tree.squared_distance(P(p)))));
  Distance_statistics s;
  s.samples = d.size();
  if (d.empty())
    return s;
  double sum = 0.0;
  for (double x : d)
    sum += x;
  s.mean = sum / double(d.size());
  std::sort(d.begin(), d.end());
  s.p95 = d[std::min(d.size() - 1, std::size_t(std::ceil(0.95 * double(d.size()))) - 1)];
  s.max = d.back();
  return s;
}

} // namespace cgal_vasc::surface

// The size field (paper 4): background grid, sources, curvature adaptation, local radius, gradation.
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/sizing/size_field.h>

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/bounding_box.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <queue>
#include <string>

namespace cgal_vasc::sizing {

namespace {

using V = Surface_mesh::Vertex_index;
using H = Surface_mesh::Halfedge_index;
using E = Surface_mesh::Edge_index;
using F = Surface_mesh::Face_index;

constexpr double pi = 3.14159265358979323846;
constexpr double inf = std::numeric_limits<double>::infinity();

bool finite_positive(double x) { return std::isfinite(x) && x > 0.0; }

void check_mesh(const Surface_mesh& m, const char* who) {
  if (m.has_garbage())
    throw Invalid_input(std::string(who) + ": the mesh has removed elements (call collect_garbage() first)");
  if (m.number_of_faces() == 0)
    throw Invalid_input(std::string(who) + ": the surface has no face");
  for (F f : m.faces())
    if (m.degree(f) != 3)
      throw Invalid_input(std::string(who) + ": face " + std::to_string(std::size_t(f)) + " is not a triangle");
  for (V v : m.vertices()) {
    const Point_3& p = m.point(v);
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z()))
      throw Invalid_input(std::string(who) + ": vertex " + std::to_string(std::size_t(v)) +
                          " has a non-finite coordinate");
  }
}

void check_number(double x, bool positive, const std::string& what) {
  if (!std::isfinite(x) || (positive ? !(x > 0.0) : x < 0.0))
    throw Invalid_input("size field: " + what + " = " + std::to_string(x) + " must be a " +
                        (positive ? "positive" : "non-negative") + " finite number");
}

double source_law(double d, double h0, double r0, double rate) {
  return d <= r0 ? h0 : h0 + rate * (d - r0);
}

double distance_to_segment(const Point_3& p, const Point_3& a, const Point_3& b) {
  const Vector_3 ab = b - a, ap = p - a;
  const double l2 = ab.squared_length();
  double t = l2 > 0.0 ? (ap * ab) / l2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const Vector_3 d = ap - t * ab;
  return std::sqrt(d.squared_length());
}

std::array<Point_3, 3> triangle(const Surface_mesh& m, F f) {
  const H h = m.halfedge(f);
  return {m.point(m.source(h)), m.point(m.target(h)), m.point(m.target(m.next(h)))};
}

} // namespace

void check_source(const Point_source& s, const std::string& what) {
  if (!std::isfinite(s.centre.x()) || !std::isfinite(s.centre.y()) || !std::isfinite(s.centre.z()))
    throw Invalid_input("size field: " + what + ": the centre is not finite");
  check_number(s.h0_mm, true, what + " h0");
  check_number(s.r0_mm, false, what + " r0");
  check_number(s.growth_rate, false, what + " growth rate");
}

void check_source(const Line_source& s, const std::string& what) {
  for (const Point_3& p : {s.a, s.b})
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z()))
      throw Invalid_input("size field: " + what + ": an end point is not finite");
  check_number(s.h0_mm, true, what + " h0");
  check_number(s.r0_mm, false, what + " r0");
  check_number(s.growth_rate, false, what + " growth rate");
}

// ------------------------------------------------------------------------------------------------
Size_field::Size_field(double h, std::vector<Point_source> points, std::vector<Line_source> lines)
    : m_background(h), m_points(std::move(points)), m_lines(std::move(lines)) {
  check_number(h, true, "uniform size");
  for (std::size_t i = 0; i < m_points.size(); ++i)
    check_source(m_points[i], "point source " + std::to_string(i));
  for (std::size_t i = 0; i < m_lines.size(); ++i)
    check_source(m_lines[i], "line source " + std::to_string(i));
}

double Size_field::source_size(const Point_3& p) const {
  double h = inf;
  for (const auto& s : m_points)
    h = std::min(h, source_law(std::sqrt(CGAL::squared_distance(p, s.centre)), s.h0_mm, s.r0_mm, s.growth_rate));
  for (const auto& s : m_lines)
    h = std::min(h, source_law(distance_to_segment(p, s.a, s.b), s.h0_mm, s.r0_mm, s.growth_rate));
  return h;
}

double Size_field::grid_size(const Point_3& p) const {
  if (!m_grid)
    return m_background;
  const auto& g = m_geometry;
  const auto& v = *m_grid;
  double c[3] = {(p.x() - g.origin[0]) * m_inv_spacing, (p.y() - g.origin[1]) * m_inv_spacing,
                 (p.z() - g.origin[2]) * m_inv_spacing};
  std::size_t i0[3];
  double t[3];
  for (int a = 0; a < 3; ++a) {
    const double hi = double(g.dims[a] - 1);
    double x = std::isfinite(c[a]) ? std::clamp(c[a], 0.0, hi) : 0.0;
    std::size_t i = std::size_t(x);
    if (i + 1 >= g.dims[a])
      i = g.dims[a] >= 2 ? g.dims[a] - 2 : 0;
    i0[a] = i;
    t[a] = g.dims[a] >= 2 ? x - double(i) : 0.0;
  }
  const std::size_t sx = 1, sy = g.dims[0], sz = g.dims[0] * g.dims[1];
  const std::size_t base = i0[0] + sy * i0[1] + sz * i0[2];
  const std::size_t dx = g.dims[0] >= 2 ? sx : 0, dy = g.dims[1] >= 2 ? sy : 0, dz = g.dims[2] >= 2 ? sz : 0;
  auto at = [&](std::size_t o) { return double(v[base + o]); };
  const double c00 = at(0) * (1 - t[0]) + at(dx) * t[0];
  const double c10 = at(dy) * (1 - t[0]) + at(dx + dy) * t[0];
  const double c01 = at(dz) * (1 - t[0]) + at(dx + dz) * t[0];
  const double c11 = at(dy + dz) * (1 - t[0]) + at(dx + dy + dz) * t[0];
  const double c0 = c00 * (1 - t[1]) + c10 * t[1];
  const double c1 = c01 * (1 - t[1]) + c11 * t[1];
  return c0 * (1 - t[2]) + c1 * t[2];
}

double Size_field::operator()(const Point_3& p) const {
  return std::min({m_background, grid_size(p), source_size(p)});
}

Size_function Size_field::function() const {
  auto self = std::make_shared<const Size_field>(*this); // the grid itself is shared, not copied
  return [self](const Point_3& p) { return (*self)(p); };
}

const std::vector<float>& Size_field::grid_values() const {
  static const std::vector<float> none;
  return m_grid ? *m_grid : none;
}

image::Image_f Size_field::sample(const image::Vec3& box_min, const image::Vec3& box_max, double spacing_mm,
                                  std::size_t max_voxels) const {
  const double s = spacing_mm > 0.0 ? spacing_mm : m_background;
  check_number(s, true, "sampling spacing");
  image::Image_geometry g;
  double count = 1.0;
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(box_min[a]) || !std::isfinite(box_max[a]) || box_max[a] < box_min[a])
      throw Invalid_input("size field: the sampling box is empty or not finite");
    g.dims[a] = std::size_t(std::floor((box_max[a] - box_min[a]) / s)) + 1;
    g.spacing[a] = s;
    g.origin[a] = box_min[a];
    count *= double(g.dims[a]);
  }
  if (count > double(max_voxels))
    throw Resource_error("size field: sampling at " + std::to_string(s) + " mm needs " + std::to_string(count) +
                         " nodes, more than the limit of " + std::to_string(max_voxels));
  image::Image_f out(g, 0.0f);
  for (std::size_t k = 0; k < g.dims[2]; ++k)
    for (std::size_t j = 0; j < g.dims[1]; ++j)
      for (std::size_t i = 0; i < g.dims[0]; ++i)
        out(i, j, k) = float((*this)(Point_3(g.origin[0] + s * double(i), g.origin[1] + s * double(j),
                                              g.origin[2] + s * double(k))));
  return out;
}

image::Image_f Size_field::sample_grid() const {
  if (!m_grid)
    throw Invalid_input("size field: this field has no background grid (uniform field and sources only)");
  const auto& g = m_geometry;
  image::Vec3 hi;
  for (int a = 0; a < 3; ++a)
    hi[a] = g.origin[a] + g.spacing[a] * double(g.dims[a] - 1);
  return sample(g.origin, hi, g.spacing[0], std::numeric_limits<std::size_t>::max());
}

// ------------------------------------------------------------------------------------------------
std::vector<double> vertex_radius_of_curvature(const Labelled_surface<Surface_mesh>& surface, double crease_angle_deg,
                                               int median_passes) {
  if (median_passes < 0 || median_passes > 100)
    throw Invalid_input("radius of curvature: " + std::to_string(median_passes) + " median passes is out of [0, 100]");
  const Surface_mesh& m = surface.mesh;
  check_mesh(m, "radius of curvature");
  if (!std::isfinite(crease_angle_deg) || crease_angle_deg < 0.0 || crease_angle_deg > 180.0)
    throw Invalid_input("radius of curvature: crease angle " + std::to_string(crease_angle_deg) +
                        " degrees is not in [0, 180]");
  const auto labels = m.property_map<F, int>(face_label_property);
  std::vector<Vector_3> normal(m.number_of_faces(), Vector_3(0, 0, 0));
  std::vector<Point_3> centroid(m.number_of_faces()); // circumcentre or centroid, see below
  for (F f : m.faces()) {
    const auto t = triangle(m, f);
    const Vector_3 n = CGAL::cross_product(t[1] - t[0], t[2] - t[0]);
    const double l = std::sqrt(n.squared_length());
    if (l > 0.0)
      normal[std::size_t(f)] = n / l;
    // The point the face's normal line starts from: the circumcentre (on a sphere, the normal line
    // through it meets the centre exactly), the centroid for obtuse triangles (circumcentre outside).
    const double a2 = CGAL::squared_distance(t[1], t[2]), b2 = CGAL::squared_distance(t[0], t[2]),
                 c2 = CGAL::squared_distance(t[0], t[1]);
    const double longest = std::max({a2, b2, c2});
    const bool obtuse = 2.0 * longest > a2 + b2 + c2; // longest^2 > sum of the two others
    centroid[std::size_t(f)] = (l > 0.0 && !obtuse) ? CGAL::circumcenter(t[0], t[1], t[2]) : CGAL::centroid(t[0], t[1], t[2]);
  }
  const double max_angle = crease_angle_deg * pi / 180.0;
  std::vector<double> radius(m.number_of_vertices(), inf);
  for (E e : m.edges()) {
    if (m.is_border(e))
      continue;
    const H h = m.halfedge(e);
    const F f0 = m.face(h), f1 = m.face(m.opposite(h));
    if (labels.second && labels.first[f0] != labels.first[f1])
      continue;
    const Vector_3& n0 = normal[std::size_t(f0)];
    const Vector_3& n1 = normal[std::size_t(f1)];
    if (n0.squared_length() == 0.0 || n1.squared_length() == 0.0)
      continue;
    // angle via atan2 (accurate for small angles, where acos is not)
    const double theta = std::atan2(std::sqrt(CGAL::cross_product(n0, n1).squared_length()), n0 * n1);
    if (!(theta > 0.0) || theta > max_angle)
      continue;
    const double chord = std::sqrt(CGAL::squared_distance(centroid[std::size_t(f0)], centroid[std::size_t(f1)]));
    const double r = chord / (2.0 * std::sin(0.5 * theta));
    for (V v : {m.source(h), m.target(h)})
      radius[std::size_t(v)] = std::min(radius[std::size_t(v)], r);
  }
  // Median over the vertex and its neighbours: an isolated noisy estimate (a sliver, a voxel
  // step) does not survive, a curved region does.
  std::vector<double> next(radius.size()), ring;
  for (int pass = 0; pass < median_passes; ++pass) {
    for (V v : m.vertices()) {
      ring.assign(1, radius[std::size_t(v)]);
      if (m.halfedge(v) != Surface_mesh::null_halfedge())
        for (V u : CGAL::vertices_around_target(m.halfedge(v), m))
          ring.push_back(radius[std::size_t(u)]);
      auto mid = ring.begin() + std::ptrdiff_t(ring.size() / 2);
      std::nth_element(ring.begin(), mid, ring.end());
      next[std::size_t(v)] = *mid;
    }
    radius.swap(next);
  }
  return radius;
}

std::vector<double> vertex_local_diameter(const Surface_mesh& m) {
  check_mesh(m, "local diameter");
  using Primitive = CGAL::AABB_face_graph_triangle_primitive<Surface_mesh>;
  using Traits = CGAL::AABB_traits<Kernel, Primitive>;
  using Tree = CGAL::AABB_tree<Traits>;
  Tree tree(faces(m).first, faces(m).second, m);
  tree.accelerate_distance_queries();
  // Orientation from the signed enclosed volume: outward normals give a positive volume.
  double volume = 0.0;
  for (F f : m.faces()) {
    const auto t = triangle(m, f);
    volume += CGAL::scalar_product(t[0] - CGAL::ORIGIN, CGAL::cross_product(t[1] - CGAL::ORIGIN, t[2] - CGAL::ORIGIN));
  }
  const double inward = volume >= 0.0 ? -1.0 : 1.0;
  std::vector<double> diameter(m.number_of_vertices(), inf);
  std::vector<F> hits;
  for (V v : m.vertices()) {
    if (m.halfedge(v) == Surface_mesh::null_halfedge())
      continue;
    Vector_3 n(0, 0, 0);
    std::vector<F> incident;
    for (F f : CGAL::faces_around_target(m.halfedge(v), m)) {
      if (f == Surface_mesh::null_face())
        continue;
      const auto t = triangle(m, f);
      n = n + CGAL::cross_product(t[1] - t[0], t[2] - t[0]);
      incident.push_back(f);
    }
    if (n.squared_length() == 0.0)
      continue;
    const Point_3& p = m.point(v);
    const Vector_3 d = inward * n / std::sqrt(n.squared_length());
    const Kernel::Ray_3 ray(p, d);
    // Every face the ray meets (exact predicate), then the distance along the ray by the plane of
    // the face (robust where the ray passes exactly through an edge or a vertex of the far wall).
    hits.clear();
    tree.all_intersected_primitives(ray, std::back_inserter(hits));
    double best = inf;
    for (F f : hits) {
      if (std::find(incident.begin(), incident.end(), f) != incident.end())
        continue;
      const auto t = triangle(m, f);
      const Vector_3 nf = CGAL::cross_product(t[1] - t[0], t[2] - t[0]);
      const double den = nf * d;
      double dist;
      if (std::abs(den) > 1e-12 * std::sqrt(nf.squared_length())) {
        dist = (nf * (t[0] - p)) / den;
      } else { // the ray lies in the plane of the face: the nearest corner
        dist = inf;
        for (const Point_3& q : t)
          dist = std::min(dist, std::sqrt(CGAL::squared_distance(p, q)));
      }
      if (dist > 0.0)
        best = std::min(best, dist);
    }
    diameter[std::size_t(v)] = best;
  }
  return diameter;
}

// ------------------------------------------------------------------------------------------------
Size_field build_size_field(const Labelled_surface<Surface_mesh>& surface, const Size_field_parameters& P) {
  const auto t0 = std::chrono::steady_clock::now();
  const Surface_mesh& m = surface.mesh;
  check_mesh(m, "size field");
  check_number(P.background_size_mm, false, "background size");
  check_number(P.curvature_fraction, false, "curvature fraction");
  check_number(P.elements_across_diameter, false, "elements across the diameter");
  check_number(P.gradation, true, "gradation");
  check_number(P.min_size_rel, false, "minimum size (relative)");
  check_number(P.grid_spacing_mm, false, "grid spacing");
  if (P.margin_cells < 0 || P.margin_cells > 1000)
    throw Invalid_input("size field: margin of " + std::to_string(P.margin_cells) + " cells is out of [0, 1000]");
  if (P.max_grid_nodes == 0)
    throw Invalid_input("size field: max_grid_nodes is 0");

  double background = P.background_size_mm;
  if (background == 0.0) {
    double sum = 0.0;
    for (E e : m.edges())
      sum += std::sqrt(CGAL::squared_distance(m.point(m.source(m.halfedge(e))), m.point(m.target(m.halfedge(e)))));
    background = sum / double(std::max<std::size_t>(1, m.number_of_edges()));
    if (!finite_positive(background))
      throw Invalid_input("size field: the surface's mean edge length is zero: give background_size_mm");
  }
  Size_field field(background, P.point_sources, P.line_sources);
  field.m_min_size = P.min_size_rel * background;
  Size_field_statistics& st = field.statistics;
  st.vertices = m.number_of_vertices();

  // Sizes the surface asks for at its vertices.
  std::vector<double> vsize(m.number_of_vertices(), inf);
  st.min_radius_of_curvature = inf;
  st.min_local_diameter = inf;
  st.max_local_diameter = 0.0;
  if (P.curvature_fraction > 0.0) {
    const auto R = vertex_radius_of_curvature(surface, P.curvature_crease_angle_deg, P.curvature_median_passes);
    for (std::size_t i = 0; i < R.size(); ++i) {
      st.min_radius_of_curvature = std::min(st.min_radius_of_curvature, R[i]);
      const double h = P.curvature_fraction * R[i];
      if (h < vsize[i] && h < background) {
        vsize[i] = h;
        ++st.curvature_vertices;
      }
    }
  }
  if (P.elements_across_diameter > 0.0) {
    const auto D = vertex_local_diameter(m);
    for (std::size_t i = 0; i < D.size(); ++i) {
      if (!std::isfinite(D[i])) {
        ++st.radius_rays_missed;
        continue;
      }
      st.min_local_diameter = std::min(st.min_local_diameter, D[i]);
      st.max_local_diameter = std::max(st.max_local_diameter, D[i]);
      const double h = D[i] / P.elements_across_diameter;
      if (h < vsize[i] && h < background) {
        if (vsize[i] < inf && std::isfinite(vsize[i]))
          --st.curvature_vertices; // was set by curvature, now by the radius
        vsize[i] = h;
        ++st.radius_vertices;
      }
    }
  }
  double smallest = inf;
  for (double& h : vsize) {
    if (!std::isfinite(h))
      continue;
    if (h < field.m_min_size) {
      h = field.m_min_size;
      ++st.clamped_vertices;
    }
    smallest = std::min(smallest, h);
  }

  // The background grid, when the surface asks for anything below the background size.
  if (std::isfinite(smallest) && smallest < background) {
    Kernel::Iso_cuboid_3 box = CGAL::bounding_box(m.points().begin(), m.points().end());
    const double ext[3] = {box.xmax() - box.xmin(), box.ymax() - box.ymin(), box.zmax() - box.zmin()};
    auto node_count = [&](double s) {
      double n = 1.0;
      for (double e : ext)
        n *= std::floor(e / s) + 2.0 + 2.0 * P.margin_cells;
      return n;
    };
    double s = P.grid_spacing_mm;
    if (s > 0.0) {
      if (node_count(s) > double(P.max_grid_nodes))
        throw Resource_error("size field: a grid spacing of " + std::to_string(s) + " mm needs " +
                             std::to_string(node_count(s)) + " nodes, more than max_grid_nodes = " +
                             std::to_string(P.max_grid_nodes));
    } else {
      s = smallest;
      while (node_count(s) > double(P.max_grid_nodes))
        s *= 1.05;
    }
    image::Image_geometry& g = field.m_geometry;
    for (int a = 0; a < 3; ++a) {
      g.dims[a] = std::size_t(std::floor(ext[a] / s)) + 2 + 2 * std::size_t(P.margin_cells);
      g.spacing[a] = s;
    }
    g.origin = {box.xmin() - P.margin_cells * s, box.ymin() - P.margin_cells * s, box.zmin() - P.margin_cells * s};
    field.m_inv_spacing = 1.0 / s;
    auto grid = std::make_shared<std::vector<float>>(g.voxel_count(), float(background));
    auto& v = *grid;
    const std::size_t nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
    // Splat: the 8 nodes of the cell holding a vertex get at most its size (conservative: the
    // interpolated field at the vertex is never above what the vertex asks).
    for (V vtx : m.vertices()) {
      const double h = vsize[std::size_t(vtx)];
      if (!std::isfinite(h) || h >= background)
        continue;
      const Point_3& p = m.point(vtx);
      const double c[3] = {(p.x() - g.origin[0]) / s, (p.y() - g.origin[1]) / s, (p.z() - g.origin[2]) / s};
      std::size_t i0[3];
      for (int a = 0; a < 3; ++a)
        i0[a] = std::min(std::size_t(std::max(0.0, std::floor(c[a]))), g.dims[a] - 2);
      for (int dk = 0; dk < 2; ++dk)
        for (int dj = 0; dj < 2; ++dj)
          for (int di = 0; di < 2; ++di) {
            float& n = v[g.linear(i0[0] + di, i0[1] + dj, i0[2] + dk)];
            n = std::min(n, float(h));
          }
    }
    // Gradation: Dijkstra over the 26-neighbour graph from the splatted nodes (one pass is exact
    // for the graph metric, which overestimates Euclidean distance by at most 8 %).
    using Item = std::pair<float, std::size_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
    for (std::size_t n = 0; n < v.size(); ++n)
      if (v[n] < float(background))
        queue.emplace(v[n], n);
    double step[27];
    std::ptrdiff_t offset[27];
    int count = 0;
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          if (!di && !dj && !dk)
            continue;
          step[count] = P.gradation * s * std::sqrt(double(di * di + dj * dj + dk * dk));
          offset[count] = di + std::ptrdiff_t(nx) * (dj + std::ptrdiff_t(ny) * dk);
          ++count;
        }
    while (!queue.empty()) {
      const auto [h, n] = queue.top();
      queue.pop();
      if (h > v[n])
        continue;
      ++st.gradation_nodes;
      const std::size_t i = n % nx, j = (n / nx) % ny, k = n / (nx * ny);
      int c = 0;
      for (int dk = -1; dk <= 1; ++dk)
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) {
            if (!di && !dj && !dk)
              continue;
            const int here = c++;
            if ((di < 0 && i == 0) || (di > 0 && i + 1 == nx) || (dj < 0 && j == 0) || (dj > 0 && j + 1 == ny) ||
                (dk < 0 && k == 0) || (dk > 0 && k + 1 == nz))
              continue;
            const std::size_t m2 = std::size_t(std::ptrdiff_t(n) + offset[here]);
            const float cand = float(double(h) + step[here]);
            if (cand < v[m2]) {
              v[m2] = cand;
              queue.emplace(cand, m2);
            }
          }
    }
    field.m_grid = std::move(grid);
  }

  // Statistics of the field at the vertices.
  st.min_vertex_size = inf;
  st.max_vertex_size = 0.0;
  double sum = 0.0;
  for (V vtx : m.vertices()) {
    const double h = field(m.point(vtx));
    st.min_vertex_size = std::min(st.min_vertex_size, h);
    st.max_vertex_size = std::max(st.max_vertex_size, h);
    sum += h;
  }
  st.mean_vertex_size = sum / double(std::max<std::size_t>(1, m.number_of_vertices()));
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return field;
}

} // namespace cgal_vasc::sizing

// Connected components, degenerate elements and soup repair (paper 3.3, 3.5).
#include <cgal_vasc/surface/check_surface.h>
#include <cgal_vasc/surface/topology.h>

#include <CGAL/Polygon_mesh_processing/manifoldness.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_degeneracies.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace cgal_vasc::surface {

namespace {
struct Union_find {
  std::vector<std::uint32_t> parent;
  explicit Union_find(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (parent[x] != x)
      x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) { parent[find(a)] = find(b); }
};

double point_triangle_distance2(const std::array<double, 3>& p, const std::array<double, 3>& a,
                                const std::array<double, 3>& b, const std::array<double, 3>& c) {
  // Ericson, Real-Time Collision Detection, 5.1.5 (closest point on triangle)
  auto sub = [](const std::array<double, 3>& x, const std::array<double, 3>& y) {
    return std::array<double, 3>{x[0] - y[0], x[1] - y[1], x[2] - y[2]};
  };
  auto dot = [](const std::array<double, 3>& x, const std::array<double, 3>& y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
  const auto ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  std::array<double, 3> q;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  auto at = [&](double v, double w) {
    return std::array<double, 3>{a[0] + v * ab[0] + w * ac[0], a[1] + v * ab[1] + w * ac[1], a[2] + v * ab[2] + w * ac[2]};
  };
  if (d1 <= 0 && d2 <= 0)
    q = a;
  else {
    const auto bp = sub(p, b);
    const double d3 = dot(ab, bp), d4 = dot(ac, bp);
    const auto cp = sub(p, c);
    const double d5 = dot(ab, cp), d6 = dot(ac, cp);
    const double vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
    if (d3 >= 0 && d4 <= d3)
      q = b;
    else if (vc <= 0 && d1 >= 0 && d3 <= 0)
      q = at(d1 / (d1 - d3), 0);
    else if (d6 >= 0 && d5 <= d6)
      q = c;
    else if (vb <= 0 && d2 >= 0 && d6 <= 0)
      q = at(0, d2 / (d2 - d6));
    else if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
      const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
      q = {b[0] + w * (c[0] - b[0]), b[1] + w * (c[1] - b[1]), b[2] + w * (c[2] - b[2])};
    } else {
      const double den = 1.0 / (va + vb + vc);
      q = at(vb * den, vc * den);
    }
  }
  const auto d = sub(p, q);
  return dot(d, d);
}

void keep_triangles(Indexed_triangles& soup, const std::vector<char>& keep) {
  Indexed_triangles out;
  std::vector<std::int64_t> map(soup.points.size(), -1);
  for (std::size_t t = 0; t < soup.triangles.size(); ++t) {
    if (!keep[t])
      continue;
    auto tr = soup.triangles[t];
    for (auto& v : tr) {
      if (map[v] < 0) {
        map[v] = std::int64_t(out.points.size());
        out.points.push_back(soup.points[v]);
      }
      v = std::uint32_t(map[v]);
    }
    out.triangles.push_back(tr);
    if (!soup.labels.empty())
      out.labels.push_back(soup.labels[t]);
  }
  soup = std::move(out);
}
} // namespace

std::vector<Component_info> connected_components(const Indexed_triangles& soup) {
  const std::size_t nt = soup.triangles.size();
  Union_find uf(nt);
  std::unordered_map<std::uint64_t, std::uint32_t> first_use;
  first_use.reserve(nt * 2);
  const std::uint64_t np = soup.points.size();
  for (std::size_t t = 0; t < nt; ++t)
    for (int e = 0; e < 3; ++e) {
      const std::uint64_t a = soup.triangles[t][e], b = soup.triangles[t][(e + 1) % 3];
      auto [it, inserted] = first_use.emplace(std::min(a, b) * np + std::max(a, b), std::uint32_t(t));
      if (!inserted)
        uf.unite(std::uint32_t(t), it->second);
    }
  std::unordered_map<std::uint32_t, std::size_t> comp_of_root;
  std::vector<Component_info> comps;
  for (std::size_t t = 0; t < nt; ++t) {
    const std::uint32_t r = uf.find(std::uint32_t(t));
    auto [it, inserted] = comp_of_root.emplace(r, comps.size());
    if (inserted) {
      comps.emplace_back();
      comps.back().bbox = {1e300, 1e300, 1e300, -1e300, -1e300, -1e300};
    }
    Component_info& c = comps[it->second];
    c.triangles.push_back(t);
    const auto& a = soup.points[soup.triangles[t][0]];
    const auto& b = soup.points[soup.triangles[t][1]];
    const auto& d = soup.points[soup.triangles[t][2]];
    for (const auto* p : {&a, &b, &d})
      for (int e = 0; e < 3; ++e) {
        c.bbox[e] = std::min(c.bbox[e], (*p)[e]);
        c.bbox[3 + e] = std::max(c.bbox[3 + e], (*p)[e]);
      }
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    c.area += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    c.signed_volume += (a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0]) +
                        a[2] * (b[0] * d[1] - b[1] * d[0])) / 6.0;
  }
  std::stable_sort(comps.begin(), comps.end(),
                   [](const Component_info& x, const Component_info& y) { return x.triangles.size() > y.triangles.size(); });
  return comps;
}

Orientation_statistics orient_outward(Indexed_triangles& soup) {
  Orientation_statistics st;
  const auto comps = connected_components(soup);
  st.components = comps.size();
  const std::uint64_t np = soup.points.size();
  std::vector<double> volume(comps.size(), 0.0);
  std::vector<char> closed(comps.size(), 1), consistent(comps.size(), 1);
  for (std::size_t c = 0; c < comps.size(); ++c) {
    // directed edges of the component: an edge used twice in one direction = inconsistent
    std::unordered_map<std::uint64_t, int> directed;
    directed.reserve(comps[c].triangles.size() * 4);
    for (std::size_t t : comps[c].triangles)
      for (int e = 0; e < 3; ++e) {
        const std::uint64_t a = soup.triangles[t][e], b = soup.triangles[t][(e + 1) % 3];
        if (++directed[a * np + b] > 1)
          consistent[c] = 0;
      }
    if (!consistent[c]) {
      ++st.undecided;
      continue;
    }
    const auto& o = soup.points[soup.triangles[comps[c].triangles.front()][0]];
    auto tet = [&](const std::array<double, 3>& a, const std::array<double, 3>& b, const std::array<double, 3>& d) {
      const double A[3] = {a[0] - o[0], a[1] - o[1], a[2] - o[2]};
      const double B[3] = {b[0] - o[0], b[1] - o[1], b[2] - o[2]};
      const double D[3] = {d[0] - o[0], d[1] - o[1], d[2] - o[2]};
      return (A[0] * (B[1] * D[2] - B[2] * D[1]) - A[1] * (B[0] * D[2] - B[2] * D[0]) +
              A[2] * (B[0] * D[1] - B[1] * D[0])) / 6.0;
    };
    for (std::size_t t : comps[c].triangles)
      volume[c] += tet(soup.points[soup.triangles[t][0]], soup.points[soup.triangles[t][1]], soup.points[soup.triangles[t][2]]);
    // boundary edges a->b (no b->a), chained into loops; each loop closed by a fan to its centroid
    std::vector<std::array<std::uint32_t, 2>> border;
    std::unordered_map<std::uint32_t, std::vector<std::size_t>> out_edges;
    for (const auto& [key, count] : directed) {
      (void)count;
      const std::uint32_t a = std::uint32_t(key / np), b = std::uint32_t(key % np);
      if (directed.find(std::uint64_t(b) * np + a) == directed.end()) {
        border.push_back({a, b});
      }
    }
    if (border.empty())
      continue;
    closed[c] = 0;
    ++st.open_components;
    std::sort(border.begin(), border.end()); // a deterministic loop order
    for (std::size_t e = 0; e < border.size(); ++e)
      out_edges[border[e][0]].push_back(e);
    std::vector<char> used(border.size(), 0);
    for (std::size_t e0 = 0; e0 < border.size(); ++e0) {
      if (used[e0])
        continue;
      std::vector<std::size_t> loop;
      for (std::size_t e = e0;;) {
        used[e] = 1;
        loop.push_back(e);
        std::size_t next = border.size();
        for (std::size_t f : out_edges[border[e][1]])
          if (!used[f]) {
            next = f;
            break;
          }
        if (next == border.size())
          break;
        e = next;
      }
      std::array<double, 3> centre{0, 0, 0};
      for (std::size_t e : loop)
        for (int k = 0; k < 3; ++k)
          centre[k] += soup.points[border[e][0]][k] / double(loop.size());
      for (std::size_t e : loop) // the cap triangle (b, a, centre) is oriented like the wall next to it
        volume[c] += tet(soup.points[border[e][1]], soup.points[border[e][0]], centre);
    }
  }
  // nesting depth of closed components (as check_soup decides it)
  std::vector<std::size_t> reverse;
  for (std::size_t c = 0; c < comps.size(); ++c) {
    if (!consistent[c])
      continue;
    int depth = 0;
    if (closed[c]) {
      const auto& t = soup.triangles[comps[c].triangles.front()];
      std::array<double, 3> q{};
      for (int k = 0; k < 3; ++k)
        q[k] = (soup.points[t[0]][k] + soup.points[t[1]][k] + soup.points[t[2]][k]) / 3.0;
      for (std::size_t d = 0; d < comps.size(); ++d) {
        if (d == c || !closed[d] || !consistent[d])
          continue;
        const auto& b = comps[d].bbox;
        if (q[0] < b[0] || q[1] < b[1] || q[2] < b[2] || q[0] > b[3] || q[1] > b[4] || q[2] > b[5])
          continue;
        if (std::abs(winding_number(soup, q, &comps[d].triangles)) > 0.5)
          ++depth;
      }
    }
    if ((volume[c] > 0) != (depth % 2 == 0)) {
      reverse.push_back(c);
      st.reversed_open += closed[c] ? 0 : 1;
    }
  }
  for (std::size_t c : reverse)
    for (std::size_t t : comps[c].triangles)
      std::swap(soup.triangles[t][1], soup.triangles[t][2]);
  st.reversed = reverse.size();
  return st;
}

Component_selection_statistics select_components(Indexed_triangles& soup, const Component_selection& selection) {
  Component_selection_statistics stats;
  auto comps = connected_components(soup);
  stats.components_before = comps.size();
  std::vector<char> keep_comp(comps.size(), 1);
  if (selection.keep_point) {
    const auto q = *selection.keep_point;
    for (double x : q)
      if (!std::isfinite(x))
        throw Invalid_input("component selection: the point is not finite");
    std::int64_t best = -1;
    double best_volume = 1e300;
    for (std::size_t c = 0; c < comps.size(); ++c) {
      const auto& b = comps[c].bbox;
      if (q[0] < b[0] || q[1] < b[1] || q[2] < b[2] || q[0] > b[3] || q[1] > b[4] || q[2] > b[5])
        continue;
      if (std::abs(winding_number(soup, q, &comps[c].triangles)) > 0.5 && std::abs(comps[c].signed_volume) < best_volume) {
        best = std::int64_t(c);
        best_volume = std::abs(comps[c].signed_volume);
      }
    }
    stats.point_enclosed = best >= 0;
    if (best < 0) {
      double best_d2 = 1e300;
      for (std::size_t c = 0; c < comps.size(); ++c)
        for (std::size_t t : comps[c].triangles) {
          const auto& tr = soup.triangles[t];
          const double d2 = point_triangle_distance2(q, soup.points[tr[0]], soup.points[tr[1]], soup.points[tr[2]]);
          if (d2 < best_d2) {
            best_d2 = d2;
            best = std::int64_t(c);
          }
        }
    }
    for (std::size_t c = 0; c < comps.size(); ++c)
      keep_comp[c] = std::int64_t(c) == best;
  }
  std::size_t kept_largest = 0;
  for (std::size_t c = 0; c < comps.size(); ++c) { // comps are sorted largest first
    if (!keep_comp[c])
      continue;
    if (comps[c].triangles.size() < selection.min_triangles)
      keep_comp[c] = 0;
    else if (selection.keep_largest > 0 && kept_largest >= selection.keep_largest)
      keep_comp[c] = 0;
    else
      ++kept_largest;
  }
  std::vector<char> keep(soup.triangles.size(), 0);
  for (std::size_t c = 0; c < comps.size(); ++c) {
    if (keep_comp[c]) {
      ++stats.components_after;
      for (std::size_t t : comps[c].triangles)
        keep[t] = 1;
    } else {
      stats.triangles_removed += comps[c].triangles.size();
    }
  }
  if (stats.triangles_removed > 0)
    keep_triangles(soup, keep);
  return stats;
}

std::size_t remove_repeated_vertex_triangles(Indexed_triangles& soup) {
  std::vector<char> keep(soup.triangles.size(), 1);
  std::size_t removed = 0;
  for (std::size_t t = 0; t < soup.triangles.size(); ++t) {
    const auto& tr = soup.triangles[t];
    if (tr[0] == tr[1] || tr[1] == tr[2] || tr[0] == tr[2]) {
      keep[t] = 0;
      ++removed;
    }
  }
  if (removed)
    keep_triangles(soup, keep);
  return removed;
}

Repair_statistics repair_soup_to_mesh(Indexed_triangles soup, Surface_mesh& mesh, const Repair_parameters& parameters) {
  namespace PMP = CGAL::Polygon_mesh_processing;
  if (!(parameters.vertex_move_fraction >= 0.0 && parameters.vertex_move_fraction <= 1.0))
    throw Invalid_input("repair: vertex_move_fraction " + std::to_string(parameters.vertex_move_fraction) +
                        " is outside [0, 1]");
  Repair_statistics stats;
  Weld_parameters wp;
  wp.tolerance = parameters.weld_tolerance;
  const auto ws = weld_points(soup, wp);
  stats.points_merged = ws.points_merged;
  stats.repeated_vertex_triangles = ws.triangles_removed;
  std::vector<Point_3> points;
  points.reserve(soup.points.size());
  for (const auto& p : soup.points)
    points.emplace_back(p[0], p[1], p[2]);
  std::vector<std::vector<std::size_t>> polygons;
  polygons.reserve(soup.triangles.size());
  for (const auto& t : soup.triangles)
    polygons.push_back({t[0], t[1], t[2]});
  const std::size_t before = points.size();
  PMP::orient_polygon_soup(points, polygons);
  stats.points_duplicated_by_orientation = points.size() - before;
  mesh.clear();
  PMP::polygon_soup_to_polygon_mesh(points, polygons, mesh);
  auto labels = face_labels(mesh);
  (void)labels;
  const std::size_t faces_before = mesh.number_of_faces();
  PMP::remove_degenerate_faces(mesh);
  mesh.collect_garbage();
  stats.degenerate_faces_removed = faces_before - mesh.number_of_faces();
  std::vector<std::vector<Surface_mesh::Vertex_index>> groups;
  stats.non_manifold_vertex_copies =
      PMP::duplicate_non_manifold_vertices(mesh, CGAL::parameters::output_iterator(std::back_inserter(groups)));
  // Move every copy toward the centroid of its circuit (its one-ring), paper 3.5.
  std::vector<std::pair<Surface_mesh::Vertex_index, Point_3>> moves;
  for (const auto& group : groups)
    for (auto v : group) {
      double c[3] = {0, 0, 0};
      int n = 0;
      for (auto h : CGAL::halfedges_around_target(mesh.halfedge(v), mesh)) {
        const auto& p = mesh.point(mesh.source(h));
        c[0] += p.x();
        c[1] += p.y();
        c[2] += p.z();
        ++n;
      }
      if (n == 0)
        continue;
      const auto& p = mesh.point(v);
      const double f = parameters.vertex_move_fraction;
      moves.emplace_back(v, Point_3(p.x() + f * (c[0] / n - p.x()), p.y() + f * (c[1] / n - p.y()), p.z() + f * (c[2] / n - p.z())));
    }
  for (const auto& [v, p] : moves)
    mesh.point(v) = p;
  if (parameters.orient_outward && CGAL::is_closed(mesh) && mesh.number_of_faces() > 0) {
    PMP::orient_to_bound_a_volume(mesh);
    stats.oriented_to_bound_volume = true;
  }
  return stats;
}

} // namespace cgal_vasc::surface

// check_surface: instantiation for the default Surface_mesh, soup-level checks, JSON and text output.
#include <cgal_vasc/surface/internal/check_surface_impl.h>
#include <cgal_vasc/surface/topology.h>

#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>

#include <nlohmann/json.hpp>

#include <unordered_map>

namespace cgal_vasc::surface {

template Surface_report check_surface<Surface_mesh>(const Surface_mesh&, const Check_parameters&);

double winding_number(const Indexed_triangles& soup, const std::array<double, 3>& q,
                      const std::vector<std::size_t>* subset) {
  double total = 0.0;
  auto add = [&](const std::array<std::uint32_t, 3>& t) {
    double a[3], b[3], c[3];
    for (int e = 0; e < 3; ++e) {
      a[e] = soup.points[t[0]][e] - q[e];
      b[e] = soup.points[t[1]][e] - q[e];
      c[e] = soup.points[t[2]][e] - q[e];
    }
    const double la = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    const double lb = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    const double lc = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    const double det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
    const double den = la * lb * lc + (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) * lc +
                       (b[0] * c[0] + b[1] * c[1] + b[2] * c[2]) * la + (c[0] * a[0] + c[1] * a[1] + c[2] * a[2]) * lb;
    total += 2.0 * std::atan2(det, den);
  };
  if (subset)
    for (std::size_t t : *subset)
      add(soup.triangles[t]);
  else
    for (const auto& t : soup.triangles)
      add(t);
  return total / (4.0 * 3.14159265358979323846);
}

Surface_report check_soup(const Indexed_triangles& soup, const Check_parameters& parameters) {
  const std::size_t np = soup.points.size();
  std::size_t repeated = 0, non_manifold_edges = 0, inconsistent = 0, border = 0, nm_vertices = 0;
  std::vector<std::string> problems;
  for (std::size_t t = 0; t < soup.triangles.size(); ++t) {
    const auto& tr = soup.triangles[t];
    for (auto v : tr)
      if (v >= np)
        throw Invalid_input("triangle " + std::to_string(t) + " refers to point " + std::to_string(v) + " of " +
                            std::to_string(np));
  }
  struct Use {
    int count = 0;
    int forward = 0;
  };
  std::unordered_map<std::uint64_t, Use> edges;
  edges.reserve(soup.triangles.size() * 2);
  std::vector<char> good(soup.triangles.size(), 1);
  for (std::size_t t = 0; t < soup.triangles.size(); ++t) {
    const auto& tr = soup.triangles[t];
    if (tr[0] == tr[1] || tr[1] == tr[2] || tr[0] == tr[2]) {
      good[t] = 0;
      if (repeated++ < parameters.max_listed)
        problems.push_back("triangle " + std::to_string(t) + " has a repeated vertex " + std::to_string(tr[0]) + " " +
                           std::to_string(tr[1]) + " " + std::to_string(tr[2]));
      continue;
    }
    for (int e = 0; e < 3; ++e) {
      const std::uint64_t a = tr[e], b = tr[(e + 1) % 3];
      auto& u = edges[std::min(a, b) * np + std::max(a, b)];
      ++u.count;
      u.forward += a < b ? 1 : -1;
    }
  }
  auto point = [&](std::uint64_t v) { return internal::point_text(soup.points[v]); };
  for (const auto& [key, u] : edges) {
    if (u.count == 1)
      ++border;
    else if (u.count > 2) {
      if (non_manifold_edges++ < parameters.max_listed)
        problems.push_back("non-manifold edge " + point(key / np) + " - " + point(key % np) + ": " +
                           std::to_string(u.count) + " triangles");
    } else if (u.count == 2 && u.forward != 0) {
      if (inconsistent++ < parameters.max_listed)
        problems.push_back("edge " + point(key / np) + " - " + point(key % np) +
                           " is used twice in the same direction (inconsistent orientation)");
    }
  }
  // Fans around each vertex: incident triangles joined through shared edges of exactly 2 triangles.
  {
    std::vector<std::uint32_t> start(np + 1, 0);
    for (std::size_t t = 0; t < soup.triangles.size(); ++t)
      if (good[t])
        for (auto v : soup.triangles[t])
          ++start[v + 1];
    for (std::size_t v = 0; v < np; ++v)
      start[v + 1] += start[v];
    std::vector<std::uint32_t> inc(start[np]);
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t t = 0; t < soup.triangles.size(); ++t)
      if (good[t])
        for (auto v : soup.triangles[t])
          inc[fill[v]++] = std::uint32_t(t);
    std::vector<int> parent;
    for (std::size_t v = 0; v < np; ++v) {
      const std::uint32_t b = start[v], e = start[v + 1];
      if (e - b <= 1)
        continue;
      parent.resize(e - b);
      std::iota(parent.begin(), parent.end(), 0);
      auto find = [&](int x) {
        while (parent[x] != x)
          x = parent[x] = parent[parent[x]];
        return x;
      };
      for (std::uint32_t x = b; x < e; ++x)
        for (std::uint32_t y = x + 1; y < e; ++y) {
          const auto& tx = soup.triangles[inc[x]];
          const auto& ty = soup.triangles[inc[y]];
          for (auto w : tx) {
            if (w == v)
              continue;
            if (w == ty[0] || w == ty[1] || w == ty[2]) {
              const std::uint64_t lo = std::min<std::uint64_t>(v, w), hi = std::max<std::uint64_t>(v, w);
              auto it = edges.find(lo * np + hi);
              if (it != edges.end() && it->second.count == 2)
                parent[find(int(x - b))] = find(int(y - b));
            }
          }
        }
      int fans = 0;
      for (std::uint32_t x = 0; x < e - b; ++x)
        fans += find(int(x)) == int(x) ? 1 : 0;
      if (fans > 1 && nm_vertices++ < parameters.max_listed)
        problems.push_back("non-manifold vertex " + std::to_string(v) + " at " + point(v) + ": " + std::to_string(fans) +
                           " fans of triangles");
    }
  }
  Surface_mesh mesh;
  if (non_manifold_edges == 0 && nm_vertices == 0 && inconsistent == 0 && repeated == 0) {
    to_mesh(soup, mesh);
  } else {
    namespace PMP = CGAL::Polygon_mesh_processing;
    std::vector<Point_3> points;
    points.reserve(np);
    for (const auto& p : soup.points)
      points.emplace_back(p[0], p[1], p[2]);
    std::vector<std::vector<std::size_t>> polygons;
    for (std::size_t t = 0; t < soup.triangles.size(); ++t)
      if (good[t])
        polygons.push_back({soup.triangles[t][0], soup.triangles[t][1], soup.triangles[t][2]});
    PMP::orient_polygon_soup(points, polygons); // duplicates points on non-manifold edges and vertices
    PMP::polygon_soup_to_polygon_mesh(points, polygons, mesh);
  }
  Surface_report r = check_surface(mesh, parameters);
  r.non_manifold_edges = non_manifold_edges;
  r.non_manifold_vertices = std::max(r.non_manifold_vertices, nm_vertices);
  r.inconsistent_edges = inconsistent;
  r.degenerate_faces += repeated;
  r.border_edges = std::max(border, r.border_edges > 0 && non_manifold_edges + inconsistent + nm_vertices == 0 ? r.border_edges : border);
  r.vertices = np;
  r.faces = soup.triangles.size();
  if (inconsistent == 0 && border > 0) {
    Indexed_triangles copy = soup;
    r.inward_open_components = orient_outward(copy).reversed_open;
  }
  problems.insert(problems.end(), r.problems.begin(), r.problems.end());
  r.problems = std::move(problems);
  return r;
}

std::string to_json(const Surface_report& r, int indent) {
  nlohmann::json j;
  j["valid_closed_manifold"] = r.valid(false);
  j["closed"] = r.closed();
  j["manifold"] = r.manifold();
  j["oriented_outward"] = r.oriented();
  j["vertices"] = r.vertices;
  j["edges"] = r.edges;
  j["faces"] = r.faces;
  j["border_edges"] = r.border_edges;
  j["boundary_loops"] = r.boundary_loops;
  j["non_manifold_edges"] = r.non_manifold_edges;
  j["non_manifold_vertices"] = r.non_manifold_vertices;
  j["inconsistent_edges"] = r.inconsistent_edges;
  j["inward_components"] = r.inward_components;
  j["inward_open_components"] = r.inward_open_components;
  j["components"] = r.components;
  j["self_intersections_checked"] = r.self_intersections_checked;
  j["self_intersecting_pairs"] = r.self_intersecting_pairs;
  j["degenerate_faces"] = r.degenerate_faces;
  j["area_mm2"] = r.area;
  j["volume_mm3"] = r.volume;
  j["min_angle_deg"] = r.min_angle_deg;
  j["max_angle_deg"] = r.max_angle_deg;
  j["min_edge_length_mm"] = r.min_edge_length;
  j["max_edge_length_mm"] = r.max_edge_length;
  nlohmann::json comps = nlohmann::json::array();
  for (const auto& c : r.component_reports)
    comps.push_back({{"faces", c.faces},
                     {"vertices", c.vertices},
                     {"edges", c.edges},
                     {"boundary_loops", c.boundary_loops},
                     {"euler_characteristic", c.euler_characteristic},
                     {"genus", c.genus},
                     {"closed", c.closed},
                     {"area_mm2", c.area},
                     {"signed_volume_mm3", c.signed_volume},
                     {"nesting_depth", c.nesting_depth},
                     {"outward", c.outward}});
  j["component_list"] = comps;
  nlohmann::json labels = nlohmann::json::object();
  for (const auto& [l, n] : r.label_counts)
    labels[std::to_string(l)] = n;
  j["label_counts"] = labels;
  j["problems"] = r.problems;
  return j.dump(indent);
}

std::string to_text(const Surface_report& r, bool allow_open) {
  std::ostringstream s;
  s.precision(8);
  auto yes = [](bool b) { return b ? "yes" : "no"; };
  s << "valid:                 " << yes(r.valid(allow_open)) << (allow_open ? " (open boundaries allowed)" : "") << "\n";
  s << "closed:                " << yes(r.closed()) << " (" << r.border_edges << " border edges, " << r.boundary_loops
    << " boundary loops)\n";
  s << "2-manifold:            " << yes(r.manifold()) << " (" << r.non_manifold_edges << " non-manifold edges, "
    << r.non_manifold_vertices << " non-manifold vertices)\n";
  s << "oriented outward:      " << yes(r.oriented()) << " (" << r.inconsistent_edges << " inconsistent edges, "
    << r.inward_components << " inward components";
  if (r.inward_open_components > 0)
    s << "; " << r.inward_open_components << " open component(s) face inward once their loops are closed";
  s << ")\n";
  s << "self-intersections:    ";
  if (r.self_intersections_checked)
    s << r.self_intersecting_pairs << " pairs (exact predicates)\n";
  else
    s << "not checked\n";
  s << "degenerate faces:      " << r.degenerate_faces << "\n";
  s << "vertices/edges/faces:  " << r.vertices << " / " << r.edges << " / " << r.faces << "\n";
  s << "components:            " << r.components << "\n";
  for (std::size_t c = 0; c < r.component_reports.size() && c < 10; ++c) {
    const auto& k = r.component_reports[c];
    s << "  component " << c << ": " << k.faces << " faces, genus " << k.genus << ", euler " << k.euler_characteristic
      << ", " << (k.closed ? "closed" : "open") << ", volume " << k.signed_volume << " mm^3, depth " << k.nesting_depth
      << "\n";
  }
  if (r.component_reports.size() > 10)
    s << "  ... " << r.component_reports.size() - 10 << " more\n";
  s << "area:                  " << r.area << " mm^2\n";
  s << "volume:                " << r.volume << " mm^3\n";
  s << "angles:                " << r.min_angle_deg << " .. " << r.max_angle_deg << " deg\n";
  s << "edge lengths:          " << r.min_edge_length << " .. " << r.max_edge_length << " mm\n";
  if (!r.label_counts.empty()) {
    s << "labels:               ";
    for (const auto& [l, n] : r.label_counts)
      s << " " << l << ":" << n;
    s << "\n";
  }
  for (const auto& p : r.problems)
    s << "problem: " << p << "\n";
  return s.str();
}

} // namespace cgal_vasc::surface

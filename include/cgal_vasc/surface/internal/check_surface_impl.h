/// \file check_surface_impl.h
/// \brief Definition of check_surface<Mesh> (included by src/surface/check_surface.cpp, which
/// instantiates it for the default Surface_mesh; include it to instantiate other mesh types).
#pragma once

#include <cgal_vasc/surface/check_surface.h>

#include <CGAL/boost/graph/helpers.h>
#include <CGAL/boost/graph/properties.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/manifoldness.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/shape_predicates.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numeric>
#include <set>
#include <sstream>

namespace cgal_vasc::surface {
namespace internal {

inline std::string point_text(const std::array<double, 3>& p) {
  std::ostringstream s;
  s.precision(6);
  s << "(" << p[0] << ", " << p[1] << ", " << p[2] << ")";
  return s.str();
}

template <class Mesh>
std::map<int, std::size_t> face_label_counts(const Mesh&) {
  return {};
}
template <class P>
std::map<int, std::size_t> face_label_counts(const CGAL::Surface_mesh<P>& mesh) {
  std::map<int, std::size_t> counts;
  auto pm = mesh.template property_map<typename CGAL::Surface_mesh<P>::Face_index, int>(face_label_property);
  if (!pm.second)
    return counts;
  for (auto f : mesh.faces())
    ++counts[pm.first[f]];
  return counts;
}

} // namespace internal

template <class Mesh>
Surface_report check_surface(const Mesh& mesh, const Check_parameters& parameters) {
  namespace PMP = CGAL::Polygon_mesh_processing;
  using GT = boost::graph_traits<Mesh>;
  using halfedge_descriptor = typename GT::halfedge_descriptor;
  using face_descriptor = typename GT::face_descriptor;
  using vertex_descriptor = typename GT::vertex_descriptor;
  Surface_report r;
  r.vertices = num_vertices(mesh);
  r.edges = num_edges(mesh);
  r.faces = num_faces(mesh);
  const auto vpm = get(CGAL::vertex_point, mesh);
  auto P = [&](vertex_descriptor v) {
    const auto& p = get(vpm, v);
    return std::array<double, 3>{CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z())};
  };
  const auto vim = CGAL::get_initialized_vertex_index_map(mesh);
  const auto him = CGAL::get_initialized_halfedge_index_map(mesh);
  const auto fim = CGAL::get_initialized_face_index_map(mesh);
  const std::size_t max_listed = parameters.max_listed;
  std::size_t listed = 0;

  // Border edges and boundary loops.
  std::vector<char> seen(num_halfedges(mesh), 0);
  std::vector<halfedge_descriptor> loop_start;
  for (halfedge_descriptor h : halfedges(mesh)) {
    if (!is_border(h, mesh))
      continue;
    ++r.border_edges;
    if (seen[get(him, h)])
      continue;
    ++r.boundary_loops;
    loop_start.push_back(h);
    halfedge_descriptor g = h;
    std::size_t guard = 0;
    do {
      seen[get(him, g)] = 1;
      g = next(g, mesh);
    } while (g != h && ++guard <= num_halfedges(mesh));
  }
  listed = 0;
  for (std::size_t l = 0; l < loop_start.size() && listed < max_listed; ++l, ++listed) {
    halfedge_descriptor h = loop_start[l];
    r.problems.push_back("open boundary: border edge from vertex " + std::to_string(get(vim, source(h, mesh))) + " " +
                         internal::point_text(P(source(h, mesh))) + " to vertex " +
                         std::to_string(get(vim, target(h, mesh))) + " " + internal::point_text(P(target(h, mesh))));
  }

  // Non-manifold vertices (several umbrellas of faces share the vertex).
  std::vector<halfedge_descriptor> nm;
  PMP::non_manifold_vertices(mesh, std::back_inserter(nm));
  std::set<std::size_t> nm_vertices;
  for (halfedge_descriptor h : nm)
    nm_vertices.insert(get(vim, target(h, mesh)));
  r.non_manifold_vertices = nm_vertices.size();
  listed = 0;
  for (halfedge_descriptor h : nm) {
    if (listed >= max_listed)
      break;
    const auto v = target(h, mesh);
    if (nm_vertices.count(get(vim, v))) {
      r.problems.push_back("non-manifold vertex " + std::to_string(get(vim, v)) + " at " + internal::point_text(P(v)) +
                           ": its faces form more than one fan");
      nm_vertices.erase(get(vim, v));
      ++listed;
    }
  }

  // Components, per-component counts, area and signed volume.
  std::vector<std::size_t> face_cc(num_faces(mesh), 0);
  auto fccmap = boost::make_iterator_property_map(face_cc.begin(), fim);
  r.components = r.faces == 0 ? 0 : PMP::connected_components(mesh, fccmap);
  std::vector<Component_report> cr(r.components);
  std::vector<std::vector<std::array<std::array<double, 3>, 3>>> tris(r.components);
  std::vector<std::array<double, 6>> bbox(r.components, {1e300, 1e300, 1e300, -1e300, -1e300, -1e300});
  double min_angle = 180.0, max_angle = 0.0;
  double min_edge = std::numeric_limits<double>::infinity(), max_edge = 0.0;
  listed = 0;
  for (face_descriptor f : faces(mesh)) {
    const std::size_t c = face_cc[get(fim, f)];
    halfedge_descriptor h = halfedge(f, mesh);
    std::array<std::array<double, 3>, 3> t{P(source(h, mesh)), P(target(h, mesh)), P(target(next(h, mesh), mesh))};
    if (next(next(next(h, mesh), mesh), mesh) != h) {
      ++r.degenerate_faces;
      if (listed++ < max_listed)
        r.problems.push_back("face " + std::to_string(get(fim, f)) + " is not a triangle");
      continue;
    }
    ++cr[c].faces;
    tris[c].push_back(t);
    for (int q = 0; q < 3; ++q)
      for (int e = 0; e < 3; ++e) {
        bbox[c][e] = std::min(bbox[c][e], t[q][e]);
        bbox[c][3 + e] = std::max(bbox[c][3 + e], t[q][e]);
      }
    const auto& a = t[0];
    const auto& b = t[1];
    const auto& d = t[2];
    const double ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double ad[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
    const double cx = ab[1] * ad[2] - ab[2] * ad[1], cy = ab[2] * ad[0] - ab[0] * ad[2], cz = ab[0] * ad[1] - ab[1] * ad[0];
    const double area = 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
    cr[c].area += area;
    r.area += area;
    // signed volume relative to the first vertex of the component's first triangle
    const auto& o = tris[c].front()[0];
    const double A[3] = {a[0] - o[0], a[1] - o[1], a[2] - o[2]};
    const double B[3] = {b[0] - o[0], b[1] - o[1], b[2] - o[2]};
    const double D[3] = {d[0] - o[0], d[1] - o[1], d[2] - o[2]};
    cr[c].signed_volume += (A[0] * (B[1] * D[2] - B[2] * D[1]) - A[1] * (B[0] * D[2] - B[2] * D[0]) +
                            A[2] * (B[0] * D[1] - B[1] * D[0])) / 6.0;
    for (int q = 0; q < 3; ++q) {
      const auto& p0 = t[q];
      const auto& p1 = t[(q + 1) % 3];
      const auto& p2 = t[(q + 2) % 3];
      const double u[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
      const double w[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
      const double lu = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
      const double lw = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
      min_edge = std::min(min_edge, lu);
      max_edge = std::max(max_edge, lu);
      if (lu > 0 && lw > 0) {
        const double cosv = std::clamp((u[0] * w[0] + u[1] * w[1] + u[2] * w[2]) / (lu * lw), -1.0, 1.0);
        const double ang = std::acos(cosv) * 180.0 / 3.14159265358979323846;
        min_angle = std::min(min_angle, ang);
        max_angle = std::max(max_angle, ang);
      } else {
        min_angle = 0.0;
      }
    }
    if (PMP::is_degenerate_triangle_face(f, mesh)) {
      ++r.degenerate_faces;
      if (listed++ < max_listed)
        r.problems.push_back("degenerate face " + std::to_string(get(fim, f)) + " (collinear or repeated vertices) at " +
                             internal::point_text(a));
    }
  }
  if (r.faces > 0) {
    r.min_angle_deg = min_angle;
    r.max_angle_deg = max_angle;
    r.min_edge_length = min_edge;
    r.max_edge_length = max_edge;
  }
  // Vertices, edges, boundary loops per component.
  {
    std::size_t border_he_count = 0;
    std::vector<std::size_t> border_he(r.components, 0);
    for (halfedge_descriptor h : halfedges(mesh))
      if (is_border(h, mesh)) {
        ++border_he_count;
        border_he[face_cc[get(fim, face(opposite(h, mesh), mesh))]]++;
      }
    std::vector<std::set<std::size_t>> verts(r.components);
    for (face_descriptor f : faces(mesh)) {
      const std::size_t c = face_cc[get(fim, f)];
      for (halfedge_descriptor h : CGAL::halfedges_around_face(halfedge(f, mesh), mesh))
        verts[c].insert(get(vim, target(h, mesh)));
    }
    for (halfedge_descriptor h : loop_start)
      cr[face_cc[get(fim, face(opposite(h, mesh), mesh))]].boundary_loops++;
    for (std::size_t c = 0; c < r.components; ++c) {
      cr[c].vertices = verts[c].size();
      cr[c].edges = (3 * cr[c].faces + border_he[c]) / 2;
      cr[c].closed = border_he[c] == 0;
      cr[c].euler_characteristic = long(cr[c].vertices) - long(cr[c].edges) + long(cr[c].faces);
      cr[c].genus = (2 - cr[c].euler_characteristic - long(cr[c].boundary_loops)) / 2;
    }
    (void)border_he_count;
  }
  // Nesting depth and outward orientation of closed components.
  for (std::size_t c = 0; c < r.components; ++c) {
    if (!cr[c].closed || tris[c].empty())
      continue;
    const auto& t = tris[c].front();
    const std::array<double, 3> q{(t[0][0] + t[1][0] + t[2][0]) / 3, (t[0][1] + t[1][1] + t[2][1]) / 3,
                                  (t[0][2] + t[1][2] + t[2][2]) / 3};
    for (std::size_t d = 0; d < r.components; ++d) {
      if (d == c || !cr[d].closed)
        continue;
      bool in_box = true;
      for (int e = 0; e < 3; ++e)
        in_box = in_box && q[e] >= bbox[d][e] && q[e] <= bbox[d][3 + e];
      if (!in_box)
        continue;
      Indexed_triangles sub;
      sub.points.reserve(tris[d].size() * 3);
      for (const auto& tr : tris[d]) {
        const std::uint32_t base = std::uint32_t(sub.points.size());
        for (int k = 0; k < 3; ++k)
          sub.points.push_back(tr[k]);
        sub.triangles.push_back({base, base + 1, base + 2});
      }
      if (std::abs(winding_number(sub, q)) > 0.5)
        ++cr[c].nesting_depth;
    }
    cr[c].outward = (cr[c].signed_volume > 0) == (cr[c].nesting_depth % 2 == 0);
  }
  listed = 0;
  for (std::size_t c = 0; c < r.components; ++c) {
    if (cr[c].closed)
      r.volume += cr[c].signed_volume;
    if (cr[c].closed && !cr[c].outward) {
      ++r.inward_components;
      if (listed++ < max_listed)
        r.problems.push_back("component " + std::to_string(c) + " (" + std::to_string(cr[c].faces) +
                             " faces, near " + internal::point_text(tris[c].front()[0]) +
                             ") is oriented inward: signed volume " + std::to_string(cr[c].signed_volume) +
                             " mm^3 at nesting depth " + std::to_string(cr[c].nesting_depth));
    }
  }
  std::stable_sort(cr.begin(), cr.end(), [](const Component_report& a, const Component_report& b) { return a.faces > b.faces; });
  r.component_reports = std::move(cr);

  // Self-intersections with exact predicates (CGAL PMP self_intersections; Epick predicates are exact).
  if (parameters.self_intersections && r.faces > 0 && r.degenerate_faces == 0) {
    std::vector<std::pair<face_descriptor, face_descriptor>> pairs;
    PMP::self_intersections(faces(mesh), mesh, std::back_inserter(pairs));
    r.self_intersections_checked = true;
    r.self_intersecting_pairs = pairs.size();
    for (std::size_t s = 0; s < pairs.size() && s < max_listed; ++s) {
      const auto f = pairs[s].first;
      r.problems.push_back("self-intersection: faces " + std::to_string(get(fim, pairs[s].first)) + " and " +
                           std::to_string(get(fim, pairs[s].second)) + " near " +
                           internal::point_text(P(target(halfedge(f, mesh), mesh))));
    }
  } else if (parameters.self_intersections && r.degenerate_faces > 0) {
    r.problems.push_back("self-intersections not checked: the surface has degenerate faces");
  }
  r.label_counts = internal::face_label_counts(mesh);
  return r;
}

} // namespace cgal_vasc::surface

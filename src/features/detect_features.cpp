// Feature detection (paper section 4): ridges, corners, discrete lines and discrete patches.
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/features/features.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>

namespace cgal_vasc::features {

namespace {

using V = Surface_mesh::Vertex_index;
using H = Surface_mesh::Halfedge_index;
using E = Surface_mesh::Edge_index;
using F = Surface_mesh::Face_index;

constexpr double pi = 3.14159265358979323846;

void check_angle(double degrees, const char* name) {
  if (!std::isfinite(degrees) || degrees < 0.0 || degrees > 180.0)
    throw Invalid_input(std::string("detect_features: ") + name + " = " + std::to_string(degrees) +
                        " degrees is not in [0, 180]");
}

} // namespace

std::size_t Feature_set::ridge_count() const {
  return std::size_t(std::count(ridge_edge.begin(), ridge_edge.end(), char(1)));
}
std::size_t Feature_set::corner_count() const {
  return std::size_t(std::count(corner_vertex.begin(), corner_vertex.end(), char(1)));
}

Feature_set detect_features(const Labelled_surface<Surface_mesh>& surface, const Feature_parameters& parameters) {
  const Surface_mesh& m = surface.mesh;
  check_angle(parameters.ridge_angle_deg, "ridge_angle_deg");
  check_angle(parameters.corner_angle_deg, "corner_angle_deg");
  if (m.has_garbage())
    throw Invalid_input("detect_features: the mesh has removed elements (call collect_garbage() first)");
  if (m.number_of_faces() == 0)
    throw Invalid_input("detect_features: the surface has no face");
  for (F f : m.faces())
    if (m.degree(f) != 3)
      throw Invalid_input("detect_features: face " + std::to_string(std::size_t(f)) + " has " +
                          std::to_string(m.degree(f)) + " vertices (a triangle mesh is required)");
  for (V v : m.vertices()) {
    const Point_3& p = m.point(v);
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z()))
      throw Invalid_input("detect_features: vertex " + std::to_string(std::size_t(v)) + " has a non-finite coordinate");
  }

  Feature_set out;
  const std::size_t ne = m.number_of_edges(), nv = m.number_of_vertices(), nf = m.number_of_faces();
  out.ridge_edge.assign(ne, 0);
  out.corner_vertex.assign(nv, 0);
  out.face_patch.assign(nf, -1);
  out.edge_line.assign(ne, -1);
  Feature_statistics& st = out.statistics;

  // Labels (wall_label when the property is missing).
  std::vector<int> label(nf, wall_label);
  {
    auto found = m.property_map<F, int>(face_label_property);
    if (found.second)
      for (F f : m.faces())
        label[std::size_t(f)] = found.first[f];
  }

  // Unit face normals (zero vector for a degenerate face).
  std::vector<Vector_3> normal(nf, Vector_3(0, 0, 0));
  std::vector<char> degenerate(nf, 0);
  for (F f : m.faces()) {
    const H h = m.halfedge(f);
    const Point_3& a = m.point(m.source(h));
    const Point_3& b = m.point(m.target(h));
    const Point_3& c = m.point(m.target(m.next(h)));
    const Vector_3 n = CGAL::cross_product(b - a, c - a);
    const double len = std::sqrt(n.squared_length());
    if (len > 0.0 && std::isfinite(len))
      normal[std::size_t(f)] = n / len;
    else {
      degenerate[std::size_t(f)] = 1;
      ++st.degenerate_faces;
    }
  }

  // 1. Ridges.
  const double cos_ridge = std::cos(parameters.ridge_angle_deg * pi / 180.0);
  for (E e : m.edges()) {
    const H h = m.halfedge(e);
    char& ridge = out.ridge_edge[std::size_t(e)];
    if (m.is_border(e)) {
      ridge = 1;
      ++st.ridges_border;
      continue;
    }
    const std::size_t f0 = std::size_t(m.face(h)), f1 = std::size_t(m.face(m.opposite(h)));
    if (parameters.label_boundaries_are_ridges && label[f0] != label[f1]) {
      ridge = 1;
      ++st.ridges_label;
      continue;
    }
    if (degenerate[f0] || degenerate[f1])
      continue;
    // ridge_angle_deg = 180 never makes an angle ridge (even a fold of exactly 180 degrees).
    if (parameters.ridge_angle_deg < 180.0 && normal[f0] * normal[f1] < cos_ridge) {
      ridge = 1;
      ++st.ridges_angle;
    }
  }

  // 2. Corners.
  const double cos_corner = std::cos((180.0 - parameters.corner_angle_deg) * pi / 180.0);
  std::vector<int> ridge_degree(nv, 0);
  for (V v : m.vertices()) {
    if (m.halfedge(v) == Surface_mesh::null_halfedge())
      continue; // isolated vertex: on no edge
    int count = 0;
    V other[2];
    for (H h : CGAL::halfedges_around_target(m.halfedge(v), m)) {
      if (!out.ridge_edge[std::size_t(m.edge(h))])
        continue;
      if (count < 2)
        other[count] = m.source(h);
      ++count;
    }
    ridge_degree[std::size_t(v)] = count;
    char& corner = out.corner_vertex[std::size_t(v)];
    if (count == 1) {
      corner = 1;
      ++st.corners_end;
    } else if (count > 2) {
      corner = 1;
      ++st.corners_junction;
    } else if (count == 2) {
      // Angle between the two edge directions from v: 180 degrees = straight on.
      const Vector_3 d0 = m.point(other[0]) - m.point(v), d1 = m.point(other[1]) - m.point(v);
      const double l = std::sqrt(d0.squared_length() * d1.squared_length());
      if (l > 0.0) {
        const double c = (d0 * d1) / l; // cos of the angle between the edges
        // angle < 180 - corner_angle  <=>  cos(angle) > cos(180 - corner_angle)
        if (parameters.corner_angle_deg < 180.0 && c > cos_corner) {
          corner = 1;
          ++st.corners_turn;
        }
      }
    }
  }

  // 3. Patches: faces connected across non-ridge edges.
  {
    std::vector<F> stack;
    int next_patch = 0;
    for (F seed : m.faces()) {
      if (out.face_patch[std::size_t(seed)] >= 0)
        continue;
      const int id = next_patch++;
      std::map<int, std::size_t> label_count;
      out.face_patch[std::size_t(seed)] = id;
      stack.assign(1, seed);
      while (!stack.empty()) {
        const F f = stack.back();
        stack.pop_back();
        ++label_count[label[std::size_t(f)]];
        for (H h : CGAL::halfedges_around_face(m.halfedge(f), m)) {
          if (out.ridge_edge[std::size_t(m.edge(h))])
            continue;
          const F g = m.face(m.opposite(h));
          if (g == Surface_mesh::null_face() || out.face_patch[std::size_t(g)] >= 0)
            continue;
          out.face_patch[std::size_t(g)] = id;
          stack.push_back(g);
        }
      }
      // The label of the patch: the only one when label boundaries are ridges, else the most frequent.
      int best = label[std::size_t(seed)];
      std::size_t best_count = 0;
      for (const auto& [l, c] : label_count)
        if (c > best_count) {
          best = l;
          best_count = c;
        }
      out.patch_label.push_back(best);
    }
    out.patch_count = std::size_t(next_patch);
  }

  // 4. Lines: chains of ridge edges between corners, then corner-free loops.
  auto patch_of = [&](H h) -> int {
    const F f = m.face(h);
    return f == Surface_mesh::null_face() ? -1 : out.face_patch[std::size_t(f)];
  };
  auto next_ridge = [&](V v, E from) -> H { // the other ridge halfedge leaving v (v has ridge degree 2)
    for (H h : CGAL::halfedges_around_source(v, m)) {
      const E e = m.edge(h);
      if (e != from && out.ridge_edge[std::size_t(e)])
        return h;
    }
    return Surface_mesh::null_halfedge();
  };
  auto trace = [&](H start, bool stop_at_corners) {
    Feature_line line;
    const int id = int(out.lines.size());
    line.vertices.push_back(m.source(start));
    line.left_patch = patch_of(start);
    line.right_patch = patch_of(m.opposite(start));
    H h = start;
    for (;;) {
      const E e = m.edge(h);
      out.edge_line[std::size_t(e)] = id;
      const V t = m.target(h);
      if (stop_at_corners && out.corner_vertex[std::size_t(t)]) {
        line.vertices.push_back(t);
        break;
      }
      if (!stop_at_corners && t == m.source(start)) {
        line.closed = true;
        break;
      }
      line.vertices.push_back(t);
      const H n = next_ridge(t, e);
      CGAL_assertion(n != Surface_mesh::null_halfedge());
      if (n == Surface_mesh::null_halfedge() || out.edge_line[std::size_t(m.edge(n))] >= 0) {
        // Cannot happen for a non-corner vertex of ridge degree 2; kept as a guard.
        throw Algorithm_failure("detect_features: inconsistent ridge chain at vertex " + std::to_string(std::size_t(t)));
      }
      h = n;
    }
    if (line.closed)
      ++st.closed_lines;
    if (line.left_patch == line.right_patch)
      ++st.embedded_lines;
    out.lines.push_back(std::move(line));
  };
  for (V v : m.vertices()) {
    if (!out.corner_vertex[std::size_t(v)] || ridge_degree[std::size_t(v)] == 0)
      continue;
    for (H h : CGAL::halfedges_around_source(v, m))
      if (out.ridge_edge[std::size_t(m.edge(h))] && out.edge_line[std::size_t(m.edge(h))] < 0)
        trace(h, true);
  }
  for (E e : m.edges())
    if (out.ridge_edge[std::size_t(e)] && out.edge_line[std::size_t(e)] < 0) {
      // Every vertex of this chain has ridge degree 2 and no corner: a loop. Start on the side
      // that has a face (the border halfedge of an open loop has none).
      H h = m.halfedge(e);
      if (m.is_border(h))
        h = m.opposite(h);
      trace(h, false);
    }
  return out;
}

} // namespace cgal_vasc::features

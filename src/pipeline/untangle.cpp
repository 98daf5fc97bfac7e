#include <cgal_vasc/pipeline/untangle.h>

#include <cgal_vasc/core/exceptions.h>

#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/shape_predicates.h>

#include <vector>

namespace cgal_vasc::pipeline {

namespace PMP = CGAL::Polygon_mesh_processing;
using F = Surface_mesh::Face_index;
using V = Surface_mesh::Vertex_index;

namespace {
// Faces that intersect another face, or are degenerate.
std::vector<F> bad_faces(const Surface_mesh& m, std::size_t* pairs_out, std::size_t* degenerate_out) {
  std::vector<F> bad;
  std::size_t degenerate = 0;
  for (F f : m.faces())
    if (PMP::is_degenerate_triangle_face(f, m)) {
      bad.push_back(f);
      ++degenerate;
    }
  std::vector<std::pair<F, F>> pairs;
  if (degenerate == 0) // PMP::self_intersections requires non-degenerate faces
    PMP::self_intersections(m.faces(), m, std::back_inserter(pairs));
  for (const auto& [a, b] : pairs) {
    bad.push_back(a);
    bad.push_back(b);
  }
  if (pairs_out)
    *pairs_out = pairs.size();
  if (degenerate_out)
    *degenerate_out = degenerate;
  return bad;
}
} // namespace

Untangle_statistics untangle_toward(Surface_mesh& mesh, const Surface_mesh& reference, const Untangle_parameters& p) {
  if (mesh.number_of_vertices() != reference.number_of_vertices() ||
      mesh.num_vertices() != reference.num_vertices())
    throw Invalid_input("untangle_toward: the mesh and its reference do not have the same vertices");
  Untangle_statistics st;
  std::vector<char> moved(mesh.num_vertices(), 0), mark(mesh.num_vertices(), 0);
  std::vector<F> bad = bad_faces(mesh, &st.initial_pairs, &st.degenerate_faces);
  for (int round = 0; !bad.empty(); ++round) {
    // The offending vertices and `rings` rings around them.
    const int rings = p.initial_rings + round / 4;
    std::vector<V> region;
    for (F f : bad)
      for (V v : CGAL::vertices_around_face(mesh.halfedge(f), mesh))
        if (!mark[v.idx()]) {
          mark[v.idx()] = 1;
          region.push_back(v);
        }
    std::size_t begin = 0;
    for (int r = 0; r < rings; ++r) {
      const std::size_t end = region.size();
      for (std::size_t i = begin; i < end; ++i)
        for (V w : CGAL::vertices_around_target(mesh.halfedge(region[i]), mesh))
          if (!mark[w.idx()]) {
            mark[w.idx()] = 1;
            region.push_back(w);
          }
      begin = end;
    }
    const bool last = round >= p.max_rounds;
    for (V v : region) {
      mark[v.idx()] = 0;
      const Point_3& ref = reference.point(v);
      const Point_3& cur = mesh.point(v);
      mesh.point(v) = last ? ref : CGAL::midpoint(ref, cur);
      if (!moved[v.idx()]) {
        moved[v.idx()] = 1;
        ++st.moved_vertices;
      }
    }
    st.rounds = round + 1;
    if (last) {
      if (st.reverted_region) { // the region at the reference is still bad: give the whole reference back
        for (V v : mesh.vertices())
          mesh.point(v) = reference.point(v);
        bad = bad_faces(mesh, nullptr, nullptr);
        break;
      }
      st.reverted_region = true;
    }
    bad = bad_faces(mesh, nullptr, nullptr);
  }
  st.clean = bad.empty();
  return st;
}

} // namespace cgal_vasc::pipeline

/// \file untangle_impl.h
/// \brief Template body of smooth::untangle_toward() (included by src/smooth/untangle.cpp and by a
/// translation unit that instantiates it for another mesh type).
#pragma once

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/smooth/untangle.h>

#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/shape_predicates.h>
#include <CGAL/boost/graph/helpers.h>
#include <CGAL/boost/graph/iterator.h>

#include <algorithm>
#include <cstdint>
#include <unordered_set>
#include <utility>
#include <vector>

namespace cgal_vasc::smooth {

namespace internal {

template <class Mesh>
class Defect_finder {
public:
  using F = typename boost::graph_traits<Mesh>::face_descriptor;

  explicit Defect_finder(const Mesh& mesh) : m_fim(CGAL::get_initialized_face_index_map(mesh)) {}

  /// Faces of the defects of `mesh`; with `record`, these become the known (input) defects.
  std::vector<F> find(const Mesh& mesh, std::size_t* pairs_out, std::size_t* degenerate_out, bool record) {
    namespace PMP = CGAL::Polygon_mesh_processing;
    std::vector<F> bad, regular;
    std::size_t degenerate = 0, pair_count = 0;
    for (F f : faces(mesh)) {
      if (PMP::is_degenerate_triangle_face(f, mesh)) {
        const auto i = index(f);
        if (record)
          m_degenerate.insert(i);
        else if (m_degenerate.count(i) == 0) {
          bad.push_back(f);
          ++degenerate;
        }
      } else
        regular.push_back(f); // PMP::self_intersections requires non-degenerate faces
    }
    std::vector<std::pair<F, F>> pairs;
    PMP::self_intersections(regular, mesh, std::back_inserter(pairs));
    for (const auto& [a, b] : pairs) {
      const std::uint64_t key = pair_key(index(a), index(b));
      if (record)
        m_pairs.insert(key);
      else if (m_pairs.count(key) == 0) {
        bad.push_back(a);
        bad.push_back(b);
        ++pair_count;
      }
    }
    if (record) {
      pair_count = m_pairs.size();
      degenerate = m_degenerate.size();
    }
    if (pairs_out)
      *pairs_out = pair_count;
    if (degenerate_out)
      *degenerate_out = degenerate;
    return bad;
  }

private:
  std::uint32_t index(F f) const { return static_cast<std::uint32_t>(get(m_fim, f)); }
  static std::uint64_t pair_key(std::uint32_t a, std::uint32_t b) {
    if (a > b)
      std::swap(a, b);
    return (std::uint64_t(a) << 32) | b;
  }
  typename CGAL::GetInitializedFaceIndexMap<Mesh>::const_type m_fim;
  std::unordered_set<std::uint64_t> m_pairs;
  std::unordered_set<std::uint32_t> m_degenerate;
};

} // namespace internal

template <class Mesh>
std::vector<Point_3> vertex_positions(const Mesh& mesh) {
  auto vim = CGAL::get_initialized_vertex_index_map(mesh);
  auto vpm = get(CGAL::vertex_point, mesh);
  std::vector<Point_3> out(num_vertices(mesh));
  for (auto v : vertices(mesh)) {
    const auto& p = get(vpm, v);
    out.at(get(vim, v)) = Point_3(CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z()));
  }
  return out;
}

template <class Mesh>
Untangle_statistics untangle_toward(Mesh& mesh, const std::vector<Point_3>& reference, const Untangle_parameters& p) {
  using V = typename boost::graph_traits<Mesh>::vertex_descriptor;
  using F = typename boost::graph_traits<Mesh>::face_descriptor;
  if (reference.size() != num_vertices(mesh))
    throw Invalid_input("untangle_toward: the reference has " + std::to_string(reference.size()) +
                        " points for " + std::to_string(num_vertices(mesh)) + " vertices");
  if (p.max_rounds < 0 || p.initial_rings < 0)
    throw Invalid_input("untangle_toward: max_rounds and initial_rings must be >= 0");
  Stopwatch clock;
  Untangle_statistics st;
  auto vim = CGAL::get_initialized_vertex_index_map(mesh);
  auto vpm = get(CGAL::vertex_point, mesh);
  using Point = typename boost::property_traits<decltype(vpm)>::value_type;
  const auto to_point = [](const Point_3& q) { return Point(q.x(), q.y(), q.z()); };
  const auto ref_of = [&](V v) -> const Point_3& { return reference[get(vim, v)]; };

  internal::Defect_finder<Mesh> finder(mesh);
  std::vector<Point> moved_positions;
  { // the reference's own defects are known, not the guard's to remove
    moved_positions.reserve(num_vertices(mesh));
    for (V v : vertices(mesh))
      moved_positions.push_back(get(vpm, v));
    for (V v : vertices(mesh))
      put(vpm, v, to_point(ref_of(v)));
    (void)finder.find(mesh, &st.input_pairs, &st.input_degenerate, true);
    std::size_t k = 0;
    for (V v : vertices(mesh))
      put(vpm, v, moved_positions[k++]);
  }
  std::vector<F> bad = finder.find(mesh, &st.new_pairs, &st.new_degenerate, false);
  std::vector<char> moved(num_vertices(mesh), 0), mark(num_vertices(mesh), 0);
  for (int round = 0; !bad.empty(); ++round) {
    // The vertices of the offending faces and `rings` rings around them.
    const int rings = p.initial_rings + round / 4;
    std::vector<V> region;
    for (F f : bad)
      for (V v : CGAL::vertices_around_face(halfedge(f, mesh), mesh))
        if (!mark[get(vim, v)]) {
          mark[get(vim, v)] = 1;
          region.push_back(v);
        }
    std::size_t begin = 0;
    for (int r = 0; r < rings; ++r) {
      const std::size_t end = region.size();
      for (std::size_t i = begin; i < end; ++i)
        for (V w : CGAL::vertices_around_target(halfedge(region[i], mesh), mesh))
          if (!mark[get(vim, w)]) {
            mark[get(vim, w)] = 1;
            region.push_back(w);
          }
      begin = end;
    }
    const bool last = round >= p.max_rounds;
    for (V v : region) {
      mark[get(vim, v)] = 0;
      const Point_3& ref = ref_of(v);
      const auto& cur = get(vpm, v);
      put(vpm, v,
          last ? to_point(ref)
               : Point(0.5 * (ref.x() + CGAL::to_double(cur.x())), 0.5 * (ref.y() + CGAL::to_double(cur.y())),
                       0.5 * (ref.z() + CGAL::to_double(cur.z()))));
      if (!moved[get(vim, v)]) {
        moved[get(vim, v)] = 1;
        ++st.moved_vertices;
      }
    }
    st.rounds = round + 1;
    if (last) {
      if (st.reverted_region) { // the region at the reference is still bad: give the whole reference back
        for (V v : vertices(mesh))
          put(vpm, v, to_point(ref_of(v)));
        st.reverted_all = true;
        break; // the reference has no new defect by definition
      }
      st.reverted_region = true;
    }
    bad = finder.find(mesh, nullptr, nullptr, false);
  }
  st.seconds = clock.seconds();
  return st;
}

} // namespace cgal_vasc::smooth

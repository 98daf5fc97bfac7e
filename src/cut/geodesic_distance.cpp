// Geodesic distance by CGAL's heat method, one factorisation per connected component.
#include <cgal_vasc/cut/geodesic_distance.h>

#include <cgal_vasc/core/exceptions.h>

#include <CGAL/Eigen_solver_traits.h>
#include <CGAL/Eigen_sparse_matrix.h>
#include <CGAL/Heat_method_3/Surface_mesh_geodesic_distances_3.h>

#include <limits>
#include <queue>
#include <string>

namespace cgal_vasc::cut {

using V = Surface_mesh::Vertex_index;
using F = Surface_mesh::Face_index;

namespace {
using Eigen_matrix = CGAL::Eigen_sparse_matrix<double>;

/// CGAL::Eigen_sparse_matrix<double> whose default constructor initialises every member. CGAL 5.5's
/// default constructor leaves m_is_symmetric indeterminate, and the heat method default-constructs
/// its member matrices, then swap()s them with built ones: swap copies the indeterminate bool (an
/// invalid bool load, UBSan; doc/robustness.md). Here the default is an empty 0x0 matrix built from
/// an empty Eigen matrix (not symmetric, nothing pending): it behaves as CGAL's default (a 0x0
/// matrix with no triplets) for every operation. Every other constructor is CGAL's.
struct Initialised_matrix : Eigen_matrix {
  using Eigen_matrix::Eigen_matrix;
  Initialised_matrix() : Eigen_matrix(Eigen_matrix::EigenType()) {}
  Initialised_matrix(const Eigen_matrix& m) : Eigen_matrix(m) {} // results of CGAL's operator* and +
};

/// The heat method's default solver (CGAL's: SimplicialLDLT on Eigen_sparse_matrix<double>), with the
/// initialised matrix type.
struct Heat_solver : CGAL::Eigen_solver_traits<Eigen::SimplicialLDLT<Eigen_matrix::EigenType>> {
  using Matrix = Initialised_matrix;
};

using Heat_idt = CGAL::Heat_method_3::Surface_mesh_geodesic_distances_3<
    Surface_mesh, CGAL::Heat_method_3::Intrinsic_Delaunay, CGAL::Default, Heat_solver>;
using Heat_direct = CGAL::Heat_method_3::Surface_mesh_geodesic_distances_3<Surface_mesh, CGAL::Heat_method_3::Direct,
                                                                           CGAL::Default, Heat_solver>;
} // namespace

/// One connected component copied into its own mesh, with its heat method solver.
struct Geodesic_solver::Component {
  Surface_mesh mesh;
  std::vector<V> to_local;  // parent vertex index -> local vertex (null if not in the component)
  std::vector<V> to_parent; // local vertex index -> parent vertex
  std::unique_ptr<Heat_idt> idt;
  std::unique_ptr<Heat_direct> direct;
};

Geodesic_solver::Geodesic_solver(const Surface_mesh& mesh, const Geodesic_params& params)
    : m_mesh(mesh), m_params(params) {
  if (mesh.has_garbage())
    throw Invalid_input("geodesic distance: the surface has removed elements not collected (call collect_garbage)");
  for (F f : mesh.faces())
    if (mesh.degree(f) != 3)
      throw Invalid_input("geodesic distance: face " + std::to_string(std::size_t(f)) + " is not a triangle");
  m_component.assign(mesh.num_vertices(), -1);
  int next = 0;
  for (V v : mesh.vertices()) {
    if (m_component[v] >= 0)
      continue;
    std::queue<V> q;
    q.push(v);
    m_component[v] = next;
    while (!q.empty()) {
      V u = q.front();
      q.pop();
      if (mesh.is_isolated(u))
        continue;
      for (V w : mesh.vertices_around_target(mesh.halfedge(u)))
        if (m_component[w] < 0) {
          m_component[w] = next;
          q.push(w);
        }
    }
    ++next;
  }
}

Geodesic_solver::~Geodesic_solver() = default;

std::vector<double> Geodesic_solver::distances(const std::vector<V>& sources) {
  if (sources.empty())
    throw Invalid_input("geodesic distance: no source vertex");
  std::map<int, std::vector<V>> by_component;
  for (V s : sources) {
    if (!s.is_valid() || std::size_t(s) >= m_mesh.num_vertices() || m_mesh.is_removed(s))
      throw Invalid_input("geodesic distance: source vertex " + std::to_string(std::size_t(s)) + " is not a vertex of the surface");
    by_component[m_component[s]].push_back(s);
  }
  std::vector<double> result(m_mesh.num_vertices(), std::numeric_limits<double>::infinity());
  for (auto& [c, srcs] : by_component) {
    auto& comp = m_solvers[c];
    if (!comp) {
      comp = std::make_unique<Component>();
      comp->to_local.assign(m_mesh.num_vertices(), V());
      for (V v : m_mesh.vertices())
        if (m_component[v] == c) {
          comp->to_local[v] = comp->mesh.add_vertex(m_mesh.point(v));
          comp->to_parent.push_back(v);
        }
      for (F f : m_mesh.faces()) {
        auto h = m_mesh.halfedge(f);
        V a = m_mesh.target(h);
        if (m_component[a] != c)
          continue;
        V b = m_mesh.target(m_mesh.next(h)), d = m_mesh.target(m_mesh.next(m_mesh.next(h)));
        if (comp->mesh.add_face(comp->to_local[a], comp->to_local[b], comp->to_local[d]) == Surface_mesh::null_face())
          throw Algorithm_failure("geodesic distance: could not copy face " + std::to_string(std::size_t(f)) +
                                  " (non-manifold surface)");
      }
      if (comp->mesh.number_of_faces() > 0) {
        if (m_params.variant == Heat_variant::intrinsic_delaunay)
          comp->idt = std::make_unique<Heat_idt>(comp->mesh);
        else
          comp->direct = std::make_unique<Heat_direct>(comp->mesh);
      }
    }
    if (comp->mesh.number_of_faces() == 0) { // an isolated vertex: only the sources themselves
      for (V s : srcs)
        result[s] = 0.0;
      continue;
    }
    auto dist = comp->mesh.add_property_map<V, double>("v:cut_geodesic", 0.0).first;
    if (comp->idt) {
      comp->idt->clear_sources();
      for (V s : srcs)
        comp->idt->add_source(comp->to_local[s]);
      comp->idt->estimate_geodesic_distances(dist);
    } else {
      comp->direct->clear_sources();
      for (V s : srcs)
        comp->direct->add_source(comp->to_local[s]);
      comp->direct->estimate_geodesic_distances(dist);
    }
    for (V lv : comp->mesh.vertices()) {
      const double d = dist[lv];
      if (!std::isfinite(d))
        throw Algorithm_failure("geodesic distance: the heat method returned a non-finite value (degenerate triangles?)");
      result[comp->to_parent[std::size_t(lv)]] = std::max(0.0, d);
    }
    for (V s : srcs)
      result[s] = 0.0;
  }
  return result;
}

std::vector<double> geodesic_distance(const Surface_mesh& mesh, const std::vector<V>& sources,
                                      const Geodesic_params& params) {
  Geodesic_solver solver(mesh, params);
  return solver.distances(sources);
}

V nearest_vertex(const Surface_mesh& mesh, const Point_3& p) {
  V best;
  double best_d = std::numeric_limits<double>::infinity();
  for (V v : mesh.vertices()) {
    const double d = CGAL::squared_distance(mesh.point(v), p);
    if (d < best_d) {
      best_d = d;
      best = v;
    }
  }
  if (!best.is_valid())
    throw Invalid_input("nearest vertex: the surface has no vertex");
  return best;
}

std::vector<double> to_point_field(const std::vector<double>& distances) {
  std::vector<double> out(distances);
  for (double& d : out)
    if (!std::isfinite(d))
      d = -1.0;
  return out;
}

} // namespace cgal_vasc::cut

/// \file geodesic_distance.h
/// \brief Geodesic distance on a triangle surface from one or more source vertices (paper 3.4),
/// by CGAL's heat method (Crane, Weischedel, Wardetzky 2013) on the intrinsic Delaunay
/// triangulation of the surface by default.
///
/// Why the heat method, and why the intrinsic Delaunay variant: the heat method costs one sparse
/// Cholesky factorisation per surface, then two back-substitutions per source set, which suits the
/// cutting stage (auto-ends solves once per vessel end). Fast marching would be O(n log n) per
/// source set but its error grows on obtuse triangles unless they are unfolded. The "direct"
/// variant of the heat method uses the cotangent Laplacian of the input triangles, which is not a
/// valid (non-negative weight) operator on the obtuse slivers that marching-tetrahedra surfaces are
/// made of; the intrinsic Delaunay variant (Fisher et al. 2006) flips edges intrinsically first and
/// is markedly more accurate on such meshes at a small extra cost (`vasc bench cut` prints both
/// errors against the exact geodesic on a cylinder).
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <map>
#include <memory>
#include <vector>

namespace cgal_vasc::cut {

/// \brief Which Laplacian the heat method uses.
enum class Heat_variant {
  intrinsic_delaunay, ///< cotangent Laplacian of the intrinsic Delaunay triangulation (default)
  direct              ///< cotangent Laplacian of the input triangles
};

/// \brief Parameters of the geodesic distance.
struct Geodesic_params {
  /// Laplacian used by the heat method; default intrinsic Delaunay (see file comment).
  Heat_variant variant = Heat_variant::intrinsic_delaunay;
};

/// \brief A geodesic distance solver bound to one surface: the factorisation is computed once per
/// connected component (lazily, for the components that hold sources) and reused for every query.
/// Vertices of a component that holds no source get +infinity.
/// \pre the mesh must not change while the solver is alive.
class Geodesic_solver {
public:
  /// \throw Invalid_input if the mesh has garbage (call collect_garbage) or a non-triangle face.
  explicit Geodesic_solver(const Surface_mesh& mesh, const Geodesic_params& params = {});
  ~Geodesic_solver();
  Geodesic_solver(const Geodesic_solver&) = delete;
  Geodesic_solver& operator=(const Geodesic_solver&) = delete;

  /// \brief Distance (mm) of every vertex, in vertex index order, from the nearest source.
  /// \throw Invalid_input if `sources` is empty or holds an invalid vertex.
  std::vector<double> distances(const std::vector<Surface_mesh::Vertex_index>& sources);

  /// \brief Connected component (by edges) of each vertex, in vertex index order.
  const std::vector<int>& components() const { return m_component; }

private:
  struct Component;
  const Surface_mesh& m_mesh;
  Geodesic_params m_params;
  std::vector<int> m_component;
  std::map<int, std::unique_ptr<Component>> m_solvers;
};

/// \brief Distance (mm) of every vertex from the source vertices (one-shot).
std::vector<double> geodesic_distance(const Surface_mesh& mesh,
                                      const std::vector<Surface_mesh::Vertex_index>& sources,
                                      const Geodesic_params& params = {});

/// \brief The vertex of `mesh` nearest to `p` (Euclidean). \throw Invalid_input on an empty mesh.
Surface_mesh::Vertex_index nearest_vertex(const Surface_mesh& mesh, const Point_3& p);

/// \brief A field writable as .vtp point data (io::Surface_write_options::point_fields): the
/// same values with +infinity (unreachable vertex) replaced by -1.
std::vector<double> to_point_field(const std::vector<double>& distances);

} // namespace cgal_vasc::cut

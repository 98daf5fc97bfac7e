/// \file smooth_surface.h
/// \brief Non-shrinking lambda|mu smoothing of a triangle surface with the sphere-neighbour term
/// (Cebral & Loehner 2001, section 3.2, eqs. 5-8; Taubin 1995), and plain Laplacian smoothing.
///
/// One iteration is a shrinking step x' = x + lambda dx (eq. 5) followed by an un-shrinking step
/// x'' = x' + mu dx' (eq. 8), dx_i = sum_j w_ij (x_j - x_i) over the points connected to i (eq. 6),
/// w_ij = phi_ij / sum_k phi_ik (eq. 7), phi_ij = 1/|x_i - x_j| (or 1: uniform weights). Both steps
/// are Jacobi updates (all vertices move from the same old positions).
///
/// The sphere-neighbour term (section 3.2, "points contained in a sphere of radius equal to the
/// maximum edge connected to i"): our interpretation, documented in doc/smooth.md, is a
/// *repulsion*: points of another part of the surface (not within `sphere_exclude_rings` rings of i)
/// closer to i than the longest edge r_i at i push i away with the force
///   R_i = sum_j v_ij (r_i - d_ij) (x_i - x_j) / d_ij,  v_ij = phi_ij / sum_k phi_ik (over those j),
/// which is zero at the sphere and grows as the walls approach; it is added with the magnitude of
/// the step coefficient (|lambda| s_lambda R_i, |mu| s_mu R_i), so it pushes apart in both steps,
/// whereas a term inside dx would attract in the lambda step. The literal reading (extra points
/// averaged into dx, i.e. attraction) is available as Sphere_term::attraction for comparison.
/// The search uses a uniform grid and Verlet lists (radius r_i + skin) with a fast set of the few
/// vertices that moved more than a quarter of the skin (searched per step), which keeps it exact
/// (doc/smooth.md); the active neighbours are summed in index order, so the result does not depend
/// on the search (Sphere_search::brute_force gives the same bits).
///
/// Constraints (vertex_constraints.h): border, junction and (with Rim_motion::fixed) rim vertices
/// do not move; rim vertices with Rim_motion::slide are smoothed along the rim polyline only (a 1-D
/// lambda|mu on the rim curve) and stay in the cap plane; cap-interior vertices move within their
/// cap's plane.
#pragma once

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/smooth/untangle.h>
#include <cgal_vasc/smooth/vertex_constraints.h>

#include <CGAL/boost/graph/helpers.h>
#include <CGAL/boost/graph/iterator.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace cgal_vasc::smooth {

/// \brief Taubin lambda|mu (section 3.2, eqs. 5-8) or plain Laplacian (eq. 5 only, for comparison).
enum class Smoothing_scheme : std::uint8_t { taubin, laplacian };
/// \brief phi_ij of eq. 7: 1/|x_i - x_j| (the paper's) or 1 (uniform, Taubin 1995's umbrella).
enum class Edge_weights : std::uint8_t { inverse_distance, uniform };
/// \brief The sphere-neighbour term of section 3.2 (see the file comment).
enum class Sphere_term : std::uint8_t { repulsion, attraction, off };
/// \brief How the sphere-neighbour candidates are found: a uniform grid with Verlet lists (exact,
/// doc/smooth.md) or all pairs (O(n^2) per step: the reference the tests compare the grid with).
enum class Sphere_search : std::uint8_t { grid, brute_force };
/// \brief What rim vertices (where two labels meet) do.
enum class Rim_motion : std::uint8_t { fixed, slide };

/// \brief Parameters of smooth_surface(). Lengths are in the mesh's units (mm) unless named `_rel`.
struct Smoothing_parameters {
  Smoothing_scheme scheme = Smoothing_scheme::taubin; ///< section 3.2 (non-shrinking)
  Edge_weights weights = Edge_weights::inverse_distance; ///< eq. 7, phi = 1/|x_i - x_j|
  /// Shrinking step factor, eq. 5 (dimensionless). Taubin 1995, pass-band k_PB = 0.1.
  double lambda = 0.6307;
  /// Un-shrinking step factor, eq. 8 (dimensionless, mu < -lambda). Taubin 1995: 1/lambda + 1/mu = k_PB.
  double mu = -0.6732;
  /// Number of lambda|mu iterations (each is two steps; Laplacian: one lambda step per iteration).
  /// The paper gives no number; 30 is this project's choice (doc/smooth.md: it smooths a voxel
  /// staircase to within 0.5 voxel of the analytic surface, more changes the volume little).
  int iterations = 30;
  Sphere_term sphere = Sphere_term::repulsion; ///< section 3.2 modification
  double sphere_scale_lambda = 0.3; ///< scale of the sphere term in the lambda step, section 3.2 ("of the order of 0.3")
  double sphere_scale_mu = 0.3;     ///< scale of the sphere term in the mu step, section 3.2 (may differ)
  /// Points within this many rings of i are "the same wall" and never act through the sphere term
  /// (1 = the paper's "not connected to i"; 2, the default, also skips the second ring, which on a
  /// smooth surface lies inside the sphere and would push i outward). Project choice, doc/smooth.md.
  int sphere_exclude_rings = 2;
  /// Verlet skin of the sphere search, relative to the mean edge length (performance only; the
  /// search is exact for any value > 0). 1.0: the fastest of 0.25, 0.5, 1, 2 on VMTK's aorta and a
  /// 200 K-triangle voxel ball (doc/smooth.md).
  double sphere_skin_rel = 1.0;
  /// How the candidates are found (performance only: both give the same result, bit for bit,
  /// because the active neighbours are summed in index order).
  Sphere_search sphere_search = Sphere_search::grid;
  Rim_motion rim = Rim_motion::slide; ///< rim vertices slide along the rim (project choice)
  /// Validity guard (beyond the paper, untangle.h): smooth_surface() never adds a self-intersecting
  /// pair or a degenerate face; vertices near one are moved back toward the input (project choice:
  /// on by default; off only to study the raw scheme).
  bool keep_valid = true;
  Untangle_parameters guard; ///< parameters of the validity guard
  /// Threads of the smoothing steps and the sphere-list builds (TBB; 0 = all cores, 1 = serial).
  /// Performance only: every step is a Jacobi update (new positions from old ones only) split into
  /// contiguous vertex chunks whose outputs are merged in order, so the result is the same bit for
  /// bit for any value (test [smooth][random]). Project choice: 1 (the machine is shared; doc/smooth.md).
  int threads = 1;
};

/// \brief What smooth_surface() did.
struct Smoothing_statistics {
  std::size_t vertices = 0;
  std::size_t free = 0, border = 0, rim_fixed = 0, rim_sliding = 0, junction = 0, cap_interior = 0;
  int iterations = 0;
  std::size_t steps = 0;
  std::size_t sphere_rebuilds = 0;          ///< Verlet list rebuilds
  std::size_t sphere_requeries = 0;         ///< single-vertex searches (a vertex broke its list's condition)
  std::size_t sphere_fast_max = 0;          ///< most vertices in the fast set (drift > skin/4) in one step
  std::size_t sphere_candidates = 0;        ///< candidate pairs at the last rebuild
  std::size_t sphere_interactions = 0;      ///< active (inside the sphere) pairs, summed over steps
  std::size_t sphere_vertices_last = 0;     ///< vertices with at least one active pair in the last step
  double max_displacement = 0;              ///< max |x_final - x_initial| (mesh units)
  double mean_displacement = 0;             ///< mean |x_final - x_initial| (mesh units)
  double seconds = 0;                       ///< wall time of the iterations
  double sphere_seconds = 0;                ///< thread CPU time spent building the sphere lists (calling thread)
  int threads = 1;                          ///< chunks (threads) the steps ran in
  bool guarded = false;                     ///< the validity guard ran (keep_valid)
  Untangle_statistics guard;                ///< what the validity guard did (displacements above are before it)
};

/// \brief Flat arrays the smoothing kernel runs on (built once from the mesh).
struct Smoothing_arrays {
  std::vector<double> xyz;                  ///< 3 per vertex
  std::vector<std::uint32_t> ring_offsets;  ///< CSR of the 1-ring (all topological neighbours)
  std::vector<std::uint32_t> ring;
  std::vector<std::uint32_t> stencil_offsets; ///< CSR of the neighbours used by dx (rim: rim only)
  std::vector<std::uint32_t> stencil;
  /// 0 free, 1 fixed, 2 in plane (axis = plane normal), 3 rim (stencil = the two rim neighbours,
  /// kept in the plane whose normal is axis; along the rim tangent when axis is zero)
  std::vector<std::uint8_t> mode;
  std::vector<double> axis;                 ///< 3 per vertex
  std::size_t size() const { return xyz.size() / 3; }
};

/// \brief Runs the smoothing on flat arrays (non-template core, compiled once).
/// \throw Invalid_input if a parameter is out of range (the message names it).
void smooth_arrays(Smoothing_arrays& arrays, const Smoothing_parameters& parameters, Smoothing_statistics& statistics,
                   Logger& logger = null_logger());

/// \brief Checks the parameters. \throw Invalid_input naming the bad member.
void check_parameters(const Smoothing_parameters& parameters);

/// \brief Builds the flat arrays of `mesh`: positions, 1-ring CSR, and the stencil and motion mode
/// of every vertex from `classification`.
template <class Mesh>
Smoothing_arrays make_smoothing_arrays(const Mesh& mesh, const Vertex_classification& classification,
                                       const Smoothing_parameters& parameters, Smoothing_statistics* statistics = nullptr) {
  auto vim = CGAL::get_initialized_vertex_index_map(mesh);
  auto vpm = get(CGAL::vertex_point, mesh);
  const std::size_t n = num_vertices(mesh);
  Smoothing_arrays a;
  a.xyz.resize(3 * n);
  a.mode.assign(n, 0);
  a.axis.assign(3 * n, 0.0);
  a.ring_offsets.assign(n + 1, 0);
  a.stencil_offsets.assign(n + 1, 0);
  for (auto v : vertices(mesh)) {
    const auto i = get(vim, v);
    const auto& p = get(vpm, v);
    a.xyz[3 * i] = CGAL::to_double(p.x());
    a.xyz[3 * i + 1] = CGAL::to_double(p.y());
    a.xyz[3 * i + 2] = CGAL::to_double(p.z());
    if (halfedge(v, mesh) != boost::graph_traits<Mesh>::null_halfedge())
      a.ring_offsets[i + 1] = static_cast<std::uint32_t>(degree(v, mesh));
  }
  for (std::size_t i = 0; i < n; ++i)
    a.ring_offsets[i + 1] += a.ring_offsets[i];
  a.ring.resize(a.ring_offsets[n]);
  for (auto v : vertices(mesh)) {
    const auto i = get(vim, v);
    if (halfedge(v, mesh) == boost::graph_traits<Mesh>::null_halfedge())
      continue;
    std::uint32_t k = a.ring_offsets[i];
    for (auto h : CGAL::halfedges_around_target(v, mesh))
      a.ring[k++] = static_cast<std::uint32_t>(get(vim, source(h, mesh)));
  }
  Smoothing_statistics local;
  Smoothing_statistics& s = statistics ? *statistics : local;
  s.vertices = n;
  // Stencil and mode.
  std::vector<std::uint32_t> count(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const auto kind = classification.kind[i];
    switch (kind) {
    case Vertex_kind::free:
      ++s.free;
      count[i] = a.ring_offsets[i + 1] - a.ring_offsets[i];
      break;
    case Vertex_kind::cap_interior: {
      ++s.cap_interior;
      a.mode[i] = 2;
      const auto& plane = classification.cap_planes.at(classification.cap_label[i]);
      for (int d = 0; d < 3; ++d)
        a.axis[3 * i + d] = plane.normal[d];
      count[i] = a.ring_offsets[i + 1] - a.ring_offsets[i];
      break;
    }
    case Vertex_kind::rim:
      if (parameters.rim == Rim_motion::slide) {
        ++s.rim_sliding;
        a.mode[i] = 3;
        const auto it = classification.cap_planes.find(classification.cap_label[i]);
        if (it != classification.cap_planes.end())
          for (int d = 0; d < 3; ++d)
            a.axis[3 * i + d] = it->second.normal[d];
        count[i] = 2;
      } else {
        ++s.rim_fixed;
        a.mode[i] = 1;
      }
      break;
    case Vertex_kind::border:
      ++s.border;
      a.mode[i] = 1;
      break;
    case Vertex_kind::junction:
      ++s.junction;
      a.mode[i] = 1;
      break;
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    a.stencil_offsets[i + 1] = a.stencil_offsets[i] + count[i];
  a.stencil.resize(a.stencil_offsets[n]);
  for (std::size_t i = 0; i < n; ++i) {
    auto k = a.stencil_offsets[i];
    if (a.mode[i] == 3) {
      a.stencil[k] = classification.rim_neighbours[i][0];
      a.stencil[k + 1] = classification.rim_neighbours[i][1];
    } else if (count[i] > 0) {
      for (auto j = a.ring_offsets[i]; j < a.ring_offsets[i + 1]; ++j)
        a.stencil[k++] = a.ring[j];
    }
  }
  return a;
}

/// \brief Smooths `mesh` in place (section 3.2). Face labels are untouched; boundary labels survive
/// through the vertex constraints.
/// \pre `mesh` is a triangle mesh.
/// With `keep_valid` (the default), the result has no self-intersecting pair and no degenerate face
/// that `mesh` did not have (untangle.h; instantiated for Surface_mesh in src/smooth/untangle.cpp,
/// include smooth/internal/untangle_impl.h for another mesh type).
/// \throw Invalid_input if a parameter is out of range or the mesh has a non-triangle face.
template <class Mesh>
Smoothing_statistics smooth_surface(Mesh& mesh, const Smoothing_parameters& parameters = {},
                                    Logger& logger = null_logger()) {
  check_parameters(parameters);
  if (!CGAL::is_triangle_mesh(mesh))
    throw Invalid_input("smooth_surface: the mesh has non-triangle faces");
  Smoothing_statistics statistics;
  const auto classification = classify_vertices(mesh);
  auto arrays = make_smoothing_arrays(mesh, classification, parameters, &statistics);
  std::vector<Point_3> before;
  if (parameters.keep_valid)
    before = vertex_positions(mesh);
  smooth_arrays(arrays, parameters, statistics, logger);
  auto vim = CGAL::get_initialized_vertex_index_map(mesh);
  auto vpm = get(CGAL::vertex_point, mesh);
  using Point = typename boost::property_traits<decltype(vpm)>::value_type;
  for (auto v : vertices(mesh)) {
    const auto i = get(vim, v);
    put(vpm, v, Point(arrays.xyz[3 * i], arrays.xyz[3 * i + 1], arrays.xyz[3 * i + 2]));
  }
  if (parameters.keep_valid) {
    statistics.guarded = true;
    statistics.guard = untangle_toward(mesh, before, parameters.guard);
    if (statistics.guard.new_pairs + statistics.guard.new_degenerate > 0)
      logger.info("smoothing: the validity guard removed " + std::to_string(statistics.guard.new_pairs) +
                  " self-intersecting pairs and " + std::to_string(statistics.guard.new_degenerate) +
                  " degenerate faces by moving " + std::to_string(statistics.guard.moved_vertices) +
                  " vertices back toward the input (" + std::to_string(statistics.guard.rounds) + " rounds" +
                  (statistics.guard.reverted_all ? ", whole input given back" : "") + ")");
  }
  return statistics;
}

/// \brief One-line summary of the statistics (for --report).
std::string to_string(const Smoothing_statistics& statistics);

/// \brief The reference loop of the benchmark: uniform-weight Taubin over a CSR adjacency, no
/// constraints, no sphere term (issue 4: "a plain Taubin loop over a compressed adjacency array").
void reference_taubin_uniform(std::vector<double>& xyz, const std::vector<std::uint32_t>& offsets,
                              const std::vector<std::uint32_t>& neighbours, double lambda, double mu, int iterations);

extern template Smoothing_statistics smooth_surface<Surface_mesh>(Surface_mesh&, const Smoothing_parameters&, Logger&);

} // namespace cgal_vasc::smooth

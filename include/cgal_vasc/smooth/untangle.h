/// \file untangle.h
/// \brief The validity guard of the vertex-moving stages: moves vertices back toward their positions
/// before the stage until the stage has added no self-intersection and no degenerate face.
///
/// Beyond the paper: section 3.2's sphere-neighbour term keeps walls apart on average, but where two
/// vessels touch at a voxel edge (a split vertex of the direct tessellation), a vessel is one or two
/// voxels thin, at the crotch of a bifurcation, or on a coarse input (a 12-triangle cube), lambda|mu
/// steps can still push a face through another. The guard makes smoothing valid by construction:
///
///   1. find the *new* defects: face pairs that intersect (exact predicates, CGAL PMP
///      self_intersections with Epick) and degenerate faces (exact collinearity) that the input did
///      not have (the input's own defects are recorded first and never counted);
///   2. move the vertices of the offending faces and `initial_rings` rings around them halfway back,
///          x_v <- x_v^ref + 1/2 (x_v - x_v^ref),
///      one more ring every four rounds;
///   3. after `max_rounds` rounds, set the offending region to the reference exactly; if that is
///      still not enough, give back the whole reference (which has no new defect by definition).
///
/// So the guard always ends clean; only the vertices near a defect move, the rest keep the stage's
/// result. Connectivity is not changed (same vertices, same faces before and after the stage).
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <cstddef>
#include <vector>

namespace cgal_vasc::smooth {

/// \brief Parameters of untangle_toward(). Project choices (doc/smooth.md, "validity guard").
struct Untangle_parameters {
  int max_rounds = 24;   ///< halving rounds before the offending region is set to the reference exactly
  int initial_rings = 1; ///< rings of vertices around an offending face moved in the first round
};

/// \brief What untangle_toward() did.
struct Untangle_statistics {
  std::size_t input_pairs = 0;      ///< self-intersecting pairs of the reference (not the guard's concern)
  std::size_t input_degenerate = 0; ///< degenerate faces of the reference (idem)
  std::size_t new_pairs = 0;        ///< self-intersecting pairs the stage added (before the guard)
  std::size_t new_degenerate = 0;   ///< degenerate faces the stage added (before the guard)
  std::size_t moved_vertices = 0;   ///< distinct vertices moved back toward the reference
  int rounds = 0;                   ///< rounds that moved something
  bool reverted_region = false;     ///< an offending region was set to the reference exactly
  bool reverted_all = false;        ///< the last resort: the whole reference given back
  double seconds = 0;               ///< wall time, including the defect searches
};

/// \brief Moves the vertices of `mesh` back toward `reference` (the positions before the stage,
/// indexed by the vertex index map) until `mesh` has no self-intersecting pair and no degenerate
/// face that the reference did not have. Always succeeds (see the file comment).
/// \throw Invalid_input if `reference` does not hold one point per vertex.
template <class Mesh>
Untangle_statistics untangle_toward(Mesh& mesh, const std::vector<Point_3>& reference,
                                    const Untangle_parameters& parameters = {});

/// \brief The positions of the vertices of `mesh`, indexed by its vertex index map (the reference
/// of a later untangle_toward()).
template <class Mesh>
std::vector<Point_3> vertex_positions(const Mesh& mesh);

extern template Untangle_statistics untangle_toward<Surface_mesh>(Surface_mesh&, const std::vector<Point_3>&,
                                                                  const Untangle_parameters&);
extern template std::vector<Point_3> vertex_positions<Surface_mesh>(const Surface_mesh&);

} // namespace cgal_vasc::smooth

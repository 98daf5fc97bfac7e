/// \file untangle.h
/// \brief Removes self-intersections that a vertex-moving stage (smoothing) made on real data, by
/// moving the vertices near them back toward their positions before the stage.
///
/// Beyond the paper: section 3.2's sphere-neighbour term keeps walls apart on average, but where two
/// vessels touch at a voxel edge (a split vertex of the direct tessellation) or a vessel is one or
/// two voxels thin, lambda|mu steps can still push a face through another (seen on AVM.nii.gz).
/// The surface before the stage is valid, so the positions
///     x_v <- x_v^ref + 1/2 (x_v - x_v^ref)
/// applied, round after round, to the vertices of the offending faces and their rings (one more ring
/// every four rounds) converge to a valid surface: at worst the reference itself, locally. Only the
/// vertices near a defect move; the rest keep the stage's result.
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <cstddef>

namespace cgal_vasc::pipeline {

struct Untangle_parameters {
  int max_rounds = 24;    ///< halving rounds before the offending region is set to the reference exactly
  int initial_rings = 1;  ///< rings of vertices around an offending face moved in the first round (project choice)
};

struct Untangle_statistics {
  std::size_t initial_pairs = 0;      ///< self-intersecting face pairs before
  std::size_t degenerate_faces = 0;   ///< degenerate faces before
  std::size_t moved_vertices = 0;     ///< distinct vertices moved toward the reference
  int rounds = 0;                     ///< rounds that moved something
  bool reverted_region = false;       ///< the last resort: offending regions set to the reference exactly
  bool clean = false;                 ///< no self-intersection and no degenerate face at the end
};

/// \brief Moves vertices of `mesh` back toward `reference` (same vertex indices: `mesh` is a copy of
/// `reference` whose points moved) until no two faces intersect (exact predicates) and no face is
/// degenerate. \throw Invalid_input if the two meshes do not have the same vertices.
Untangle_statistics untangle_toward(Surface_mesh& mesh, const Surface_mesh& reference,
                                    const Untangle_parameters& parameters = {});

} // namespace cgal_vasc::pipeline

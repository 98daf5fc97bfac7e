/// \file features.h
/// \brief Feature lines and discrete surface patches (paper section 4): the contract shared by the
/// feature detector (src/features), the surface re-triangulation (remesh) and the volume meshers.
///
/// Definitions (issue 8):
/// - a ridge is an edge whose two face normals differ by more than `ridge_angle_deg`, or an edge
///   between faces of different boundary labels (cap rims are always ridges when
///   `label_boundaries_are_ridges`), or a border edge of an open surface;
/// - a corner is a vertex on exactly one ridge edge (a ridge that ends), on more than two ridge edges,
///   or on exactly two ridge edges meeting at an angle (between the edge directions, 180 = straight)
///   below 180 - `corner_angle_deg`;
/// - a feature line is a maximal chain of ridge edges between corners (or a closed loop of ridge
///   edges without corner, e.g. a cap rim);
/// - a patch is a maximal set of faces connected across non-ridge edges. A line lies between two
///   patches, or inside one (used twice: both sides are the same patch).
///
/// Index conventions: vectors are indexed by the integer value of the Surface_mesh index
/// (`std::size_t(e)`, `std::size_t(v)`, `std::size_t(f)`); the mesh must have no removed elements
/// (call `collect_garbage()` first; detect_features throws Invalid_input otherwise).
#pragma once

#include "cgal_vasc/core/mesh_types.h"

#include <cstddef>
#include <vector>

namespace cgal_vasc::features {

/// \brief Parameters of the feature detection; defaults from the paper (section 4) and issue 8.
struct Feature_parameters {
  /// Dihedral tolerance (degrees) between adjacent face normals above which an edge is a ridge.
  /// Paper: 10 degrees keeps detail; a large value (e.g. 180) gives one patch per label.
  double ridge_angle_deg = 10.0;
  /// Every edge between faces of different labels is a ridge (cap rims), whatever its angle.
  bool label_boundaries_are_ridges = true;
  /// Two ridge edges at a vertex make a corner when they turn by more than this (degrees).
  double corner_angle_deg = 30.0;
};

/// \brief One discrete feature line: a chain of ridge edges.
struct Feature_line {
  std::vector<Surface_mesh::Vertex_index> vertices; ///< in order; closed lines do not repeat the first
  bool closed = false;                              ///< a loop without corner
  int left_patch = -1, right_patch = -1;            ///< patches on either side (equal: line inside one patch)
};

/// \brief The features of a surface.
struct Feature_set {
  std::vector<char> ridge_edge;      ///< per edge: 1 if ridge
  std::vector<char> corner_vertex;   ///< per vertex: 1 if corner
  std::vector<int> face_patch;       ///< per face: patch id in [0, patch_count)
  std::vector<int> patch_label;      ///< per patch: the boundary label of its faces
  std::vector<Feature_line> lines;
  std::size_t patch_count = 0;
};

/// \brief Detects ridges, corners, lines and patches of `surface` (see the file comment).
/// \throws Invalid_input if the mesh has removed elements or is not a pure triangle mesh.
Feature_set detect_features(const Labelled_surface<Surface_mesh>& surface, const Feature_parameters& parameters = {});

} // namespace cgal_vasc::features

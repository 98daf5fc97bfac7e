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

/// \brief Counts of what detect_features found and why (a ridge may have several reasons; each
/// ridge edge is counted once, under the first reason in this order: border, label, angle).
struct Feature_statistics {
  std::size_t ridges_border = 0;   ///< border edges of an open surface
  std::size_t ridges_label = 0;    ///< edges between faces of different labels
  std::size_t ridges_angle = 0;    ///< edges whose normals differ by more than ridge_angle_deg
  std::size_t corners_end = 0;     ///< corners on exactly one ridge edge (paper 4, case a)
  std::size_t corners_junction = 0;///< corners on more than two ridge edges (case b)
  std::size_t corners_turn = 0;    ///< corners on two ridge edges turning more than corner_angle_deg (case c)
  std::size_t degenerate_faces = 0;///< faces of zero area: no normal, their edges are never angle ridges
  std::size_t closed_lines = 0;    ///< lines without corner (loops)
  std::size_t embedded_lines = 0;  ///< lines with the same patch on both sides (used twice)
};

/// \brief The features of a surface.
struct Feature_set {
  std::vector<char> ridge_edge;      ///< per edge: 1 if ridge
  std::vector<char> corner_vertex;   ///< per vertex: 1 if corner
  std::vector<int> face_patch;       ///< per face: patch id in [0, patch_count)
  std::vector<int> patch_label;      ///< per patch: the boundary label of its faces
  std::vector<Feature_line> lines;
  std::size_t patch_count = 0;
  std::vector<int> edge_line;        ///< per edge: index into `lines` of the line it belongs to, -1 if not a ridge
  Feature_statistics statistics;     ///< counts per reason

  std::size_t ridge_count() const;   ///< number of ridge edges
  std::size_t corner_count() const;  ///< number of corner vertices
};

/// \brief Detects ridges, corners, lines and patches of `surface` (see the file comment).
/// Numbering is deterministic: patches in the order of their smallest face index, lines first from
/// corners (in vertex order, then halfedge order around the corner), then loops (in edge order).
/// A line from a corner back to the same corner (a loop with one corner) is open (`closed` false)
/// and lists that corner at both ends. `left_patch` is the patch of the face on the left of the
/// halfedge from vertices[0] to vertices[1] (CGAL: `face(h)`), `right_patch` the one across it;
/// -1 for the missing side of a border edge.
/// \throws Invalid_input if the mesh has removed elements or is not a pure triangle mesh, or a
/// parameter is out of range (angles must be finite, in [0, 180]).
Feature_set detect_features(const Labelled_surface<Surface_mesh>& surface, const Feature_parameters& parameters = {});

} // namespace cgal_vasc::features

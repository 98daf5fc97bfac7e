/// \file tessellate_direct.h
/// \brief Direct tessellation of the voxel faces that separate a label from the rest (paper 3.1,
/// Figure 4c): 2 triangles per face, or 4 around a face-centre point; closed, 2-manifold,
/// oriented and free of self-intersections by construction on any label image.
///
/// Geometry: voxel (i, j, k) is the cube [i-1/2, i+1/2] x [j-1/2, j+1/2] x [k-1/2, k+1/2] in
/// continuous index coordinates, mapped to the world by Image_geometry::index_to_world (so the
/// surface lines up with the image in LPS mm). Voxels outside the grid are background (label 0).
///
/// Welding: points are created once per lattice vertex (exact integer key, two lattice planes kept
/// at a time: O(n) time, O(nx ny) memory), never compared by distance.
///
/// Topology (doc/surface.md, "non-manifold configurations"): the label is taken as 6-connected and
/// the rest as 18-connected at the voxel level. Where two label voxels touch only along a lattice
/// edge, the edge gets one copy per voxel, each with its own midpoint moved `edge_shift_voxels`
/// toward its voxel; where the faces around a lattice vertex form several circuits (paper 3.5,
/// Figure 10a), the vertex gets one copy per circuit, moved `vertex_shift_voxels` toward the
/// centroid of its circuit. Faces touching a moved point are fanned around their centre. Every
/// other point stays on the lattice, so the enclosed volume is exactly voxel count x voxel volume
/// when no configuration needed a copy.
///
/// Orientation: outward from the label (normals point from inside to outside), the CFD
/// convention; `Orientation::toward_increasing_label` is the paper's "direction of increasing
/// intensity" (inward for a binary segmentation). Mirroring direction matrices are accounted for.
#pragma once

#include <cgal_vasc/image/image.h>
#include <cgal_vasc/surface/triangle_soup.h>

#include <map>
#include <utility>

namespace cgal_vasc::surface {

/// \brief Which way the triangle normals point.
enum class Orientation {
  outward,                 ///< from inside the label to outside (default, CFD convention)
  toward_increasing_label  ///< paper 3.1: toward increasing intensity (inward for label 1 in 0)
};

struct Direct_tessellation_parameters {
  /// Label to surround: voxels with this value are inside; 0 (default) means every non-zero voxel
  /// is inside (a binary segmentation). Unit: label value.
  int label = 0;
  /// If >= 0, only faces between the inside and voxels of exactly this label are emitted (one
  /// surface of a label pair; open in general). -1 (default): faces against every other label,
  /// a closed surface. Unit: label value.
  int outside_label = -1;
  /// Paper 3.1, Figure 4c: 4 triangles per voxel face around a face-centre point instead of 2.
  bool four_triangles = false;
  /// Normal direction; see Orientation. Default outward (not the paper's convention).
  Orientation orientation = Orientation::outward;
  /// Distance (in voxels, index space) by which each copy of a split vertex moves toward the
  /// centroid of its circuit of faces. Paper 3.5 moves it all the way to the circuit centroid
  /// (about 0.5 voxel): we move 0.2 voxel, which keeps the copies apart and every face embedded
  /// (the nearest non-incident face is 1 voxel away) while changing the volume by little.
  double vertex_shift_voxels = 0.2;
  /// Distance (in voxels) by which the midpoint of each copy of a split edge moves toward the
  /// centre of its voxel (perpendicular to the edge). Not in the paper (it relies on the
  /// statistical filter to avoid such edges); same reasoning as vertex_shift_voxels.
  double edge_shift_voxels = 0.2;
  /// Label written into "f:label" for every triangle. Default: core wall label.
  int face_label = wall_label;
};

struct Direct_tessellation_statistics {
  std::size_t inside_voxels = 0;
  std::size_t voxel_faces = 0;       ///< boundary faces between inside and outside
  std::size_t split_vertices = 0;    ///< lattice vertices with more than one circuit
  std::size_t vertex_copies = 0;     ///< extra copies created for them
  std::size_t split_edges = 0;       ///< lattice edges shared by two diagonal inside voxels
  std::size_t fanned_faces = 0;      ///< faces triangulated around their centre
  double seconds = 0.0;
};

/// \brief Tessellates the boundary of `parameters.label` in `image` (see the file comment).
/// \post the result is a closed (when outside_label < 0), 2-manifold, consistently oriented
/// triangle set without self-intersections; empty if the label has no voxel.
/// \throw Invalid_input for an empty or singular image geometry, a label outside [0, 255],
/// shifts outside [0.01, 0.45] voxel; Resource_error when the output would exceed 2^32 points.
Indexed_triangles tessellate_direct(const image::Label_image& image,
                                         const Direct_tessellation_parameters& parameters = {},
                                    Direct_tessellation_statistics* statistics = nullptr);

/// \brief Same, written into `out` (cleared first), whose storage is reused: for a caller that
/// tessellates many images or label pairs, it saves the fresh memory, which costs more than the
/// tessellation itself on some machines (doc/surface.md). `out` is empty when it throws.
void tessellate_direct(const image::Label_image& image, Indexed_triangles& out,
                       const Direct_tessellation_parameters& parameters = {},
                       Direct_tessellation_statistics* statistics = nullptr);

/// \brief Same, into a mesh (any MutableFaceGraph; tested with Surface_mesh).
template <class Mesh>
void tessellate_direct_mesh(const image::Label_image& image, Mesh& mesh,
                            const Direct_tessellation_parameters& parameters = {},
                            Direct_tessellation_statistics* statistics = nullptr) {
  to_mesh(tessellate_direct(image, parameters, statistics), mesh);
}

/// \brief One surface per pair of labels (a, b), a < b, that touch through a voxel face (label 0
/// and the outside of the grid count as label 0): the faces between a and b, oriented outward
/// from a (toward b). Each is an open surface whose border is where a third label meets;
/// the union of the surfaces of a with every b is the closed surface of a.
std::map<std::pair<int, int>, Indexed_triangles>
tessellate_label_pairs(const image::Label_image& image, const Direct_tessellation_parameters& parameters = {});

} // namespace cgal_vasc::surface

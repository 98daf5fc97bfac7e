/// \file marching_tetrahedra.h
/// \brief Iso-surface of a gray (or binary) image by marching tetrahedra (paper 3.1, Figure 4a-b).
///
/// The cells are the cubes of 8 neighbouring voxel centres; each is split into the 6 tetrahedra
/// of the Kuhn (Freudenthal) triangulation around its main diagonal (0,0,0)-(1,1,1), the same in
/// every cell, so the face diagonals of neighbouring cells match and the tetrahedra form one
/// conforming mesh. The image is padded with one layer of "outside" voxels, so the surface is
/// closed. Points are placed by linear interpolation along the tetrahedron edges crossed by the
/// iso-value: 3 crossed edges give 1 triangle, 4 give 2. Points are welded by edge key (lower
/// lattice vertex, one of the 7 edge directions), two lattice planes at a time.
///
/// Values equal to the iso-value are treated as lying above it by a symbolic amount (a value
/// iso + eta with eta = 1e-6 times the image range): the result is then exactly the iso-surface of
/// a piecewise-linear field whose iso-value is no vertex value, hence a closed 2-manifold without
/// self-intersection (up to the rounding of the interpolated points).
///
/// Orientation: outward (normals toward lower values when `inside_above`), or the paper's
/// convention (toward increasing intensity) with Orientation::toward_increasing_label.
#pragma once

#include <cgal_vasc/image/image.h>
#include <cgal_vasc/surface/tessellate_direct.h>
#include <cgal_vasc/surface/triangle_soup.h>

namespace cgal_vasc::surface {

struct Marching_tetrahedra_parameters {
  /// Iso-value (image units). Paper 3.1: "A typical value of 0.5 is used for binarized images."
  double iso_value = 0.5;
  /// Inside is where the value is above the iso-value (bright vessels, the default) or below it.
  bool inside_above = true;
  /// Normal direction; outward by default. Orientation::toward_increasing_label = paper 3.1.
  Orientation orientation = Orientation::outward;
  /// Label written into "f:label" for every triangle.
  int face_label = wall_label;
};

struct Marching_tetrahedra_statistics {
  std::size_t cells_crossed = 0;
  std::size_t values_on_iso = 0; ///< voxels whose value equals the iso-value (symbolically perturbed)
  double seconds = 0.0;
};

/// \brief Iso-surface of `image` at `parameters.iso_value` (see the file comment).
/// \throw Invalid_input for an empty or singular image, a non-finite iso-value or a NaN voxel
/// (the message gives its index); Resource_error beyond 2^32 points.
Indexed_triangles marching_tetrahedra(const image::Image_f& image, const Marching_tetrahedra_parameters& parameters = {},
                                      Marching_tetrahedra_statistics* statistics = nullptr);

/// \brief Same on a label image (values 0..255 as numbers; for a binary image use iso 0.5).
Indexed_triangles marching_tetrahedra(const image::Label_image& image, const Marching_tetrahedra_parameters& parameters = {},
                                      Marching_tetrahedra_statistics* statistics = nullptr);

/// \brief Same, into a mesh.
template <class Mesh, class T>
void marching_tetrahedra_mesh(const image::Image<T>& image, Mesh& mesh, const Marching_tetrahedra_parameters& parameters = {},
                              Marching_tetrahedra_statistics* statistics = nullptr) {
  to_mesh(marching_tetrahedra(image, parameters, statistics), mesh);
}

} // namespace cgal_vasc::surface

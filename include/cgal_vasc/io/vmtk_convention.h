/// \file vmtk_convention.h
/// \brief Where VMTK puts things: map cgal_vasc world points (LPS, mm) to the coordinates of
/// VMTK's surfaces and centrelines computed from the same MetaImage, and back.
///
/// VMTK reads a .mha through vtkImageData, which keeps ElementSpacing and Offset but ignores
/// TransformMatrix, and its surfaces of vmtk-test-data's aorta.mha come out at
///     vmtk = index * ElementSpacing - Offset           (component-wise)
/// (verified: the vertices of aorta-surface.stl sample aorta-final-levelset.mha at |phi| < 2e-5
/// under this map, see test/io/test_image_io.cpp). cgal_vasc reads the same file as ITK does,
///     lps = Offset + D diag(ElementSpacing) index      (D = TransformMatrix, here diag(-1, -1, 1)),
/// so for aorta.mha vmtk = (-x, -y, z - 2 Offset_z) = (-x, -y, z) of the LPS point. The functions
/// below do the general case through the continuous index, for any image geometry.
#pragma once

#include <cgal_vasc/image/image.h>

namespace cgal_vasc::io {

/// \brief VMTK surface coordinates (mm) of an LPS world point of the image with geometry `g`
/// (as read by io::read_image from the MetaImage that VMTK segmented).
/// \throw Invalid_input if the geometry is singular.
inline image::Vec3 lps_to_vmtk(const image::Image_geometry& g, const image::Vec3& lps) {
  const image::Vec3 ijk = g.world_to_index(lps);
  return {ijk[0] * g.spacing[0] - g.origin[0], ijk[1] * g.spacing[1] - g.origin[1],
          ijk[2] * g.spacing[2] - g.origin[2]};
}

/// \brief Inverse of lps_to_vmtk(): the LPS world point of a VMTK surface point.
inline image::Vec3 vmtk_to_lps(const image::Image_geometry& g, const image::Vec3& vmtk) {
  const image::Vec3 ijk{(vmtk[0] + g.origin[0]) / g.spacing[0], (vmtk[1] + g.origin[1]) / g.spacing[1],
                        (vmtk[2] + g.origin[2]) / g.spacing[2]};
  return g.index_to_world(ijk);
}

} // namespace cgal_vasc::io

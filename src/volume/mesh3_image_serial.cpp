// CGAL Mesh_3, image form, serial (CGAL::Sequential_tag): the one translation unit of this instantiation.

#include "mesh3_impl.h"

namespace cgal_vasc::volume::internal {

Volume_mesh mesh3_image_serial(const image::Label_image& labels, const Mesh3_parameters& p,
                            const Labelled_surface<>* label_source, Mesh3_statistics& s, Logger& logger) {
  return mesh3_image_impl<CGAL::Sequential_tag>(labels, p, label_source, s, logger);
}

} // namespace cgal_vasc::volume::internal


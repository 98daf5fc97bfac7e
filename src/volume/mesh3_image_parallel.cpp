// CGAL Mesh_3, image form, parallel (CGAL::Parallel_tag): the one translation unit of this instantiation.
#ifdef CGAL_LINKED_WITH_TBB
#include "mesh3_impl.h"

namespace cgal_vasc::volume::internal {

Volume_mesh mesh3_image_parallel(const image::Label_image& labels, const Mesh3_parameters& p,
                            const Labelled_surface<>* label_source, Mesh3_statistics& s, Logger& logger) {
  return mesh3_image_impl<CGAL::Parallel_tag>(labels, p, label_source, s, logger);
}

} // namespace cgal_vasc::volume::internal
#endif

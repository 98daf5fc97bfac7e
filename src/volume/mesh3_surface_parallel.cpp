// CGAL Mesh_3, surface form, parallel (CGAL::Parallel_tag): the one translation unit of this instantiation.
#ifdef CGAL_LINKED_WITH_TBB
#include "mesh3_impl.h"

namespace cgal_vasc::volume::internal {

Volume_mesh mesh3_surface_parallel(const Labelled_surface<>& surface, const Mesh3_parameters& p, Mesh3_statistics& s,
                              Logger& logger) {
  return mesh3_surface_impl<CGAL::Parallel_tag>(surface, p, s, logger);
}

} // namespace cgal_vasc::volume::internal
#endif

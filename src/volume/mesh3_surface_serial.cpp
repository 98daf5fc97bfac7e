// CGAL Mesh_3, surface form, serial (CGAL::Sequential_tag): the one translation unit of this instantiation.

#include "mesh3_impl.h"

namespace cgal_vasc::volume::internal {

Volume_mesh mesh3_surface_serial(const Labelled_surface<>& surface, const Mesh3_parameters& p, Mesh3_statistics& s,
                              Logger& logger) {
  return mesh3_surface_impl<CGAL::Sequential_tag>(surface, p, s, logger);
}

} // namespace cgal_vasc::volume::internal


// The sanitizer subset build (CGAL_VASC_SANITIZE_SUBSET, cmake/stages/robustness.cmake) leaves out
// the four CGAL Mesh_3 instantiation units (~15 min each to compile under ASan on 2 cores); these
// definitions take their place so that everything else links, and refuse with a clear message.
// The main build always has the real ones.
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/volume/mesh3_mesher.h>

namespace cgal_vasc::volume::internal {

namespace {
[[noreturn]] void unavailable() {
  throw Algorithm_failure("CGAL Mesh_3 is not in this build (the sanitizer subset leaves it out); use tetgen or aft");
}
} // namespace

Volume_mesh mesh3_surface_serial(const Labelled_surface<>&, const Mesh3_parameters&, Mesh3_statistics&, Logger&) {
  unavailable();
}
Volume_mesh mesh3_image_serial(const image::Label_image&, const Mesh3_parameters&, const Labelled_surface<>*,
                               Mesh3_statistics&, Logger&) {
  unavailable();
}
Volume_mesh mesh3_surface_parallel(const Labelled_surface<>&, const Mesh3_parameters&, Mesh3_statistics&, Logger&) {
  unavailable();
}
Volume_mesh mesh3_image_parallel(const image::Label_image&, const Mesh3_parameters&, const Labelled_surface<>*,
                                 Mesh3_statistics&, Logger&) {
  unavailable();
}

} // namespace cgal_vasc::volume::internal

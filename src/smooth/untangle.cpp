// The validity guard of the vertex-moving stages, instantiated once for the default mesh.
#include <cgal_vasc/smooth/internal/untangle_impl.h>

namespace cgal_vasc::smooth {

template Untangle_statistics untangle_toward<Surface_mesh>(Surface_mesh&, const std::vector<Point_3>&,
                                                           const Untangle_parameters&);
template std::vector<Point_3> vertex_positions<Surface_mesh>(const Surface_mesh&);

} // namespace cgal_vasc::smooth

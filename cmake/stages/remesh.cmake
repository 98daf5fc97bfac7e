# Stage: remesh (paper 4): surface re-triangulation by advancing front on discrete surface patches.
list(APPEND CGAL_VASC_SOURCES
  src/remesh/remesh_surface.cpp
  src/remesh/isotropic_reference.cpp
  src/remesh/simplify_features.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/remesh/test_remesh.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES
  tools/vasc/cmd_remesh.cpp)

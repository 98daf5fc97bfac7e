# Stage: surface (tessellation, topology repair, surface checks) -- engineer "surface", issue 3.
list(APPEND CGAL_VASC_SOURCES
  src/surface/tessellate_direct.cpp
  src/surface/marching_tetrahedra.cpp
  src/surface/triangle_soup.cpp
  src/surface/topology.cpp
  src/surface/surface_distance.cpp
  src/surface/check_surface.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES
  tools/vasc/cmd_surface.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/surface/test_surface.cpp
  test/surface/test_surface_tools.cpp)

# Stage: phantom (analytic vessel geometries, rasterisers) -- owned by engineer "segment".
list(APPEND CGAL_VASC_SOURCES
  src/phantom/phantom.cpp
  src/phantom/rasterize.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/phantom/test_phantom.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES
  tools/vasc/cmd_phantom.cpp)

# Stage: sizing (paper 4): the element size field (background grid, sources, curvature, local radius).
list(APPEND CGAL_VASC_SOURCES
  src/sizing/size_field.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/sizing/test_size_field.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES
  tools/vasc/cmd_sizing.cpp)

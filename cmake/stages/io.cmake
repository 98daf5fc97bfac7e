# Stage: io (images) -- compression, byte order, image readers/writers, PNG, MIP.
list(APPEND CGAL_VASC_SOURCES
  src/io/compression.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/io/test_compression.cpp)

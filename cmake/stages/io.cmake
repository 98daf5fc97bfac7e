# Stage: io (images) -- compression, byte order, image readers/writers, PNG, MIP.
list(APPEND CGAL_VASC_SOURCES
  src/io/compression.cpp
  src/io/image_io.cpp
  src/io/nifti.cpp
  src/io/metaimage.cpp
  src/io/inrimage.cpp
  src/io/vtk_image.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/io/test_compression.cpp
  test/io/test_image_io.cpp)

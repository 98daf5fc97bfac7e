# Stage: io (images) -- compression, byte order, image readers/writers, PNG, MIP, info.
list(APPEND CGAL_VASC_SOURCES
  src/io/compression.cpp
  src/io/data_source.cpp
  src/io/image_io.cpp
  src/io/nifti.cpp
  src/io/metaimage.cpp
  src/io/inrimage.cpp
  src/io/vtk_image.cpp
  src/io/png.cpp
  src/io/mip.cpp
  src/io/image_summary.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES
  tools/vasc/cmd_io.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/io/test_compression.cpp
  test/io/test_image_io.cpp
  test/io/test_io_tools.cpp)

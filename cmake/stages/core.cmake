# Stage: core (exceptions, atomic files, logger, image type) -- owned by the foundation.
list(APPEND CGAL_VASC_SOURCES
  src/core/atomic_file.cpp
  src/core/logger.cpp
  src/image/any_image.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/core/test_core.cpp
  test/fixtures/real_data.cpp
  test/fixtures/kuhn_grid.cpp)

# Stage: features (paper 4): ridges, corners, discrete lines and discrete surface patches.
list(APPEND CGAL_VASC_SOURCES
  src/features/detect_features.cpp
  src/features/write_features.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/features/test_features.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES
  tools/vasc/cmd_features.cpp)

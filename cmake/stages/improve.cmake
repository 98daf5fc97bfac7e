# Stage: improve (section 3.5: guarded edge collapse, diagonal swap, centroid smoothing).
list(APPEND CGAL_VASC_SOURCES src/improve/improve.cpp
  # The project's one exact triangle-triangle test (used by improve and aft; surface/exact_triangles.h).
  src/surface/exact_triangles.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES tools/vasc/cmd_improve.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES test/improve/test_improve.cpp)

# Stage: improve (section 3.5: guarded edge collapse, diagonal swap, centroid smoothing).
list(APPEND CGAL_VASC_SOURCES src/improve/improve.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES tools/vasc/cmd_improve.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES test/improve/test_improve.cpp)

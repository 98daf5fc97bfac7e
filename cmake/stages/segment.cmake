# Stage: segment (the image operators of section 2, region growing, painting, automatic seed)
# -- owned by engineer "segment".
list(APPEND CGAL_VASC_SOURCES
  src/segment/operators.cpp
  src/segment/region_grow.cpp
  src/segment/paint.cpp
  src/segment/auto_seed.cpp
  src/segment/segment.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/segment/test_segment.cpp
  test/segment/test_segment_real.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES
  tools/vasc/cmd_segment.cpp)

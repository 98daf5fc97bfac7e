# Stage: cut (paper 3.4): geodesic distance, cutting branches, planar caps, boundary labels.
list(APPEND CGAL_VASC_SOURCES
  src/cut/geodesic_distance.cpp
  src/cut/cut_surface.cpp
  src/cut/cap_holes.cpp
  src/cut/labels.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/cut/cut_phantoms.cpp
  test/cut/test_cut.cpp
  test/cut/test_cut_labels_survive.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES
  tools/vasc/cmd_cut.cpp)

# Stage: volume -- the volume mesh type, its validation and quality report, the TetGen and CGAL
# Mesh_3 backends, `vasc volume`, `vasc check-volume`, `vasc bench volume`.
list(APPEND CGAL_VASC_SOURCES
  src/volume/boundary.cpp
  src/volume/check_volume_mesh.cpp
  src/volume/volume_quality.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/volume/test_check_volume.cpp)

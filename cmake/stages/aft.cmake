# Stage: aft -- our own advancing-front tetrahedral mesher (issue 9), owned by engineer "aft".
list(APPEND CGAL_VASC_SOURCES
  src/aft/advancing_front_mesh.cpp
  src/aft/aft_geometry.cpp
  src/aft/improve_regions.cpp
  src/aft/improve_tetrahedra.cpp
  src/aft/test_surfaces.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES
  tools/vasc/cmd_aft.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/aft/test_aft.cpp)

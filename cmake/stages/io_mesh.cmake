# Stage: io (mesh files) -- surface and volume mesh readers/writers with boundary labels.
list(APPEND CGAL_VASC_SOURCES
  src/io/surface_common.cpp
  src/io/surface_io.cpp
  src/io/surface_stl.cpp
  src/io/surface_ply.cpp
  src/io/surface_vtk.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/io/test_mesh_io.cpp)
list(APPEND CGAL_VASC_SOURCES
  src/io/volume_io.cpp
  src/io/volume_gmsh.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES
  tools/vasc/cmd_io_mesh.cpp)

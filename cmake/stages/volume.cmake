# Stage: volume -- the volume mesh type, its validation and quality report, the TetGen and CGAL
# Mesh_3 backends, `vasc volume`, `vasc check-volume`, `vasc bench volume`.
list(APPEND CGAL_VASC_SOURCES
  src/volume/bench_volume.cpp
  src/volume/boundary.cpp
  src/volume/check_volume_mesh.cpp
  src/volume/isolated_run.cpp
  src/volume/mesh3_image_parallel.cpp
  src/volume/mesh3_image_serial.cpp
  src/volume/mesh3_mesher.cpp
  src/volume/mesh3_surface_parallel.cpp
  src/volume/mesh3_surface_serial.cpp
  src/volume/test_surfaces.cpp
  src/volume/volume_quality.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES
  tools/vasc/cmd_volume.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/volume/test_check_volume.cpp
  test/volume/test_volume_meshers.cpp
  test/volume/test_volume_tools.cpp)

# CGAL Mesh_3: each instantiation in its own translation unit; with TBB, the parallel ones too.
# CGAL_LINKED_WITH_TBB is set on every Mesh_3 unit alike (one definition of CGAL's classes).
set(_cgal_vasc_mesh3_units src/volume/mesh3_image_parallel.cpp src/volume/mesh3_image_serial.cpp
    src/volume/mesh3_surface_parallel.cpp src/volume/mesh3_surface_serial.cpp)
if(TBB_FOUND)
  set_source_files_properties(${_cgal_vasc_mesh3_units} PROPERTIES COMPILE_DEFINITIONS "CGAL_LINKED_WITH_TBB;NOMINMAX")
  set_source_files_properties(src/volume/mesh3_mesher.cpp PROPERTIES COMPILE_DEFINITIONS CGAL_VASC_MESH3_PARALLEL)
  # Concurrent Mesh_3 allocates with tbb::scalable_allocator.
  if(TARGET TBB::tbbmalloc)
    list(APPEND CGAL_VASC_EXTRA_LIBS TBB::tbbmalloc)
  endif()
  message(STATUS "cgal_vasc: CGAL Mesh_3 serial and parallel (TBB)")
else()
  message(STATUS "cgal_vasc: CGAL Mesh_3 serial only (TBB not found)")
endif()

# TetGen (AGPL) in its own target, linked into vasc and the tests through CGAL_VASC_EXTRA_LIBS.
if(CGAL_VASC_WITH_TETGEN)
  find_path(TETGEN_INCLUDE_DIR tetgen.h)
  find_library(TETGEN_LIBRARY NAMES tet)
  if(TETGEN_INCLUDE_DIR AND TETGEN_LIBRARY)
    add_library(cgal_vasc_tetgen STATIC src/volume/tetgen/tetgen_mesher.cpp)
    target_include_directories(cgal_vasc_tetgen PRIVATE ${TETGEN_INCLUDE_DIR})
    target_compile_definitions(cgal_vasc_tetgen PRIVATE TETLIBRARY PUBLIC CGAL_VASC_HAVE_TETGEN=1)
    target_link_libraries(cgal_vasc_tetgen PUBLIC cgal_vasc_default ${TETGEN_LIBRARY})
    target_compile_options(cgal_vasc_tetgen PRIVATE -Wall -Wextra)
    list(APPEND CGAL_VASC_EXTRA_LIBS cgal_vasc_tetgen)
    message(STATUS "cgal_vasc: TetGen adapter enabled (${TETGEN_LIBRARY})")
  else()
    message(STATUS "cgal_vasc: TetGen not found (Debian: libtet1.5-dev): the TetGen adapter is not built")
  endif()
endif()

# Stage: robustness (issue 10) -- bad-input table tests, regression replays of fuzzer findings;
# the sanitizer subset build. The fuzz targets are a separate small build: fuzz/CMakeLists.txt.
option(CGAL_VASC_SANITIZE_SUBSET "Leave out the CGAL Mesh_3 units (the CI sanitizer build, .ci/sanitize)" OFF)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/robustness/test_bad_input.cpp
  test/robustness/test_bad_config.cpp
  test/robustness/test_regressions.cpp
  test/robustness/test_corpus.cpp)
if(CGAL_VASC_SANITIZE_SUBSET)
  # The four CGAL Mesh_3 instantiation units take ~15 min each to compile under ASan on 2 cores:
  # the subset replaces them by definitions that refuse (test/robustness/mesh3_unavailable.cpp), and
  # .ci/sanitize leaves out the tests that need Mesh_3. Everything else is built and tested.
  set(_cgal_vasc_mesh3_units src/volume/mesh3_image_parallel.cpp src/volume/mesh3_image_serial.cpp
      src/volume/mesh3_surface_parallel.cpp src/volume/mesh3_surface_serial.cpp)
  list(REMOVE_ITEM CGAL_VASC_SOURCES ${_cgal_vasc_mesh3_units})
  list(APPEND CGAL_VASC_SOURCES test/robustness/mesh3_unavailable.cpp)
  message(STATUS "cgal_vasc: sanitizer subset, without the CGAL Mesh_3 units")
endif()
if(CGAL_VASC_SANITIZE)
  # The sanitizer build (.ci/sanitize): the command-line units of `vasc` (argument parsing and calls
  # into the library, where the work is done) at -O0: they compile in about half the time of -O1
  # under ASan, and the time the tests spend in them is negligible.
  file(GLOB _cgal_vasc_tool_units "${CMAKE_CURRENT_SOURCE_DIR}/tools/vasc/*.cpp")
  set_source_files_properties(${_cgal_vasc_tool_units} PROPERTIES COMPILE_OPTIONS -O0)
endif()

# Stage: robustness (issue 10) -- bad-input table tests, regression replays of fuzzer findings;
# the sanitizer subset build. The fuzz targets are a separate small build: fuzz/CMakeLists.txt.
option(CGAL_VASC_SANITIZE_SUBSET
  "Leave out the CGAL Mesh_3 units and what needs them (volume meshers, pipeline): the CI sanitizer build" OFF)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/robustness/test_bad_input.cpp
  test/robustness/test_regressions.cpp
  test/robustness/test_corpus.cpp)
if(NOT CGAL_VASC_SANITIZE_SUBSET)
  list(APPEND CGAL_VASC_TEST_SOURCES test/robustness/test_bad_config.cpp)
else()
  # Each Mesh_3 unit takes ~15 min to compile under ASan on 2 cores; everything that calls them goes too.
  set(_cgal_vasc_not_in_subset
    src/volume/mesh3_image_parallel.cpp src/volume/mesh3_image_serial.cpp
    src/volume/mesh3_surface_parallel.cpp src/volume/mesh3_surface_serial.cpp src/volume/mesh3_mesher.cpp
    src/volume/bench_volume.cpp tools/vasc/cmd_volume.cpp test/volume/test_volume_meshers.cpp
    src/pipeline/render.cpp src/pipeline/html_report.cpp src/pipeline/pipeline_config.cpp
    src/pipeline/run_pipeline.cpp tools/vasc/cmd_pipeline.cpp tools/vasc/volume_mesher_binding.cpp
    test/pipeline/test_pipeline.cpp)
  foreach(_list CGAL_VASC_SOURCES CGAL_VASC_COMMAND_SOURCES CGAL_VASC_TEST_SOURCES)
    list(REMOVE_ITEM ${_list} ${_cgal_vasc_not_in_subset})
  endforeach()
  message(STATUS "cgal_vasc: sanitizer subset (no Mesh_3, no pipeline): ${_cgal_vasc_not_in_subset}")
endif()
if(CGAL_VASC_SANITIZE_SUBSET)
  set_source_files_properties(test/robustness/test_regressions.cpp PROPERTIES COMPILE_DEFINITIONS CGAL_VASC_FUZZ_NO_PIPELINE)
endif()

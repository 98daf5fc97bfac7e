# libFuzzer targets for every reader of cgal_vasc: a small build of its own (only the I/O sources,
# no Mesh_3), with clang:  CC=clang CXX=clang++ cmake -S fuzz -B build-fuzz && cmake --build build-fuzz -j2
# Then .ci/fuzz runs each target for a bounded time (doc/robustness.md).
cmake_minimum_required(VERSION 3.18)
project(cgal_vasc_fuzz LANGUAGES CXX C)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): CC=clang CXX=clang++")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
# Assertions on (CGAL_assertion, assert): a failed one is a finding too.
string(REPLACE "-DNDEBUG" "" CMAKE_CXX_FLAGS_RELWITHDEBINFO "${CMAKE_CXX_FLAGS_RELWITHDEBINFO}")
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
find_package(CGAL 5.5 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
find_path(NLOHMANN_JSON_INCLUDE_DIR nlohmann/json.hpp REQUIRED)
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

set(root "${CMAKE_CURRENT_SOURCE_DIR}/..")
set(sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_library(cgal_vasc_fuzz_io STATIC
  ${root}/src/core/atomic_file.cpp ${root}/src/core/logger.cpp ${root}/src/image/any_image.cpp
  ${root}/src/io/compression.cpp ${root}/src/io/data_source.cpp ${root}/src/io/image_io.cpp
  ${root}/src/io/nifti.cpp ${root}/src/io/metaimage.cpp ${root}/src/io/inrimage.cpp ${root}/src/io/vtk_image.cpp
  ${root}/src/io/surface_common.cpp ${root}/src/io/surface_io.cpp ${root}/src/io/surface_stl.cpp
  ${root}/src/io/surface_ply.cpp ${root}/src/io/surface_vtk.cpp
  ${root}/src/io/volume_io.cpp ${root}/src/io/volume_gmsh.cpp
  ${root}/src/segment/paint.cpp ${root}/src/pipeline/pipeline_config.cpp)
target_include_directories(cgal_vasc_fuzz_io PUBLIC ${root}/include ${NLOHMANN_JSON_INCLUDE_DIR})
target_link_libraries(cgal_vasc_fuzz_io PUBLIC CGAL::CGAL ZLIB::ZLIB Threads::Threads)
target_compile_options(cgal_vasc_fuzz_io PUBLIC ${sanitizers} -fsanitize=fuzzer-no-link)
target_link_options(cgal_vasc_fuzz_io PUBLIC -fsanitize=address,undefined)

# One binary for every reader; the format is chosen at run time (CGAL_VASC_FUZZ_FORMAT).
add_executable(fuzz_reader fuzz_reader.cpp)
target_link_libraries(fuzz_reader PRIVATE cgal_vasc_fuzz_io)
target_link_options(fuzz_reader PRIVATE -fsanitize=fuzzer)

# The reader part of the sanitizer suite (doc/robustness.md, "Sanitizer suite"): the unit tests of
# core and of every reader, and the replay of the fuzz seeds and regression files, linked with the
# same ASan + UBSan instrumented I/O library (so it costs only its test units). Run by .ci/fuzz.
find_package(Catch2 2 QUIET)
if(Catch2_FOUND)
  add_executable(reader_tests ${root}/test/test_main.cpp ${root}/test/core/test_core.cpp
    ${root}/test/io/test_compression.cpp ${root}/test/io/test_image_io.cpp ${root}/test/io/test_mesh_io.cpp
    ${root}/test/robustness/test_regressions.cpp ${root}/test/fixtures/kuhn_grid.cpp
    ${root}/src/io/png.cpp ${root}/src/io/mip.cpp ${root}/src/io/image_summary.cpp)
  target_include_directories(reader_tests PRIVATE ${root}/test)
  get_filename_component(_shared "${root}/../shared/data" ABSOLUTE)
  get_filename_component(_source "${root}" ABSOLUTE)
  # No vasc in this build: the tests that run the tool are in the main suite (test_io_tools.cpp).
  target_compile_definitions(reader_tests PRIVATE CGAL_VASC_SHARED_DATA="${_shared}"
    CGAL_VASC_SOURCE_DIR="${_source}" CGAL_VASC_TOOL="/nonexistent/vasc")
  target_link_libraries(reader_tests PRIVATE cgal_vasc_fuzz_io Catch2::Catch2)
endif()

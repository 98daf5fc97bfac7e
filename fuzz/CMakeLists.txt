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

cmake_minimum_required(VERSION 3.18)
project(cgal_vasc VERSION 0.1.0 DESCRIPTION "From medical images of arteries to CFD-ready finite element grids"
        LANGUAGES CXX C)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CGAL_VASC_BUILD_TESTS "Build the Catch2 test suite" ON)
option(CGAL_VASC_WITH_TETGEN "Build the TetGen adapter (AGPL, separate target)" ON)
option(CGAL_VASC_WITH_TBB "Use TBB for parallel paths (CGAL Mesh_3 parallel, image operators)" ON)
option(CGAL_VASC_ASSERTIONS "Keep assertions on in Release (tests are built this way)" ON)
option(CGAL_VASC_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

# Release with assertions on: drop -DNDEBUG so CGAL_assertion and assert stay active.
if(CGAL_VASC_ASSERTIONS)
  foreach(cfg RELEASE RELWITHDEBINFO)
    string(REPLACE "-DNDEBUG" "" CMAKE_CXX_FLAGS_${cfg} "${CMAKE_CXX_FLAGS_${cfg}}")
    string(REPLACE "-DNDEBUG" "" CMAKE_C_FLAGS_${cfg} "${CMAKE_C_FLAGS_${cfg}}")
  endforeach()
endif()
if(CGAL_VASC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
find_package(CGAL 5.5 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
find_path(NLOHMANN_JSON_INCLUDE_DIR nlohmann/json.hpp REQUIRED)
if(CGAL_VASC_WITH_TBB)
  find_package(TBB QUIET)
endif()

# Where the real data of ../shared/data lives (read in place, never copied).
set(CGAL_VASC_SHARED_DATA "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the shared real data")

# --- the stages: each cmake/stages/<stage>.cmake appends to these lists -------------------------
set(CGAL_VASC_SOURCES "")          # compiled library (default instantiations, non-template code)
set(CGAL_VASC_COMMAND_SOURCES "")  # tools/vasc/cmd_*.cpp
set(CGAL_VASC_TEST_SOURCES "")     # test/<stage>/*.cpp (few translation units)
set(CGAL_VASC_EXTRA_LIBS "")       # optional libraries the tool links (e.g. the TetGen adapter)
set(CGAL_VASC_STAGES core image io io_mesh phantom segment surface smooth improve cut volume features sizing remesh
    aft quality pipeline robustness bench)
foreach(stage IN LISTS CGAL_VASC_STAGES)
  include(cmake/stages/${stage}.cmake OPTIONAL)
endforeach()

# --- header target: cgal_vasc::cgal_vasc -------------------------------------------------------------
add_library(cgal_vasc INTERFACE)
add_library(cgal_vasc::cgal_vasc ALIAS cgal_vasc)
target_include_directories(cgal_vasc INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(cgal_vasc INTERFACE CGAL::CGAL Eigen3::Eigen Boost::boost ZLIB::ZLIB Threads::Threads)
target_compile_features(cgal_vasc INTERFACE cxx_std_17)

# --- compiled target with the default instantiations: cgal_vasc::default ---------------------------
add_library(cgal_vasc_default STATIC ${CGAL_VASC_SOURCES})
add_library(cgal_vasc::default ALIAS cgal_vasc_default)
target_link_libraries(cgal_vasc_default PUBLIC cgal_vasc)
target_include_directories(cgal_vasc_default PRIVATE ${CLI11_INCLUDE_DIR} ${NLOHMANN_JSON_INCLUDE_DIR})
if(TBB_FOUND)
  target_link_libraries(cgal_vasc_default PUBLIC TBB::tbb)
  target_compile_definitions(cgal_vasc_default PUBLIC CGAL_VASC_HAVE_TBB=1)
endif()
target_compile_options(cgal_vasc_default PRIVATE -Wall -Wextra)

# --- the command-line driver -------------------------------------------------------------------------
add_executable(vasc tools/vasc/main.cpp ${CGAL_VASC_COMMAND_SOURCES})
target_include_directories(vasc PRIVATE tools/vasc ${CLI11_INCLUDE_DIR} ${NLOHMANN_JSON_INCLUDE_DIR})
target_link_libraries(vasc PRIVATE cgal_vasc_default ${CGAL_VASC_EXTRA_LIBS})
target_compile_definitions(vasc PRIVATE CGAL_VASC_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_compile_options(vasc PRIVATE -Wall -Wextra)

# --- tests ---------------------------------------------------------------------------------------------
if(CGAL_VASC_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2 REQUIRED)
  include(Catch)
  add_executable(cgal_vasc_tests test/test_main.cpp ${CGAL_VASC_TEST_SOURCES})
  target_include_directories(cgal_vasc_tests PRIVATE test tools/vasc ${NLOHMANN_JSON_INCLUDE_DIR})
  target_link_libraries(cgal_vasc_tests PRIVATE cgal_vasc_default Catch2::Catch2 ${CGAL_VASC_EXTRA_LIBS})
  target_compile_definitions(cgal_vasc_tests PRIVATE
    CGAL_VASC_SHARED_DATA="${CGAL_VASC_SHARED_DATA}"
    CGAL_VASC_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
    CGAL_VASC_TOOL="$<TARGET_FILE:vasc>")
  add_dependencies(cgal_vasc_tests vasc)
  catch_discover_tests(cgal_vasc_tests WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}"
                       PROPERTIES TIMEOUT 1200)
endif()

# --- install and package config: find_package(cgal_vasc) ---------------------------------------------
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(DIRECTORY include/cgal_vasc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS cgal_vasc cgal_vasc_default EXPORT cgal_vascTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS vasc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT cgal_vascTargets NAMESPACE cgal_vasc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cgal_vasc)
configure_package_config_file(cmake/cgal_vascConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/cgal_vascConfig.cmake"
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cgal_vasc)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/cgal_vascConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/cgal_vascConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/cgal_vascConfigVersion.cmake"
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cgal_vasc)

# Stage: smooth (section 3.2: Taubin lambda|mu + sphere-neighbour term, Laplacian, constraints).
list(APPEND CGAL_VASC_SOURCES src/smooth/smooth_surface.cpp src/smooth/icosphere.cpp src/smooth/cgal_reference.cpp
  src/smooth/untangle.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES tools/vasc/cmd_smooth.cpp tools/vasc/surface_tool_io.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES test/smooth/test_smooth.cpp)
# The smoothing kernel's 1/sqrt need not set errno (lets the compiler inline sqrt).
set_source_files_properties(src/smooth/smooth_surface.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno")

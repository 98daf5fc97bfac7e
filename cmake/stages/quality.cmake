# Stage: quality (element quality, histograms, fidelity: Hausdorff, volume change).
list(APPEND CGAL_VASC_SOURCES src/quality/quality.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES tools/vasc/cmd_quality.cpp)

# Stage: pipeline (vasc run: configuration, orchestration, report).
list(APPEND CGAL_VASC_SOURCES
  src/pipeline/render.cpp
  src/pipeline/html_report.cpp
  src/pipeline/pipeline_config.cpp
  src/pipeline/run_pipeline.cpp)
list(APPEND CGAL_VASC_COMMAND_SOURCES
  tools/vasc/cmd_pipeline.cpp
  tools/vasc/volume_mesher_binding.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/pipeline/test_pipeline.cpp
  tools/vasc/volume_mesher_binding.cpp)

# Stage: pipeline (vasc run: configuration, orchestration, report).
list(APPEND CGAL_VASC_SOURCES
  src/pipeline/render.cpp
  src/pipeline/html_report.cpp)
list(APPEND CGAL_VASC_TEST_SOURCES
  test/pipeline/test_pipeline.cpp)

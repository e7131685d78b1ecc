# Renderer tests run on whatever GL the machine has (llvmpipe through EGL or OSMesa on CI).
add_library(gridlight_renderer_test_support STATIC test_support.cpp)
target_link_libraries(gridlight_renderer_test_support PUBLIC gridlight_renderer opencv_imgproc)
target_compile_definitions(gridlight_renderer_test_support PRIVATE GRIDLIGHT_DATA_DIR="${GRIDLIGHT_DATA_DIR}")
gridlight_set_warnings(gridlight_renderer_test_support)

gridlight_add_test(renderer_geometry_test
  SOURCES geometry_test.cpp
  LINKS gridlight_renderer_test_support opencv_calib3d
  TIMEOUT 120)

gridlight_add_test(renderer_platform_test
  SOURCES platform_test.cpp
  LINKS gridlight_renderer_test_support
  TIMEOUT 120)
# Tests the backend fallback logic directly, so it sees the private header.
if(TARGET renderer_platform_test)
  target_include_directories(renderer_platform_test PRIVATE ${PROJECT_SOURCE_DIR}/renderer/src)
endif()

gridlight_add_test(renderer_errors_test
  SOURCES errors_test.cpp
  LINKS gridlight_renderer_test_support
  TIMEOUT 120)

gridlight_add_test(renderer_occlusion_test
  SOURCES occlusion_test.cpp
  LINKS gridlight_renderer_test_support opencv_calib3d
  TIMEOUT 120)

gridlight_add_test(renderer_golden_test
  SOURCES golden_test.cpp
  LINKS gridlight_renderer_test_support opencv_imgcodecs
  TIMEOUT 120)

gridlight_add_test(renderer_memory_test
  SOURCES memory_test.cpp
  LINKS gridlight_renderer_test_support
  TIMEOUT 300)

gridlight_add_test(renderer_lifecycle_test
  SOURCES lifecycle_test.cpp
  LINKS gridlight_renderer_test_support Threads::Threads
  TIMEOUT 300)

gridlight_add_test(renderer_content_test
  SOURCES content_test.cpp
  LINKS gridlight_renderer_test_support opencv_imgcodecs opencv_videoio opencv_calib3d
  TIMEOUT 120)

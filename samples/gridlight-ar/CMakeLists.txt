# gridlight-ar: the AR sample, through the public C API only. Builds inside the Gridlight tree
# (against the gridlight_capi target) or on its own against an installed Gridlight, as an app would:
#   cmake -S samples/gridlight-ar -B build-ar -DCMAKE_PREFIX_PATH=/install/prefix && cmake --build build-ar
cmake_minimum_required(VERSION 3.22)
project(gridlight_ar LANGUAGES CXX)
if(NOT TARGET Gridlight::gridlight)
  find_package(Gridlight 0.1 REQUIRED)
endif()
add_executable(gridlight-ar gridlight_ar.cpp)
set_target_properties(gridlight-ar PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
target_compile_options(gridlight-ar PRIVATE -Wall -Wextra -Werror)
target_link_libraries(gridlight-ar PRIVATE Gridlight::gridlight)

# The bar test (headless): the virtual rig run meets the tracking bars, and its recording replays
# to the same poses. Not in sanitizer builds: the sample is a plain app, without the sanitizer
# runtime the library then needs.
if(GRIDLIGHT_BUILD_TESTS AND NOT GRIDLIGHT_SANITIZE)
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME samples_gridlight_ar_meets_the_tracking_bars_and_replays
             COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/../../tests/ar_sample_test.py
                     $<TARGET_FILE:gridlight-ar> ${CMAKE_CURRENT_BINARY_DIR}/ar-test)
    set_tests_properties(samples_gridlight_ar_meets_the_tracking_bars_and_replays PROPERTIES TIMEOUT 300)
    add_test(NAME samples_gridlight_ar_reports_bad_usage
             COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/../../tests/ar_sample_test.py --errors
                     $<TARGET_FILE:gridlight-ar> ${CMAKE_CURRENT_BINARY_DIR}/ar-errors)
    set_tests_properties(samples_gridlight_ar_reports_bad_usage PROPERTIES TIMEOUT 120)
  endif()
endif()

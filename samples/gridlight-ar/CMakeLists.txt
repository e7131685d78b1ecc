# gridlight-ar: the AR sample, through the public C API only. Builds inside the Gridlight tree
# (against the gridlight_capi target) or on its own against an installed Gridlight, as an app would:
#   cmake -S samples/gridlight-ar -B build-ar -DCMAKE_PREFIX_PATH=/install/prefix && cmake --build build-ar
cmake_minimum_required(VERSION 3.22)
project(gridlight_ar LANGUAGES CXX)
if(NOT TARGET Gridlight::gridlight)
  find_package(Gridlight 0.1 REQUIRED)
endif()
add_executable(gridlight-ar gridlight_ar.cpp windows.cpp)
set_target_properties(gridlight-ar PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
target_compile_options(gridlight-ar PRIVATE -Wall -Wextra -Werror)
target_link_libraries(gridlight-ar PRIVATE Gridlight::gridlight)

# SDL2 is optional and for this sample's windows only (the pattern on the projector, the live
# overlay); without it the sample builds and says at run time that windows are unavailable.
option(GRIDLIGHT_AR_WINDOWS "gridlight-ar: on-screen windows with SDL2 when it is installed" ON)
set(GRIDLIGHT_AR_SDL2 OFF)
if(GRIDLIGHT_AR_WINDOWS)
  find_package(SDL2 CONFIG QUIET)
  if(TARGET SDL2::SDL2)
    target_link_libraries(gridlight-ar PRIVATE SDL2::SDL2)
    set(GRIDLIGHT_AR_SDL2 ON)
  else()
    find_package(PkgConfig QUIET)
    if(PkgConfig_FOUND)
      pkg_check_modules(GRIDLIGHT_AR_SDL2_PC QUIET IMPORTED_TARGET sdl2)
      if(GRIDLIGHT_AR_SDL2_PC_FOUND)
        target_link_libraries(gridlight-ar PRIVATE PkgConfig::GRIDLIGHT_AR_SDL2_PC)
        set(GRIDLIGHT_AR_SDL2 ON)
      endif()
    endif()
  endif()
endif()
if(GRIDLIGHT_AR_SDL2)
  target_compile_definitions(gridlight-ar PRIVATE GRIDLIGHT_AR_HAVE_SDL2)
  message(STATUS "gridlight-ar: windows with SDL2")
else()
  message(STATUS "gridlight-ar: no SDL2 (libsdl2-dev), headless only")
endif()

# The bar test (headless): the virtual rig run meets the tracking bars, and its recording replays
# to the same poses. Not in sanitizer builds: the sample is a plain app, without the sanitizer
# runtime the library then needs.
if(GRIDLIGHT_BUILD_TESTS AND NOT GRIDLIGHT_SANITIZE)
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME samples_gridlight_ar_meets_the_tracking_bars_and_replays
             COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/../../tests/ar_sample_test.py
                     $<TARGET_FILE:gridlight-ar> ${CMAKE_CURRENT_BINARY_DIR}/ar-test)
    # Headless whatever the terminal it is run from: a DISPLAY would otherwise open a window.
    set_tests_properties(samples_gridlight_ar_meets_the_tracking_bars_and_replays PROPERTIES TIMEOUT 300
                         ENVIRONMENT "DISPLAY=;WAYLAND_DISPLAY=")
    add_test(NAME samples_gridlight_ar_reports_bad_usage
             COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/../../tests/ar_sample_test.py --errors
                     $<TARGET_FILE:gridlight-ar> ${CMAKE_CURRENT_BINARY_DIR}/ar-errors)
    set_tests_properties(samples_gridlight_ar_reports_bad_usage PROPERTIES TIMEOUT 120
                         ENVIRONMENT "DISPLAY=;WAYLAND_DISPLAY=")
    # The windows under Xvfb: same poses as headless, the window path taken, clear errors without
    # a display or with a wrong display index. Skipped (77) only without Xvfb or without SDL2.
    add_test(NAME samples_gridlight_ar_window_under_xvfb
             COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/../../tests/ar_window_test.py
                     $<TARGET_FILE:gridlight-ar> ${CMAKE_CURRENT_BINARY_DIR}/ar-window ${GRIDLIGHT_AR_SDL2})
    set_tests_properties(samples_gridlight_ar_window_under_xvfb PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
  endif()
endif()

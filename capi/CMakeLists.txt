# libgridlight: the stable C ABI, one shared library with the SDK linked in.
add_library(gridlight_capi SHARED
  src/c_api_support.cpp src/c_api_core.cpp src/c_api_rig.cpp src/c_api_session.cpp src/scan_function.cpp src/c_api_virtual_rig.cpp src/c_api_renderer.cpp src/c_api_platform.cpp src/c_api_video.cpp)
add_library(Gridlight::gridlight ALIAS gridlight_capi)
set_target_properties(gridlight_capi PROPERTIES
  OUTPUT_NAME gridlight
  EXPORT_NAME gridlight
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}
  C_VISIBILITY_PRESET hidden
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gridlight.map)
target_include_directories(gridlight_capi
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(gridlight_capi PRIVATE gridlight_calibration gridlight_sim gridlight_structured_light gridlight_tracking gridlight_renderer opencv_imgproc)
target_link_libraries(gridlight_capi PRIVATE opencv_imgcodecs gridlight_platform)
target_compile_definitions(gridlight_capi PRIVATE GRIDLIGHT_DATA_DIR="${GRIDLIGHT_DATA_DIR}")
target_link_options(gridlight_capi PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/gridlight.map)
# Every symbol resolved at link time, except under sanitizers: clang puts their runtime in the
# executable, not in shared libraries.
if(NOT GRIDLIGHT_SANITIZE)
  target_link_options(gridlight_capi PRIVATE -Wl,--no-undefined)
endif()
gridlight_set_warnings(gridlight_capi)
# Debug info in the C ABI's own objects lets abidiff compare struct layouts, not just symbols.
target_compile_options(gridlight_capi PRIVATE -g)

# Install: header, library, pkg-config file and a CMake package (find_package(Gridlight)).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS gridlight_capi EXPORT GridlightTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES include/gridlight/gridlight.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/gridlight)
install(EXPORT GridlightTargets NAMESPACE Gridlight:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Gridlight)
configure_package_config_file(GridlightConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/GridlightConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Gridlight)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/GridlightConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/GridlightConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/GridlightConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Gridlight)
configure_file(gridlight.pc.in ${CMAKE_CURRENT_BINARY_DIR}/gridlight.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/gridlight.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# The header is C99 and clean under -pedantic.
add_library(gridlight_header_c99_check OBJECT tests/header_c99_check.c)
target_include_directories(gridlight_header_c99_check PRIVATE include)
set_target_properties(gridlight_header_c99_check PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(gridlight_header_c99_check PRIVATE -Wall -Wextra -pedantic -Werror)

gridlight_add_test(capi_test
  SOURCES tests/capi_test.cpp
  LINKS gridlight_capi)

# Error cases of every entry point, and the inputs the fuzzers found (fuzz/regressions).
gridlight_add_test(capi_errors_test
  SOURCES tests/capi_errors_test.cpp
  LINKS gridlight_capi)

# The exported symbols must be exactly the committed list (abi/symbols.txt): adding one means
# updating the list on purpose; removing one breaks apps.
if(GRIDLIGHT_BUILD_TESTS)
  add_test(NAME capi_exported_symbols_match_the_committed_list
           COMMAND ${CMAKE_COMMAND} -DLIB=$<TARGET_FILE:gridlight_capi> -DLIST=${CMAKE_CURRENT_SOURCE_DIR}/abi/symbols.txt
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/check_symbols.cmake)
endif()

# abidiff against the committed baseline (abi/libgridlight.abi, made with abidw): additions pass,
# an incompatible change (removed symbol, changed struct layout or signature) fails.
find_program(GRIDLIGHT_ABIDIFF abidiff)
if(GRIDLIGHT_BUILD_TESTS AND GRIDLIGHT_ABIDIFF AND NOT GRIDLIGHT_SANITIZE)
  add_test(NAME capi_abi_is_compatible_with_the_baseline
           COMMAND ${CMAKE_COMMAND} -DABIDIFF=${GRIDLIGHT_ABIDIFF} -DLIB=$<TARGET_FILE:gridlight_capi>
                   -DBASELINE=${CMAKE_CURRENT_SOURCE_DIR}/abi/libgridlight.abi -DHEADERS=${CMAKE_CURRENT_SOURCE_DIR}/include
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/check_abi.cmake)
endif()


# Session entry points on frames from the C ABI's virtual rig.
gridlight_add_test(capi_session_test
  SOURCES tests/capi_session_test.cpp
  LINKS gridlight_capi gridlight_sim opencv_imgproc Threads::Threads)

# libFuzzer targets over the C ABI, each run for GRIDLIGHT_FUZZ_SECONDS as a test, starting from
# the committed seed corpus and the inputs found before (fuzz/regressions; new inputs go to a
# scratch folder, never into the repository). -timeout: an input that takes longer is a failure.
set(GRIDLIGHT_FUZZ_SECONDS 60 CACHE STRING "How long each fuzz test runs")
if(GRIDLIGHT_FUZZ)
  foreach(fuzzer rig_file_fuzzer frame_fuzzer)
    add_executable(${fuzzer} fuzz/${fuzzer}.cpp)
    target_link_libraries(${fuzzer} PRIVATE gridlight_capi)
    target_link_options(${fuzzer} PRIVATE -fsanitize=fuzzer)
    gridlight_set_warnings(${fuzzer})
  endforeach()
  add_test(NAME fuzz_rig_file_loading_runs_clean
           COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
                   sh -c "rm -rf \"$0\" && mkdir -p \"$0\" && \"$1\" -max_total_time=${GRIDLIGHT_FUZZ_SECONDS} -timeout=20 -rss_limit_mb=4096 -print_final_stats=1 \"$0\" \"$2\" \"$3\""
                   ${CMAKE_CURRENT_BINARY_DIR}/fuzz-rig $<TARGET_FILE:rig_file_fuzzer> ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/rig
                   ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regressions/rig)
  add_test(NAME fuzz_frame_ingestion_runs_clean
           COMMAND sh -c "rm -rf \"$0\" && mkdir -p \"$0\" && \"$1\" -max_total_time=${GRIDLIGHT_FUZZ_SECONDS} -timeout=20 -rss_limit_mb=4096 -print_final_stats=1 \"$0\" \"$2\" \"$3\""
                   ${CMAKE_CURRENT_BINARY_DIR}/fuzz-frame $<TARGET_FILE:frame_fuzzer> ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/frame
                   ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regressions/frame)
  set_tests_properties(fuzz_rig_file_loading_runs_clean fuzz_frame_ingestion_runs_clean PROPERTIES
                       TIMEOUT 900 LABELS fuzz)
endif()

gridlight_add_test(capi_renderer_test
  SOURCES tests/capi_renderer_test.cpp
  LINKS gridlight_capi)

# Frame sequences to video through the C ABI.
gridlight_add_test(capi_video_test
  SOURCES tests/capi_video_test.cpp
  LINKS gridlight_capi opencv_videoio)
# Frame sources and recordings through the C ABI.
gridlight_add_test(capi_platform_test
  SOURCES tests/capi_platform_test.cpp
  LINKS gridlight_capi opencv_imgcodecs opencv_videoio)
# The camera entry points against platform's emulated V4L2 device (stall, unplug, reconnect): the
# shared library hides its internals, so the test compiles the entry-point sources in and injects
# the device through capi::open_camera_source().
if(TARGET gridlight_platform_emulated_v4l2)
  gridlight_add_test(capi_platform_camera_test
    SOURCES tests/capi_platform_camera_test.cpp src/c_api_platform.cpp src/c_api_support.cpp src/c_api_core.cpp
    LINKS gridlight_platform_emulated_v4l2 gridlight_platform gridlight_sim gridlight_structured_light gridlight_calibration
          opencv_imgproc)
  target_include_directories(capi_platform_camera_test PRIVATE src include)
endif()

# The C ABI's cost on a tracked frame: the same frames through gridlight::Session and
# gridlight_session_track (never run by the tests; see docs/capi.md).
gridlight_add_benchmark(capi_overhead_benchmark
  SOURCES bench/capi_overhead_benchmark.cpp
  LINKS gridlight_capi gridlight_tracking gridlight_sim gridlight_structured_light)

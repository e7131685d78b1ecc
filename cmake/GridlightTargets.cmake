# Helpers that give every Gridlight target the same warnings, layout and test wiring.

# Warnings are errors in project code only: third-party headers come in as SYSTEM includes.
# maybe-uninitialized is off: GCC 12 reports false positives inside inlined cv::Matx at -O3.
function(gridlight_set_warnings target)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Werror -Wno-error=deprecated-declarations>
    $<$<AND:$<COMPILE_LANGUAGE:CXX>,$<CXX_COMPILER_ID:GNU>>:-Wno-maybe-uninitialized>
    $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra -Werror>)
endfunction()

# Fuzzing (clang only): all code gets libFuzzer's coverage instrumentation, the fuzz targets link
# its driver. Used together with GRIDLIGHT_SANITIZE.
if(GRIDLIGHT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GRIDLIGHT_FUZZ needs clang (CC=clang CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# GRIDLIGHT_SANITIZE=ON: AddressSanitizer + UndefinedBehaviorSanitizer; =thread: ThreadSanitizer
# (scripts/tsan.sh; it cannot be combined with AddressSanitizer).
if(GRIDLIGHT_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(GRIDLIGHT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# gridlight_add_library(<name> SOURCES ... [PUBLIC_LINKS ...] [PRIVATE_LINKS ...])
# Public headers live in <module>/include/gridlight/..., everything else is private.
function(gridlight_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_LINKS;PRIVATE_LINKS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  add_library(Gridlight::${name} ALIAS ${name})
  target_include_directories(${name}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_LINKS} PRIVATE ${ARG_PRIVATE_LINKS})
  gridlight_set_warnings(${name})
endfunction()

# gridlight_add_test(<name> SOURCES ... LINKS ... [LABELS ...])
# Each test binary knows where the shared data is through GRIDLIGHT_DATA_DIR.
function(gridlight_add_test name)
  if(NOT GRIDLIGHT_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LINKS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LINKS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    GRIDLIGHT_DATA_DIR="${GRIDLIGHT_DATA_DIR}"
    GRIDLIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gridlight_set_warnings(${name})
  add_test(NAME ${name} COMMAND ${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}")
endfunction()

# gridlight_add_benchmark(<name> SOURCES ... LINKS ...): built by default, never run by ctest.
function(gridlight_add_benchmark name)
  if(NOT GRIDLIGHT_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;LINKS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LINKS} benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE GRIDLIGHT_DATA_DIR="${GRIDLIGHT_DATA_DIR}")
  gridlight_set_warnings(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/benchmarks)
endfunction()

cmake_minimum_required(VERSION 3.22)
project(Gridlight VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(GRIDLIGHT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GRIDLIGHT_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(GRIDLIGHT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# Real captures and meshes live beside the checkout, read in place (never copied).
set(GRIDLIGHT_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the shared test data (procam, oxford, meshes)")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GridlightTargets)

find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d flann video videoio ximgproc)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

if(GRIDLIGHT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()
if(GRIDLIGHT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

add_subdirectory(sdk)
add_subdirectory(renderer)
add_subdirectory(platform)
add_subdirectory(capi)
add_subdirectory(samples)
if(GRIDLIGHT_BUILD_TESTS)
  add_subdirectory(tests)
endif()

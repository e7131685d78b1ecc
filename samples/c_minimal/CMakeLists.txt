# Builds the C sample against an installed Gridlight only (find_package), as an app would:
#   cmake -S samples/c_minimal -B build-c -DCMAKE_PREFIX_PATH=/install/prefix && cmake --build build-c
cmake_minimum_required(VERSION 3.22)
project(gridlight_c_minimal LANGUAGES C)
find_package(Gridlight 0.1 REQUIRED)
add_executable(c_minimal c_minimal.c)
set_target_properties(c_minimal PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(c_minimal PRIVATE -Wall -Wextra -pedantic -Werror)
target_link_libraries(c_minimal PRIVATE Gridlight::gridlight m)

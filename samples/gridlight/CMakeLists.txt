# The `gridlight` command line: one executable, one file per subcommand (cmd_<name>.cpp), each
# registering itself with the command registry.
find_package(CLI11 REQUIRED)
file(GLOB GRIDLIGHT_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(gridlight main.cpp command_registry.cpp cli_util.cpp ${GRIDLIGHT_COMMAND_SOURCES})
target_include_directories(gridlight PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(gridlight PRIVATE GRIDLIGHT_DATA_DIR="${GRIDLIGHT_DATA_DIR}")
# Every SDK module that exists; a subcommand uses what it needs.
foreach(lib gridlight_core gridlight_geometry gridlight_calibration gridlight_sim
            gridlight_structured_light gridlight_features gridlight_tracking gridlight_renderer
            gridlight_procam_calibration gridlight_platform)
  if(TARGET ${lib})
    target_link_libraries(gridlight PRIVATE ${lib})
  endif()
endforeach()
target_link_libraries(gridlight PRIVATE CLI11::CLI11 opencv_imgcodecs opencv_imgproc)
gridlight_set_warnings(gridlight)
set_target_properties(gridlight PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# `gridlight calibrate` on rig-a against the library's result (issue 9); the test lives with the
# calibration module.
if(TARGET gridlight_procam_calibration)
  gridlight_add_test(procam_calibration_cli_test
    SOURCES ${PROJECT_SOURCE_DIR}/sdk/calibration/procam/tests/procam_cli_test.cpp
    LINKS gridlight_procam_calibration opencv_imgcodecs)
  if(TARGET procam_calibration_cli_test)
    target_compile_definitions(procam_calibration_cli_test PRIVATE GRIDLIGHT_CLI="$<TARGET_FILE:gridlight>")
    add_dependencies(procam_calibration_cli_test gridlight)
  endif()
endif()

# Projector-camera calibration from the colour grid (issue 9). A module of its own because it
# needs the grid decoder (structured_light), which itself depends on gridlight_calibration.
gridlight_add_library(gridlight_procam_calibration
  SOURCES
    src/procam_options.cpp
    src/procam_observation.cpp
    src/board_plane.cpp
    src/procam_solver.cpp
    src/bundle_adjustment.cpp
    src/procam_calibration.cpp
    src/procam_folder.cpp
    src/surface_fit.cpp
    src/procam_plot.cpp
  PUBLIC_LINKS gridlight_calibration gridlight_structured_light gridlight_core opencv_core
  PRIVATE_LINKS Eigen3::Eigen opencv_calib3d opencv_imgproc opencv_imgcodecs)

# Measures every bar of issue 9 on rig-a against its reference calibration.
add_executable(gridlight_procam_evaluate tools/procam_evaluate.cpp)
target_link_libraries(gridlight_procam_evaluate PRIVATE gridlight_procam_calibration opencv_calib3d opencv_imgcodecs)
target_compile_definitions(gridlight_procam_evaluate PRIVATE GRIDLIGHT_DATA_DIR="${GRIDLIGHT_DATA_DIR}")
gridlight_set_warnings(gridlight_procam_evaluate)


gridlight_add_test(procam_calibration_synthetic_test
  SOURCES tests/procam_synthetic_test.cpp
  LINKS gridlight_procam_calibration)

gridlight_add_test(procam_calibration_rig_a_test
  SOURCES tests/procam_rig_a_test.cpp tests/surface_fit_test.cpp
  LINKS gridlight_procam_calibration opencv_calib3d opencv_imgcodecs)
if(TARGET procam_calibration_rig_a_test)
  target_include_directories(procam_calibration_rig_a_test PRIVATE tools)
endif()

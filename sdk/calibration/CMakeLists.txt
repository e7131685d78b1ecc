gridlight_add_library(gridlight_calibration
  SOURCES src/rig_file.cpp
  PUBLIC_LINKS gridlight_geometry)

gridlight_add_test(calibration_rig_file_test
  SOURCES rig_file_test.cpp
  LINKS gridlight_calibration)

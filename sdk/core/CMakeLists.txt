gridlight_add_library(gridlight_core
  SOURCES src/error.cpp src/stage_timer.cpp
  PUBLIC_LINKS opencv_core)

gridlight_add_test(core_test
  SOURCES error_test.cpp
  LINKS gridlight_core)

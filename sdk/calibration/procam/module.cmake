# Included from sdk/CMakeLists.txt after the module loop: the procam calibration needs both
# gridlight_calibration (rig files) and gridlight_structured_light (the grid decoder), and
# structured_light itself depends on calibration, so it cannot live inside sdk/calibration.
if(TARGET gridlight_calibration AND TARGET gridlight_structured_light)
  add_subdirectory(${CMAKE_CURRENT_LIST_DIR} ${CMAKE_CURRENT_BINARY_DIR}/calibration/procam)
endif()

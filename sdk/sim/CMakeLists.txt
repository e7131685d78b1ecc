# Editing a preset re-runs the configure step, which re-embeds it.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS presets/thesis-rig.yml presets/default-scene.yml
  presets/textured-head-scene.yml)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/presets/thesis-rig.yml GRIDLIGHT_PRESET_RIG)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/presets/default-scene.yml GRIDLIGHT_PRESET_SCENE)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/presets/textured-head-scene.yml GRIDLIGHT_PRESET_HEAD_SCENE)
configure_file(src/presets.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/presets.cpp @ONLY)

gridlight_add_library(gridlight_sim
  SOURCES src/virtual_rig.cpp src/visibility_buffer.cpp src/shapes.cpp src/scene_file.cpp src/trajectory.cpp
          ${CMAKE_CURRENT_BINARY_DIR}/presets.cpp
  PUBLIC_LINKS gridlight_geometry gridlight_mesh gridlight_calibration opencv_core
  PRIVATE_LINKS opencv_imgproc opencv_imgcodecs)

gridlight_add_test(sim_test
  SOURCES virtual_rig_test.cpp
  LINKS gridlight_sim opencv_imgproc opencv_imgcodecs)

gridlight_add_benchmark(sim_benchmark
  SOURCES virtual_rig_benchmark.cpp
  LINKS gridlight_sim)

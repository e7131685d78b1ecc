# One-shot structured light: the colour-grid pattern, the grid decoder and the 3D reconstruction.
gridlight_add_library(gridlight_structured_light
  SOURCES
    src/pattern.cpp
    src/scan_result.cpp
    src/stripe_detection.cpp
    src/stripe_colours.cpp
    src/grid_topology.cpp
    src/stripe_indexing.cpp
    src/epipolar_decoding.cpp
    src/node_propagation.cpp
    src/grid_decoder.cpp
    src/reconstruction.cpp
    src/scanner.cpp
    src/debug_image.cpp
  PUBLIC_LINKS gridlight_core gridlight_geometry gridlight_mesh opencv_core
  PRIVATE_LINKS opencv_imgproc)

# Evaluation against the real captures (shared/data/procam/rig-a): prints the per-view tables.
add_executable(gridlight_sl_evaluate tools/sl_evaluate.cpp)
target_link_libraries(gridlight_sl_evaluate PRIVATE gridlight_structured_light gridlight_calibration opencv_imgcodecs opencv_imgproc)
target_compile_definitions(gridlight_sl_evaluate PRIVATE GRIDLIGHT_DATA_DIR="${GRIDLIGHT_DATA_DIR}")
gridlight_set_warnings(gridlight_sl_evaluate)

gridlight_add_test(structured_light_pattern_test
  SOURCES tests/pattern_test.cpp
  LINKS gridlight_structured_light)

# Developer view of the intermediate stages (uses the private headers on purpose).
add_executable(gridlight_sl_inspect tools/sl_inspect.cpp)
target_link_libraries(gridlight_sl_inspect PRIVATE gridlight_structured_light opencv_imgcodecs opencv_imgproc)
target_include_directories(gridlight_sl_inspect PRIVATE src)
gridlight_set_warnings(gridlight_sl_inspect)

gridlight_add_test(structured_light_real_test
  SOURCES tests/decoder_real_test.cpp
  LINKS gridlight_structured_light gridlight_calibration opencv_imgcodecs opencv_imgproc)
if(TARGET structured_light_real_test)
  target_include_directories(structured_light_real_test PRIVATE tools)
endif()

gridlight_add_test(structured_light_bad_input_test
  SOURCES tests/bad_input_test.cpp
  LINKS gridlight_structured_light gridlight_calibration opencv_imgcodecs opencv_imgproc)
if(TARGET structured_light_bad_input_test)
  target_include_directories(structured_light_bad_input_test PRIVATE tools)
endif()

# Synthetic evaluation on the virtual rig (needs gridlight_sim).
if(TARGET gridlight_sim)
  add_executable(gridlight_sl_synthetic tools/sl_synthetic.cpp)
  target_link_libraries(gridlight_sl_synthetic PRIVATE gridlight_structured_light gridlight_sim)
  target_compile_definitions(gridlight_sl_synthetic PRIVATE GRIDLIGHT_DATA_DIR="${GRIDLIGHT_DATA_DIR}")
  gridlight_set_warnings(gridlight_sl_synthetic)
  # Developer attribution of missed/mislabelled synthetic nodes to decoder stages (private headers).
  add_executable(gridlight_sl_diagnose tools/sl_diagnose.cpp)
  target_link_libraries(gridlight_sl_diagnose PRIVATE gridlight_structured_light gridlight_sim opencv_imgcodecs)
  target_include_directories(gridlight_sl_diagnose PRIVATE src)
  target_compile_definitions(gridlight_sl_diagnose PRIVATE GRIDLIGHT_DATA_DIR="${GRIDLIGHT_DATA_DIR}")
  gridlight_set_warnings(gridlight_sl_diagnose)
endif()

if(TARGET gridlight_sim)
  gridlight_add_test(structured_light_synthetic_test
    SOURCES tests/synthetic_test.cpp
    LINKS gridlight_structured_light gridlight_sim)
  if(TARGET structured_light_synthetic_test)
    target_include_directories(structured_light_synthetic_test PRIVATE tools)
  endif()
  gridlight_add_benchmark(structured_light_benchmark
    SOURCES bench/scan_benchmark.cpp
    LINKS gridlight_structured_light gridlight_calibration gridlight_sim opencv_imgcodecs)
endif()

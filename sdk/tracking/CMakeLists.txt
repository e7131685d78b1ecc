# Camera tracking against a scan: SURF keypoints of the reference frame anchored on the scanned
# surface, per-frame PnP pose with loss and recovery, optional KLT between detections.
gridlight_add_library(gridlight_tracking
  SOURCES
    src/tracking_state.cpp
    src/frame_check.cpp
    src/appearance_check.cpp
    src/surface_map.cpp
    src/surface_map_file.cpp
    src/pose_estimator.cpp
    src/pose_geometry.cpp
    src/pose_seeds.cpp
    src/pose_rivals.cpp
    src/pose_alignment.cpp
    src/similarity_votes.cpp
    src/tracker.cpp
    src/pose_smoother.cpp
    src/session.cpp
  PUBLIC_LINKS gridlight_core gridlight_geometry gridlight_structured_light gridlight_features
               opencv_core opencv_features2d
  PRIVATE_LINKS opencv_imgproc opencv_imgcodecs opencv_calib3d opencv_video opencv_flann)

# Synthetic sequences with ground truth (virtual rig) and real frames under a pure rotation, shared
# by the tests and the evaluations.
add_library(gridlight_tracking_synthetic STATIC testing/synthetic_sequences.cpp testing/sequence_evaluation.cpp
            testing/rotated_view.cpp)
target_include_directories(gridlight_tracking_synthetic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/testing)
target_link_libraries(gridlight_tracking_synthetic PUBLIC gridlight_tracking gridlight_sim gridlight_structured_light
                      PRIVATE opencv_imgproc opencv_calib3d)
gridlight_set_warnings(gridlight_tracking_synthetic)

# Full synthetic evaluation: 300 frames per sequence, 5,000 noise frames; prints the table.
add_executable(gridlight_track_synthetic_eval tools/track_synthetic_eval.cpp)
target_link_libraries(gridlight_track_synthetic_eval PRIVATE gridlight_tracking gridlight_tracking_synthetic
                      opencv_imgcodecs)
target_compile_definitions(gridlight_track_synthetic_eval PRIVATE GRIDLIGHT_DATA_DIR="${GRIDLIGHT_DATA_DIR}")
gridlight_set_warnings(gridlight_track_synthetic_eval)

gridlight_add_test(tracking_test
  SOURCES tests/surface_map_test.cpp tests/session_test.cpp tests/pose_smoother_test.cpp tests/guided_matching_test.cpp
    tests/planar_twin_test.cpp tests/cluster_seed_test.cpp tests/appearance_check_test.cpp
  LINKS gridlight_tracking gridlight_tracking_synthetic gridlight_sim gridlight_calibration opencv_imgproc opencv_imgcodecs opencv_features2d)

gridlight_add_test(tracking_sequence_test
  SOURCES tests/sequence_test.cpp
  LINKS gridlight_tracking gridlight_tracking_synthetic)

# Real-data evaluation on procam/rig-a (pure rotation warps; board pairs), through the scanner.
add_executable(gridlight_track_rig_a_eval tools/track_rig_a_eval.cpp)
target_link_libraries(gridlight_track_rig_a_eval PRIVATE gridlight_tracking gridlight_tracking_synthetic
                      gridlight_calibration opencv_imgcodecs opencv_imgproc opencv_calib3d)
target_compile_definitions(gridlight_track_rig_a_eval PRIVATE GRIDLIGHT_DATA_DIR="${GRIDLIGHT_DATA_DIR}")
gridlight_set_warnings(gridlight_track_rig_a_eval)

gridlight_add_benchmark(tracking_benchmark
  SOURCES bench/tracking_benchmark.cpp
  LINKS gridlight_tracking gridlight_tracking_synthetic opencv_imgproc opencv_calib3d opencv_features2d)

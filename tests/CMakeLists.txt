# Cross-module tests: the command line end to end.
if(TARGET gridlight)
  add_test(NAME cli_demo_writes_frames_and_ground_truth
           COMMAND ${CMAKE_COMMAND} -DGRIDLIGHT=$<TARGET_FILE:gridlight> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/demo
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_demo_test.cmake)
  set_tests_properties(cli_demo_writes_frames_and_ground_truth PROPERTIES TIMEOUT 600)
  add_test(NAME cli_reports_unbuilt_and_bad_usage
           COMMAND ${CMAKE_COMMAND} -DGRIDLIGHT=$<TARGET_FILE:gridlight> -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_errors_test.cmake)
endif()

# The C and Python samples, built against the installed library only.
find_package(Python3 COMPONENTS Interpreter)
# gridlight track on rig-a against the data's board poses, and its errors (needs the shared data).
if(TARGET gridlight AND Python3_Interpreter_FOUND AND EXISTS ${GRIDLIGHT_DATA_DIR}/procam/rig-a/calibration.yml)
  add_test(NAME cli_track_poses_real_board_views_and_refuses_bad_input
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cli_track_test.py $<TARGET_FILE:gridlight>
                   ${GRIDLIGHT_DATA_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli_track)
  set_tests_properties(cli_track_poses_real_board_views_and_refuses_bad_input PROPERTIES TIMEOUT 600)
endif()
# Not in sanitizer builds: the samples are plain apps, without the sanitizer runtime the library
# then needs.
# The C++ reference: c_minimal's flow through gridlight::Session directly.
if(TARGET gridlight_tracking AND TARGET gridlight_sim)
  add_executable(cpp_session_poses cpp_session_poses.cpp)
  target_link_libraries(cpp_session_poses PRIVATE gridlight_tracking gridlight_sim gridlight_structured_light)
  target_compile_definitions(cpp_session_poses PRIVATE GRIDLIGHT_DATA_DIR="${GRIDLIGHT_DATA_DIR}")
  gridlight_set_warnings(cpp_session_poses)
endif()
if(TARGET gridlight_capi AND TARGET cpp_session_poses AND Python3_Interpreter_FOUND AND NOT GRIDLIGHT_SANITIZE)
  add_test(NAME samples_c_python_and_cpp_report_the_same_poses
           COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DSOURCE=${PROJECT_SOURCE_DIR}
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/samples -DPYTHON=${Python3_EXECUTABLE} -DFRAMES=5
                   -DCPP=$<TARGET_FILE:cpp_session_poses>
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/samples_test.cmake)
  set_tests_properties(samples_c_python_and_cpp_report_the_same_poses PROPERTIES TIMEOUT 900)
endif()

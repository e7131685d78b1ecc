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
# Not in sanitizer builds: the samples are plain apps, without the sanitizer runtime the library
# then needs.
if(TARGET gridlight_capi AND Python3_Interpreter_FOUND AND NOT GRIDLIGHT_SANITIZE)
  add_test(NAME samples_c_and_python_report_the_same_poses
           COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DSOURCE=${PROJECT_SOURCE_DIR}
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/samples -DPYTHON=${Python3_EXECUTABLE} -DFRAMES=3
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/samples_test.cmake)
  set_tests_properties(samples_c_and_python_report_the_same_poses PROPERTIES TIMEOUT 900)
endif()

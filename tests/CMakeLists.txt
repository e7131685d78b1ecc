# Cross-module tests: the command line end to end.
if(TARGET gridlight)
  add_test(NAME cli_demo_writes_frames_and_ground_truth
           COMMAND ${CMAKE_COMMAND} -DGRIDLIGHT=$<TARGET_FILE:gridlight> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/demo
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_demo_test.cmake)
  set_tests_properties(cli_demo_writes_frames_and_ground_truth PROPERTIES TIMEOUT 600)
  add_test(NAME cli_reports_unbuilt_and_bad_usage
           COMMAND ${CMAKE_COMMAND} -DGRIDLIGHT=$<TARGET_FILE:gridlight> -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_errors_test.cmake)
endif()

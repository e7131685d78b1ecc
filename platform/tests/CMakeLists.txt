if(NOT GRIDLIGHT_BUILD_TESTS)
  return()
endif()

# The emulated V4L2 device: test-only, never part of the library.
add_library(gridlight_platform_emulated_v4l2 STATIC emulated_v4l2_device.cpp)
target_include_directories(gridlight_platform_emulated_v4l2 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gridlight_platform_emulated_v4l2 PUBLIC gridlight_platform opencv_core PRIVATE opencv_imgcodecs)
gridlight_set_warnings(gridlight_platform_emulated_v4l2)

gridlight_add_test(platform_v4l2_test
  SOURCES emulated_device_test.cpp v4l2_camera_test.cpp v4l2_faults_test.cpp v4l2_kernel_test.cpp frame_decoder_test.cpp
  LINKS gridlight_platform gridlight_platform_emulated_v4l2 opencv_imgproc opencv_imgcodecs libjpeg-turbo::turbojpeg
  TIMEOUT 120)
target_include_directories(platform_v4l2_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../src)

add_library(gridlight_platform_test_support STATIC platform_test_support.cpp)
target_include_directories(gridlight_platform_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gridlight_platform_test_support PUBLIC gridlight_sim opencv_core)
target_compile_definitions(gridlight_platform_test_support PRIVATE GRIDLIGHT_DATA_DIR="${GRIDLIGHT_DATA_DIR}")
gridlight_set_warnings(gridlight_platform_test_support)

gridlight_add_test(platform_sources_test
  SOURCES image_folder_source_test.cpp video_file_source_test.cpp virtual_rig_source_test.cpp frame_pacer_test.cpp
          source_factory_test.cpp
  LINKS gridlight_platform gridlight_platform_test_support opencv_imgcodecs opencv_videoio opencv_imgproc
  TIMEOUT 120)

gridlight_add_test(platform_recording_test
  SOURCES recording_test.cpp replay_errors_test.cpp
  LINKS gridlight_platform gridlight_platform_test_support opencv_imgcodecs
  TIMEOUT 120)

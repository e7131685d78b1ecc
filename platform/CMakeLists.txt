# Frame sources (V4L2 cameras, image folders, videos, the virtual rig), recording and replay.
# Depends on the SDK only; the SDK never depends on this.
find_package(libjpeg-turbo REQUIRED CONFIG)

gridlight_add_library(gridlight_platform
  SOURCES
    src/frame.cpp
    src/v4l2_kernel_system.cpp
    src/v4l2_io.cpp
    src/v4l2_query.cpp
    src/v4l2_mode.cpp
    src/v4l2_controls.cpp
    src/v4l2_buffers.cpp
    src/frame_decoder.cpp
    src/v4l2_camera.cpp
    src/frame_pacer.cpp
    src/to_bgr8.cpp
    src/image_folder_source.cpp
    src/video_file_source.cpp
    src/virtual_rig_source.cpp
    src/recording_format.cpp
    src/session_recorder.cpp
    src/replay_source.cpp
    src/source_factory.cpp
  PUBLIC_LINKS gridlight_core gridlight_geometry gridlight_calibration gridlight_sim opencv_core
  PRIVATE_LINKS opencv_imgproc opencv_imgcodecs opencv_videoio libjpeg-turbo::turbojpeg)


# Checks a real camera: gridlight-camera-probe --device /dev/video0 (see docs/platform.md).
add_executable(gridlight-camera-probe tools/camera_probe.cpp)
target_link_libraries(gridlight-camera-probe PRIVATE gridlight_platform)
gridlight_set_warnings(gridlight-camera-probe)
if(GRIDLIGHT_BUILD_TESTS)
  # Every machine has /dev/null, and it is no camera: the probe must say so.
  add_test(NAME platform_camera_probe_refuses_non_camera COMMAND gridlight-camera-probe --device /dev/null)
  set_tests_properties(platform_camera_probe_refuses_non_camera PROPERTIES
    PASS_REGULAR_EXPRESSION "/dev/null: not a V4L2 device" TIMEOUT 30)
  add_test(NAME platform_camera_probe_bad_size COMMAND gridlight-camera-probe --size 640)
  set_tests_properties(platform_camera_probe_bad_size PROPERTIES
    PASS_REGULAR_EXPRESSION "--size takes WIDTHxHEIGHT" TIMEOUT 30)
endif()

add_subdirectory(tests)

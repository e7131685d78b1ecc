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
  PUBLIC_LINKS gridlight_core gridlight_geometry gridlight_calibration gridlight_sim opencv_core
  PRIVATE_LINKS opencv_imgproc opencv_imgcodecs opencv_videoio libjpeg-turbo::turbojpeg)

add_subdirectory(tests)

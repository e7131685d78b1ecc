gridlight_add_library(gridlight_geometry
  SOURCES src/camera_model.cpp src/rigid_transform.cpp src/rig.cpp src/gl_camera.cpp
  PUBLIC_LINKS gridlight_core opencv_core
  PRIVATE_LINKS opencv_calib3d)

gridlight_add_test(geometry_test
  SOURCES camera_model_test.cpp rigid_transform_test.cpp rig_test.cpp gl_camera_test.cpp
  LINKS gridlight_geometry opencv_calib3d)

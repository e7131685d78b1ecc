#pragma once
// The pinhole camera of the tracking unit tests' synthetic scenes: VGA, 600 px focal length,
// no distortion.

#include "gridlight/geometry/camera_model.hpp"

namespace gridlight::test_support {

inline CameraIntrinsics vga_camera() {
  CameraIntrinsics c;
  c.image_size = {640, 480};
  c.fx = c.fy = 600.0;
  c.cx = 319.5, c.cy = 239.5;
  return c;
}

}  // namespace gridlight::test_support

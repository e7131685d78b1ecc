#pragma once
// Helpers shared by the V4L2 tests: a camera on an emulated webcam, and image comparison.

#include <opencv2/core.hpp>

#include <memory>

#include "emulated_v4l2_device.hpp"
#include "gridlight/platform/v4l2_camera.hpp"

namespace gridlight::testing {

inline V4l2CameraOptions emulated_options(cv::Size size = {640, 480}, double fps = 30.0,
                                          V4l2PixelFormat format = V4l2PixelFormat::kAny) {
  V4l2CameraOptions options;
  options.device = "/dev/video7";
  options.size = size;
  options.fps = fps;
  options.format = format;
  return options;
}

// Mean absolute difference per channel value between two BGR8 images of one size.
inline double mean_abs_diff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  const cv::Scalar m = cv::mean(diff);
  return (m[0] + m[1] + m[2]) / 3.0;
}

}  // namespace gridlight::testing

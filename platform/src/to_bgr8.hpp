#pragma once
// Any 8- or 16-bit grey, BGR or BGRA image as BGR8, the one format frames come in.

#include <opencv2/core.hpp>

namespace gridlight {

cv::Mat to_bgr8(const cv::Mat& image);

}  // namespace gridlight

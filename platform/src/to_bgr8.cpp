#include "to_bgr8.hpp"

#include <opencv2/imgproc.hpp>

#include "gridlight/core/error.hpp"

namespace gridlight {

cv::Mat to_bgr8(const cv::Mat& image) {
  cv::Mat eight = image;
  if (image.depth() == CV_16U) image.convertTo(eight, CV_8U, 1.0 / 257.0);
  else if (image.depth() != CV_8U) throw InvalidArgument("to_bgr8: only 8- and 16-bit images");
  cv::Mat bgr;
  switch (eight.channels()) {
    case 1: cv::cvtColor(eight, bgr, cv::COLOR_GRAY2BGR); return bgr;
    case 3: return eight;
    case 4: cv::cvtColor(eight, bgr, cv::COLOR_BGRA2BGR); return bgr;
    default: throw InvalidArgument("to_bgr8: images need 1, 3 or 4 channels");
  }
}

}  // namespace gridlight

#include "test_images.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace gridlight::test {

std::string data_path(const std::string& relative) { return std::string(GRIDLIGHT_DATA_DIR) + "/" + relative; }

cv::Mat grey_image(const std::string& relative) {
  cv::Mat image = cv::imread(data_path(relative), cv::IMREAD_GRAYSCALE);
  if (image.empty()) ADD_FAILURE() << "cannot read " << data_path(relative);
  return image;
}

const cv::Mat& graf_640() {
  static const cv::Mat image = [] {
    cv::Mat full = grey_image("oxford/graf/img1.ppm"), out;
    if (!full.empty()) cv::resize(full, out, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
    return out;
  }();
  return image;
}

const cv::Mat& box() {
  static const cv::Mat image = grey_image("images/opencv_samples/box.png");
  return image;
}

}  // namespace gridlight::test

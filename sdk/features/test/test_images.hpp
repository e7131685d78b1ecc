#pragma once
// Real photos from the shared data for the SURF tests, read once per process.

#include <opencv2/core.hpp>

#include <string>

namespace gridlight::test {

std::string data_path(const std::string& relative);
// Greyscale image; fails the calling test (ADD_FAILURE) and returns an empty Mat when unreadable.
cv::Mat grey_image(const std::string& relative);
// oxford/graf/img1 at 640x480 (INTER_AREA), the speed-bar frame; textured, ~2000 keypoints at 400.
const cv::Mat& graf_640();
// images/opencv_samples/box.png, a small real photo of a box on a desk.
const cv::Mat& box();

}  // namespace gridlight::test

#pragma once
// The SURF descriptor (Bay et al. 2008, section 4.2).

#include <opencv2/core.hpp>

#include <cstddef>
#include <vector>

#include "integral_image.hpp"

namespace gridlight::surf_detail {

// Box sums of side b at every top-left pixel, as float images, for the few small sides that most
// keypoints use: reading four of them replaces reading sixteen integral entries per patch cell.
struct BoxImages {
  static constexpr int kMaxSide = 8;
  int width = 0;                            // row stride of every image (the frame's width)
  std::vector<float> image[kMaxSide + 1];  // image[b]: box sums of side b, or empty
};

// Fills the box images worth having for describing `keypoints` (a side used by enough of them to
// pay for the image); the others are left empty.
void prepare_box_images(const IntegralImage& ii, const std::vector<cv::KeyPoint>& keypoints, BoxImages& out);

// Writes the descriptors of keypoints [begin, end) into rows [begin, end) of `descriptors`
// (CV_32F, 64 or 128 columns). A 20s square on the keypoint's angle (0 when upright) is split into
// 4x4 sub-regions of 5x5 samples of Haar responses (side 2s) in the keypoint's frame, Gaussian
// weighted (sigma 4.5s). Samples whose wavelet leaves the image contribute nothing.
void describe_keypoints(const IntegralImage& ii, const std::vector<cv::KeyPoint>& keypoints, std::size_t begin,
                        std::size_t end, bool extended, bool upright, const BoxImages& boxes, cv::Mat& descriptors);

}  // namespace gridlight::surf_detail

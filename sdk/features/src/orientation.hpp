#pragma once
// Dominant orientation of a SURF keypoint (Bay et al. 2008, section 4.1).

#include <opencv2/core.hpp>

#include <cstddef>
#include <vector>

#include "integral_image.hpp"

namespace gridlight::surf_detail {

// Sets keypoints[i].angle (degrees, [0, 360), image coordinates) for i in [begin, end) from the
// Gaussian-weighted Haar responses in a radius-6s disc; the 60-degree window with the longest
// summed response vector wins. A keypoint with no usable response (flat, or the disc outside the
// image) gets angle 0.
void assign_orientations(const IntegralImage& ii, std::vector<cv::KeyPoint>& keypoints, std::size_t begin,
                         std::size_t end);

}  // namespace gridlight::surf_detail

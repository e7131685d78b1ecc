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

// atan2(y, x) in degrees in [0, 360), accurate to about 0.01 degree; 0 for (0, 0).
float fast_atan2_degrees(float y, float x);

}  // namespace gridlight::surf_detail

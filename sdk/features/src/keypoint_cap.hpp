#pragma once
// Keeping the strongest keypoints without letting one textured corner take them all.

#include <opencv2/core.hpp>

#include <vector>

namespace gridlight::surf_detail {

// Keeps at most max_keypoints (> 0) of `keypoints`: the image is cut into a grid of about
// max_keypoints / 8 cells (at most 16 x 16), each keeps its strongest floor(max / cells), and the
// slots left go to the strongest of the rest. Ties in response break by position then size, so
// the result is deterministic. The survivors keep their original relative order.
void cap_keypoints(std::vector<cv::KeyPoint>& keypoints, int max_keypoints, cv::Size image_size);

}  // namespace gridlight::surf_detail

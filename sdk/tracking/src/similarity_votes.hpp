#pragma once
// Hough voting of candidate matches for the 2D similarity (turn, scale, shift) between the
// reference image and a frame, after Lowe (IJCV 2004, section 7.3). Internal to gridlight_tracking.
//
// Each pair (reference keypoint, frame keypoint) implies a similarity from its keypoints' angle
// difference, size ratio and positions; it votes for where that similarity puts the reference
// image's centre, in bins of turn, log-scale and position, into the two nearest bins of each
// dimension (16 bins), so that a cluster is not split at a bin edge. Right matches of a view the
// similarity roughly describes (a camera turning, rolling, moving in depth in front of a surface)
// fall in one bin; on repetitive texture wrong matches are scattered over many, each look-alike
// corner at its own offset. A bin is only a candidate set: PnP inside RANSAC judges it.

#include <opencv2/core.hpp>

#include <utility>
#include <vector>

namespace gridlight::detail {

struct SimilarityVoteBins {
  double turn_deg = 30.0;     // bin width of the keypoint angle difference
  double scale_factor = 2.0;  // bin width of the size ratio, as a factor
  double position_px = 80.0;  // bin width of the predicted reference centre, pixels
};

// `pairs` are (reference index, frame index). Returns the pair indices of the `max_clusters`
// bins with the most distinct frame keypoints (at least `min_members`), most first. A keypoint
// with a negative angle (no orientation) counts as angle 0.
std::vector<std::vector<int>> similarity_clusters(const std::vector<cv::KeyPoint>& reference,
                                                  const std::vector<cv::KeyPoint>& frame,
                                                  const std::vector<std::pair<int, int>>& pairs,
                                                  const cv::Point2f& reference_centre, const SimilarityVoteBins& bins,
                                                  int max_clusters, int min_members);

}  // namespace gridlight::detail

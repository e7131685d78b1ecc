#pragma once
// Feature quality on image pairs with a known homography: the Oxford affine-region protocol
// (Mikolajczyk et al., IJCV 2005) exactly as ../shared/data/oxford/REFERENCE.md states it, so that
// figures for gridlight::Surf, cv::SIFT, cv::ORB and the original SURF can be set side by side.
// Works with any detector/descriptor; the tests, surf_oxford_eval and docs/features.md use it.

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace gridlight {

struct PairProtocol {
  double repeat_distance_px = 2.5;   // projected position within this of a keypoint of the other image
  double repeat_size_ratio = 1.5;    // and sizes (img1's scaled by sqrt|det J_H|) within this factor
  double ratio_test = 0.7;           // 2-NN match kept when best < ratio_test * second best
  double correct_distance_px = 3.0;  // a match is correct when H(img1 point) is this close
};

struct PairScore {
  int keypoints1 = 0;
  int keypoints2 = 0;
  double repeatability_percent = 0.0;
  int matches = 0;
  int correct = 0;
  double precision_percent = 0.0;  // 100 * correct / matches, 0 without matches
};

// Maps img1 pixels to img2 pixels.
cv::Point2d apply_homography(const cv::Matx33d& h, const cv::Point2d& p);

// repeat% of the protocol: keypoints of each image that land inside the other form the visible
// sets; a visible keypoint repeats when one of the other image's is within repeat_distance_px of
// its projection with sizes agreeing; min(repeated1, repeated2) / min(visible1, visible2) * 100.
double repeatability_percent(const std::vector<cv::KeyPoint>& keypoints1, cv::Size size1,
                             const std::vector<cv::KeyPoint>& keypoints2, cv::Size size2, const cv::Matx33d& h12,
                             const PairProtocol& protocol = {});

// The whole protocol for one pair. norm: cv::NORM_L2 for float descriptors, cv::NORM_HAMMING for
// binary ones. Descriptors are rows matching the keypoints.
PairScore evaluate_pair(const std::vector<cv::KeyPoint>& keypoints1, const cv::Mat& descriptors1, cv::Size size1,
                        const std::vector<cv::KeyPoint>& keypoints2, const cv::Mat& descriptors2, cv::Size size2,
                        const cv::Matx33d& h12, int norm, const PairProtocol& protocol = {});

// --- The Oxford data set as it lies in ../shared/data/oxford ---------------------------------

// bark, bikes, boat, graf, leuven, wall.
const std::vector<std::string>& oxford_sets();
// <oxford_dir>/<set>/img<index>.ppm (boat: .pgm), index 1..6.
std::string oxford_image_path(const std::string& oxford_dir, const std::string& set, int index);
// Reads <oxford_dir>/<set>/H1to<index>p (nine numbers, row-major). Throws gridlight::FileError.
cv::Matx33d read_oxford_homography(const std::string& oxford_dir, const std::string& set, int index);

struct ReferenceRow {
  std::string set;
  int image = 0;  // the pair is 1-image
  PairScore score;
};

// Parses the table of REFERENCE.md (rows "| set | 1-N | kp1 | kpN | repeat% | matches | correct |
// precision% |"). Throws gridlight::FileError when the file is missing or holds no such row.
std::vector<ReferenceRow> read_reference_table(const std::string& path);

// The quality bar of issue 4: where the reference finds at least min_reference_correct correct
// matches, ours finds at least correct_fraction of them, with precision at most
// precision_slack_points below the reference's.
struct QualityBar {
  int min_reference_correct = 50;
  double correct_fraction = 0.95;
  double precision_slack_points = 2.0;
};

struct BarVerdict {
  bool applies = false;
  bool enough_correct = true;
  bool precise_enough = true;
  bool holds() const { return !applies || (enough_correct && precise_enough); }
};

BarVerdict check_bar(const PairScore& ours, const PairScore& reference, const QualityBar& bar = {});

}  // namespace gridlight

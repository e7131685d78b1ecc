#pragma once
// Pieces of the pose estimator shared by its source files (solving and refinement, the frame
// keypoint grid, a seed's pairs): private to the tracking library.

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <optional>
#include <unordered_map>
#include <vector>

#include "gridlight/tracking/pose_estimator.hpp"

namespace gridlight::detail {

inline cv::Mat K_of(const CameraIntrinsics& c) { return cv::Mat(c.K(), true); }

inline cv::TermCriteria lm_criteria(int iterations) {
  return cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, iterations, FLT_EPSILON);
}

// The Laplacian sign our SURF stores in class_id: keypoints of opposite signs never match.
inline int sign_bucket(const cv::KeyPoint& kp) { return kp.class_id > 0 ? 1 : 0; }

inline int solver_flag(MinimalSolver s) {
  switch (s) {
    case MinimalSolver::kP3P: return cv::SOLVEPNP_P3P;
    case MinimalSolver::kAP3P: return cv::SOLVEPNP_AP3P;
    case MinimalSolver::kEPnP: return cv::SOLVEPNP_EPNP;
  }
  return cv::SOLVEPNP_AP3P;
}

// Reprojection error of each pair at `pose`, px, through the camera's distortion.
inline std::vector<double> residuals(const std::vector<cv::Point3f>& points, const std::vector<cv::Point2f>& pixels,
                                     const CameraIntrinsics& camera, const RigidTransform& pose) {
  std::vector<cv::Point2f> projected;
  const cv::Vec3d rvec = pose.rodrigues();
  cv::projectPoints(points, rvec, pose.t, K_of(camera), camera.distortion_mat(), projected);
  std::vector<double> r(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) r[i] = cv::norm(projected[i] - pixels[i]);
  return r;
}

// The descriptor cap of guided matching around a pose: `factor` x the median descriptor distance
// of the matches the pose stands on (0 when there are none).
inline float descriptor_cap(std::vector<float> distances, double factor) {
  if (distances.empty()) return 0.0f;
  std::nth_element(distances.begin(), distances.begin() + distances.size() / 2, distances.end());
  return static_cast<float>(factor) * distances[distances.size() / 2];
}

// One match per key (`key_of(match)`: its map point or its frame keypoint), the closest in
// descriptor, in the order the keys first appear.
template <class MatchT, class KeyOf>
std::vector<MatchT> closest_per_key(const std::vector<MatchT>& matches, const KeyOf& key_of) {
  std::unordered_map<int, std::size_t> slot;
  std::vector<MatchT> unique;
  for (const MatchT& m : matches) {
    const auto [it, added] = slot.emplace(key_of(m), unique.size());
    if (added) {
      unique.push_back(m);
    } else if (m.distance < unique[it->second].distance) {
      unique[it->second] = m;
    }
  }
  return unique;
}

// The pairs within `threshold_of(i)` px of where `cam_from_world` puts them, and their RMS.
template <class ThresholdOf>
RefinedPose recount_inliers(const std::vector<cv::Point3f>& points, const std::vector<cv::Point2f>& pixels,
                            const CameraIntrinsics& camera, const RigidTransform& cam_from_world,
                            const ThresholdOf& threshold_of) {
  RefinedPose out;
  out.cam_from_world = cam_from_world;
  const std::vector<double> r = residuals(points, pixels, camera, cam_from_world);
  double sum = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (r[i] < threshold_of(i)) {
      out.inliers.push_back(static_cast<int>(i));
      sum += r[i] * r[i];
    }
  }
  out.rms_px = out.inliers.empty() ? 0.0 : std::sqrt(sum / out.inliers.size());
  return out;
}

// refine_pose with an inlier threshold per pair (`threshold_of(i)`, px).
template <class ThresholdOf>
RefinedPose refine_pose_with(const std::vector<cv::Point3f>& points, const std::vector<cv::Point2f>& pixels,
                             const CameraIntrinsics& camera, const RigidTransform& cam_from_world,
                             const ThresholdOf& threshold_of, int lm_iterations) {
  RefinedPose out;
  out.cam_from_world = cam_from_world;
  // Two rounds: the first refinement may pull in or push out points near the threshold.
  for (int round = 0; round < 2; ++round) {
    const std::vector<double> r = residuals(points, pixels, camera, out.cam_from_world);
    std::vector<cv::Point3f> in_points;
    std::vector<cv::Point2f> in_pixels;
    for (std::size_t i = 0; i < r.size(); ++i) {
      if (r[i] < threshold_of(i)) {
        in_points.push_back(points[i]);
        in_pixels.push_back(pixels[i]);
      }
    }
    if (in_points.size() < 4) break;
    out.cam_from_world = fit_pose_lm(in_points, in_pixels, camera, out.cam_from_world, lm_iterations);
  }
  return recount_inliers(points, pixels, camera, out.cam_from_world, threshold_of);
}

// The RANSAC inliers solved again by SQPnP and refined on all the pairs: cv::solvePnPRansac
// finishes its P3P/AP3P winner with EPnP on the inliers, which on a planar handful can land far
// off. Nothing when SQPnP fails.
std::optional<RefinedPose> resolve_by_sqpnp(const std::vector<cv::Point3f>& points,
                                            const std::vector<cv::Point2f>& pixels, const cv::Mat& ransac_inliers,
                                            const CameraIntrinsics& camera, double threshold_px, int lm_iterations);

// A seed's inlier pairs, whether they spread over `side` pixels in both image directions, and
// the descriptor cap of guided matching from it (`factor` x their median distance).
struct SeedPairs {
  std::vector<cv::Point3f> points;
  std::vector<cv::Point2f> pixels;
  bool spread = false;
  float max_distance = 0;
};

template <class MatchT>
SeedPairs seed_pairs(const RefinedPose& seed, const std::vector<cv::Point3f>& points,
                     const std::vector<cv::Point2f>& pixels, const std::vector<MatchT>& matches, double side,
                     double factor) {
  SeedPairs out;
  std::vector<float> distance;
  float min_x = 1e30f, min_y = 1e30f, max_x = -1e30f, max_y = -1e30f;
  for (int i : seed.inliers) {
    out.points.push_back(points[i]);
    out.pixels.push_back(pixels[i]);
    distance.push_back(matches[i].distance);
    min_x = std::min(min_x, pixels[i].x), max_x = std::max(max_x, pixels[i].x);
    min_y = std::min(min_y, pixels[i].y), max_y = std::max(max_y, pixels[i].y);
  }
  out.spread = !distance.empty() && max_x - min_x >= side && max_y - min_y >= side;
  out.max_distance = descriptor_cap(std::move(distance), factor);
  return out;
}

// Frame keypoints bucketed on a grid of radius-sized cells, so that the keypoints within the
// radius of a point are found by looking at the 3x3 cells around it.
class KeypointGrid {
 public:
  KeypointGrid(const std::vector<cv::KeyPoint>& keypoints, const cv::Size& image, double radius)
      : keypoints_(keypoints), r_(radius), r2_(radius * radius),
        gw_(static_cast<int>(image.width / radius) + 1), gh_(static_cast<int>(image.height / radius) + 1),
        cells_(static_cast<std::size_t>(gw_) * gh_) {
    for (std::size_t i = 0; i < keypoints.size(); ++i) {
      const int cx = static_cast<int>(keypoints[i].pt.x / r_), cy = static_cast<int>(keypoints[i].pt.y / r_);
      if (cx >= 0 && cy >= 0 && cx < gw_ && cy < gh_) cells_[cy * gw_ + cx].push_back(static_cast<int>(i));
    }
  }
  // Calls visit(i) for each keypoint i within the radius of p, until it returns true.
  template <typename Visit>
  void near(const cv::Point2f& p, Visit&& visit) const {
    near_within(p, r2_, visit);
  }
  // The same within a smaller radius (squared; at most the grid's).
  template <typename Visit>
  void near_within(const cv::Point2f& p, double r2, Visit&& visit) const {
    if (!(p.x >= -r_ && p.y >= -r_ && p.x < (gw_ + 1) * r_ && p.y < (gh_ + 1) * r_)) return;
    const int cx = static_cast<int>(std::floor(p.x / r_)), cy = static_cast<int>(std::floor(p.y / r_));
    for (int y = std::max(0, cy - 1); y <= std::min(gh_ - 1, cy + 1); ++y) {
      for (int x = std::max(0, cx - 1); x <= std::min(gw_ - 1, cx + 1); ++x) {
        for (int i : cells_[y * gw_ + x]) {
          const double dx = keypoints_[i].pt.x - p.x, dy = keypoints_[i].pt.y - p.y;
          if (dx * dx + dy * dy <= r2 && visit(i)) return;
        }
      }
    }
  }

 private:
  const std::vector<cv::KeyPoint>& keypoints_;
  double r_, r2_;
  int gw_, gh_;
  std::vector<std::vector<int>> cells_;
};

}  // namespace gridlight::detail

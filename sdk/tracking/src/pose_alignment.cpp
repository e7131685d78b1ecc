// Alignment by appearance (step 3c'): a pose refused for its conditioning refined on its keypoint
// inliers and the map's appearance patches located in the frame.
#include "gridlight/tracking/pose_estimator.hpp"

#include <algorithm>
#include <cmath>

#include "pose_solving.hpp"
#include "row_selection.hpp"

namespace gridlight {

using namespace detail;  // the estimator's private pieces (pose_solving.hpp)

PoseEstimator::PatchAlignment PoseEstimator::align_on_patches(const cv::Mat& frame_half, const RigidTransform& start,
                                                              std::vector<cv::Point3f> joint_points,
                                                              std::vector<cv::Point2f> joint_pixels) const {
  const std::size_t keypoint_pairs = joint_points.size();
  const auto threshold = [&](std::size_t i) {
    // Keypoints at the RANSAC threshold, patches at their own: they are located to a fraction of
    // a pixel, and a looser threshold lets a pose percents off gather the patches near its keypoints.
    return i < keypoint_pairs ? options_.ransac_threshold_px : options_.alignment_threshold_px;
  };
  PatchAlignment out;
  out.pose.cam_from_world = start;
  for (int round = 0; round < options_.alignment_rounds; ++round) {
    const AppearanceLocation located = appearance_.locate(frame_half, out.pose.cam_from_world, options_.alignment);
    out.visible = located.visible;
    if (static_cast<int>(located.matches.size()) < options_.alignment_min_patches) return PatchAlignment{};
    joint_points.resize(keypoint_pairs);
    joint_pixels.resize(keypoint_pairs);
    for (const AppearanceMatch& m : located.matches) {
      joint_points.push_back(m.point);
      joint_pixels.push_back(m.pixel);
    }
    out.pose = refine_pose_with(joint_points, joint_pixels, map_->camera, out.pose.cam_from_world, threshold,
                                options_.lm_iterations);
    if (out.pose.inliers.size() < 4) return PatchAlignment{};
  }
  // The pairs of the last round's search that the final pose fits.
  for (int i : out.pose.inliers) out.patches += static_cast<std::size_t>(i) >= keypoint_pairs ? 1 : 0;
  out.sigma = pose_sigma(out.pose, joint_points, map_->camera);
  out.aligned = true;
  return out;
}

bool PoseEstimator::holds_on_patches(const PatchAlignment& a) const {
  return a.aligned && a.patches >= options_.alignment_min_patches &&
         a.patches >= options_.alignment_min_fraction * a.visible;
}

AppearanceScore PoseEstimator::located_score(const cv::Mat& frame_half, const RigidTransform& pose) const {
  const AppearanceLocation located = appearance_.locate(frame_half, pose, options_.alignment);
  AppearanceScore out;
  out.visible = located.visible;
  if (located.matches.empty()) return out;
  std::vector<cv::Point3f> points;
  std::vector<cv::Point2f> pixels;
  for (const AppearanceMatch& m : located.matches) {
    points.push_back(m.point);
    pixels.push_back(m.pixel);
  }
  for (double r : residuals(points, pixels, map_->camera, pose)) out.agreeing += r < options_.alignment_threshold_px;
  return out;
}

std::optional<PoseEstimator::AlignedPose> PoseEstimator::align_by_appearance(AppearanceFrame& frame,
                                                                          const RefinedPose& refined,
                                                                          const std::vector<cv::Point3f>& points,
                                                                          const std::vector<cv::Point2f>& pixels,
                                                                          double limit, PoseEstimate& est) const {
  const PatchAlignment joint = align_on_patches(frame.half_resolution(), refined.cam_from_world,
                                                detail::select_items(points, refined.inliers),
                                                detail::select_items(pixels, refined.inliers));
  if (!joint.aligned) return std::nullopt;
  est.aligned_patches = joint.patches;
  est.alignment_visible = joint.visible;
  if (!holds_on_patches(joint)) return std::nullopt;
  AlignedPose out;
  out.sigma = joint.sigma;
  if (!(out.sigma.position_percent <= limit)) return std::nullopt;
  if (options_.max_rotation_sigma_deg > 0 && !(out.sigma.rotation_deg <= options_.max_rotation_sigma_deg)) {
    return std::nullopt;
  }
  // The keypoint pairs, recounted on the aligned pose: it must keep most of what it started from.
  out.pose = recount_inliers(points, pixels, map_->camera, joint.pose.cam_from_world,
                             [&](std::size_t) { return options_.ransac_threshold_px; });
  if (out.pose.inliers.empty() ||
      !(out.pose.inliers.size() >= options_.weak_seed_kept_fraction * refined.inliers.size())) {
    return std::nullopt;
  }
  return out;
}

}  // namespace gridlight

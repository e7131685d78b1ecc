#include "gridlight/tracking/pose_estimator.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/flann.hpp>

#include <algorithm>
#include <cmath>
#include <cfloat>
#include <climits>
#include <cstdint>
#include <limits>
#include <unordered_map>

#include "gridlight/core/error.hpp"
#include "gridlight/features/surf.hpp"
#include "plane_fit.hpp"
#include "row_selection.hpp"
#include "similarity_votes.hpp"

namespace gridlight {

using detail::fit_plane;
using detail::PlaneFit;

void PoseEstimatorOptions::check() const {
  if (!(ratio > 0 && ratio <= 1)) throw InvalidArgument("pose: ratio must be in (0, 1]");
  if (ransac_iterations < 1) throw InvalidArgument("pose: ransac_iterations must be >= 1");
  if (!(ransac_threshold_px > 0)) throw InvalidArgument("pose: ransac_threshold_px must be > 0");
  if (!(ransac_confidence > 0 && ransac_confidence < 1)) throw InvalidArgument("pose: ransac_confidence must be in (0, 1)");
  if (min_matches < 4) throw InvalidArgument("pose: min_matches must be >= 4");
  if (min_inliers < 4) throw InvalidArgument("pose: min_inliers must be >= 4");
  if (good_inliers < min_inliers) throw InvalidArgument("pose: good_inliers must be >= min_inliers");
  if (!(min_inlier_ratio >= 0 && min_inlier_ratio <= 1)) throw InvalidArgument("pose: min_inlier_ratio must be in [0, 1]");
  if (!(max_rms_px > 0)) throw InvalidArgument("pose: max_rms_px must be > 0");
  if (!(min_spread_fraction >= 0 && min_spread_fraction < 1)) {
    throw InvalidArgument("pose: min_spread_fraction must be in [0, 1)");
  }
  if (!(colocated_px >= 0)) throw InvalidArgument("pose: colocated_px must be >= 0");
  if (candidate_k < 0 || candidate_k > 16) throw InvalidArgument("pose: candidate_k must be in [0, 16]");
  if (seed_inliers < 4 || seed_inliers > min_inliers) {
    throw InvalidArgument("pose: seed_inliers must be in [4, min_inliers]");
  }
  if (!(max_rotation_sigma_deg >= 0)) throw InvalidArgument("pose: max_rotation_sigma_deg must be >= 0");
  if (!(min_refined_fraction >= 0 && min_refined_fraction <= 1)) {
    throw InvalidArgument("pose: min_refined_fraction must be in [0, 1]");
  }
  if (min_support_inliers < min_inliers) throw InvalidArgument("pose: min_support_inliers must be >= min_inliers");
  if (!(max_position_sigma_percent >= 0)) throw InvalidArgument("pose: max_position_sigma_percent must be >= 0");
  if (!(guided_radius_px > 0)) throw InvalidArgument("pose: guided_radius_px must be > 0");
  if (!(guided_ratio > 0 && guided_ratio <= 1)) throw InvalidArgument("pose: guided_ratio must be in (0, 1]");
  if (!(guided_distance_factor > 0)) throw InvalidArgument("pose: guided_distance_factor must be > 0");
  if (guided_rounds < 1 || guided_rounds > 8) throw InvalidArgument("pose: guided_rounds must be in [1, 8]");
  if (weak_seed_inliers < 4 || weak_seed_inliers > min_inliers) {
    throw InvalidArgument("pose: weak_seed_inliers must be in [4, min_inliers]");
  }
  if (!(weak_seed_spread_fraction >= 0 && weak_seed_spread_fraction < 1)) {
    throw InvalidArgument("pose: weak_seed_spread_fraction must be in [0, 1)");
  }
  if (!(weak_radius_base_px > 0)) throw InvalidArgument("pose: weak_radius_base_px must be > 0");
  if (!(weak_radius_sigmas >= 0)) throw InvalidArgument("pose: weak_radius_sigmas must be >= 0");
  if (!(weak_radius_max_px >= weak_radius_base_px && weak_radius_max_px <= 64)) {
    throw InvalidArgument("pose: weak_radius_max_px must be in [weak_radius_base_px, 64]");
  }
  if (weak_rounds < 1 || weak_rounds > 8) throw InvalidArgument("pose: weak_rounds must be in [1, 8]");
  if (weak_min_inliers < min_inliers) throw InvalidArgument("pose: weak_min_inliers must be >= min_inliers");
  if (!(weak_seed_kept_fraction >= 0 && weak_seed_kept_fraction <= 1)) {
    throw InvalidArgument("pose: weak_seed_kept_fraction must be in [0, 1]");
  }
  if (lm_iterations < 1 || lm_iterations > 1000) throw InvalidArgument("pose: lm_iterations must be in [1, 1000]");
  if (!(rival_sigmas >= 0)) throw InvalidArgument("pose: rival_sigmas must be >= 0");
  if (!(evidence_radius_px > 0)) throw InvalidArgument("pose: evidence_radius_px must be > 0");
  if (rival_k < 1 || rival_k > 64) throw InvalidArgument("pose: rival_k must be in [1, 64]");
  if (cluster_seed && candidate_k < 1) throw InvalidArgument("pose: cluster_seed needs candidate_k >= 1");
  if (!(cluster_turn_bin_deg >= 1 && cluster_turn_bin_deg <= 360)) {
    throw InvalidArgument("pose: cluster_turn_bin_deg must be in [1, 360]");
  }
  if (!(cluster_scale_bin > 1)) throw InvalidArgument("pose: cluster_scale_bin must be > 1");
  if (!(cluster_position_bin_fraction > 0 && cluster_position_bin_fraction <= 1)) {
    throw InvalidArgument("pose: cluster_position_bin_fraction must be in (0, 1]");
  }
  if (cluster_peaks < 1 || cluster_peaks > 16) throw InvalidArgument("pose: cluster_peaks must be in [1, 16]");
  if (cluster_ransac_iterations < 1) throw InvalidArgument("pose: cluster_ransac_iterations must be >= 1");
  if (cluster_seed_inliers < 4 || cluster_seed_inliers > min_inliers) {
    throw InvalidArgument("pose: cluster_seed_inliers must be in [4, min_inliers]");
  }
  if (!(cluster_distinct_px > 0)) throw InvalidArgument("pose: cluster_distinct_px must be > 0");
  if (!(cluster_rival_sigmas >= 0)) throw InvalidArgument("pose: cluster_rival_sigmas must be >= 0");
  if (!(appearance_min_correlation > -1 && appearance_min_correlation < 1)) {
    throw InvalidArgument("pose: appearance_min_correlation must be in (-1, 1)");
  }
  if (!(appearance_max_view_angle_deg > 0 && appearance_max_view_angle_deg < 90)) {
    throw InvalidArgument("pose: appearance_max_view_angle_deg must be in (0, 90)");
  }
  if (appearance_min_visible < 1) throw InvalidArgument("pose: appearance_min_visible must be >= 1");
  if (!(appearance_rival_margin > 0 && appearance_rival_margin <= 1)) {
    throw InvalidArgument("pose: appearance_rival_margin must be in (0, 1]");
  }
  if (alignment_rounds < 1) throw InvalidArgument("pose: alignment_rounds must be >= 1");
  if (!(alignment_threshold_px > 0)) throw InvalidArgument("pose: alignment_threshold_px must be > 0");
  if (alignment_min_patches < 4) throw InvalidArgument("pose: alignment_min_patches must be >= 4");
  if (!(alignment_min_fraction >= 0 && alignment_min_fraction <= 1)) {
    throw InvalidArgument("pose: alignment_min_fraction must be in [0, 1]");
  }
  alignment.check();
  if (!(strict_max_position_sigma_percent >= 0))
    throw InvalidArgument("pose: strict_max_position_sigma_percent must be >= 0");
  if (!(cluster_min_explained_fraction >= 0 && cluster_min_explained_fraction <= 1)) {
    throw InvalidArgument("pose: cluster_min_explained_fraction must be in [0, 1]");
  }
  if (!(cluster_support_ratio > 0 && cluster_support_ratio <= 1)) {
    throw InvalidArgument("pose: cluster_support_ratio must be in (0, 1]");
  }
}

namespace {

cv::Mat K_of(const CameraIntrinsics& c) { return cv::Mat(c.K(), true); }

cv::TermCriteria lm_criteria(int iterations) {
  return cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, iterations, FLT_EPSILON);
}

int sign_bucket(const cv::KeyPoint& kp) { return kp.class_id > 0 ? 1 : 0; }

int solver_flag(MinimalSolver s) {
  switch (s) {
    case MinimalSolver::kP3P: return cv::SOLVEPNP_P3P;
    case MinimalSolver::kAP3P: return cv::SOLVEPNP_AP3P;
    case MinimalSolver::kEPnP: return cv::SOLVEPNP_EPNP;
  }
  return cv::SOLVEPNP_AP3P;
}

std::vector<double> residuals(const std::vector<cv::Point3f>& points, const std::vector<cv::Point2f>& pixels,
                              const CameraIntrinsics& camera, const RigidTransform& pose) {
  std::vector<cv::Point2f> projected;
  const cv::Vec3d rvec = pose.rodrigues();
  cv::projectPoints(points, rvec, pose.t, K_of(camera), camera.distortion_mat(), projected);
  std::vector<double> r(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) r[i] = cv::norm(projected[i] - pixels[i]);
  return r;
}

}  // namespace

RigidTransform fit_pose_lm(const std::vector<cv::Point3f>& points, const std::vector<cv::Point2f>& pixels,
                           const CameraIntrinsics& camera, const RigidTransform& cam_from_world, int lm_iterations) {
  cv::Mat rvec(cam_from_world.rodrigues()), tvec(cam_from_world.t);
  cv::solvePnPRefineLM(points, pixels, K_of(camera), camera.distortion_mat(), rvec, tvec, lm_criteria(lm_iterations));
  return RigidTransform::from_rodrigues(cv::Vec3d(rvec), cv::Vec3d(tvec));
}

namespace {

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
  const std::vector<double> r = residuals(points, pixels, camera, out.cam_from_world);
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

}  // namespace

RefinedPose refine_pose(const std::vector<cv::Point3f>& points, const std::vector<cv::Point2f>& pixels,
                        const CameraIntrinsics& camera, const RigidTransform& cam_from_world, double threshold_px,
                        int lm_iterations) {
  return refine_pose_with(points, pixels, camera, cam_from_world, [threshold_px](std::size_t) { return threshold_px; },
                          lm_iterations);
}

namespace {

// The RANSAC inliers solved again by SQPnP and refined on all the pairs: cv::solvePnPRansac
// finishes its P3P/AP3P winner with EPnP on the inliers, which on a planar handful can land far
// off. Nothing when SQPnP fails.
std::optional<RefinedPose> resolve_by_sqpnp(const std::vector<cv::Point3f>& points,
                                            const std::vector<cv::Point2f>& pixels, const cv::Mat& ransac_inliers,
                                            const CameraIntrinsics& camera, double threshold_px, int lm_iterations) {
  std::vector<cv::Point3f> r_points;
  std::vector<cv::Point2f> r_pixels;
  for (int k = 0; k < ransac_inliers.rows; ++k) {
    r_points.push_back(points[ransac_inliers.at<int>(k)]);
    r_pixels.push_back(pixels[ransac_inliers.at<int>(k)]);
  }
  cv::Mat r, t;
  bool solved = false;
  try {
    solved = cv::solvePnP(r_points, r_pixels, K_of(camera), camera.distortion_mat(), r, t, false,
                          cv::SOLVEPNP_SQPNP) &&
             cv::checkRange(r) && cv::checkRange(t);
  } catch (const cv::Exception&) {
    solved = false;
  }
  if (!solved) return std::nullopt;
  return refine_pose(points, pixels, camera, RigidTransform::from_rodrigues(cv::Vec3d(r), cv::Vec3d(t)), threshold_px,
                     lm_iterations);
}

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
  if (!distance.empty()) {
    std::nth_element(distance.begin(), distance.begin() + distance.size() / 2, distance.end());
    out.max_distance = static_cast<float>(factor) * distance[distance.size() / 2];
  }
  return out;
}

}  // namespace

double median_depth(const RigidTransform& cam_from_world, const std::vector<cv::Point3f>& points_in_world) {
  std::vector<double> depth;
  depth.reserve(points_in_world.size());
  for (const cv::Point3f& p : points_in_world) depth.push_back(cam_from_world.apply(cv::Vec3d(p.x, p.y, p.z))[2]);
  std::nth_element(depth.begin(), depth.begin() + depth.size() / 2, depth.end());
  return depth[depth.size() / 2];
}

PoseSigma pose_sigma(const RefinedPose& pose, const std::vector<cv::Point3f>& points, const CameraIntrinsics& camera) {
  const double inf = std::numeric_limits<double>::infinity();
  if (pose.inliers.size() < 4) return {inf, inf};
  const std::vector<cv::Point3f> in_points = detail::select_items(points, pose.inliers);
  const double distance = median_depth(pose.cam_from_world, in_points);
  const cv::Vec3d rvec = pose.cam_from_world.rodrigues(), tvec = pose.cam_from_world.t;
  std::vector<cv::Point2f> projected;
  cv::Mat jacobian;  // 2N x (3 rotation, 3 translation, 4 focal/centre, distortion)
  cv::projectPoints(in_points, rvec, tvec, K_of(camera), camera.distortion_mat(), projected, jacobian);
  const cv::Mat J = jacobian.colRange(0, 6);
  cv::Mat covariance;
  if (!(distance > 0) || cv::invert(J.t() * J, covariance, cv::DECOMP_SVD) < 1e-12) return {inf, inf};
  cv::Mat eigenvalues;
  cv::eigen(covariance(cv::Rect(0, 0, 3, 3)), eigenvalues);
  PoseSigma out;
  out.rotation_deg = std::sqrt(std::max(0.0, eigenvalues.at<double>(0))) * 180.0 / CV_PI;
  // Camera centre C = -R^T t: its Jacobian in t is -R^T, in the Rodrigues vector by differences.
  cv::Mat Jc(3, 6, CV_64F);
  const cv::Vec3d centre = -(pose.cam_from_world.R.t() * tvec);
  for (int k = 0; k < 3; ++k) {
    cv::Vec3d r = rvec;
    const double h = 1e-6;
    r[k] += h;
    const cv::Vec3d c = -(rotation_from_rodrigues(r).t() * tvec);
    for (int m = 0; m < 3; ++m) Jc.at<double>(m, k) = (c[m] - centre[m]) / h;
  }
  const cv::Matx33d Rt = pose.cam_from_world.R.t();
  for (int m = 0; m < 3; ++m)
    for (int k = 0; k < 3; ++k) Jc.at<double>(m, 3 + k) = -Rt(m, k);
  cv::eigen(Jc * covariance * Jc.t(), eigenvalues);
  out.position_percent = 100.0 * std::sqrt(std::max(0.0, eigenvalues.at<double>(0))) / distance;
  return out;
}

TrackingReason verdict(const RefinedPose& pose, const std::vector<cv::Point3f>& points,
                       const std::vector<cv::Point2f>& pixels, int matches, const CameraIntrinsics& camera,
                       const PoseEstimatorOptions& o) {
  const cv::Size image_size = camera.image_size;
  const int n = static_cast<int>(pose.inliers.size());
  if (n < o.min_inliers) return TrackingReason::kTooFewInliers;
  if (matches > 0 && static_cast<double>(n) / matches < o.min_inlier_ratio) return TrackingReason::kLowInlierRatio;
  if (pose.rms_px > o.max_rms_px) return TrackingReason::kHighReprojectionError;
  float min_x = 1e30f, min_y = 1e30f, max_x = -1e30f, max_y = -1e30f;
  for (int i : pose.inliers) {
    const cv::Vec3d p = pose.cam_from_world.apply(cv::Vec3d(points[i].x, points[i].y, points[i].z));
    if (!(p[2] > 0)) return TrackingReason::kImplausiblePose;
    min_x = std::min(min_x, pixels[i].x), max_x = std::max(max_x, pixels[i].x);
    min_y = std::min(min_y, pixels[i].y), max_y = std::max(max_y, pixels[i].y);
  }
  const double side = o.min_spread_fraction * std::min(image_size.width, image_size.height);
  if (max_x - min_x < side || max_y - min_y < side) return TrackingReason::kImplausiblePose;
  if (o.max_rotation_sigma_deg > 0 || o.max_position_sigma_percent > 0) {
    const PoseSigma sigma = pose_sigma(pose, points, camera);
    if ((o.max_rotation_sigma_deg > 0 && !(sigma.rotation_deg <= o.max_rotation_sigma_deg)) ||
        (o.max_position_sigma_percent > 0 && !(sigma.position_percent <= o.max_position_sigma_percent))) {
      return TrackingReason::kAmbiguousPose;
    }
  }
  return TrackingReason::kNone;
}

namespace {

// The least-squares plane of a point set (PCA): its centroid, its axes from the largest spread
// to the smallest (rows of `axes`; the last is the normal) and the variance along each.
// IPPE gives a planar pose's two solutions, but only for exactly coplanar points: for a scanned
// board, planar to a millimetre or so, OpenCV's solvePnPGeneric returns no solution at all (and
// points merely projected onto their plane in world coordinates are still not coplanar enough
// in float). So the points are expressed in their plane's own frame, with z = 0 exactly; the two
// solutions, mapped back, are starting points, refined on the real points.
std::vector<cv::Point3f> in_plane_frame(const std::vector<cv::Point3f>& points, const RigidTransform& plane_from_world) {
  std::vector<cv::Point3f> in_plane;
  in_plane.reserve(points.size());
  for (const cv::Point3f& p : points) {
    const cv::Vec3d q = plane_from_world.apply(cv::Vec3d(p.x, p.y, p.z));
    in_plane.emplace_back(static_cast<float>(q[0]), static_cast<float>(q[1]), 0.0f);
  }
  return in_plane;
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

}  // namespace

TrackingReason resolve_planar_twin(const std::vector<cv::Point3f>& points, const std::vector<cv::Point2f>& pixels,
                                   const CameraIntrinsics& camera, const PoseEstimatorOptions& o, RefinedPose& pose,
                                   std::optional<RigidTransform>* twin) {
  if (twin) twin->reset();
  std::vector<cv::Point3f> in_points;
  std::vector<cv::Point2f> in_pixels;
  for (int i : pose.inliers) {
    in_points.push_back(points[i]);
    in_pixels.push_back(pixels[i]);
  }
  const PlaneFit plane = in_points.size() >= 4 ? fit_plane(in_points) : PlaneFit{};
  const bool planar = in_points.size() >= 4 && plane.thin(o.planar_thickness_fraction);
  if (!planar && !o.second_opinion) return TrackingReason::kNone;
  std::vector<cv::Mat> rvecs, tvecs;
  if (planar) {
    try {
      const RigidTransform plane_from_world = plane.plane_from_world();
      const std::vector<cv::Point3f> in_plane = in_plane_frame(in_points, plane_from_world);
      cv::solvePnPGeneric(in_plane, in_pixels, K_of(camera), camera.distortion_mat(), rvecs, tvecs, false, cv::SOLVEPNP_IPPE);
      for (std::size_t k = 0; k < rvecs.size(); ++k) {
        cv::Mat r, t;
        rvecs[k].convertTo(r, CV_64F);
        tvecs[k].convertTo(t, CV_64F);
        const RigidTransform cam_from_world =
            RigidTransform::from_rodrigues(cv::Vec3d(r.reshape(1, 3)), cv::Vec3d(t.reshape(1, 3))) * plane_from_world;
        rvecs[k] = cv::Mat(cam_from_world.rodrigues()).clone();
        tvecs[k] = cv::Mat(cam_from_world.t).clone();
      }
    } catch (const cv::Exception&) {
      rvecs.clear();  // IPPE refuses degenerate input; the other checks still apply
      tvecs.clear();
    }
  }
  // The second opinion: EPnP on all the final inliers, independent of the RANSAC start. LM from a
  // bad minimal solution can settle in a pose tens of degrees off that still fits every right
  // correspondence within the threshold (rig-a warp, view 07: 122 of 122 inliers right, 0.91 px,
  // 32 deg off); EPnP + LM on the same inliers lands on the true one, which fits better.
  if (o.second_opinion && in_points.size() >= 6) {
    cv::Mat r, t;
    try {
      if (cv::solvePnP(in_points, in_pixels, K_of(camera), camera.distortion_mat(), r, t, false, cv::SOLVEPNP_EPNP) &&
          cv::checkRange(r) && cv::checkRange(t)) {
        rvecs.push_back(r);
        tvecs.push_back(t);
      }
    } catch (const cv::Exception&) {
      // degenerate input: no second opinion
    }
  }
  if (rvecs.empty()) return TrackingReason::kNone;
  // The IPPE solutions, the second opinion and the current pose, each refined on the same
  // inliers; RMS over them all.
  std::vector<std::pair<double, RigidTransform>> candidates;
  auto rms_of = [&](const RigidTransform& t) {
    std::vector<cv::Point2f> proj;
    cv::projectPoints(in_points, t.rodrigues(), t.t, K_of(camera), camera.distortion_mat(), proj);
    double sum = 0;
    for (std::size_t i = 0; i < proj.size(); ++i) sum += std::pow(cv::norm(proj[i] - in_pixels[i]), 2);
    return std::sqrt(sum / proj.size());
  };
  candidates.emplace_back(rms_of(pose.cam_from_world), pose.cam_from_world);
  for (std::size_t k = 0; k < rvecs.size(); ++k) {
    cv::Mat r = rvecs[k].clone(), t = tvecs[k].clone();
    r.convertTo(r, CV_64F);
    t.convertTo(t, CV_64F);
    cv::solvePnPRefineLM(in_points, in_pixels, K_of(camera), camera.distortion_mat(), r, t, lm_criteria(o.lm_iterations));
    const RigidTransform c = RigidTransform::from_rodrigues(cv::Vec3d(r), cv::Vec3d(t));
    candidates.emplace_back(rms_of(c), c);
  }
  std::sort(candidates.begin(), candidates.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  const RigidTransform& best = candidates.front().second;
  // The nearest distinct solution (more than a degree away) is the twin.
  for (std::size_t k = 1; k < candidates.size(); ++k) {
    if (rotation_angle_between(candidates[k].second.R, best.R) < 1.0 * CV_PI / 180.0) continue;
    if (twin) *twin = candidates[k].second;
    if (candidates[k].first < o.planar_ambiguity_ratio * std::max(candidates.front().first, 0.05)) {
      return TrackingReason::kAmbiguousPose;
    }
    break;
  }
  if (rotation_angle_between(best.R, pose.cam_from_world.R) > 1e-9 || cv::norm(best.t - pose.cam_from_world.t) > 1e-9) {
    pose = refine_pose(points, pixels, camera, best, o.ransac_threshold_px, o.lm_iterations);
  }
  return TrackingReason::kNone;
}

PoseEstimator::PoseEstimator(const SurfaceMap& map, int norm, PoseEstimatorOptions options)
    : map_(&map), norm_(norm), options_(options) {
  options_.check();
  map.check();
  if (options_.appearance_check) appearance_ = AppearanceModel(map.patches, map.reference, map.camera);
  if (map.empty()) throw InvalidArgument("pose estimator: the map is empty");
  turned_.push_back(map.descriptors);
  const bool surf_layout =
      map.descriptors.type() == CV_32F && (map.descriptors.cols == 64 || map.descriptors.cols == 128);
  if (options_.quarter_turns && surf_layout) {
    for (int q = 1; q < 4; ++q) turned_.push_back(turn_surf_descriptors(map.descriptors, q));
  }
  partitions_.resize(options_.laplacian_sign_culling ? 2 : 1);
  std::vector<std::vector<int>> rows(partitions_.size());
  for (std::size_t i = 0; i < map.keypoints.size(); ++i) {
    rows[options_.laplacian_sign_culling ? sign_bucket(map.keypoints[i]) : 0].push_back(static_cast<int>(i));
  }
  for (std::size_t p = 0; p < partitions_.size(); ++p) {
    partitions_[p].map_index = rows[p];
    partitions_[p].descriptors = detail::select_rows(map.descriptors, rows[p]);
  }
}

float PoseEstimator::descriptor_distance(const cv::Mat& frame_row, int j) const {
  float best = std::numeric_limits<float>::max();
  for (const cv::Mat& turned : turned_) best = std::min(best, static_cast<float>(cv::norm(frame_row, turned.row(j), norm_)));
  return best;
}

std::vector<PoseEstimator::Match> PoseEstimator::match(const std::vector<cv::KeyPoint>& keypoints,
                                                       const cv::Mat& descriptors,
                                                       std::vector<Match>* candidates,
                                                       std::vector<Match>* rival_candidates) const {
  std::vector<Match> out;
  const std::size_t buckets = partitions_.size();
  std::vector<std::vector<int>> query_rows(buckets);
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    query_rows[buckets == 2 ? sign_bucket(keypoints[i]) : 0].push_back(static_cast<int>(i));
  }
  // Enough neighbours to skip a co-located second one and to give the candidates.
  const int ratio_k = std::max({2, options_.colocated_px > 0 ? 3 : 2, candidates ? options_.candidate_k : 0});
  const int k = std::max(ratio_k, rival_candidates ? options_.rival_k : 0);
  const double colocated2 = options_.colocated_px * options_.colocated_px;
  for (std::size_t p = 0; p < buckets; ++p) {
    const Partition& part = partitions_[p];
    if (query_rows[p].empty() || part.descriptors.rows < 2) continue;
    const cv::Mat query = detail::select_rows(descriptors, query_rows[p]);
    std::vector<std::vector<cv::DMatch>> knn;
    if (options_.matcher == MatcherKind::kFlann) {
      cv::Ptr<cv::flann::IndexParams> index =
          norm_ == cv::NORM_HAMMING ? cv::Ptr<cv::flann::IndexParams>(cv::makePtr<cv::flann::LshIndexParams>(6, 12, 1))
                                    : cv::Ptr<cv::flann::IndexParams>(cv::makePtr<cv::flann::KDTreeIndexParams>(4));
      cv::FlannBasedMatcher matcher(index, cv::makePtr<cv::flann::SearchParams>(64));
      matcher.knnMatch(query, part.descriptors, knn, k);
    } else {
      cv::BFMatcher matcher(norm_);
      matcher.knnMatch(query, part.descriptors, knn, k);
    }
    for (const auto& m : knn) {
      if (m.empty()) continue;
      const int frame = query_rows[p][m[0].queryIdx];
      if (candidates) {
        for (std::size_t c = 0; c < m.size() && static_cast<int>(c) < options_.candidate_k; ++c) {
          candidates->push_back({frame, part.map_index[m[c].trainIdx], m[c].distance});
        }
      }
      if (rival_candidates) {
        for (std::size_t c = 0; c < m.size() && static_cast<int>(c) < options_.rival_k; ++c) {
          rival_candidates->push_back({frame, part.map_index[m[c].trainIdx], m[c].distance});
        }
      }
      const cv::Point2f& first = map_->keypoints[part.map_index[m[0].trainIdx]].pt;
      // The ratio test looks no further than without the rivals' neighbours (same matches).
      const std::size_t looked = std::min(m.size(), static_cast<std::size_t>(ratio_k));
      std::size_t rival = 1;
      while (rival < looked && colocated2 > 0) {
        const cv::Point2f d = map_->keypoints[part.map_index[m[rival].trainIdx]].pt - first;
        if (d.x * d.x + d.y * d.y > colocated2) break;
        ++rival;
      }
      if (rival >= looked || !(m[0].distance < options_.ratio * m[rival].distance)) continue;
      out.push_back({frame, part.map_index[m[0].trainIdx], m[0].distance});
    }
  }
  // A map point is seen at most once: keep the closest of the frame keypoints that chose it.
  std::unordered_map<int, std::size_t> best;
  std::vector<Match> unique;
  for (const Match& m : out) {
    auto it = best.find(m.map);
    if (it == best.end()) {
      best[m.map] = unique.size();
      unique.push_back(m);
    } else if (m.distance < unique[it->second].distance) {
      unique[it->second] = m;
    }
  }
  return unique;
}

std::vector<PoseEstimator::Match> PoseEstimator::guided_match(const std::vector<cv::KeyPoint>& keypoints,
                                                             const cv::Mat& descriptors,
                                                             const RigidTransform& cam_from_world,
                                                             float max_distance) const {
  const SurfaceMap& map = *map_;
  std::vector<cv::Point2f> projected;
  cv::projectPoints(map.points, cam_from_world.rodrigues(), cam_from_world.t, K_of(map.camera),
                    map.camera.distortion_mat(), projected);
  // One radius for every map point: the pose is an accepted one, not a weak seed.
  const std::vector<double> radius(projected.size(), options_.guided_radius_px);
  return guided_match_radii(keypoints, descriptors, cam_from_world, projected, radius, options_.guided_radius_px,
                            max_distance);
}

PoseEstimator::GuidedPose PoseEstimator::guided_pose(const std::vector<cv::KeyPoint>& keypoints,
                                                     const cv::Mat& descriptors, const RigidTransform& start,
                                                     float max_distance, std::size_t min_matches) const {
  GuidedPose g;
  g.matches = guided_match(keypoints, descriptors, start, max_distance);
  if (g.matches.size() < min_matches) return g;
  correspondences(g.matches, keypoints, g.points, g.pixels);
  g.pose = refine_pose(g.points, g.pixels, map_->camera, start, options_.ransac_threshold_px, options_.lm_iterations);
  return g;
}

std::vector<PoseEstimator::Match> PoseEstimator::guided_match_radii(const std::vector<cv::KeyPoint>& keypoints,
                                                                   const cv::Mat& descriptors,
                                                                   const RigidTransform& cam_from_world,
                                                                   const std::vector<cv::Point2f>& projected,
                                                                   const std::vector<double>& radius, double max_radius,
                                                                   float max_distance) const {
  const SurfaceMap& map = *map_;
  const cv::Size image = map.camera.image_size;
  const KeypointGrid grid(keypoints, image, max_radius);
  std::vector<Match> out;
  for (std::size_t j = 0; j < projected.size(); ++j) {
    if (!(radius[j] > 0)) continue;
    const cv::Vec3d pc = cam_from_world.apply(cv::Vec3d(map.points[j].x, map.points[j].y, map.points[j].z));
    const cv::Point2f& p = projected[j];
    if (!(pc[2] > 0) || p.x < 0 || p.y < 0 || p.x >= image.width || p.y >= image.height) continue;
    // The ratio is taken among the local candidates of the map point's sign: a checkerboard corner
    // has look-alikes all over the board, but rarely a second one within a few pixels.
    float best = 1e30f, second = 1e30f;
    int best_i = -1;
    grid.near_within(p, radius[j] * radius[j], [&](int i) {
      if (options_.laplacian_sign_culling && sign_bucket(keypoints[i]) != sign_bucket(map.keypoints[j])) return false;
      const float d = descriptor_distance(descriptors.row(i), static_cast<int>(j));
      if (d < best) {
        second = best;
        best = d;
        best_i = i;
      } else if (d < second) {
        second = d;
      }
      return false;
    });
    if (best_i < 0 || best > max_distance || !(best < options_.guided_ratio * second || second == 1e30f)) continue;
    out.push_back({best_i, static_cast<int>(j), best});
  }
  // A frame keypoint serves one map point: the closest in descriptor.
  std::unordered_map<int, std::size_t> by_frame;
  std::vector<Match> unique;
  for (const Match& m : out) {
    auto it = by_frame.find(m.frame);
    if (it == by_frame.end()) {
      by_frame[m.frame] = unique.size();
      unique.push_back(m);
    } else if (m.distance < unique[it->second].distance) {
      unique[it->second] = m;
    }
  }
  return unique;
}

void PoseEstimator::correspondences(const std::vector<Match>& matches, const std::vector<cv::KeyPoint>& keypoints,
                                    std::vector<cv::Point3f>& points, std::vector<cv::Point2f>& pixels) const {
  points.clear();
  pixels.clear();
  points.reserve(matches.size());
  pixels.reserve(matches.size());
  for (const Match& m : matches) {
    points.push_back(map_->points[m.map]);
    pixels.push_back(keypoints[m.frame].pt);
  }
}

PoseEstimator::WeakSeedPose PoseEstimator::weak_seed_pose(const std::vector<cv::KeyPoint>& keypoints,
                                                          const cv::Mat& descriptors, const RefinedPose& seed,
                                                          const std::vector<cv::Point3f>& seed_points,
                                                          const std::vector<cv::Point2f>& seed_pixels,
                                                          float max_distance) const {
  const SurfaceMap& map = *map_;
  WeakSeedPose out;
  RigidTransform pose = seed.cam_from_world;
  // The pose's covariance from the points it stands on, at their own RMS (no less than half a
  // pixel: five points can fit a wrong pose to 0.1 px).
  std::vector<cv::Point3f> basis_points = seed_points;
  double noise_px = std::max(seed.rms_px, 0.5);
  const double max_r = options_.weak_radius_max_px;
  for (int round = 0; round < options_.weak_rounds; ++round) {
    cv::Mat covariance;
    {
      std::vector<cv::Point2f> proj;
      cv::Mat jacobian;
      cv::projectPoints(basis_points, pose.rodrigues(), pose.t, K_of(map.camera), map.camera.distortion_mat(), proj,
                        jacobian);
      const cv::Mat J = jacobian.colRange(0, 6);
      if (cv::invert(J.t() * J, covariance, cv::DECOMP_SVD) < 1e-12) return out;
      covariance *= noise_px * noise_px;
    }
    std::vector<cv::Point2f> projected;
    cv::Mat jacobian;
    cv::projectPoints(map.points, pose.rodrigues(), pose.t, K_of(map.camera), map.camera.distortion_mat(), projected,
                      jacobian);
    std::vector<double> radius(projected.size(), 0.0);
    for (std::size_t j = 0; j < projected.size(); ++j) {
      const cv::Mat Jj = jacobian(cv::Rect(0, 2 * static_cast<int>(j), 6, 2));
      const cv::Mat S = Jj * covariance * Jj.t();
      const double a = S.at<double>(0, 0), b = S.at<double>(0, 1), d = S.at<double>(1, 1);
      const double largest = 0.5 * (a + d) + std::sqrt(0.25 * (a - d) * (a - d) + b * b);
      const double r = options_.weak_radius_base_px + options_.weak_radius_sigmas * std::sqrt(std::max(0.0, largest));
      // Beyond the cap the seed does not say where the point is; matching there is guessing.
      radius[j] = std::isfinite(r) && r <= max_r ? r : 0.0;
    }
    std::vector<Match> guided =
        guided_match_radii(keypoints, descriptors, pose, projected, radius, max_r, max_distance);
    out.guided = static_cast<int>(guided.size());
    // Every round stands on weak_min_inliers: letting early rounds grow from 15 gave gross pair
    // poses (1 to 2 of 56 on rig-a).
    if (static_cast<int>(guided.size()) < options_.weak_min_inliers) return out;
    std::vector<cv::Point3f> g_points;
    std::vector<cv::Point2f> g_pixels;
    correspondences(guided, keypoints, g_points, g_pixels);
    // RANSAC again: the guided matches near a seed that is a little off hold wrong neighbours,
    // which LM alone would average in. Starting from the seed keeps it local.
    cv::Mat rvec(pose.rodrigues()), tvec(pose.t), inliers;
    bool found = false;
    try {
      found = cv::solvePnPRansac(g_points, g_pixels, K_of(map.camera), map.camera.distortion_mat(), rvec, tvec, true,
                                 options_.ransac_iterations, static_cast<float>(options_.ransac_threshold_px),
                                 options_.ransac_confidence, inliers, solver_flag(options_.solver));
    } catch (const cv::Exception&) {
      found = false;
    }
    RigidTransform start = pose;
    if (found && cv::checkRange(rvec) && cv::checkRange(tvec)) {
      start = RigidTransform::from_rodrigues(cv::Vec3d(rvec), cv::Vec3d(tvec));
    }
    RefinedPose refined = refine_pose(g_points, g_pixels, map.camera, start,
                                  options_.ransac_threshold_px, options_.lm_iterations);
    const RefinedPose from_seed = refine_pose(g_points, g_pixels, map.camera, pose,
                                  options_.ransac_threshold_px, options_.lm_iterations);
    if (from_seed.inliers.size() > refined.inliers.size()) refined = from_seed;
    if (static_cast<int>(refined.inliers.size()) < options_.weak_min_inliers) return out;
    pose = refined.cam_from_world;
    noise_px = std::max(refined.rms_px, 0.5);
    basis_points.clear();
    for (int i : refined.inliers) basis_points.push_back(g_points[i]);
    out.pose = std::move(refined);
    out.matches = std::move(guided);
    out.points = std::move(g_points);
    out.pixels = std::move(g_pixels);
  }
  // The guided pose must still be the seed's: most seed inliers stay inliers (a seed of five may
  // hold one wrong match, which the right pose drops).
  const std::vector<double> r = residuals(seed_points, seed_pixels, map.camera, out.pose.cam_from_world);
  const auto kept = std::count_if(r.begin(), r.end(), [&](double x) { return x < options_.ransac_threshold_px; });
  out.kept = static_cast<double>(kept) >= options_.weak_seed_kept_fraction * static_cast<double>(r.size());
  return out;
}

PoseEstimator::WeakSeedPose PoseEstimator::cluster_seed_pose(const std::vector<cv::KeyPoint>& keypoints,
                                                             const cv::Mat& descriptors,
                                                             const std::vector<Match>& candidates,
                                                             int* clusters_tried, TrackingReason* refusal) const {
  const SurfaceMap& map = *map_;
  const cv::Size image = map.camera.image_size;
  std::vector<std::pair<int, int>> pairs;
  pairs.reserve(candidates.size());
  for (const Match& c : candidates) pairs.emplace_back(c.map, c.frame);
  const detail::SimilarityVoteBins bins{options_.cluster_turn_bin_deg, options_.cluster_scale_bin,
                                        options_.cluster_position_bin_fraction * std::max(image.width, image.height)};
  const std::vector<std::vector<int>> clusters =
      detail::similarity_clusters(map.keypoints, keypoints, pairs, cv::Point2f(image.width * 0.5f, image.height * 0.5f),
                                  bins, options_.cluster_peaks, options_.cluster_seed_inliers);
  const double side =
      options_.weak_seed_spread_fraction * std::min(image.width, image.height);
  std::vector<std::pair<int, RigidTransform>> seeds;  // candidate support and pose of every seed and grown pose
  WeakSeedPose best;
  int best_support = -1;
  *refusal = TrackingReason::kNone;
  for (const std::vector<int>& cluster : clusters) {
    // One pair per frame keypoint and per map point, the closest in descriptor first.
    std::vector<int> order = cluster;
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return candidates[a].distance != candidates[b].distance ? candidates[a].distance < candidates[b].distance : a < b;
    });
    std::vector<char> frame_used(keypoints.size(), 0), map_used(map.points.size(), 0);
    std::vector<Match> picked;
    for (int k : order) {
      const Match& c = candidates[k];
      if (frame_used[c.frame] || map_used[c.map]) continue;
      frame_used[c.frame] = map_used[c.map] = 1;
      picked.push_back(c);
    }
    if (static_cast<int>(picked.size()) < options_.cluster_seed_inliers) continue;
    ++*clusters_tried;
    std::vector<cv::Point3f> points;
    std::vector<cv::Point2f> pixels;
    correspondences(picked, keypoints, points, pixels);
    // No more iterations than finding the smallest usable seed (cluster_seed_inliers of these
    // pairs, the lowest inlier share a seed can have) at the RANSAC confidence needs: a small
    // cluster (most chance bins of a frame with nothing to match hold 12-26 pairs) is done sooner.
    const double share = static_cast<double>(options_.cluster_seed_inliers) / static_cast<double>(picked.size());
    const double all_inliers = std::pow(share, 4);  // AP3P / P3P draw 4 points, EPnP more: a lower bound
    const int needed = all_inliers >= 1 ? 1
                       : static_cast<int>(std::ceil(std::log(1 - options_.ransac_confidence) / std::log(1 - all_inliers)));
    const int iterations = std::max(1, std::min(options_.cluster_ransac_iterations, needed));
    cv::Mat rvec, tvec, inliers;
    bool found = false;
    try {
      found = cv::solvePnPRansac(points, pixels, K_of(map.camera), map.camera.distortion_mat(), rvec, tvec, false,
                                 iterations, static_cast<float>(options_.ransac_threshold_px),
                                 options_.ransac_confidence, inliers, solver_flag(options_.solver));
    } catch (const cv::Exception&) {
      found = false;
    }
    if (!found || inliers.rows < options_.cluster_seed_inliers || !cv::checkRange(rvec) || !cv::checkRange(tvec)) {
      continue;
    }
    RefinedPose seed = refine_pose(points, pixels, map.camera,
                                   RigidTransform::from_rodrigues(cv::Vec3d(rvec), cv::Vec3d(tvec)),
                                   options_.ransac_threshold_px, options_.lm_iterations);
    // cv::solvePnPRansac ends with EPnP on its inliers, which on a planar set can land far off
    // (32 RANSAC inliers, 9 left after LM, on a rig-a warp): those inliers are solved again by
    // SQPnP, and that pose is the seed when LM keeps more of them from it.
    if (seed.inliers.size() < static_cast<std::size_t>(inliers.rows)) {
      std::optional<RefinedPose> again = resolve_by_sqpnp(points, pixels, inliers, map.camera,
                                                          options_.ransac_threshold_px, options_.lm_iterations);
      if (again && again->inliers.size() > seed.inliers.size()) seed = std::move(*again);
    }
    // A seed LM keeps (almost) whole. Every such seed is a pose the frame's candidates argue for.
    if (static_cast<int>(seed.inliers.size()) < options_.cluster_seed_inliers ||
        static_cast<double>(seed.inliers.size()) < options_.min_refined_fraction * inliers.rows) {
      continue;
    }
    // On a checkerboard a corner's orientation is ambiguous by a half turn, so the board's
    // symmetric alias gathers a cluster as well as the true pose, and guided matching finds
    // look-alikes for either. What tells them apart is how many frame keypoints have the pose's
    // map point among their few nearest descriptors (candidate support).
    seeds.push_back({static_cast<int>(candidate_support(keypoints, candidates, seed.cam_from_world).size()),
                     seed.cam_from_world});
    const SeedPairs pairs_of_seed = seed_pairs(seed, points, pixels, picked, side, options_.guided_distance_factor);
    if (!pairs_of_seed.spread) continue;
    WeakSeedPose grown = weak_seed_pose(keypoints, descriptors, seed, pairs_of_seed.points, pairs_of_seed.pixels,
                                        pairs_of_seed.max_distance);
    // A seed of min_inliers stands as a pose of its own when it does not grow, as a ratio-test
    // RANSAC pose of that many would (rig-a: a true seed of 28 inliers found 25 guided matches,
    // under the 30 growth needs, and an alias was posed in its place).
    if (!grown.kept && static_cast<int>(seed.inliers.size()) >= options_.min_inliers) {
      grown.kept = true;
      grown.pose = seed;
      grown.matches = picked;
      grown.points = points;
      grown.pixels = pixels;
    }
    if (!grown.kept) continue;
    const int support = static_cast<int>(candidate_support(keypoints, candidates, grown.pose.cam_from_world).size());
    seeds.push_back({support, grown.pose.cam_from_world});
    if (support > best_support) {
      best_support = support;
      best = std::move(grown);
    }
  }
  if (best_support < 0) return {};
  // A distinct pose, grown or not, with nearly the winner's support makes the choice a guess.
  // Distinct: it moves the winner's inliers by more than cluster_distinct_px (median), which a
  // turned or a shifted alias does and a less precise seed of the same pose does not.
  std::vector<cv::Point3f> best_points;
  std::vector<cv::Point2f> best_pixels;
  for (int i : best.pose.inliers) {
    best_points.push_back(best.points[i]);
    best_pixels.push_back(best.pixels[i]);
  }
  for (const auto& [support, pose] : seeds) {
    std::vector<double> moved = residuals(best_points, best_pixels, map.camera, pose);
    std::nth_element(moved.begin(), moved.begin() + moved.size() / 2, moved.end());
    if (moved[moved.size() / 2] > options_.cluster_distinct_px && support >= options_.cluster_support_ratio * best_support) {
      *refusal = TrackingReason::kAmbiguousPose;
      return {};
    }
  }
  // A shifted alias of a repetitive pattern (the board moved by whole squares) can gather the
  // fullest cluster when the true view is mostly out of the frame; it puts many map points in
  // view that the frame does not show (rig-a: 100 of 254 explained, the true pose 78 of 125).
  const Evidence own = evidence(keypoints, best.pose.cam_from_world);
  if (own.explained < options_.cluster_min_explained_fraction * own.in_view) {
    *refusal = TrackingReason::kLowInlierRatio;
    return {};
  }
  return best;
}

PoseEstimator::Evidence PoseEstimator::evidence(const std::vector<cv::KeyPoint>& keypoints,
                                                const RigidTransform& cam_from_world,
                                                std::vector<uchar>* explained) const {
  const SurfaceMap& map = *map_;
  std::vector<cv::Point2f> projected;
  cv::projectPoints(map.points, cam_from_world.rodrigues(), cam_from_world.t, K_of(map.camera),
                    map.camera.distortion_mat(), projected);
  const double r = options_.evidence_radius_px;
  const cv::Size image = map.camera.image_size;
  const KeypointGrid grid(keypoints, image, r);
  Evidence out;
  if (explained) explained->assign(projected.size(), 0);
  for (std::size_t j = 0; j < projected.size(); ++j) {
    const cv::Vec3d pc = cam_from_world.apply(cv::Vec3d(map.points[j].x, map.points[j].y, map.points[j].z));
    const cv::Point2f& p = projected[j];
    // Only where a keypoint could have been detected: the detector skips a border about as wide.
    if (!(pc[2] > 0) || p.x < r || p.y < r || p.x >= image.width - r || p.y >= image.height - r) continue;
    ++out.in_view;
    if (explained) (*explained)[j] = 1;
    bool found = false;
    grid.near(p, [&](int i) {
      found = !options_.laplacian_sign_culling || sign_bucket(keypoints[i]) == sign_bucket(map.keypoints[j]);
      return found;
    });
    out.explained += found;
    if (explained && found) (*explained)[j] = 2;
  }
  return out;
}

std::optional<PoseEstimator::Rival> PoseEstimator::best_rival(const std::vector<cv::KeyPoint>& keypoints,
                                                              const cv::Mat& descriptors,
                                                              const std::vector<Match>& candidates,
                                                              const RigidTransform& winner,
                                                              const std::vector<cv::Point3f>& inlier_points,
                                                              float max_distance,
                                                              const std::vector<uchar>& winner_flags,
                                                              PoseTrace* trace, std::vector<Rival>* tried) const {
  const SurfaceMap& map = *map_;
  if (inlier_points.size() < 4 || candidates.empty()) return std::nullopt;
  // The twin test's notion of planar; its default when that test is turned off (a turn about the
  // normal is a symmetry only of a plane, whatever the twin test does).
  const double thickness = options_.planar_thickness_fraction > 0 ? options_.planar_thickness_fraction : 0.15;
  const PlaneFit plane = fit_plane(inlier_points);
  if (!plane.thin(thickness)) return std::nullopt;
  // The inliers' plane (world frame): centroid and normal, and an in-plane basis.
  const cv::Vec3d c = plane.centroid, e1 = plane.axis(0);
  const cv::Vec3d n = cv::normalize(plane.axis(2));
  const cv::Vec3d u = cv::normalize(e1 - n * n.dot(e1)), v = n.cross(u);
  // Vote bins of two inlier thresholds on the plane at the median depth: a right pair's shift
  // differs from its rivals' by its keypoint error only.
  const double bin = 2.0 * options_.ransac_threshold_px * median_depth(winner, inlier_points) / map.camera.fx;
  if (!(bin > 0)) return std::nullopt;
  // Every frame keypoint back-projected onto the plane under the winner: the winner and a
  // symmetric alias put the plane in the same place, so these points serve every rival.
  std::vector<cv::Point2f> pixels, normalized;
  for (const cv::KeyPoint& kp : keypoints) pixels.push_back(kp.pt);
  cv::undistortPoints(pixels, normalized, K_of(map.camera), map.camera.distortion_mat());
  const RigidTransform world_from_cam = winner.inverse();
  const cv::Vec3d centre = world_from_cam.t;
  std::vector<cv::Vec2d> on_plane(keypoints.size());
  std::vector<uchar> hits(keypoints.size(), 0);
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    const cv::Vec3d d = world_from_cam.R * cv::Vec3d(normalized[i].x, normalized[i].y, 1.0);
    const double denom = n.dot(d);
    if (std::abs(denom) < 0.26 * cv::norm(d)) continue;  // within 15 deg of grazing
    const double s = n.dot(c - centre) / denom;
    if (!(s > 0)) continue;
    const cv::Vec3d b = centre + s * d - c;
    on_plane[i] = {b.dot(u), b.dot(v)};
    hits[i] = 1;
  }
  // Map points on the plane (within the vote bin), in plane coordinates.
  std::vector<cv::Vec2d> map_plane(map.points.size());
  std::vector<uchar> map_on(map.points.size(), 0);
  for (std::size_t j = 0; j < map.points.size(); ++j) {
    const cv::Vec3d x = cv::Vec3d(map.points[j].x, map.points[j].y, map.points[j].z) - c;
    if (std::abs(x.dot(n)) > bin) continue;
    map_plane[j] = {x.dot(u), x.dot(v)};
    map_on[j] = 1;
  }
  std::optional<Rival> best;
  int leading = 0;
  for (int turn = 0; turn < 4; ++turn) {
    const double angle = turn * CV_PI / 2;
    const double ca = std::cos(angle), sa = std::sin(angle);
    // The rival maps a plane point X to the winner's view of turn(X) + shift, turn about c: a frame
    // keypoint at plane point B votes shift = turn^-1(B) - X for each of its candidate map points X.
    std::vector<cv::Vec2d> shift(candidates.size());
    std::vector<cv::Point> cell(candidates.size(), cv::Point(INT_MIN, INT_MIN));
    int x0 = INT_MAX, y0 = INT_MAX, x1 = INT_MIN, y1 = INT_MIN;
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      const Match& m = candidates[k];
      if (!hits[m.frame] || !map_on[m.map]) continue;
      const cv::Vec2d& b = on_plane[m.frame];
      const cv::Vec2d back(ca * b[0] + sa * b[1], -sa * b[0] + ca * b[1]);
      shift[k] = back - map_plane[m.map];
      const double fx = std::floor(shift[k][0] / bin), fy = std::floor(shift[k][1] / bin);
      if (!(std::abs(fx) < 1e5 && std::abs(fy) < 1e5)) continue;  // a ray nearly along the plane
      cell[k] = cv::Point(static_cast<int>(fx), static_cast<int>(fy));
      x0 = std::min(x0, cell[k].x), x1 = std::max(x1, cell[k].x);
      y0 = std::min(y0, cell[k].y), y1 = std::max(y1, cell[k].y);
    }
    if (x0 > x1) continue;
    // Counts on a dense grid with a one-bin border, then their 3x3 sums: the bin whose
    // neighbourhood holds the most votes, the winner's own (turn 0, no shift) excepted.
    const int gw = x1 - x0 + 3, gh = y1 - y0 + 3;
    if (static_cast<double>(gw) * gh > 4e6) continue;  // shifts spread over metres: no pattern
    std::vector<int> counts(static_cast<std::size_t>(gw) * gh, 0), rows(counts.size(), 0);
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      if (cell[k].x != INT_MIN) ++counts[static_cast<std::size_t>(cell[k].y - y0 + 1) * gw + (cell[k].x - x0 + 1)];
    }
    for (int gy = 0; gy < gh; ++gy) {
      for (int gx = 1; gx < gw - 1; ++gx) {
        const std::size_t i = static_cast<std::size_t>(gy) * gw + gx;
        rows[i] = counts[i - 1] + counts[i] + counts[i + 1];
      }
    }
    int best_x = 0, best_y = 0, best_count = 0;
    for (int gx = 1; gx < gw - 1; ++gx) {
      for (int gy = 1; gy < gh - 1; ++gy) {
        const std::size_t i = static_cast<std::size_t>(gy) * gw + gx;
        if (counts[i] == 0) continue;
        const int sum = rows[i - gw] + rows[i] + rows[i + gw];
        if (sum <= best_count) continue;
        const int bx = gx - 1 + x0, by = gy - 1 + y0;
        if (turn == 0 && std::hypot(bx + 0.5, by + 0.5) < 3.0) continue;
        best_count = sum, best_x = bx, best_y = by;
      }
    }
    if (best_count < options_.seed_inliers) continue;
    std::vector<cv::Point3f> r_points;
    std::vector<cv::Point2f> r_pixels;
    cv::Vec2d mean_shift(0, 0);
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      if (cell[k].x == INT_MIN || std::abs(cell[k].x - best_x) > 1 || std::abs(cell[k].y - best_y) > 1) continue;
      r_points.push_back(map.points[candidates[k].map]);
      r_pixels.push_back(keypoints[candidates[k].frame].pt);
      mean_shift += shift[k];
    }
    mean_shift *= 1.0 / r_points.size();
    // world -> world: X -> c + turn(X - c + shift), then the winner's camera.
    const cv::Matx33d turn_R = rotation_from_rodrigues(n * angle);
    const cv::Vec3d shift3 = mean_shift[0] * u + mean_shift[1] * v;
    const RigidTransform motion{turn_R, c + turn_R * (shift3 - c)};
    RefinedPose rival = refine_pose(r_points, r_pixels, map.camera, winner * motion,
                                  options_.ransac_threshold_px, options_.lm_iterations);
    if (static_cast<int>(rival.inliers.size()) < options_.seed_inliers) continue;
    GuidedPose g = guided_pose(keypoints, descriptors, rival.cam_from_world, max_distance, 4);
    if (g.pose.inliers.size() > rival.inliers.size()) rival = std::move(g.pose);
    // A rival that converged back onto the winner is the winner.
    const double moved = cv::norm(rival.cam_from_world.inverse().t - centre);
    if (rotation_angle_between(rival.cam_from_world.R, winner.R) < 1.0 * CV_PI / 180.0 && moved < bin) continue;
    // Both poses are judged on the map points both put in view: a rival turned or shifted over a
    // partial view brings map points into the image that the winner rightly leaves outside, and
    // those land on the visible part of the pattern.
    std::vector<uchar> flags;
    const Evidence e = evidence(keypoints, rival.cam_from_world, &flags);
    Rival candidate{rival.cam_from_world, e, turn * 90.0, 0, 0};
    for (std::size_t j = 0; j < flags.size(); ++j) {
      if (flags[j] == 0 || winner_flags[j] == 0) continue;
      candidate.winner_only += winner_flags[j] == 2 && flags[j] != 2;
      candidate.rival_only += flags[j] == 2 && winner_flags[j] != 2;
    }
    if (trace) {
      trace->rival_tries.push_back({turn * 90.0, best_count, static_cast<int>(rival.inliers.size()),
                                    e.explained, candidate.winner_only, candidate.rival_only, rival.cam_from_world});
    }
    if (candidate.margin() <= -options_.rival_sigmas) ++leading;
    if (tried) tried->push_back(candidate);
    if (!best || candidate.margin() < best->margin()) best = candidate;
  }
  if (best) best->leading = leading;
  return best;
}

std::vector<PoseEstimator::Match> PoseEstimator::candidate_support(const std::vector<cv::KeyPoint>& keypoints,
                                                                   const std::vector<Match>& candidates,
                                                                   const RigidTransform& cam_from_world) const {
  const SurfaceMap& map = *map_;
  std::vector<cv::Point2f> projected;
  cv::projectPoints(map.points, cam_from_world.rodrigues(), cam_from_world.t, K_of(map.camera),
                    map.camera.distortion_mat(), projected);
  const double t2 = options_.ransac_threshold_px * options_.ransac_threshold_px;
  // The nearest candidate within the threshold, one per map point, then one per frame keypoint.
  std::unordered_map<int, std::pair<double, std::size_t>> by_map;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const Match& m = candidates[c];
    const cv::Point2f d = keypoints[m.frame].pt - projected[m.map];
    const double r2 = static_cast<double>(d.x) * d.x + static_cast<double>(d.y) * d.y;
    if (!(r2 < t2)) continue;
    auto it = by_map.find(m.map);
    if (it == by_map.end() || r2 < it->second.first) by_map[m.map] = {r2, c};
  }
  std::unordered_map<int, std::pair<double, std::size_t>> by_frame;
  for (const auto& entry : by_map) {
    const std::pair<double, std::size_t>& best = entry.second;
    const int frame = candidates[best.second].frame;
    auto it = by_frame.find(frame);
    if (it == by_frame.end() || best.first < it->second.first) by_frame[frame] = best;
  }
  std::vector<std::size_t> kept;
  for (const auto& [frame, best] : by_frame) kept.push_back(best.second);
  std::sort(kept.begin(), kept.end());  // deterministic order: the hash maps' is not
  std::vector<Match> out;
  for (std::size_t c : kept) out.push_back(candidates[c]);
  return out;
}

PoseEstimate PoseEstimator::estimate(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                                     PoseTrace* trace) const {
  AppearanceFrame unseen;
  return estimate_on(keypoints, descriptors, unseen, trace);
}

PoseEstimate PoseEstimator::estimate(const cv::Mat& frame, const std::vector<cv::KeyPoint>& keypoints,
                                     const cv::Mat& descriptors, PoseTrace* trace) const {
  if (frame.type() != CV_8UC1 || frame.size() != map_->camera.image_size) {
    throw InvalidArgument("pose estimator: the frame must be a camera-sized CV_8UC1 image");
  }
  AppearanceFrame seen;
  if (options_.appearance_check && !appearance_.empty()) seen.grey = frame;
  return estimate_on(keypoints, descriptors, seen, trace);
}

PoseEstimate PoseEstimator::estimate_on(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                                        AppearanceFrame& frame, PoseTrace* trace) const {
  PoseEstimate est;
  if (trace) *trace = PoseTrace{};
  est.keypoints = static_cast<int>(keypoints.size());
  if (!keypoints.empty() && (descriptors.rows != est.keypoints || descriptors.cols != map_->descriptors.cols ||
                             descriptors.type() != map_->descriptors.type())) {
    throw InvalidArgument("pose estimator: frame descriptors do not match the map's (size or type): "
                          "was the map built by another detector?");
  }
  StageTimer timer;
  std::vector<Match> candidates, rival_candidates;
  const std::vector<Match> matches =
      keypoints.empty() ? std::vector<Match>{}
                        : match(keypoints, descriptors, options_.candidate_k > 0 ? &candidates : nullptr,
                                options_.rival_sigmas > 0 ? &rival_candidates : nullptr);
  timer.lap(est.timings, "match");
  est.matches = static_cast<int>(matches.size());
  if (trace) {
    for (const Match& m : matches) trace->matches.emplace_back(m.frame, m.map);
  }
  // With candidate support or a weak seed, a seed needs fewer matches than a pose; the count is
  // checked below.
  const int needed_for_seed = options_.candidate_k > 0 ? options_.seed_inliers : options_.min_matches;
  const int needed = options_.weak_seed_guided ? std::min(needed_for_seed, options_.weak_seed_inliers) : needed_for_seed;
  // A frame with fewer matches than a candidate-support seed needs, that only the weak seed tried
  // and did not pose, still lacks matches (the reason it had without the weak seed).
  const TrackingReason too_few =
      est.matches < needed_for_seed ? TrackingReason::kTooFewMatches : TrackingReason::kTooFewInliers;
  // Step 2d at any exit before a pose: none of steps 1-2c found one.
  const auto cluster_or = [&](TrackingReason reason) {
    if (options_.cluster_seed && !candidates.empty()) {
      TrackingReason refusal = TrackingReason::kNone;
      WeakSeedPose c = cluster_seed_pose(keypoints, descriptors, candidates, &est.clusters_tried, &refusal);
      timer.lap(est.timings, "cluster");
      if (refusal != TrackingReason::kNone) reason = refusal;
      if (c.kept) {
        est.cluster_seed_kept = true;
        if (trace) trace->cluster_seed_kept = true;
        est.matches = std::max(est.matches, static_cast<int>(c.matches.size()));
        return finish_pose(keypoints, descriptors, frame, rival_candidates, std::move(c.pose),
                           std::move(c.matches), std::move(c.points), std::move(c.pixels), std::move(est), trace,
                           timer, true, true);
      }
    }
    est.reason = reason;
    return est;
  };
  if (est.matches < needed) return cluster_or(TrackingReason::kTooFewMatches);
  std::vector<cv::Point3f> points;
  std::vector<cv::Point2f> pixels;
  correspondences(matches, keypoints, points, pixels);
  cv::Mat rvec, tvec, inliers;
  bool found = false;
  try {
    found = cv::solvePnPRansac(points, pixels, K_of(map_->camera), map_->camera.distortion_mat(), rvec, tvec, false,
                               options_.ransac_iterations, static_cast<float>(options_.ransac_threshold_px),
                               options_.ransac_confidence, inliers, solver_flag(options_.solver));
  } catch (const cv::Exception&) {
    found = false;  // degenerate minimal sets can make the solvers throw; that is "no pose"
  }
  if (trace) {
    for (int k = 0; k < inliers.rows; ++k) trace->ransac_inliers.push_back(inliers.at<int>(k));
  }
  if (!found || inliers.rows < 4 || !cv::checkRange(rvec) || !cv::checkRange(tvec)) {
    timer.lap(est.timings, "pnp");
    est.inliers = inliers.rows;
    return cluster_or(too_few);
  }
  const RigidTransform initial = RigidTransform::from_rodrigues(cv::Vec3d(rvec), cv::Vec3d(tvec));
  RefinedPose refined = refine_pose(points, pixels, map_->camera, initial,
                                  options_.ransac_threshold_px, options_.lm_iterations);
  timer.lap(est.timings, "pnp");
  if (trace) trace->refined_inliers = refined.inliers;
  std::vector<Match> final_matches = matches;
  bool from_candidates = false;
  // A seed must hold together: one that loses RANSAC inliers under LM was fitted to an
  // inconsistent set (every gross support pose on the rig-a warps came from such a seed or from
  // one of 6-7 inliers).
  const bool seed_holds = static_cast<int>(refined.inliers.size()) >= options_.seed_inliers &&
                          refined.inliers.size() >= static_cast<std::size_t>(inliers.rows);
  if (options_.candidate_k > 0 && static_cast<int>(refined.inliers.size()) < options_.min_inliers && seed_holds) {
    std::vector<cv::Point3f> seed_points;
    std::vector<cv::Point2f> seed_pixels;
    for (int i : refined.inliers) {
      seed_points.push_back(points[i]);
      seed_pixels.push_back(pixels[i]);
    }
    // Two rounds: the refined seed brings in candidates the first one missed by a pixel.
    RigidTransform pose = refined.cam_from_world;
    for (int round = 0; round < 2; ++round) {
      std::vector<Match> support = candidate_support(keypoints, candidates, pose);
      if (static_cast<int>(support.size()) < options_.min_inliers) break;
      std::vector<cv::Point3f> s_points;
      std::vector<cv::Point2f> s_pixels;
      correspondences(support, keypoints, s_points, s_pixels);
      RefinedPose s = refine_pose(s_points, s_pixels, map_->camera, pose,
                                  options_.ransac_threshold_px, options_.lm_iterations);
      pose = s.cam_from_world;
      // The support must agree with the seed it grew from: every seed inlier stays one.
      const std::vector<double> seed_r = residuals(seed_points, seed_pixels, map_->camera, pose);
      const bool keeps_seed = std::all_of(seed_r.begin(), seed_r.end(),
                                          [&](double r) { return r < options_.ransac_threshold_px; });
      if (!keeps_seed) break;
      if (round == 1 && static_cast<int>(s.inliers.size()) >= options_.min_support_inliers) {
        refined = std::move(s);
        points = std::move(s_points);
        pixels = std::move(s_pixels);
        final_matches = std::move(support);
        from_candidates = true;
        if (trace) trace->candidate_kept = true;
      }
    }
    timer.lap(est.timings, "support");
  }
  // Step 2c. Unlike step 3b this creates support, so its seed must hold together (LM kept every
  // RANSAC inlier) and be spread out, and the guided pose must keep the seed and gather many
  // inliers; then everything after (twin, verdict, rivals) judges it like any other pose.
  bool from_weak_seed = false;
  const bool regular_fails =
      static_cast<int>(refined.inliers.size()) < options_.min_inliers ||
      static_cast<double>(refined.inliers.size()) < options_.min_refined_fraction * inliers.rows;
  if (options_.weak_seed_guided && !from_candidates && regular_fails && inliers.rows >= options_.weak_seed_inliers) {
    // The seed: the refined RANSAC pose when LM kept every RANSAC inlier. Otherwise the RANSAC
    // inliers are solved again by SQPnP: cv::solvePnPRansac finishes the P3P/AP3P winner with
    // EPnP on its inliers, which on a planar handful can land far off (30 RANSAC inliers, 2 left
    // after LM, on the rig-a warps). A seed that still loses inliers is no seed.
    RefinedPose seed = refined;
    if (options_.weak_seed_resolve && seed.inliers.size() < static_cast<std::size_t>(inliers.rows)) {
      std::optional<RefinedPose> again = resolve_by_sqpnp(points, pixels, inliers, map_->camera,
                                                          options_.ransac_threshold_px, options_.lm_iterations);
      if (again) seed = std::move(*again);
    }
    const bool seed_holds_together = seed.inliers.size() >= static_cast<std::size_t>(inliers.rows);
    const double side =
        options_.weak_seed_spread_fraction * std::min(map_->camera.image_size.width, map_->camera.image_size.height);
    const SeedPairs pairs_of_seed = seed_pairs(seed, points, pixels, matches, side, options_.guided_distance_factor);
    if (seed_holds_together && pairs_of_seed.spread) {
      est.weak_seed_tried = true;
      est.weak_seed_inliers = static_cast<int>(seed.inliers.size());
      if (trace) trace->weak_seed = seed.cam_from_world;
      WeakSeedPose weak = weak_seed_pose(keypoints, descriptors, seed, pairs_of_seed.points, pairs_of_seed.pixels,
                                         pairs_of_seed.max_distance);
      est.weak_guided_matches = weak.guided;
      if (weak.kept) {
        refined = std::move(weak.pose);
        points = std::move(weak.points);
        pixels = std::move(weak.pixels);
        final_matches = std::move(weak.matches);
        // The pose's matches are the guided ones now, as after step 3b.
        est.matches = std::max(est.matches, static_cast<int>(final_matches.size()));
        from_weak_seed = true;
        est.weak_seed_kept = true;
        if (trace) trace->weak_seed_kept = true;
      }
    }
    timer.lap(est.timings, "weak");
  }
  // Guided matching may add support, never create it: on repetitive texture (a checkerboard) a
  // wrong pose from a handful of ratio-test inliers collects plenty of aliased guided matches.
  const bool refinement_holds = from_candidates || from_weak_seed ||
                                static_cast<double>(refined.inliers.size()) >= options_.min_refined_fraction * inliers.rows;
  if (static_cast<int>(refined.inliers.size()) < options_.min_inliers || !refinement_holds) {
    est.inliers = static_cast<int>(refined.inliers.size());
    est.rms_px = refined.rms_px;
    return cluster_or(too_few);
  }
  if (!from_candidates && !from_weak_seed && est.matches < options_.min_matches) {
    return cluster_or(TrackingReason::kTooFewMatches);
  }
  return finish_pose(keypoints, descriptors, frame, rival_candidates, std::move(refined),
                     std::move(final_matches), std::move(points), std::move(pixels), std::move(est), trace, timer,
                     options_.weak_seed_strict_rivals && from_weak_seed, true);
}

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
  if (joint.patches < options_.alignment_min_patches ||
      !(joint.patches >= options_.alignment_min_fraction * joint.visible)) {
    return std::nullopt;
  }
  AlignedPose out;
  out.sigma = joint.sigma;
  if (!(out.sigma.position_percent <= limit)) return std::nullopt;
  if (options_.max_rotation_sigma_deg > 0 && !(out.sigma.rotation_deg <= options_.max_rotation_sigma_deg)) {
    return std::nullopt;
  }
  // The keypoint pairs, recounted on the aligned pose: it must keep most of what it started from.
  out.pose.cam_from_world = joint.pose.cam_from_world;
  const std::vector<double> r = residuals(points, pixels, map_->camera, joint.pose.cam_from_world);
  double sum = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (r[i] < options_.ransac_threshold_px) {
      out.pose.inliers.push_back(static_cast<int>(i));
      sum += r[i] * r[i];
    }
  }
  if (out.pose.inliers.empty() ||
      !(out.pose.inliers.size() >= options_.weak_seed_kept_fraction * refined.inliers.size())) {
    return std::nullopt;
  }
  out.pose.rms_px = std::sqrt(sum / out.pose.inliers.size());
  return out;
}

PoseEstimate PoseEstimator::finish_pose(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                                        AppearanceFrame& frame, const std::vector<Match>& rival_candidates, RefinedPose refined,
                                        std::vector<Match> final_matches, std::vector<cv::Point3f> points,
                                        std::vector<cv::Point2f> pixels, PoseEstimate est, PoseTrace* trace,
                                        StageTimer& timer, bool strict, bool may_swap) const {
  // The descriptor cap of guided matching, the winner's and its rivals' (step 3d).
  float max_distance = 0;
  {
    std::vector<float> d;
    for (int i : refined.inliers) d.push_back(final_matches[i].distance);
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    max_distance = static_cast<float>(options_.guided_distance_factor) * d[d.size() / 2];
  }
  if (options_.guided_matching) {
    for (int round = 0; round < options_.guided_rounds; ++round) {
      GuidedPose g = guided_pose(keypoints, descriptors, refined.cam_from_world, max_distance, 4);
      est.guided_matches = static_cast<int>(g.matches.size());
      // Keep the guided result only when it has more support than the pose it started from.
      if (g.pose.inliers.size() <= refined.inliers.size()) break;
      refined = std::move(g.pose);
      points = std::move(g.points);
      pixels = std::move(g.pixels);
      final_matches = std::move(g.matches);
      est.matches = std::max(est.matches, static_cast<int>(final_matches.size()));
      if (trace) trace->guided_kept = true;
    }
    timer.lap(est.timings, "guided");
  }
  est.inliers = static_cast<int>(refined.inliers.size());
  est.reason = TrackingReason::kNone;
  // A swapped pose starts from the refuted one's estimate: its scores are its own or none.
  est.appearance = est.rival_appearance = est.twin_appearance = AppearanceScore{};
  std::optional<RigidTransform> twin;  // step 3c's nearest distinct solution, however worse it fits
  if (options_.planar_thickness_fraction > 0 || options_.second_opinion) {
    est.reason = resolve_planar_twin(points, pixels, map_->camera, options_, refined, &twin);
    timer.lap(est.timings, "planar");
  }
  bool ill_conditioned = false;  // refused for the conditioning alone
  if (est.reason == TrackingReason::kNone) {
    est.reason = verdict(refined, points, pixels, static_cast<int>(final_matches.size()), map_->camera, options_);
    ill_conditioned = est.reason == TrackingReason::kAmbiguousPose;  // the verdict's last test
  }
  est.sigma = pose_sigma(refined, points, map_->camera);
  double sigma_limit = options_.max_position_sigma_percent;
  if (strict && options_.strict_max_position_sigma_percent > 0) {
    sigma_limit = sigma_limit > 0 ? std::min(sigma_limit, options_.strict_max_position_sigma_percent)
                                  : options_.strict_max_position_sigma_percent;
    if (est.reason == TrackingReason::kNone &&
        !(est.sigma.position_percent <= options_.strict_max_position_sigma_percent)) {
      est.reason = TrackingReason::kAmbiguousPose;
      ill_conditioned = true;
    }
  }
  est.appearance_aligned = false;
  est.aligned_patches = est.alignment_visible = 0;
  if (ill_conditioned && options_.appearance_alignment && !frame.grey.empty() && !appearance_.empty()) {
    if (std::optional<AlignedPose> a = align_by_appearance(frame, refined, points, pixels, sigma_limit, est)) {
      // The keypoints alone still fail the conditioning; the joint pairs have passed it.
      PoseEstimatorOptions unconditioned = options_;
      unconditioned.max_rotation_sigma_deg = unconditioned.max_position_sigma_percent = 0;
      est.reason = verdict(a->pose, points, pixels, static_cast<int>(final_matches.size()), map_->camera, unconditioned);
      if (est.reason == TrackingReason::kNone) {
        refined = std::move(a->pose);
        est.sigma = a->sigma;
        est.appearance_aligned = true;
      }
    }
    timer.lap(est.timings, "alignment");
  }
  // The pose is final from here on (the rivals only judge it, a swap returns its own estimate).
  if (est.reason == TrackingReason::kNone && options_.rival_sigmas > 0) {
    std::vector<uchar> own_flags;
    const Evidence own = evidence(keypoints, refined.cam_from_world, &own_flags);
    est.evidence_in_view = own.in_view;
    est.evidence_explained = own.explained;
    std::vector<cv::Point3f> in_points;
    for (int i : refined.inliers) in_points.push_back(points[i]);
    std::vector<Rival> tried;
    const std::optional<Rival> rival =
        best_rival(keypoints, descriptors, rival_candidates, refined.cam_from_world, in_points, max_distance,
                   own_flags, trace, &tried);
    est.rival_explained = rival ? rival->evidence.explained : 0;
    est.rival_in_view = rival ? rival->evidence.in_view : 0;
    // Set whether or not a rival was found: a swapped pose starts from the refuted one's estimate.
    est.winner_only = rival ? rival->winner_only : 0;
    est.rival_only = rival ? rival->rival_only : 0;
    if (trace) trace->passed = refined.cam_from_world;
    if (trace && rival) {
      trace->rival = rival->cam_from_world;
      trace->rival_turn_deg = rival->turn_deg;
    }
    // A sign test on the map points where the two disagree: were both equally right, each such
    // point would favour either with even odds. A rival leading by rival_sigmas standard
    // deviations of that count is evidence against the winner. A rival that merely ties is not:
    // on the rig-a board the half-turn rival of a right pose ties on most warps (the pattern is
    // nearly symmetric), and there the descriptors that chose the winner decide.
    if (rival && rival->margin() <= -options_.rival_sigmas) est.reason = TrackingReason::kAmbiguousPose;
    // A pose from clustered candidates stood on no ratio test, so a rival ahead of it by fewer
    // sigmas refuses it (rig-a pair 3 -> 1: a quarter-turn alias 2.5 sigmas behind the true pose).
    if (rival && strict && rival->margin() <= -options_.cluster_rival_sigmas) {
      est.reason = TrackingReason::kAmbiguousPose;
    }
    timer.lap(est.timings, "rivals");
    bool rival_looks_better = false;
    std::optional<Rival> best_looking;  // the rival whose patches agree most
    bool sole_best_looking = false;     // ... by the margin over every other rival
    // Step 3e: the frame's own intensities where each pose puts the reference's textured patches.
    // On a pattern symmetric under a half turn the keypoints cannot tell a pose from its alias
    // (rig-a seed 14 view 01 warp 116: the alias led its rival, the true pose, by 0.4 sigmas),
    // but the faint marks around the pattern can.
    // Only where there is something to compare the pose with.
    if (!frame.grey.empty() && (!tried.empty() || twin || est.appearance_aligned)) {
      const cv::Mat& frame_half = frame.half_resolution();
      est.appearance = appearance_.score(frame_half, refined.cam_from_world, options_.appearance_min_correlation,
                                         options_.appearance_max_view_angle_deg);
      // Every rival tried, not only the one the keypoints favour. The one that looks best may take
      // the pose's place only when it also looks clearly better than every other rival: on rig-a
      // seed 14 view 01 warp 80 (120 per view) three rivals agreed equally (77 %, the true pose
      // 100 %), and the swap took whichever came out a hair ahead, a quarter-turn alias.
      // An aligned pose is compared with its rivals and twin aligned as well (the better-looking of
      // each one's two poses): they stood on the same few keypoints, and unaligned they look worse
      // than they are (rig-a seed 13 view 07 warp 78, 120 per view: a clustered seed 5 % off,
      // aligned, 77 % agreeing; its rivals unaligned 72 %, the true pose 100 %).
      const auto looks = [&](const RigidTransform& pose) {
        AppearanceScore a = appearance_.score(frame_half, pose, options_.appearance_min_correlation,
                                              options_.appearance_max_view_angle_deg);
        if (est.appearance_aligned) {
          const PatchAlignment aligned = align_on_patches(frame_half, pose, {}, {});
          if (aligned.aligned) {
            const AppearanceScore b = appearance_.score(frame_half, aligned.pose.cam_from_world,
                                                        options_.appearance_min_correlation,
                                                        options_.appearance_max_view_angle_deg);
            if (b.visible >= options_.appearance_min_visible && b.fraction() > a.fraction()) a = b;
          }
        }
        return a;
      };
      double runner_up = 0;
      for (const Rival& r : tried) {
        const AppearanceScore a = looks(r.cam_from_world);
        if (a.visible < options_.appearance_min_visible) continue;
        if (!best_looking || a.fraction() > est.rival_appearance.fraction()) {
          if (best_looking) runner_up = est.rival_appearance.fraction();
          best_looking = r;
          est.rival_appearance = a;
        } else {
          runner_up = std::max(runner_up, a.fraction());
        }
      }
      sole_best_looking = best_looking && est.rival_appearance.fraction() - runner_up >= options_.appearance_rival_margin;
      // The twin of step 3c fits the inliers worse, but a small planar patch of right
      // correspondences fits a pose far off nearly as well (rig-a seed 44 view 05 warp 31: a
      // ratio-test pose 80 deg off on 34 right inliers, 67 % agreeing, its twin, the true pose, 94 %).
      if (twin && est.appearance.visible >= options_.appearance_min_visible) {
        est.twin_appearance = looks(*twin);
        if (est.twin_appearance.visible >= options_.appearance_min_visible &&
            est.twin_appearance.fraction() - est.appearance.fraction() >= options_.appearance_rival_margin) {
          est.reason = TrackingReason::kAmbiguousPose;
        }
      }
      if (best_looking && est.appearance.visible >= options_.appearance_min_visible &&
          est.rival_appearance.fraction() - est.appearance.fraction() >= options_.appearance_rival_margin) {
        est.reason = TrackingReason::kAmbiguousPose;
        rival_looks_better = true;
      }
      // An aligned pose (step 3c') stood on keypoints too few or too bunched to pin it, and the
      // patches align an alias of a repetitive pattern as readily as the true pose (rig-a seed 22
      // view 04 warp 107: a quarter-turn alias, aligned, agreed on 95 %, its rival on 100 %): it
      // must look clearly better than its rivals and twin, not merely no worse.
      if (est.appearance_aligned) {
        const double rival_looks = std::max(best_looking ? est.rival_appearance.fraction() : 0.0,
                                            est.twin_appearance.visible >= options_.appearance_min_visible
                                                ? est.twin_appearance.fraction()
                                                : 0.0);
        if (!(est.appearance.visible >= options_.appearance_min_visible &&
              est.appearance.fraction() - rival_looks >= options_.appearance_rival_margin)) {
          est.reason = TrackingReason::kAmbiguousPose;
        }
      }
      timer.lap(est.timings, "appearance");
    }
    // The rival leads by so much that it, not the winner, may be the pose (rig-a: a winner
    // shifted by whole squares explains 183 of the 365 map points it puts in view, its rival, the
    // true pose, 157 of 217). It is finished as a pose of its own, as strictly as one from
    // clustered candidates, and with no further swap: kept only if it then stands on its own.
    // Only a rival that alone refutes the winner: two of different turns both leading it say the
    // evidence singles out no pose (rig-a seed 14 view 01 warp 80, 120 per view: a winner 0.4 deg
    // / 5.1 % off led by its shifted rival, the true pose, and by its quarter turn, an alias, which
    // led further; swapped, the alias stood against its own rivals and was posed 90 deg off).
    // A rival that the frame's appearance prefers (step 3e) is finished the same way.
    const bool refuted_by_keypoints = rival && rival->margin() <= -options_.rival_sigmas &&
                                      (!options_.rival_swap_needs_sole_leader || rival->leading == 1);
    const bool refuted_by_appearance = rival_looks_better && sole_best_looking;
    if (rival && may_swap && options_.rival_swap && (refuted_by_keypoints || refuted_by_appearance)) {
      const Rival& taken = refuted_by_appearance ? *best_looking : *rival;
      GuidedPose s = guided_pose(keypoints, descriptors, taken.cam_from_world, max_distance,
                                 static_cast<std::size_t>(options_.min_inliers));
      if (!s.pose.inliers.empty()) {
        // Its own trace, kept only with the pose: a refused swap leaves the winner's as it was.
        std::optional<PoseTrace> swap_trace;
        if (trace) swap_trace = *trace;
        PoseEstimate swapped =
            finish_pose(keypoints, descriptors, frame, rival_candidates, std::move(s.pose), std::move(s.matches),
                        std::move(s.points), std::move(s.pixels), est, swap_trace ? &*swap_trace : nullptr, timer,
                        true, false);
        // The pose that replaces a refuted one must itself lead its own best rival (seed 5 of the
        // rig-a warps: a winner 44 deg off, refuted by a rival 97 deg off, whose refinement then
        // stood 1.3 sigmas behind a rival of its own). With no rival found (both counts 0)
        // nothing says it leads, and the frame keeps the refusal.
        // Swapped in on appearance alone, it must itself look clearly better than its own best
        // rival and its twin: where the winner was a few percent off (and so agreed poorly), the
        // best-looking rival could be an alias that merely agreed by chance (rig-a seed 12 view 06
        // warp 15, 120 per view: a winner 4.4 % off swapped for its half turn, 45 % agreeing
        // against its twin's 46 %).
        const double rival_looks = std::max(swapped.rival_appearance.fraction(), swapped.twin_appearance.fraction());
        const bool leads = refuted_by_keypoints
                               ? swapped.winner_only > swapped.rival_only
                               : swapped.appearance.visible >= options_.appearance_min_visible &&
                                     swapped.appearance.fraction() - rival_looks >= options_.appearance_rival_margin;
        if (swapped.cam_from_world && leads) {
          swapped.rival_swapped = true;
          if (trace) {
            *trace = std::move(*swap_trace);
            trace->rival_swapped = true;
          }
          return swapped;
        }
      }
    }
  }
  est.inliers = static_cast<int>(refined.inliers.size());
  est.rms_px = refined.rms_px;
  if (trace) {
    for (const Match& m : final_matches) trace->final_pairs.emplace_back(m.frame, m.map);
    trace->final_inliers = refined.inliers;
  }
  if (est.reason != TrackingReason::kNone) return est;
  est.cam_from_world = refined.cam_from_world;
  for (int i : refined.inliers) {
    est.inlier_pixels.push_back(pixels[i]);
    est.inlier_points.push_back(points[i]);
    est.inlier_map_indices.push_back(final_matches[i].map);
  }
  return est;
}

}  // namespace gridlight

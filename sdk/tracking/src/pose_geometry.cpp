// Pose solving and its judgement: LM refinement, the pose covariance, the verdict on a pose and
// the planar twin (the second solution of a planar inlier set).
#include "gridlight/tracking/pose_estimator.hpp"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "plane_fit.hpp"
#include "pose_solving.hpp"
#include "row_selection.hpp"

namespace gridlight {

using detail::fit_plane;
using detail::K_of;
using detail::lm_criteria;
using detail::refine_pose_with;
using detail::PlaneFit;
using detail::residuals;

RigidTransform fit_pose_lm(const std::vector<cv::Point3f>& points, const std::vector<cv::Point2f>& pixels,
                           const CameraIntrinsics& camera, const RigidTransform& cam_from_world, int lm_iterations) {
  cv::Mat rvec(cam_from_world.rodrigues()), tvec(cam_from_world.t);
  cv::solvePnPRefineLM(points, pixels, K_of(camera), camera.distortion_mat(), rvec, tvec, lm_criteria(lm_iterations));
  return RigidTransform::from_rodrigues(cv::Vec3d(rvec), cv::Vec3d(tvec));
}

RefinedPose refine_pose(const std::vector<cv::Point3f>& points, const std::vector<cv::Point2f>& pixels,
                        const CameraIntrinsics& camera, const RigidTransform& cam_from_world, double threshold_px,
                        int lm_iterations) {
  return refine_pose_with(points, pixels, camera, cam_from_world, [threshold_px](std::size_t) { return threshold_px; },
                          lm_iterations);
}

std::optional<RefinedPose> detail::resolve_by_sqpnp(const std::vector<cv::Point3f>& points,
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

}  // namespace gridlight

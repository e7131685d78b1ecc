#include "board_plane.hpp"

#include <opencv2/calib3d.hpp>

#include <cmath>

namespace gridlight::procam {
namespace {

std::vector<cv::Point2f> project_points(const CameraIntrinsics& device, const RigidTransform& device_from_board,
                                        const std::vector<cv::Point3f>& points) {
  std::vector<cv::Point2f> out;
  cv::projectPoints(points, cv::Vec3d(device_from_board.rodrigues()), device_from_board.t, cv::Mat(device.K()),
                    device.distortion_mat(), out);
  return out;
}

// Stacked residuals (camera x, y, then projector x, y per point) of a pose given as rvec | t.
cv::Mat residuals(const RigCalibration& rig, const cv::Vec6d& pose, const std::vector<cv::Point3f>& board_points,
                  const std::vector<cv::Point2f>& cam_px, const std::vector<cv::Point2f>& prj_px) {
  const RigidTransform cam_from_board =
      RigidTransform::from_rodrigues(cv::Vec3d(pose[0], pose[1], pose[2]), cv::Vec3d(pose[3], pose[4], pose[5]));
  const auto c = project_points(rig.camera, cam_from_board, board_points);
  const auto p = project_points(rig.projector, rig.prj_from_cam * cam_from_board, board_points);
  const int n = static_cast<int>(board_points.size());
  cv::Mat r(4 * n, 1, CV_64F);
  for (int i = 0; i < n; ++i) {
    r.at<double>(4 * i + 0) = c[i].x - cam_px[i].x;
    r.at<double>(4 * i + 1) = c[i].y - cam_px[i].y;
    r.at<double>(4 * i + 2) = p[i].x - prj_px[i].x;
    r.at<double>(4 * i + 3) = p[i].y - prj_px[i].y;
  }
  return r;
}

}  // namespace

bool lift_to_board(const CameraIntrinsics& camera, const RigidTransform& cam_from_board, const cv::Point2d& cam_px,
                   cv::Point3f& board_point) {
  const cv::Vec3d ray = unproject(camera, cam_px);
  const cv::Vec3d normal(cam_from_board.R(0, 2), cam_from_board.R(1, 2), cam_from_board.R(2, 2));
  const double denom = normal.dot(ray);
  if (std::abs(denom) < 1e-6) return false;
  const double s = normal.dot(cam_from_board.t) / denom;
  if (!(s > 0.0)) return false;
  const cv::Vec3d in_board = cam_from_board.inverse().apply(cv::Vec3d(ray * s));
  board_point = cv::Point3f(static_cast<float>(in_board[0]), static_cast<float>(in_board[1]), 0.0f);
  return true;
}

DeviceErrors reprojection_errors(const RigCalibration& rig, const RigidTransform& cam_from_board,
                                 const std::vector<cv::Point3f>& board_points, const std::vector<cv::Point2f>& cam_px,
                                 const std::vector<cv::Point2f>& prj_px) {
  DeviceErrors e;
  if (board_points.empty()) return e;
  const auto c = project_points(rig.camera, cam_from_board, board_points);
  const auto p = project_points(rig.projector, rig.prj_from_cam * cam_from_board, board_points);
  for (size_t i = 0; i < board_points.size(); ++i) {
    e.camera.push_back(cv::norm(c[i] - cam_px[i]));
    e.projector.push_back(cv::norm(p[i] - prj_px[i]));
  }
  return e;
}

RigidTransform refine_board_pose(const RigCalibration& rig, const RigidTransform& initial,
                                 const std::vector<cv::Point3f>& board_points, const std::vector<cv::Point2f>& cam_px,
                                 const std::vector<cv::Point2f>& prj_px) {
  const cv::Vec3d r0 = initial.rodrigues();
  cv::Vec6d pose(r0[0], r0[1], r0[2], initial.t[0], initial.t[1], initial.t[2]);
  if (board_points.size() < 3) return initial;
  cv::Mat r = residuals(rig, pose, board_points, cam_px, prj_px);
  double cost = r.dot(r);
  // Six parameters and a well-conditioned start (the stereo refinement's own optimum is close):
  // a few damped Gauss-Newton steps with a numerical Jacobian are plenty.
  double lambda = 1e-3;
  for (int iter = 0; iter < 20; ++iter) {
    cv::Mat J(r.rows, 6, CV_64F);
    for (int k = 0; k < 6; ++k) {
      const double h = k < 3 ? 1e-6 : 1e-4;
      cv::Vec6d p = pose;
      p[k] += h;
      cv::Mat col = (residuals(rig, p, board_points, cam_px, prj_px) - r) / h;
      col.copyTo(J.col(k));
    }
    const cv::Mat JtJ = J.t() * J;
    const cv::Mat Jtr = J.t() * r;
    bool improved = false;
    for (int attempt = 0; attempt < 8 && !improved; ++attempt) {
      cv::Mat A = JtJ + lambda * cv::Mat::diag(JtJ.diag());
      cv::Mat step;
      if (!cv::solve(A, -Jtr, step, cv::DECOMP_CHOLESKY)) break;
      cv::Vec6d candidate = pose;
      for (int k = 0; k < 6; ++k) candidate[k] += step.at<double>(k);
      cv::Mat rc = residuals(rig, candidate, board_points, cam_px, prj_px);
      const double c = rc.dot(rc);
      if (c < cost) {
        const bool converged = cost - c < 1e-10 * cost;
        pose = candidate, r = rc, cost = c, lambda = std::max(1e-9, lambda / 10.0), improved = true;
        if (converged) iter = 100;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  return RigidTransform::from_rodrigues(cv::Vec3d(pose[0], pose[1], pose[2]), cv::Vec3d(pose[3], pose[4], pose[5]));
}

}  // namespace gridlight::procam

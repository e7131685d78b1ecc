#pragma once
// The held-out test of a calibration on one board view it did not see: the view's board pose
// from its checkerboard alone (the rig's camera, cv::solvePnP); each bright node's camera pixel
// lifted onto that board plane and projected into the projector, against the projector pixel
// the node really is. The whole rig (both intrinsics and prj_from_cam) must be right for this to
// land. Shared by procam_evaluate's held-out check and the bent-board study.
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "gridlight/calibration/procam_calibration.hpp"

namespace gridlight::held_out {

struct ViewPrediction {
  RigidTransform cam_from_board;         // from the corners alone
  double corner_rms_px = 0.0;            // the corners at that pose
  std::vector<const ProcamNode*> nodes;  // the bright nodes tested (white level >= 0.6)
  std::vector<double> errors;            // their projector prediction errors, px
};

inline ViewPrediction predict_view(const RigCalibration& rig, const ProcamViewObservations& test, const BoardSpec& board) {
  ViewPrediction out;
  const std::vector<cv::Point3f> model = board.corner_points();
  const cv::Mat K(rig.camera.K()), D = rig.camera.distortion_mat();
  cv::Vec3d rvec, tvec;
  cv::solvePnP(model, test.corners, K, D, rvec, tvec);
  std::vector<cv::Point2f> back;
  cv::projectPoints(model, rvec, tvec, K, D, back);
  double sc = 0.0;
  for (size_t i = 0; i < back.size(); ++i) sc += std::pow(cv::norm(back[i] - test.corners[i]), 2);
  out.corner_rms_px = std::sqrt(sc / static_cast<double>(std::max<size_t>(1, back.size())));
  out.cam_from_board = RigidTransform::from_rodrigues(rvec, tvec);
  const cv::Vec3d normal(out.cam_from_board.R(0, 2), out.cam_from_board.R(1, 2), out.cam_from_board.R(2, 2));
  for (const ProcamNode& n : test.nodes) {
    if (n.white_fraction < 0.6) continue;
    const cv::Vec3d ray = unproject(rig.camera, n.cam_px);
    const cv::Vec3d X = rig.prj_from_cam.apply(ray * (normal.dot(out.cam_from_board.t) / normal.dot(ray)));
    out.nodes.push_back(&n);
    out.errors.push_back(cv::norm(project(rig.projector, cv::Point3d(X[0], X[1], X[2])) - n.prj_px));
  }
  return out;
}

}  // namespace gridlight::held_out

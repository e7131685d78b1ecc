#pragma once
// Real frames under a pure camera rotation, for the rig-a evaluation and the tests that pin its
// cases: the frame a camera turned about its centre would see is exact for any scene (K R K^-1
// with the lens distortion), so its ground truth is [R | 0] without knowing the scene's depth.

#include <opencv2/core.hpp>

#include "gridlight/geometry/camera_model.hpp"

namespace gridlight::tracking_testing {

// new_from_old = Rz(roll) * Rx(pitch) * Ry(yaw), angles in radians (the rig-a evaluation's order).
cv::Matx33d rotation_from_yaw_pitch_roll(double yaw, double pitch, double roll);

// The rotations of the rig-a evaluation (gridlight_track_rig_a_eval): yaw and pitch uniform in
// +-12 deg and roll in +-180 deg, drawn in that order from the stream seed * 1000 + view, so that
// a view's warps do not depend on which other views run and a test can replay any warp of a run
// (printed to six digits, the angles are not the same frame).
struct WarpRotation {
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
  cv::Matx33d new_from_old;  // rotation_from_yaw_pitch_roll of the angles
};
class EvaluationRotations {
 public:
  EvaluationRotations(unsigned seed, int view) : rng_(seed * 1000 + view) {}
  WarpRotation next();

 private:
  cv::RNG rng_;
};

// The frame a camera turned by `new_from_old` about its centre would see (black where the
// original frame does not reach). `in_view` (optional) gets the fraction of the new frame's
// pixels that come from inside the original frame.
cv::Mat rotate_view(const cv::Mat& image, const CameraIntrinsics& camera, const cv::Matx33d& new_from_old,
                    double* in_view = nullptr);

}  // namespace gridlight::tracking_testing

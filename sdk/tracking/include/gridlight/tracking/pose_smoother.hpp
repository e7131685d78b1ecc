#pragma once
// PoseSmoother: optional smoothing of the per-frame camera pose that never lags more than a frame.
//
// A constant-velocity (alpha-beta) filter on the camera centre and orientation: each frame the
// previous smoothed pose is carried forward by the filtered velocity, and the measured pose pulls
// it back by a gain that grows with how far the measurement lies from that prediction, in units of
// the measurement's own predicted uncertainty (PoseSigma). Within one sigma the gain is `min_gain`
// (jitter is averaged away); at `follow_sigmas` or more it is 1 (a real change of motion is taken
// at once). Motion at constant velocity is followed without lag once the velocity has settled.
//
// The lag bound is enforced, not hoped for: the smoothed pose never lies further from this frame's
// measurement than the previous frame's measurement does (in rotation angle and in camera-centre
// distance), so the output is at most one frame behind whatever the camera does.
//
// A frame without a pose (or reset()) forgets the history: the next posed frame is passed through.
// Session smooths detection poses only: a KLT pose is refined from the previous pose and is smooth
// already (measured: smoothing it doubled the frame-to-frame jitter), so it is passed through and
// only updates the filter.

#include <optional>

#include "gridlight/geometry/rigid_transform.hpp"
#include "gridlight/tracking/pose_estimator.hpp"

namespace gridlight {

struct PoseSmoothingOptions {
  bool enabled = false;
  // Weight of a measurement that agrees with the prediction to within its sigma (0 < g <= 1).
  double min_gain = 0.4;
  // Deviation, in sigmas, from which the measurement is taken whole (> 1).
  double follow_sigmas = 4.0;
  // How fast the velocity follows the measured motion (0 = constant-position filter, < 1).
  double velocity_gain = 0.7;
  // Floors of the sigmas (a pose estimator can report tiny ones for hundreds of inliers):
  // degrees and % of the camera-to-scene distance.
  double min_sigma_rotation_deg = 0.01;
  double min_sigma_position_percent = 0.02;
  // Throws InvalidArgument naming the field.
  void check() const;
};

class PoseSmoother {
 public:
  explicit PoseSmoother(PoseSmoothingOptions options = {});

  // The smoothed cam_from_world for a posed frame. `sigma` is the measurement's predicted
  // uncertainty; `scene_distance` (rig units, > 0) turns its position percentage into a length.
  RigidTransform update(const RigidTransform& measured_cam_from_world, const PoseSigma& sigma,
                        double scene_distance);
  // Takes a pose that is smooth already (a KLT frame, refined from the previous pose) as it is,
  // carrying the filter's state and velocity along, and returns it.
  RigidTransform pass_through(const RigidTransform& measured_cam_from_world);
  // Forget the history (a frame without a pose, a new map).
  void reset();

  const PoseSmoothingOptions& options() const { return options_; }

 private:
  struct State {
    cv::Matx33d world_R_cam;   // smoothed orientation
    cv::Vec3d centre;          // smoothed camera centre, world
    cv::Vec3d angular_step;    // rotation vector per frame (world frame), filtered
    cv::Vec3d centre_step;     // centre motion per frame, filtered
    cv::Matx33d measured_R;    // last measured orientation (world_R_cam)
    cv::Vec3d measured_centre; // last measured centre
  };
  // The new smoothed pose becomes the state; the velocity follows the step it made.
  void advance(const cv::Matx33d& out_R, const cv::Vec3d& out_centre, const cv::Matx33d& measured_R,
               const cv::Vec3d& measured_centre);

  PoseSmoothingOptions options_;
  std::optional<State> state_;
};

}  // namespace gridlight

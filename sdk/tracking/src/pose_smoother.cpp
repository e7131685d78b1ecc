#include "gridlight/tracking/pose_smoother.hpp"

#include <algorithm>
#include <cmath>

#include "gridlight/core/error.hpp"

namespace gridlight {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// Moves `value` toward `anchor` until it lies within `limit` of it (the lag bound).
cv::Vec3d clamp_toward(const cv::Vec3d& value, const cv::Vec3d& anchor, double limit) {
  const double d = cv::norm(value - anchor);
  return d <= limit ? value : anchor + (value - anchor) * (limit / d);
}

cv::Matx33d clamp_toward(const cv::Matx33d& R, const cv::Matx33d& anchor, double limit_rad) {
  const cv::Vec3d off = rodrigues_from_rotation(R * anchor.t());
  const double angle = cv::norm(off);
  return angle <= limit_rad ? R : rotation_from_rodrigues(off * (limit_rad / angle)) * anchor;
}

}  // namespace

void PoseSmoothingOptions::check() const {
  if (!(min_gain > 0.0 && min_gain <= 1.0)) throw InvalidArgument("pose smoothing: min_gain must be in (0, 1]");
  if (!(follow_sigmas > 1.0) || !std::isfinite(follow_sigmas)) {
    throw InvalidArgument("pose smoothing: follow_sigmas must be finite and > 1");
  }
  if (!(velocity_gain >= 0.0 && velocity_gain < 1.0)) {
    throw InvalidArgument("pose smoothing: velocity_gain must be in [0, 1)");
  }
  if (!(min_sigma_rotation_deg > 0.0) || !std::isfinite(min_sigma_rotation_deg)) {
    throw InvalidArgument("pose smoothing: min_sigma_rotation_deg must be finite and > 0");
  }
  if (!(min_sigma_position_percent > 0.0) || !std::isfinite(min_sigma_position_percent)) {
    throw InvalidArgument("pose smoothing: min_sigma_position_percent must be finite and > 0");
  }
}

PoseSmoother::PoseSmoother(PoseSmoothingOptions options) : options_(options) { options_.check(); }

void PoseSmoother::reset() { state_.reset(); }

RigidTransform PoseSmoother::pass_through(const RigidTransform& measured_cam_from_world) {
  // world_from_cam: R is the camera's orientation, t its centre.
  const RigidTransform measured = measured_cam_from_world.inverse();
  advance(measured.R, measured.t, measured.R, measured.t);
  return measured_cam_from_world;
}

void PoseSmoother::advance(const cv::Matx33d& out_R, const cv::Vec3d& out_centre, const cv::Matx33d& measured_R,
                           const cv::Vec3d& measured_centre) {
  if (!state_) {
    state_ = State{out_R, out_centre, {0, 0, 0}, {0, 0, 0}, measured_R, measured_centre};
    return;
  }
  State& s = *state_;
  const double b = options_.velocity_gain;
  s.angular_step = s.angular_step * (1.0 - b) + rodrigues_from_rotation(out_R * s.world_R_cam.t()) * b;
  s.centre_step = s.centre_step * (1.0 - b) + (out_centre - s.centre) * b;
  s.world_R_cam = out_R;
  s.centre = out_centre;
  s.measured_R = measured_R;
  s.measured_centre = measured_centre;
}

RigidTransform PoseSmoother::update(const RigidTransform& measured_cam_from_world, const PoseSigma& sigma,
                                    double scene_distance) {
  if (!(scene_distance > 0.0) || !std::isfinite(scene_distance)) {
    throw InvalidArgument("pose smoothing: scene_distance must be finite and > 0");
  }
  if (!state_) return pass_through(measured_cam_from_world);
  const RigidTransform world_from_cam = measured_cam_from_world.inverse();
  const cv::Matx33d& measured_R = world_from_cam.R;
  const cv::Vec3d& measured_centre = world_from_cam.t;
  const State& s = *state_;
  const cv::Matx33d predicted_R = rotation_from_rodrigues(s.angular_step) * s.world_R_cam;
  const cv::Vec3d predicted_centre = s.centre + s.centre_step;
  const cv::Vec3d rotation_residual = rodrigues_from_rotation(measured_R * predicted_R.t());
  const cv::Vec3d centre_residual = measured_centre - predicted_centre;

  const double sigma_rotation = std::max(sigma.rotation_deg, options_.min_sigma_rotation_deg) * kDeg;
  const double sigma_centre =
      std::max(sigma.position_percent, options_.min_sigma_position_percent) / 100.0 * scene_distance;
  const double z = std::max(cv::norm(rotation_residual) / sigma_rotation, cv::norm(centre_residual) / sigma_centre);
  const double ramp = std::clamp((z - 1.0) / (options_.follow_sigmas - 1.0), 0.0, 1.0);
  const double gain = options_.min_gain + (1.0 - options_.min_gain) * ramp;

  cv::Matx33d out_R = orthonormalize(rotation_from_rodrigues(rotation_residual * gain) * predicted_R);
  cv::Vec3d out_centre = predicted_centre + centre_residual * gain;
  // At most one frame behind: no further from this measurement than the last measurement is.
  out_R = clamp_toward(out_R, measured_R, rotation_angle_between(measured_R, s.measured_R));
  out_centre = clamp_toward(out_centre, measured_centre, cv::norm(measured_centre - s.measured_centre));

  advance(out_R, out_centre, measured_R, measured_centre);
  return RigidTransform{out_R, out_centre}.inverse();
}

}  // namespace gridlight

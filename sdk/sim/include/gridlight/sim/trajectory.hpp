#pragma once
// Camera trajectories for the virtual rig: lists of cam_from_world poses with time stamps.

#include <vector>

#include "gridlight/sim/virtual_rig.hpp"

namespace gridlight::sim {

// A camera looking at `target` (world frame) from a direction turned by yaw (about the world y
// axis) and pitch (about x) from the scan-time view, at `distance_scale` times the scan-time
// distance. (0, 0, 1) gives the identity: the camera where it stood at scan time.
RigidTransform orbit_pose(const cv::Vec3d& target, double yaw_rad, double pitch_rad, double distance_scale = 1.0);

struct OrbitOptions {
  int frames = 30;
  double fps = 30.0;
  double yaw_amplitude_rad = 0.17;    // one full sine period of yaw over the sequence
  double pitch_amplitude_rad = 0.09;  // half a period of pitch
  double distance_min = 1.0, distance_max = 1.0;  // distance scale swept once, min -> max -> min
  // Throws InvalidArgument naming the bad field.
  void check() const;
};

// A smooth orbit starting at the scan-time pose.
std::vector<TimedPose> orbit_trajectory(const cv::Vec3d& target, const OrbitOptions& options = {});

}  // namespace gridlight::sim

#include "gridlight/sim/trajectory.hpp"

#include <cmath>

#include "gridlight/core/error.hpp"

namespace gridlight::sim {

RigidTransform orbit_pose(const cv::Vec3d& target, double yaw, double pitch, double distance_scale) {
  const cv::Matx33d Ry(std::cos(yaw), 0, std::sin(yaw), 0, 1, 0, -std::sin(yaw), 0, std::cos(yaw));
  const cv::Matx33d Rx(1, 0, 0, 0, std::cos(pitch), -std::sin(pitch), 0, std::sin(pitch), std::cos(pitch));
  const cv::Matx33d world_R_cam = Ry * Rx;
  // At scan time the camera sits at the origin looking along +z at the target, so its offset
  // from the target is -target; turn that offset and scale it.
  const cv::Vec3d centre = target + world_R_cam * (-target * distance_scale);
  RigidTransform cam_from_world;
  cam_from_world.R = world_R_cam.t();
  cam_from_world.t = -(cam_from_world.R * centre);
  return cam_from_world;
}

void OrbitOptions::check() const {
  if (frames < 1) throw InvalidArgument("orbit: frames must be >= 1");
  if (!(fps > 0)) throw InvalidArgument("orbit: fps must be > 0");
  if (!(distance_min > 0) || !(distance_max >= distance_min)) {
    throw InvalidArgument("orbit: need 0 < distance_min <= distance_max");
  }
  if (!std::isfinite(yaw_amplitude_rad) || !std::isfinite(pitch_amplitude_rad)) {
    throw InvalidArgument("orbit: amplitudes must be finite");
  }
}

std::vector<TimedPose> orbit_trajectory(const cv::Vec3d& target, const OrbitOptions& o) {
  o.check();
  std::vector<TimedPose> out;
  const double pi = 3.14159265358979323846;
  for (int i = 0; i < o.frames; ++i) {
    const double s = o.frames > 1 ? static_cast<double>(i) / (o.frames - 1) : 0.0;
    const double yaw = o.yaw_amplitude_rad * std::sin(2 * pi * s);
    const double pitch = o.pitch_amplitude_rad * std::sin(pi * s);
    const double d = o.distance_min + (o.distance_max - o.distance_min) * 0.5 * (1 - std::cos(2 * pi * s));
    out.push_back({i / o.fps, orbit_pose(target, yaw, pitch, d)});
  }
  return out;
}

}  // namespace gridlight::sim

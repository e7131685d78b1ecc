#pragma once
// The projector-camera rig: two devices and the transform between them.

#include <optional>
#include <string>

#include "gridlight/geometry/camera_model.hpp"
#include "gridlight/geometry/rigid_transform.hpp"

namespace gridlight {

struct RigCalibration {
  CameraIntrinsics camera;
  CameraIntrinsics projector;
  RigidTransform prj_from_cam;  // X_prj = R * X_cam + T
  std::string units = "mm";     // unit of prj_from_cam.t and of every 3D point derived from it

  // Throws InvalidArgument naming what is wrong (intrinsics of either device, R not a rotation,
  // non-finite or zero baseline).
  void check() const;

  // Fundamental matrix for undistorted pixels: x_prj^T F x_cam = 0.
  cv::Matx33d fundamental() const;
};

// Distance (pixels) of an undistorted projector pixel from the epipolar line of an undistorted
// camera pixel.
double epipolar_distance(const cv::Matx33d& F, const cv::Point2d& cam_px_undistorted,
                         const cv::Point2d& prj_px_undistorted);

// Closest approach of the rays origin_a + s * dir_a and origin_b + u * dir_b (unit directions):
// s, u, the midpoint of the two closest points and their distance. Empty for (nearly) parallel
// rays. Both triangulations of the SDK (camera-projector, and two tracked camera views) use it.
struct RayApproach {
  double s = 0, u = 0;
  cv::Vec3d midpoint;
  double gap = 0;
};
std::optional<RayApproach> closest_approach(const cv::Vec3d& origin_a, const cv::Vec3d& dir_a, const cv::Vec3d& origin_b,
                                            const cv::Vec3d& dir_b);

// Triangulates a camera pixel and a projector pixel (both raw, i.e. distorted) by the midpoint of
// the two rays. Returns the point in the camera frame; `ray_gap` (optional) gets the distance
// between the rays at their closest approach, in rig units.
cv::Point3d triangulate(const RigCalibration& rig, const cv::Point2d& cam_px,
                        const cv::Point2d& prj_px, double* ray_gap = nullptr);

}  // namespace gridlight

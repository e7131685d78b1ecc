#pragma once
// The projector-camera rig: two devices and the transform between them.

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

// Triangulates a camera pixel and a projector pixel (both raw, i.e. distorted) by the midpoint of
// the two rays. Returns the point in the camera frame; `ray_gap` (optional) gets the distance
// between the rays at their closest approach, in rig units.
cv::Point3d triangulate(const RigCalibration& rig, const cv::Point2d& cam_px,
                        const cv::Point2d& prj_px, double* ray_gap = nullptr);

}  // namespace gridlight

#pragma once
// Rigid transforms, named for what they map: `prj_from_cam.apply(point_in_cam)` gives the point in
// the projector frame. Rotation conversions (Rodrigues, quaternion, matrix) live here, once.

#include <opencv2/core.hpp>

namespace gridlight {

// Unit quaternion, Hamilton convention, w first.
struct Quaternion {
  double w = 1.0, x = 0.0, y = 0.0, z = 0.0;
};

struct RigidTransform {
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Vec3d t = cv::Vec3d(0, 0, 0);

  static RigidTransform identity() { return {}; }
  static RigidTransform from_rodrigues(const cv::Vec3d& rvec, const cv::Vec3d& t);

  cv::Point3d apply(const cv::Point3d& p) const;
  cv::Vec3d apply(const cv::Vec3d& p) const;
  RigidTransform inverse() const;
  // (a * b).apply(p) == a.apply(b.apply(p)): `a_from_c = a_from_b * b_from_c`.
  RigidTransform operator*(const RigidTransform& other) const;
  cv::Vec3d rodrigues() const;
  // 4x4 homogeneous matrix [R t; 0 1].
  cv::Matx44d matrix() const;
  // Position of this transform's source origin in the target frame is t; the target origin in
  // the source frame (e.g. the camera centre in world coordinates for cam_from_world) is:
  cv::Vec3d target_origin_in_source() const;
};

cv::Matx33d rotation_from_rodrigues(const cv::Vec3d& rvec);
cv::Vec3d rodrigues_from_rotation(const cv::Matx33d& R);
Quaternion quaternion_from_rotation(const cv::Matx33d& R);
cv::Matx33d rotation_from_quaternion(const Quaternion& q);

// Nearest rotation matrix in the Frobenius sense (SVD), det +1.
cv::Matx33d orthonormalize(const cv::Matx33d& M);
// Rotation angle (radians) of a rotation matrix; angle between two rotations via A^T B.
double rotation_angle(const cv::Matx33d& R);
double rotation_angle_between(const cv::Matx33d& A, const cv::Matx33d& B);

// True when R^T R = I and det R = +1 within `tolerance` (max abs entry deviation).
bool is_rotation(const cv::Matx33d& R, double tolerance = 1e-6);

}  // namespace gridlight

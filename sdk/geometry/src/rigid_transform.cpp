#include "gridlight/geometry/rigid_transform.hpp"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>

namespace gridlight {

RigidTransform RigidTransform::from_rodrigues(const cv::Vec3d& rvec, const cv::Vec3d& t) {
  return {rotation_from_rodrigues(rvec), t};
}

cv::Point3d RigidTransform::apply(const cv::Point3d& p) const {
  const cv::Vec3d q = R * cv::Vec3d(p.x, p.y, p.z) + t;
  return {q[0], q[1], q[2]};
}

cv::Vec3d RigidTransform::apply(const cv::Vec3d& p) const { return R * p + t; }

RigidTransform RigidTransform::inverse() const {
  const cv::Matx33d Rt = R.t();
  return {Rt, -(Rt * t)};
}

RigidTransform RigidTransform::operator*(const RigidTransform& o) const { return {R * o.R, R * o.t + t}; }

cv::Vec3d RigidTransform::rodrigues() const { return rodrigues_from_rotation(R); }

cv::Matx44d RigidTransform::matrix() const {
  return {R(0, 0), R(0, 1), R(0, 2), t[0], R(1, 0), R(1, 1), R(1, 2), t[1],
          R(2, 0), R(2, 1), R(2, 2), t[2], 0,       0,       0,       1};
}

cv::Vec3d RigidTransform::target_origin_in_source() const { return -(R.t() * t); }

cv::Matx33d rotation_from_rodrigues(const cv::Vec3d& rvec) {
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  return R;
}

cv::Vec3d rodrigues_from_rotation(const cv::Matx33d& R) {
  cv::Vec3d r;
  cv::Rodrigues(R, r);
  return r;
}

Quaternion quaternion_from_rotation(const cv::Matx33d& R) {
  // Shepperd's method: pick the largest diagonal term for numerical stability.
  Quaternion q;
  const double tr = R(0, 0) + R(1, 1) + R(2, 2);
  if (tr > 0) {
    const double s = std::sqrt(tr + 1.0) * 2;
    q.w = 0.25 * s;
    q.x = (R(2, 1) - R(1, 2)) / s;
    q.y = (R(0, 2) - R(2, 0)) / s;
    q.z = (R(1, 0) - R(0, 1)) / s;
  } else if (R(0, 0) > R(1, 1) && R(0, 0) > R(2, 2)) {
    const double s = std::sqrt(1.0 + R(0, 0) - R(1, 1) - R(2, 2)) * 2;
    q.w = (R(2, 1) - R(1, 2)) / s;
    q.x = 0.25 * s;
    q.y = (R(0, 1) + R(1, 0)) / s;
    q.z = (R(0, 2) + R(2, 0)) / s;
  } else if (R(1, 1) > R(2, 2)) {
    const double s = std::sqrt(1.0 + R(1, 1) - R(0, 0) - R(2, 2)) * 2;
    q.w = (R(0, 2) - R(2, 0)) / s;
    q.x = (R(0, 1) + R(1, 0)) / s;
    q.y = 0.25 * s;
    q.z = (R(1, 2) + R(2, 1)) / s;
  } else {
    const double s = std::sqrt(1.0 + R(2, 2) - R(0, 0) - R(1, 1)) * 2;
    q.w = (R(1, 0) - R(0, 1)) / s;
    q.x = (R(0, 2) + R(2, 0)) / s;
    q.y = (R(1, 2) + R(2, 1)) / s;
    q.z = 0.25 * s;
  }
  if (q.w < 0) q = {-q.w, -q.x, -q.y, -q.z};  // one canonical sign
  return q;
}

cv::Matx33d rotation_from_quaternion(const Quaternion& in) {
  const double n = std::sqrt(in.w * in.w + in.x * in.x + in.y * in.y + in.z * in.z);
  const double w = in.w / n, x = in.x / n, y = in.y / n, z = in.z / n;
  return {1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
          2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
          2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y)};
}

cv::Matx33d orthonormalize(const cv::Matx33d& M) {
  cv::Mat w, u, vt;
  cv::SVD::compute(cv::Mat(M), w, u, vt);
  cv::Mat R = u * vt;
  if (cv::determinant(R) < 0) {
    u.col(2) *= -1;
    R = u * vt;
  }
  return cv::Matx33d(R);
}

double rotation_angle(const cv::Matx33d& R) {
  const double c = std::clamp((R(0, 0) + R(1, 1) + R(2, 2) - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

double rotation_angle_between(const cv::Matx33d& A, const cv::Matx33d& B) { return rotation_angle(A.t() * B); }

bool is_rotation(const cv::Matx33d& R, double tolerance) {
  const cv::Matx33d E = R.t() * R - cv::Matx33d::eye();
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(R.val[i]) || std::abs(E.val[i]) > tolerance) return false;
  }
  return std::abs(cv::determinant(R) - 1.0) <= tolerance * 3;
}

}  // namespace gridlight

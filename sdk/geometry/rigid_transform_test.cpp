#include <gtest/gtest.h>

#include "gridlight/geometry/rigid_transform.hpp"

namespace gridlight {
namespace {

TEST(RigidTransform, ComposeAndInverseFollowTargetFromSourceNaming) {
  const RigidTransform b_from_a = RigidTransform::from_rodrigues({0.1, -0.2, 0.3}, {10, 20, 30});
  const RigidTransform c_from_b = RigidTransform::from_rodrigues({-0.3, 0.05, 0.2}, {-5, 1, 2});
  const RigidTransform c_from_a = c_from_b * b_from_a;
  const cv::Point3d p_in_a(1, 2, 3);
  const cv::Point3d direct = c_from_b.apply(b_from_a.apply(p_in_a));
  const cv::Point3d composed = c_from_a.apply(p_in_a);
  EXPECT_NEAR(cv::norm(direct - composed), 0, 1e-12);
  const cv::Point3d back = c_from_a.inverse().apply(composed);
  EXPECT_NEAR(cv::norm(back - p_in_a), 0, 1e-12);
}

TEST(RigidTransform, RodriguesQuaternionMatrixRoundTrip) {
  const std::vector<cv::Vec3d> rvecs = {{0, 0, 0}, {0.3, -0.1, 0.7}, {3.0, 0.1, 0.0}, {0, -3.1, 0.2}, {0, 0, 1.57}};
  for (const auto& r : rvecs) {
    const cv::Matx33d R = rotation_from_rodrigues(r);
    const Quaternion q = quaternion_from_rotation(R);
    EXPECT_NEAR(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z, 1.0, 1e-12);
    EXPECT_LT(rotation_angle_between(R, rotation_from_quaternion(q)), 1e-9);
    EXPECT_LT(rotation_angle_between(R, rotation_from_rodrigues(rodrigues_from_rotation(R))), 1e-9);
    EXPECT_NEAR(rotation_angle(R), cv::norm(r), 1e-9);
  }
}

TEST(RigidTransform, OrthonormalizeGivesTheNearestRotation) {
  const cv::Matx33d M(0.95, 0.06, -0.32, -0.03, 0.99, 0.11, 0.33, -0.09, 0.94);
  EXPECT_FALSE(is_rotation(M));
  const cv::Matx33d R = orthonormalize(M);
  EXPECT_TRUE(is_rotation(R, 1e-12));
  EXPECT_LT(cv::norm(R - M), 0.1);
}

TEST(RigidTransform, TargetOriginInSourceIsTheCameraCentre) {
  const RigidTransform cam_from_world = RigidTransform::from_rodrigues({0.2, 0.4, -0.1}, {100, -50, 1000});
  const cv::Vec3d centre_in_world = cam_from_world.target_origin_in_source();
  EXPECT_NEAR(cv::norm(cam_from_world.apply(centre_in_world)), 0, 1e-9);
}

}  // namespace
}  // namespace gridlight

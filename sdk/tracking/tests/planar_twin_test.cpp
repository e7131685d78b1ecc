// The planar twin test (PoseEstimator step 3c) on scanned-board-like points: planar only to a
// fraction of a millimetre, as the Scanner's surface is. IPPE, which gives a planar pose's two
// solutions, returns none for points that are not exactly coplanar, so the twin test must feed it
// the points flattened onto their plane.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <vector>

#include "gridlight/tracking/pose_estimator.hpp"
#include "test_camera.hpp"

namespace gridlight {
namespace {

CameraIntrinsics camera() { return test_support::vga_camera(); }

struct Patch {
  std::vector<cv::Point3f> points;
  std::vector<cv::Point2f> pixels;
  RigidTransform cam_from_world;
};

// A `size_mm` square of 10 x 10 points on a tilted plane with +-`bump_mm` off it, seen at
// `depth_mm`, with 0.3 px of pixel noise.
Patch make_patch(double size_mm, double depth_mm, double bump_mm) {
  Patch p;
  cv::RNG rng(7);
  const RigidTransform world_from_board = RigidTransform::from_rodrigues({0.6, 0.2, 0.0}, {0, 0, 0});
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) {
      const cv::Vec3d on_board(size_mm * (i / 9.0 - 0.5), size_mm * (j / 9.0 - 0.5), rng.uniform(-bump_mm, bump_mm));
      const cv::Vec3d w = world_from_board.apply(on_board);
      p.points.emplace_back(static_cast<float>(w[0]), static_cast<float>(w[1]), static_cast<float>(w[2]));
    }
  p.cam_from_world = RigidTransform::from_rodrigues({0.0, 0.3, 0.0}, {0, 0, depth_mm});
  const CameraIntrinsics c = camera();
  cv::projectPoints(p.points, p.cam_from_world.rodrigues(), p.cam_from_world.t, c.K(), c.distortion_mat(), p.pixels);
  for (cv::Point2f& px : p.pixels) px += cv::Point2f(static_cast<float>(rng.gaussian(0.3)), static_cast<float>(rng.gaussian(0.3)));
  return p;
}

RefinedPose pose_at(const Patch& p) {
  RefinedPose pose;
  pose.cam_from_world = p.cam_from_world;
  for (int i = 0; i < static_cast<int>(p.points.size()); ++i) pose.inliers.push_back(i);
  return pose;
}

TEST(PlanarTwin, FindsTheTwinOfANearlyPlanarPatch) {
  // A small patch far away: the two planar solutions fit almost equally. With the second opinion
  // off, only IPPE can propose the twin, and any distinct candidate counts as ambiguous.
  const Patch p = make_patch(120.0, 1500.0, 0.5);
  PoseEstimatorOptions o;
  o.second_opinion = false;
  o.planar_ambiguity_ratio = 1000.0;
  RefinedPose pose = pose_at(p);
  EXPECT_EQ(resolve_planar_twin(p.points, p.pixels, camera(), o, pose), TrackingReason::kAmbiguousPose);
}

TEST(PlanarTwin, KeepsAWellConditionedPose) {
  // A large patch close by: the twin fits far worse, the pose stays.
  const Patch p = make_patch(400.0, 800.0, 0.5);
  PoseEstimatorOptions o;
  o.second_opinion = false;
  RefinedPose pose = pose_at(p);
  EXPECT_EQ(resolve_planar_twin(p.points, p.pixels, camera(), o, pose), TrackingReason::kNone);
  EXPECT_LT(rotation_angle_between(pose.cam_from_world.R, p.cam_from_world.R) * 180.0 / CV_PI, 0.2);
}

}  // namespace
}  // namespace gridlight

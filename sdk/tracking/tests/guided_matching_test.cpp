// Guided matching from a weak seed (PoseEstimator step 2c) on a synthetic repetitive pattern: a
// plane of map points whose descriptors repeat in a 2x2 tiling (as a checkerboard's corners do),
// so the global ratio test keeps only a handful of distinctive points, spread over the image.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "gridlight/core/error.hpp"
#include "gridlight/features/surf.hpp"
#include "gridlight/tracking/pose_estimator.hpp"
#include "test_camera.hpp"

namespace gridlight {
namespace {

constexpr int kCols = 18, kRows = 14, kDims = 64;
constexpr double kSpacingMm = 40.0, kDepthMm = 1000.0;

CameraIntrinsics camera() { return test_support::vga_camera(); }

cv::Mat unit_row(cv::RNG& rng) {
  cv::Mat r(1, kDims, CV_32F);
  rng.fill(r, cv::RNG::NORMAL, 0.0, 1.0);
  return r / cv::norm(r);
}

struct Scene {
  SurfaceMap map;
  std::vector<int> distinctive;  // map indices with a descriptor of their own
};

// Map descriptors: one of four class descriptors (by column and row parity) plus a small own part,
// so look-alikes differ from each other by less than a frame's noise (the ratio test fails); six
// points, spread over the pattern, have their own descriptor.
Scene make_scene() {
  cv::RNG rng(7);
  Scene s;
  s.map.camera = camera();
  s.map.detector = "test";
  std::vector<cv::Mat> classes;
  for (int k = 0; k < 4; ++k) classes.push_back(unit_row(rng));
  const std::vector<cv::Point> special = {{1, 1}, {16, 1}, {8, 6}, {1, 12}, {16, 12}, {9, 11}};
  s.map.descriptors.create(kCols * kRows, kDims, CV_32F);
  for (int row = 0; row < kRows; ++row) {
    for (int col = 0; col < kCols; ++col) {
      const int j = row * kCols + col;
      const cv::Point3f p(static_cast<float>((col - (kCols - 1) / 2.0) * kSpacingMm),
                          static_cast<float>((row - (kRows - 1) / 2.0) * kSpacingMm), static_cast<float>(kDepthMm));
      s.map.points.push_back(p);
      const double u = s.map.camera.fx * p.x / p.z + s.map.camera.cx, v = s.map.camera.fy * p.y / p.z + s.map.camera.cy;
      cv::KeyPoint kp(static_cast<float>(u), static_cast<float>(v), 12.0f);
      kp.class_id = 1;
      s.map.keypoints.push_back(kp);
      cv::Mat d;
      if (std::find(special.begin(), special.end(), cv::Point(col, row)) != special.end()) {
        d = unit_row(rng);
        s.distinctive.push_back(j);
      } else {
        d = classes[(col % 2) + 2 * (row % 2)] + 0.04 * unit_row(rng);
      }
      cv::Mat(d / cv::norm(d)).copyTo(s.map.descriptors.row(j));
    }
  }
  return s;
}

// Frame keypoints: every map point in view at its projection under `truth` (0.3 px noise), its
// descriptor plus noise larger than the look-alikes' own parts; the distinctive ones at their
// projection under `seed_pose` instead (the truth, or a wrong seed).
void make_frame(const Scene& s, const RigidTransform& truth, const RigidTransform& seed_pose,
                std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) {
  cv::RNG rng(11);
  const CameraIntrinsics& c = s.map.camera;
  std::vector<cv::Point2f> at_truth, at_seed;
  cv::projectPoints(s.map.points, truth.rodrigues(), truth.t, cv::Mat(c.K()), cv::noArray(), at_truth);
  cv::projectPoints(s.map.points, seed_pose.rodrigues(), seed_pose.t, cv::Mat(c.K()), cv::noArray(), at_seed);
  keypoints.clear();
  std::vector<cv::Mat> rows;
  for (std::size_t j = 0; j < s.map.points.size(); ++j) {
    const bool special = std::find(s.distinctive.begin(), s.distinctive.end(), static_cast<int>(j)) != s.distinctive.end();
    cv::Point2f p = special ? at_seed[j] : at_truth[j];
    p += cv::Point2f(static_cast<float>(rng.gaussian(0.3)), static_cast<float>(rng.gaussian(0.3)));
    if (p.x < 8 || p.y < 8 || p.x > c.image_size.width - 8 || p.y > c.image_size.height - 8) continue;
    cv::KeyPoint kp(p, 12.0f);
    kp.class_id = 1;
    keypoints.push_back(kp);
    cv::Mat d = s.map.descriptors.row(static_cast<int>(j)) + 0.1 * unit_row(rng);
    rows.push_back(d / cv::norm(d));
  }
  cv::vconcat(rows, descriptors);
}

RigidTransform truth_pose() {
  return RigidTransform::from_rodrigues({0.05, -0.07, 0.3}, {25.0, -15.0, 40.0});
}

// A frame of the scene at the truth, its distinctive keypoints too.
struct Frame {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};
Frame frame_at_truth(const Scene& s) {
  Frame f;
  make_frame(s, truth_pose(), truth_pose(), f.keypoints, f.descriptors);
  return f;
}

double angle_deg(const RigidTransform& a, const RigidTransform& b) {
  return rotation_angle_between(a.R, b.R) * 180.0 / CV_PI;
}

TEST(GuidedMatching, AWeakSeedRecoversThePoseTheGlobalRatioTestMisses) {
  const Scene s = make_scene();
  const RigidTransform truth = truth_pose();
  const auto [keypoints, descriptors] = frame_at_truth(s);
  ASSERT_GT(keypoints.size(), 200u);

  PoseEstimatorOptions off;
  off.weak_seed_guided = false;
  off.cluster_seed = false;  // step 2d alone (cluster_seed_test.cpp)
  const PoseEstimate without = PoseEstimator(s.map, cv::NORM_L2, off).estimate(keypoints, descriptors);
  // The global ratio test keeps the distinctive points and few else: a seed, not a pose.
  EXPECT_FALSE(without.cam_from_world.has_value());
  EXPECT_GE(without.matches, 5);
  EXPECT_LT(without.matches, PoseEstimatorOptions{}.min_matches);

  const PoseEstimate with = PoseEstimator(s.map, cv::NORM_L2).estimate(keypoints, descriptors);
  ASSERT_TRUE(with.cam_from_world.has_value()) << to_string(with.reason);
  EXPECT_TRUE(with.weak_seed_tried);
  EXPECT_TRUE(with.weak_seed_kept);
  EXPECT_GE(with.weak_seed_inliers, 5);
  EXPECT_GT(with.inliers, 150);
  EXPECT_GT(with.weak_guided_matches, 150);
  EXPECT_GT(with.timings.get("weak"), 0.0);
  EXPECT_LT(angle_deg(*with.cam_from_world, truth), 0.1);
  EXPECT_LT(cv::norm(with.cam_from_world->inverse().t - truth.inverse().t), 0.005 * kDepthMm);
}

TEST(GuidedMatching, AWrongSeedGainsNoSupport) {
  // The distinctive keypoints agree on a pose 2 deg and 30 mm off; the pattern is at the truth. The
  // seed's projections fall between or on other-class keypoints: no support, no pose.
  const Scene s = make_scene();
  const RigidTransform truth = truth_pose();
  const RigidTransform wrong = RigidTransform::from_rodrigues({0.0, 0.035, 0.0}, {0, 0, 0}) *
                               RigidTransform::from_rodrigues({0, 0, 0}, {30.0, 0, 0}) * truth;
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  make_frame(s, truth, wrong, keypoints, descriptors);
  PoseEstimatorOptions weak_only;
  weak_only.cluster_seed = false;  // this is step 2c's test; step 2d could find the pattern's own pose
  const PoseEstimate est = PoseEstimator(s.map, cv::NORM_L2, weak_only).estimate(keypoints, descriptors);
  EXPECT_TRUE(est.weak_seed_tried);
  EXPECT_FALSE(est.weak_seed_kept);
  EXPECT_LT(est.weak_guided_matches, PoseEstimatorOptions{}.weak_min_inliers);
  EXPECT_FALSE(est.cam_from_world.has_value());
  // Six ratio-test matches: what the frame lacks is matches, as it said before the weak seed.
  EXPECT_LT(est.matches, PoseEstimatorOptions{}.seed_inliers);
  EXPECT_EQ(est.reason, TrackingReason::kTooFewMatches);
}

// A checkerboard corner's orientation is ambiguous by quarter turns: the frame's keypoint may have
// picked another of the four, and its descriptor is then the map's turned (a signed permutation,
// turn_surf_descriptors). Here every other look-alike keypoint is so turned: with quarter_turns the
// guided matching still pairs it, without it those keypoints are lost.
TEST(GuidedMatching, QuarterTurnedLookAlikesStillMatch) {
  const Scene s = make_scene();
  const RigidTransform truth = truth_pose();
  auto [keypoints, descriptors] = frame_at_truth(s);
  int turned = 0;
  for (int i = 0; i < descriptors.rows; i += 2) {
    bool distinctive = false;
    for (int j : s.distinctive) distinctive |= cv::norm(keypoints[i].pt - s.map.keypoints[j].pt) < 40.0f &&
                                               cv::norm(descriptors.row(i), s.map.descriptors.row(j)) < 0.5;
    if (distinctive) continue;
    turn_surf_descriptors(descriptors.row(i), 1 + (i / 2) % 3).copyTo(descriptors.row(i));
    ++turned;
  }
  ASSERT_GT(turned, 100);
  PoseEstimatorOptions off;
  off.quarter_turns = false;
  const PoseEstimate without = PoseEstimator(s.map, cv::NORM_L2, off).estimate(keypoints, descriptors);
  const PoseEstimate with = PoseEstimator(s.map, cv::NORM_L2).estimate(keypoints, descriptors);
  ASSERT_TRUE(with.cam_from_world.has_value()) << to_string(with.reason);
  EXPECT_GT(with.inliers, static_cast<int>(keypoints.size()) - 20);
  EXPECT_LT(angle_deg(*with.cam_from_world, truth), 0.1);
  // Without the turns the turned half is not matched, whether or not the rest still poses.
  EXPECT_LT(without.inliers, static_cast<int>(keypoints.size()) - turned + 10);
}

TEST(GuidedMatching, OptionsAreChecked) {
  const Scene s = make_scene();
  auto bad = [&](auto edit) {
    PoseEstimatorOptions o;
    edit(o);
    EXPECT_THROW(PoseEstimator(s.map, cv::NORM_L2, o), InvalidArgument);
  };
  bad([](PoseEstimatorOptions& o) { o.weak_seed_inliers = 3; });
  bad([](PoseEstimatorOptions& o) { o.weak_seed_inliers = o.min_inliers + 1; });
  bad([](PoseEstimatorOptions& o) { o.weak_radius_base_px = 0; });
  bad([](PoseEstimatorOptions& o) { o.weak_radius_max_px = 1; });
  bad([](PoseEstimatorOptions& o) { o.weak_radius_sigmas = -1; });
  bad([](PoseEstimatorOptions& o) { o.weak_rounds = 0; });
  bad([](PoseEstimatorOptions& o) { o.weak_min_inliers = o.min_inliers - 1; });
  bad([](PoseEstimatorOptions& o) { o.weak_seed_kept_fraction = 1.5; });
  bad([](PoseEstimatorOptions& o) { o.weak_seed_spread_fraction = 1; });
  bad([](PoseEstimatorOptions& o) { o.guided_rounds = 0; });
  bad([](PoseEstimatorOptions& o) { o.lm_iterations = 0; });
}

}  // namespace
}  // namespace gridlight

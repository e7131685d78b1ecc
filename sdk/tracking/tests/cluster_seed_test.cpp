// Seeds from clustered candidates (PoseEstimator step 2d) and the similarity votes behind them, on
// a synthetic repetitive pattern: a plane of map points whose descriptors repeat in a 2x2 tiling
// (as a checkerboard's corners do) with no distinctive point at all, so neither the ratio test nor
// a weak seed can start a pose.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>
#include <vector>

#include "../src/similarity_votes.hpp"
#include "gridlight/core/error.hpp"
#include "gridlight/tracking/pose_estimator.hpp"
#include "test_camera.hpp"

namespace gridlight {
namespace {

constexpr int kCols = 18, kRows = 14, kDims = 64;
constexpr double kSpacingMm = 40.0, kDepthMm = 1000.0, kPi = 3.14159265358979323846;

cv::Mat unit_row(cv::RNG& rng) {
  cv::Mat r(1, kDims, CV_32F);
  rng.fill(r, cv::RNG::NORMAL, 0.0, 1.0);
  return r / cv::norm(r);
}

// Map keypoints at the pattern's projection from the world origin, each with an orientation of
// its own (as SURF gives one) and the descriptor of its class plus a small own part.
SurfaceMap make_map() {
  cv::RNG rng(3);
  SurfaceMap map;
  map.camera = test_support::vga_camera();
  map.detector = "test";
  std::vector<cv::Mat> classes;
  for (int k = 0; k < 4; ++k) classes.push_back(unit_row(rng));
  map.descriptors.create(kCols * kRows, kDims, CV_32F);
  for (int row = 0; row < kRows; ++row) {
    for (int col = 0; col < kCols; ++col) {
      const int j = row * kCols + col;
      const cv::Point3f p(static_cast<float>((col - (kCols - 1) / 2.0) * kSpacingMm),
                          static_cast<float>((row - (kRows - 1) / 2.0) * kSpacingMm), static_cast<float>(kDepthMm));
      map.points.push_back(p);
      const double u = map.camera.fx * p.x / p.z + map.camera.cx, v = map.camera.fy * p.y / p.z + map.camera.cy;
      map.keypoints.emplace_back(cv::Point2f(static_cast<float>(u), static_cast<float>(v)), 12.0f,
                                 static_cast<float>(rng.uniform(0.0, 360.0)), 1.0f, 0, 1);
      const cv::Mat d = classes[(col % 2) + 2 * (row % 2)] + 0.04 * unit_row(rng);
      cv::Mat(d / cv::norm(d)).copyTo(map.descriptors.row(j));
    }
  }
  return map;
}

// The frame under `cam_from_world`: a keypoint at every visible map point's projection (0.3 px
// noise), turned by the camera's roll and scaled by its depth, with its descriptor plus noise
// larger than the look-alikes' own parts: the global ratio test keeps almost nothing.
void make_frame(const SurfaceMap& map, const RigidTransform& cam_from_world, double roll_deg,
                std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) {
  cv::RNG rng(5);
  const CameraIntrinsics& c = map.camera;
  std::vector<cv::Point2f> projected;
  cv::projectPoints(map.points, cam_from_world.rodrigues(), cam_from_world.t, cv::Mat(c.K()), cv::noArray(), projected);
  keypoints.clear();
  std::vector<cv::Mat> rows;
  for (std::size_t j = 0; j < map.points.size(); ++j) {
    const cv::Vec3d pc = cam_from_world.apply(cv::Vec3d(map.points[j].x, map.points[j].y, map.points[j].z));
    cv::Point2f p = projected[j];
    p += cv::Point2f(static_cast<float>(rng.gaussian(0.3)), static_cast<float>(rng.gaussian(0.3)));
    if (p.x < 8 || p.y < 8 || p.x > c.image_size.width - 8 || p.y > c.image_size.height - 8) continue;
    const cv::KeyPoint& r = map.keypoints[j];
    const float angle = static_cast<float>(std::fmod(r.angle + roll_deg + 360.0, 360.0));
    keypoints.emplace_back(p, static_cast<float>(r.size * kDepthMm / pc[2]), angle, 1.0f, 0, 1);
    cv::Mat d = map.descriptors.row(static_cast<int>(j)) + 0.1 * unit_row(rng);
    rows.push_back(d / cv::norm(d));
  }
  cv::vconcat(rows, descriptors);
}

// A camera rolled by 40 deg, a little tilted, 15% closer: far from the reference view's frame.
constexpr double kRollDeg = 40.0;
RigidTransform truth_pose() {
  return RigidTransform::from_rodrigues({0.04, -0.05, kRollDeg * kPi / 180.0}, {20.0, -10.0, -150.0});
}

double angle_deg(const RigidTransform& a, const RigidTransform& b) {
  return rotation_angle_between(a.R, b.R) * 180.0 / kPi;
}

TEST(SimilarityVotes, RightPairsShareOneBinWhateverTheTurnAndScale) {
  cv::RNG rng(9);
  const cv::Point2f centre(320, 240);
  std::vector<cv::KeyPoint> reference, frame;
  std::vector<std::pair<int, int>> pairs;
  // 60 right pairs under a similarity (turn 130 deg, scale 0.7, shift), 240 wrong ones.
  const double turn = 130.0 * kPi / 180.0, scale = 0.7;
  for (int i = 0; i < 60; ++i) {
    const cv::Point2f p(static_cast<float>(rng.uniform(0.0, 640.0)), static_cast<float>(rng.uniform(0.0, 480.0)));
    const float a = static_cast<float>(rng.uniform(0.0, 360.0));
    reference.emplace_back(p, 20.0f, a);
    const double dx = p.x - centre.x, dy = p.y - centre.y;
    const cv::Point2f q(static_cast<float>(300 + scale * (std::cos(turn) * dx - std::sin(turn) * dy)),
                        static_cast<float>(200 + scale * (std::sin(turn) * dx + std::cos(turn) * dy)));
    frame.emplace_back(q, static_cast<float>(20.0 * scale), static_cast<float>(std::fmod(a + 130.0, 360.0)));
    pairs.emplace_back(i, i);
  }
  for (int i = 0; i < 240; ++i) {
    reference.emplace_back(cv::Point2f(static_cast<float>(rng.uniform(0.0, 640.0)), static_cast<float>(rng.uniform(0.0, 480.0))),
                           static_cast<float>(rng.uniform(10.0, 40.0)), static_cast<float>(rng.uniform(0.0, 360.0)));
    frame.emplace_back(cv::Point2f(static_cast<float>(rng.uniform(0.0, 640.0)), static_cast<float>(rng.uniform(0.0, 480.0))),
                       static_cast<float>(rng.uniform(10.0, 40.0)), static_cast<float>(rng.uniform(0.0, 360.0)));
    pairs.emplace_back(60 + i, 60 + i);
  }
  const std::vector<std::vector<int>> clusters =
      detail::similarity_clusters(reference, frame, pairs, centre, {}, 3, 8);
  ASSERT_FALSE(clusters.empty());
  const std::set<int> first(clusters[0].begin(), clusters[0].end());
  int right = 0;
  for (int k : first) right += k < 60;
  EXPECT_EQ(right, 60);                              // every right pair, in one bin
  EXPECT_LT(first.size() - right, 10u);              // and few of the wrong ones
  for (std::size_t c = 1; c < clusters.size(); ++c) {  // the runners-up are not the peak again
    const auto repeated = std::count_if(clusters[c].begin(), clusters[c].end(), [](int k) { return k < 60; });
    EXPECT_LT(repeated, 30);
  }
  // No bin holds more frame keypoints than the peak.
  EXPECT_TRUE(detail::similarity_clusters(reference, frame, pairs, centre, {}, 3, static_cast<int>(first.size()) + 1).empty());
}

TEST(ClusterSeed, PosesARepetitivePatternNoOtherStepCanStart) {
  const SurfaceMap map = make_map();
  const RigidTransform truth = truth_pose();
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  make_frame(map, truth, kRollDeg, keypoints, descriptors);
  ASSERT_GT(keypoints.size(), 150u);

  PoseEstimatorOptions off;
  off.cluster_seed = false;
  const PoseEstimate without = PoseEstimator(map, cv::NORM_L2, off).estimate(keypoints, descriptors);
  EXPECT_FALSE(without.cam_from_world.has_value());
  EXPECT_EQ(without.clusters_tried, 0);

  const PoseEstimate with = PoseEstimator(map, cv::NORM_L2).estimate(keypoints, descriptors);
  ASSERT_TRUE(with.cam_from_world.has_value()) << to_string(with.reason);
  EXPECT_TRUE(with.cluster_seed_kept);
  EXPECT_GE(with.clusters_tried, 1);
  EXPECT_GT(with.inliers, 100);
  EXPECT_GT(with.timings.get("cluster"), 0.0);
  EXPECT_LT(angle_deg(*with.cam_from_world, truth), 0.1);
  EXPECT_LT(cv::norm(with.cam_from_world->inverse().t - truth.inverse().t), 0.005 * kDepthMm);
}

TEST(ClusterSeed, ASeedOfMinInliersIsAPoseWhereGuidedGrowthCannotReachItsCount) {
  // The camera, 0.55 m from the pattern, slid sideways until only a corner of it, under 30
  // points, is in view:
  // fewer guided matches than the 30 a grown seed needs, so the cluster's own RANSAC seed (at
  // least min_inliers) has to stand on its own.
  const SurfaceMap map = make_map();
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  RigidTransform truth = truth_pose();
  for (double shift = 0; shift < 2000; shift += 10) {
    truth = RigidTransform::from_rodrigues({0.04, -0.05, kRollDeg * kPi / 180.0}, {20.0 - shift, -10.0 - 0.5 * shift, -450.0});
    make_frame(map, truth, kRollDeg, keypoints, descriptors);
    if (keypoints.size() < 28) break;
  }
  ASSERT_GE(keypoints.size(), 20u);
  ASSERT_LT(keypoints.size(), 28u);
  // A corner of the pattern conditions the pose poorly (~1.5 % predicted position sigma): here
  // without the tighter limit that poses from clustered candidates face by default.
  PoseEstimatorOptions loose;
  loose.strict_max_position_sigma_percent = 0;
  const PoseEstimate est = PoseEstimator(map, cv::NORM_L2, loose).estimate(keypoints, descriptors);
  ASSERT_TRUE(est.cam_from_world.has_value()) << to_string(est.reason) << ", " << keypoints.size() << " keypoints";
  EXPECT_TRUE(est.cluster_seed_kept);
  EXPECT_GE(est.inliers, PoseEstimatorOptions{}.min_inliers);
  EXPECT_LT(est.inliers, PoseEstimatorOptions{}.weak_min_inliers);
  EXPECT_LT(angle_deg(*est.cam_from_world, truth), 0.5);

  // With the defaults the same pose is refused: it stood on no ratio test, and the 5 % line is
  // not 4 predicted sigmas away.
  ASSERT_GT(est.sigma.position_percent, PoseEstimatorOptions{}.strict_max_position_sigma_percent);
  const PoseEstimate strict = PoseEstimator(map, cv::NORM_L2).estimate(keypoints, descriptors);
  EXPECT_FALSE(strict.cam_from_world.has_value());
  EXPECT_EQ(strict.reason, TrackingReason::kAmbiguousPose);
}

TEST(ClusterSeed, NoiseKeypointsGetNoPose) {
  const SurfaceMap map = make_map();
  cv::RNG rng(23);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors(300, kDims, CV_32F);
    for (int i = 0; i < 300; ++i) {
      keypoints.emplace_back(cv::Point2f(static_cast<float>(rng.uniform(0.0, 640.0)), static_cast<float>(rng.uniform(0.0, 480.0))),
                             static_cast<float>(rng.uniform(8.0, 30.0)), static_cast<float>(rng.uniform(0.0, 360.0)), 1.0f, 0, 1);
      unit_row(rng).copyTo(descriptors.row(i));
    }
    const PoseEstimate est = PoseEstimator(map, cv::NORM_L2).estimate(keypoints, descriptors);
    EXPECT_FALSE(est.cam_from_world.has_value()) << "trial " << trial;
  }
}

TEST(ClusterSeed, OptionsAreChecked) {
  const SurfaceMap map = make_map();
  auto bad = [&](auto edit) {
    PoseEstimatorOptions o;
    edit(o);
    EXPECT_THROW(PoseEstimator(map, cv::NORM_L2, o), InvalidArgument);
  };
  bad([](PoseEstimatorOptions& o) { o.candidate_k = 0; });  // the votes come from the candidates
  bad([](PoseEstimatorOptions& o) { o.cluster_turn_bin_deg = 0; });
  bad([](PoseEstimatorOptions& o) { o.cluster_scale_bin = 1; });
  bad([](PoseEstimatorOptions& o) { o.cluster_position_bin_fraction = 0; });
  bad([](PoseEstimatorOptions& o) { o.cluster_peaks = 0; });
  bad([](PoseEstimatorOptions& o) { o.cluster_ransac_iterations = 0; });
  bad([](PoseEstimatorOptions& o) { o.cluster_seed_inliers = 3; });
  bad([](PoseEstimatorOptions& o) { o.cluster_distinct_px = 0; });
  bad([](PoseEstimatorOptions& o) { o.cluster_support_ratio = 0; });
  bad([](PoseEstimatorOptions& o) { o.cluster_min_explained_fraction = 1.5; });
  bad([](PoseEstimatorOptions& o) { o.cluster_rival_sigmas = -1; });
  bad([](PoseEstimatorOptions& o) { o.strict_max_position_sigma_percent = -1; });
  // Step 3c', alignment by appearance.
  bad([](PoseEstimatorOptions& o) { o.alignment_rounds = 0; });
  bad([](PoseEstimatorOptions& o) { o.alignment_threshold_px = 0; });
  bad([](PoseEstimatorOptions& o) { o.alignment_min_patches = 3; });
  bad([](PoseEstimatorOptions& o) { o.alignment_min_fraction = 1.5; });
  bad([](PoseEstimatorOptions& o) { o.alignment.search_radius = 0; });
  PoseEstimatorOptions without;
  without.cluster_seed = false;
  without.candidate_k = 0;
  EXPECT_NO_THROW(PoseEstimator(map, cv::NORM_L2, without));
}

}  // namespace
}  // namespace gridlight

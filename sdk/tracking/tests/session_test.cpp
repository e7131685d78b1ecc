// Session and Tracker behaviour on the virtual rig: errors, states and reasons, map files,
// independent mode. The accuracy bars on whole sequences are in sequence_test.cpp.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <filesystem>
#include <memory>

#include <opencv2/imgcodecs.hpp>

#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/core/error.hpp"
#include "gridlight/tracking/session.hpp"
#include "rotated_view.hpp"
#include "synthetic_sequences.hpp"

namespace gridlight {
namespace {

using tracking_testing::SequenceKind;
using tracking_testing::SyntheticWorld;

const SyntheticWorld& world() {
  static const SyntheticWorld w(GRIDLIGHT_DATA_DIR, 1);
  return w;
}
const sim::RenderedFrame& reference() {
  static const sim::RenderedFrame r = world().reference();
  return r;
}
ScanFunction truth_scanner() {
  return [](const cv::Mat&) { return world().ground_truth_scan(); };
}

double rotation_error_deg(const RigidTransform& a, const RigidTransform& b) {
  return rotation_angle_between(a.R, b.R) * 180.0 / CV_PI;
}

TEST(Session, TrackBeforeScanIsAnInvalidState) {
  Session s(world().rig(), {}, truth_scanner());
  EXPECT_FALSE(s.has_map());
  EXPECT_THROW(s.track(reference().image), InvalidState);
  EXPECT_THROW(s.map(), InvalidState);
}

TEST(Session, ScanWithoutAPatternIsAnInvalidState) {
  Session s(world().rig());
  EXPECT_THROW(s.scan(reference().image, reference().image), InvalidState);
}

// Board-to-camera pose of rig-a view `view` (1-based) from calibration.yml's camRvecs/camTvecs.
RigidTransform rig_a_board_to_cam(const std::string& dir, int view) {
  cv::FileStorage fs(dir + "calibration.yml", cv::FileStorage::READ);
  cv::Mat r, t;
  fs["camRvecs"][view - 1] >> r;
  fs["camTvecs"][view - 1] >> t;
  r.convertTo(r, CV_64F);
  t.convertTo(t, CV_64F);
  return RigidTransform::from_rodrigues(cv::Vec3d(r.reshape(1, 3)), cv::Vec3d(t.reshape(1, 3)));
}

// A session on rig-a (calibration.yml, the cropped 1920x1440 pattern) that treats every frame on
// its own and has scanned view `view` (colorGridNN.png, lightGridNN.png as the reference).
std::unique_ptr<Session> rig_a_session(const std::string& dir, const RigCalibration& rig, int view,
                                       const PoseEstimatorOptions& pose) {
  SessionOptions o;
  o.tracker.independent = true;
  o.tracker.pose = pose;
  auto s = std::make_unique<Session>(rig, make_pattern(rig.projector.image_size, {1920, 1440}), o);
  s->scan(cv::imread(dir + cv::format("colorGrid%02d.png", view)), cv::imread(dir + cv::format("lightGrid%02d.png", view)));
  return s;
}

// The median depth of a session's map points: the scene distance the rig-a evaluation's
// translation errors are percentages of.
double median_map_depth(const Session& s) {
  std::vector<double> z;
  for (const cv::Point3f& p : s.map().points) z.push_back(p.z);
  std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
  return z[z.size() / 2];
}

// The rig-a evaluation's warp: view `view`'s white-light frame as the camera turned by yaw, pitch
// and roll (degrees) would see it; `in_view` is the share of the reference still in the frame.
struct RigAWarp {
  cv::Matx33d R;
  cv::Mat frame;
  double in_view = 0;
};
RigAWarp rig_a_warp(const std::string& dir, const RigCalibration& rig, int view, double yaw_deg, double pitch_deg,
                    double roll_deg) {
  const double deg = CV_PI / 180.0;
  RigAWarp w;
  w.R = tracking_testing::rotation_from_yaw_pitch_roll(yaw_deg * deg, pitch_deg * deg, roll_deg * deg);
  w.frame = tracking_testing::rotate_view(cv::imread(dir + cv::format("lightGrid%02d.png", view)), rig.camera, w.R,
                                          &w.in_view);
  return w;
}

// Warp `k` of `view` in the rig-a evaluation run with `seed` (gridlight_track_rig_a_eval --seed).
RigAWarp rig_a_eval_warp(const std::string& dir, const RigCalibration& rig, unsigned seed, int view, int k) {
  tracking_testing::EvaluationRotations rotations(seed, view);
  tracking_testing::WarpRotation w;
  for (int i = 0; i <= k; ++i) w = rotations.next();
  return rig_a_warp(dir, rig, view, w.yaw_deg, w.pitch_deg, w.roll_deg);
}

// The product path on real captures: the structured-light Scanner decodes rig-a's colour-grid
// frame, the map is anchored on its depth map, and the white-light frame of the same pose tracks at
// the identity. (The synthetic sequences anchor theirs on the Scanner's scan of the head scene.)
TEST(Session, ScansRealFramesWithTheStructuredLightScanner) {
  const std::string dir = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/";
  if (!std::filesystem::exists(dir + "calibration.yml")) GTEST_SKIP() << "no rig-a data at " << dir;
  const RigCalibration rig = load_rig(dir + "calibration.yml").rig;
  Session s(rig, make_pattern(rig.projector.image_size, {1920, 1440}));
  const cv::Mat pattern_frame = cv::imread(dir + "colorGrid01.png"), white = cv::imread(dir + "lightGrid01.png");
  const ScanResult scan = s.scan(pattern_frame, white);
  EXPECT_GT(scan.counts.triangulated, 100) << scan.summary();
  EXPECT_GE(s.map().size(), 30u);
  for (const cv::Point3f& p : s.map().points) {
    EXPECT_GT(p.z, 700.0f);  // the board is 0.9-1.1 m away (mm)
    EXPECT_LT(p.z, 1300.0f);
  }
  const FrameResult r = s.track(white);
  ASSERT_TRUE(r.has_pose()) << to_string(r.reason);
  EXPECT_LT(rotation_error_deg(*r.cam_from_world, {}), 0.05);
  EXPECT_LT(cv::norm(r.cam_from_world->t), 1.0);
}

// The checkerboard's quarter-turn alias (rig-a, scan view 01, track the white-light frame of view 02,
// where the board turned 88.5 deg): without the rival test a pose 90 deg off stands on ~100 inliers
// at 0.2 px; its quarter-turn rival, found by voting, puts far more map points onto frame
// keypoints, so the pose is refused as ambiguous. That rival is the true pose, and it takes the
// alias's place (the rival swap) only when it is matched under its own descriptor cap: the alias
// stands on near-identical corners, and its cap let 3 of the true pose's matches through.
// Pair 08 -> 02 (98 deg) keeps its right pose: its best rival (the half turn) explains clearly fewer.
TEST(Session, RefusesTheCheckerboardsQuarterTurnAlias) {
  const std::string dir = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/";
  if (!std::filesystem::exists(dir + "calibration.yml")) GTEST_SKIP() << "no rig-a data at " << dir;
  const RigCalibration rig = load_rig(dir + "calibration.yml").rig;
  auto board_to_cam = [&](int view) { return rig_a_board_to_cam(dir, view); };
  auto track_pair = [&](int a, int b, double rival_sigmas, bool swap) {
    PoseEstimatorOptions pose;
    pose.rival_sigmas = rival_sigmas;
    pose.rival_swap = swap;
    return rig_a_session(dir, rig, a, pose)->track(cv::imread(dir + cv::format("lightGrid%02d.png", b)));
  };
  const double sigmas = SessionOptions{}.tracker.pose.rival_sigmas;
  const RigidTransform truth_12 = board_to_cam(2) * board_to_cam(1).inverse();
  const FrameResult unchecked = track_pair(1, 2, 0.0, true);
  ASSERT_TRUE(unchecked.has_pose()) << to_string(unchecked.reason);
  EXPECT_GT(rotation_error_deg(*unchecked.cam_from_world, truth_12), 45.0);
  const FrameResult checked = track_pair(1, 2, sigmas, false);
  EXPECT_FALSE(checked.has_pose());
  EXPECT_EQ(checked.reason, TrackingReason::kAmbiguousPose);
  EXPECT_LT(checked.evidence_explained, checked.rival_explained);
  const auto session_1 = rig_a_session(dir, rig, 1, PoseEstimatorOptions{});
  const FrameResult swapped = session_1->track(cv::imread(dir + "lightGrid02.png"));
  ASSERT_TRUE(swapped.has_pose()) << to_string(swapped.reason);
  EXPECT_TRUE(swapped.rival_swapped);
  EXPECT_LT(rotation_error_deg(*swapped.cam_from_world, truth_12), 1.5);  // measured 0.74 deg, 1.2 %
  EXPECT_LT(cv::norm(swapped.cam_from_world->inverse().t - truth_12.inverse().t), 0.02 * median_map_depth(*session_1));

  const FrameResult right = track_pair(8, 2, sigmas, true);
  ASSERT_TRUE(right.has_pose()) << to_string(right.reason);
  EXPECT_LT(rotation_error_deg(*right.cam_from_world, board_to_cam(2) * board_to_cam(8).inverse()), 1.0);
  EXPECT_GT(right.evidence_explained, right.rival_explained);
}

// Seeds from clustered candidates (PoseEstimator step 2d) on real board pairs: scan view 02,
// track the white-light frame of view 03, where the board turned 159 deg. The ratio test leaves
// too few inliers (no pose without the step); the candidates' similarity votes seed the right one.
// (Pair 04 -> 02 showed this until the decoder's creases moved a few of view 04's nodes: its
// ratio test now finds the pose alone.)
// Pair 03 -> 01: the fullest cluster grows a quarter-turn alias that step 3d's sign test leaves
// 2.5 sigmas behind its rival, under the 4 a ratio-test pose is held to; a cluster pose is held
// to 2, and is refused.
TEST(Session, ClusteredCandidatesPoseARealBoardPairAndRefuseItsAlias) {
  const std::string dir = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/";
  if (!std::filesystem::exists(dir + "calibration.yml")) GTEST_SKIP() << "no rig-a data at " << dir;
  const RigCalibration rig = load_rig(dir + "calibration.yml").rig;
  auto board_to_cam = [&](int view) { return rig_a_board_to_cam(dir, view); };
  auto session = [&](int a, const PoseEstimatorOptions& pose) { return rig_a_session(dir, rig, a, pose); };
  const cv::Mat frame_3 = cv::imread(dir + "lightGrid03.png"), frame_1 = cv::imread(dir + "lightGrid01.png");
  PoseEstimatorOptions off;
  off.cluster_seed = false;
  EXPECT_FALSE(session(2, off)->track(frame_3).has_pose());
  const FrameResult right = session(2, {})->track(frame_3);
  ASSERT_TRUE(right.has_pose()) << to_string(right.reason);
  EXPECT_TRUE(right.cluster_seed_kept);
  EXPECT_GE(right.clusters_tried, 1);
  const RigidTransform truth_23 = board_to_cam(3) * board_to_cam(2).inverse();
  EXPECT_LT(rotation_error_deg(*right.cam_from_world, truth_23), 1.0);
  EXPECT_LT(cv::norm(right.cam_from_world->inverse().t - truth_23.inverse().t), 0.01 * cv::norm(truth_23.t));

  PoseEstimatorOptions lax;
  lax.cluster_rival_sigmas = lax.rival_sigmas;
  lax.appearance_check = false;
  const FrameResult alias = session(3, lax)->track(frame_1);
  ASSERT_TRUE(alias.has_pose()) << to_string(alias.reason);
  EXPECT_TRUE(alias.cluster_seed_kept);
  EXPECT_GT(rotation_error_deg(*alias.cam_from_world, board_to_cam(1) * board_to_cam(3).inverse()), 45.0);
  const FrameResult refused = session(3, {})->track(frame_1);
  EXPECT_FALSE(refused.has_pose());
  EXPECT_EQ(refused.reason, TrackingReason::kAmbiguousPose);
  // The appearance check (step 3e) refuses the alias on its own: a rival looks more like the frame.
  lax.appearance_check = true;
  const FrameResult seen = session(3, lax)->track(frame_1);
  EXPECT_FALSE(seen.has_pose());
  EXPECT_EQ(seen.reason, TrackingReason::kAmbiguousPose);
  EXPECT_GT(seen.rival_appearance.fraction(), seen.appearance.fraction() + 0.05);
}

// A refuted winner's rival is the pose (rival_swap): scan view 07, track the white-light frame of
// view 08 (the board turned 93 deg). The clustered candidates grow the quarter-turn alias, 90 deg
// off; its rival, the true pose, explains 105 map points the alias does not against 29 (6.6
// sigmas). Without the swap the frame has no pose; with it the rival, finished as a pose of its
// own, is posed within a degree or two.
TEST(Session, ARivalFarAheadOfTheWinnerIsThePose) {
  const std::string dir = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/";
  if (!std::filesystem::exists(dir + "calibration.yml")) GTEST_SKIP() << "no rig-a data at " << dir;
  const RigCalibration rig = load_rig(dir + "calibration.yml").rig;
  auto track_7_8 = [&](bool swap) {
    PoseEstimatorOptions pose;
    pose.rival_swap = swap;
    return rig_a_session(dir, rig, 7, pose)->track(cv::imread(dir + "lightGrid08.png"));
  };
  const FrameResult refused = track_7_8(false);
  EXPECT_FALSE(refused.has_pose());
  EXPECT_EQ(refused.reason, TrackingReason::kAmbiguousPose);
  EXPECT_LT(refused.evidence_explained, refused.rival_explained);

  const FrameResult swapped = track_7_8(true);
  ASSERT_TRUE(swapped.has_pose()) << to_string(swapped.reason);
  EXPECT_TRUE(swapped.rival_swapped);
  const RigidTransform truth = rig_a_board_to_cam(dir, 8) * rig_a_board_to_cam(dir, 7).inverse();
  EXPECT_LT(rotation_error_deg(*swapped.cam_from_world, truth), 2.0);
  EXPECT_LT(cv::norm(swapped.cam_from_world->inverse().t - truth.inverse().t), 0.03 * cv::norm(truth.t));
  // Its own best rival (the alias it replaced, or another) is behind it now.
  EXPECT_GT(swapped.evidence_explained, swapped.rival_explained);
}

// A pose from clustered candidates stood on no ratio-test majority, so its conditioning is held
// to strict_max_position_sigma_percent. Rig-a view 01 turned by yaw -9.46, pitch 8.51, roll 60.39
// deg (warp 57 of seed 2 in gridlight_track_rig_a_eval), 36 % of the reference in view: a
// clustered seed grows to ~41 nearly all right inliers in the top third of the image, whose pose
// is 4.4 deg / 7.5 % off (a gross error) at a predicted position sigma of ~1.7 %, under the 2 %
// every pose faces.
TEST(Session, APoseFromClusteredCandidatesMustBeWellConditioned) {
  const std::string dir = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/";
  if (!std::filesystem::exists(dir + "calibration.yml")) GTEST_SKIP() << "no rig-a data at " << dir;
  const RigCalibration rig = load_rig(dir + "calibration.yml").rig;
  const RigAWarp warp = rig_a_warp(dir, rig, 1, -9.46397, 8.50882, 60.3935);
  const cv::Mat& frame = warp.frame;
  EXPECT_NEAR(warp.in_view, 0.36, 0.01);
  double distance = 0;  // the median depth of the map points, as the evaluation's
  auto track = [&](double strict_sigma) {
    PoseEstimatorOptions pose;
    pose.strict_max_position_sigma_percent = strict_sigma;
    pose.appearance_alignment = false;  // aligned, this pose is the true one (docs/tracking.md)
    const std::unique_ptr<Session> s = rig_a_session(dir, rig, 1, pose);
    distance = median_map_depth(*s);
    return s->track(frame);
  };
  const FrameResult loose = track(0.0);
  ASSERT_TRUE(loose.has_pose()) << to_string(loose.reason);
  EXPECT_TRUE(loose.cluster_seed_kept);
  const double position_percent = 100.0 * cv::norm(loose.cam_from_world->inverse().t) / distance;
  EXPECT_GT(position_percent, 5.0) << "no longer the gross pose this test is about";
  EXPECT_GT(loose.sigma.position_percent, PoseEstimatorOptions{}.strict_max_position_sigma_percent);
  EXPECT_LE(loose.sigma.position_percent, PoseEstimatorOptions{}.max_position_sigma_percent);

  const FrameResult strict = track(PoseEstimatorOptions{}.strict_max_position_sigma_percent);
  EXPECT_FALSE(strict.has_pose());
  EXPECT_EQ(strict.reason, TrackingReason::kAmbiguousPose);
}

// Step 3c' gives an ill-conditioned pose what its keypoints cannot: the map's appearance patches,
// located in the frame around where the pose puts them, cover the lit board in view, and the pose
// refined on them and the keypoints together is pinned. Rig-a view 04, seed 1, warp 22 (half the
// reference in view): a weak seed's pose on 91 inliers bunched in part of the image, 1.45 %
// predicted sigma, refused without the step; aligned on 150 patches, 0.08 deg / 0.15 % off.
TEST(Session, AnIllConditionedPoseIsAlignedOnTheAppearancePatches) {
  const std::string dir = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/";
  if (!std::filesystem::exists(dir + "calibration.yml")) GTEST_SKIP() << "no rig-a data at " << dir;
  const RigCalibration rig = load_rig(dir + "calibration.yml").rig;
  const RigAWarp warp = rig_a_eval_warp(dir, rig, 1, 4, 22);
  const RigidTransform truth{warp.R, {0, 0, 0}};
  PoseEstimatorOptions unaligned;
  unaligned.appearance_alignment = false;
  const FrameResult refused = rig_a_session(dir, rig, 4, unaligned)->track(warp.frame);
  EXPECT_FALSE(refused.has_pose());
  EXPECT_EQ(refused.reason, TrackingReason::kAmbiguousPose);
  EXPECT_GT(refused.sigma.position_percent, PoseEstimatorOptions{}.strict_max_position_sigma_percent);

  const std::unique_ptr<Session> s = rig_a_session(dir, rig, 4, PoseEstimatorOptions{});
  const double distance = median_map_depth(*s);
  const FrameResult r = s->track(warp.frame);
  ASSERT_TRUE(r.has_pose()) << to_string(r.reason);
  EXPECT_TRUE(r.appearance_aligned);
  EXPECT_GE(r.aligned_patches, PoseEstimatorOptions{}.alignment_min_patches);
  EXPECT_GE(r.aligned_patches, PoseEstimatorOptions{}.alignment_min_fraction * r.alignment_visible);
  EXPECT_LE(r.sigma.position_percent, PoseEstimatorOptions{}.strict_max_position_sigma_percent);
  EXPECT_LT(rotation_error_deg(*r.cam_from_world, truth), 0.5);
  EXPECT_LT(100.0 * cv::norm(r.cam_from_world->inverse().t) / distance, 0.5);
}

// A surface of faint texture: rig-a view 09, a printed calendar sheet, anchors 10 keypoints at the
// map threshold (300) and is refused; mapped again at the faint threshold (SessionOptions::faint)
// it has hundreds. Its keypoints sit ~1 px from their true place, and the pose they give can be
// degrees off (seed 1 warp 0: 3.0 deg / 5.2 % on 44 inliers, 31 of them right matches); placed on
// the map's appearance patches it is within a few tenths. The plain cylinder of view 10 gets a
// faint map too, and no wrong pose from it.
TEST(Session, MapsAFaintSurfaceAtTheFaintThresholdAndPlacesItsPosesOnThePatches) {
  const std::string dir = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/";
  if (!std::filesystem::exists(dir + "calibration.yml")) GTEST_SKIP() << "no rig-a data at " << dir;
  const RigCalibration rig = load_rig(dir + "calibration.yml").rig;
  SessionOptions bad;
  bad.faint.hessian_threshold = 0;
  EXPECT_THROW(bad.check(), InvalidArgument);
  bad = {};
  bad.faint.max_rms_px = -1;
  EXPECT_THROW(bad.check(), InvalidArgument);
  bad = {};
  bad.tracker.pose.patch_refinement_min_fraction = 1.5;
  EXPECT_THROW(bad.check(), InvalidArgument);

  SessionOptions o;
  o.tracker.independent = true;
  const PatternDescriptor pattern = make_pattern(rig.projector.image_size, {1920, 1440});
  const cv::Mat pattern_frame = cv::imread(dir + "colorGrid09.png"), white = cv::imread(dir + "lightGrid09.png");
  SessionOptions without = o;
  without.faint.enabled = false;
  Session refused(rig, pattern, without);
  EXPECT_THROW(refused.scan(pattern_frame, white), InvalidArgument);
  EXPECT_FALSE(refused.has_map());
  EXPECT_FALSE(refused.faint_texture());

  Session s(rig, pattern, o);
  s.scan(pattern_frame, white);
  ASSERT_TRUE(s.has_map());
  EXPECT_TRUE(s.faint_texture());
  EXPECT_GT(s.map().size(), 300u);
  float weakest = 1e9f;
  for (const cv::KeyPoint& k : s.map().keypoints) weakest = std::min(weakest, k.response);
  EXPECT_LT(weakest, SessionOptions{}.map_features.hessian_threshold);
  EXPECT_GE(weakest, SessionOptions{}.faint.hessian_threshold);
  const double distance = median_map_depth(s);

  const RigAWarp warp = rig_a_eval_warp(dir, rig, 1, 9, 0);
  EXPECT_NEAR(warp.in_view, 0.60, 0.01);
  const FrameResult r = s.track(warp.frame);
  ASSERT_TRUE(r.has_pose()) << to_string(r.reason);
  EXPECT_TRUE(r.patch_refined);
  EXPECT_GE(r.refined_patches, PoseEstimatorOptions{}.alignment_min_patches);
  EXPECT_GE(r.refined_patches, PoseEstimatorOptions{}.alignment_min_fraction * r.refinement_visible);
  EXPECT_GT(r.timings.get("refinement"), 0.0);
  const RigidTransform truth{warp.R, {0, 0, 0}};
  EXPECT_LT(rotation_error_deg(*r.cam_from_world, truth), 0.5);
  EXPECT_LT(100.0 * cv::norm(r.cam_from_world->inverse().t) / distance, 1.0);

  Session cylinder(rig, pattern, o);
  cylinder.scan(cv::imread(dir + "colorGrid10.png"), cv::imread(dir + "lightGrid10.png"));
  EXPECT_TRUE(cylinder.faint_texture());
  const double cylinder_distance = median_map_depth(cylinder);
  for (int k = 0; k < 12; ++k) {
    const RigAWarp w = rig_a_eval_warp(dir, rig, 1, 10, k);
    const FrameResult c = cylinder.track(w.frame);
    if (!c.has_pose()) {
      EXPECT_NE(c.reason, TrackingReason::kNone);
      continue;
    }
    EXPECT_LT(rotation_error_deg(*c.cam_from_world, RigidTransform{w.R, {0, 0, 0}}), 5.0) << "warp " << k;
    EXPECT_LT(100.0 * cv::norm(c.cam_from_world->inverse().t) / cylinder_distance, 5.0) << "warp " << k;
  }
}

// The patches align an alias of the checkerboard as readily as the true pose, so an aligned pose
// must look clearly better than its rivals. Rig-a view 04 turned by yaw -10.97, pitch 11.14, roll
// 18.23 deg (seed 22, warp 107 at 120 per view; a third of the reference in view): the clustered
// seed is a quarter-turn alias, refused for its conditioning; aligned, it agrees on 95 % of its
// patches and its rival, the true pose, on 100 %: refused, not posed 90 deg off.
TEST(Session, AnAlignedPoseMustLookClearlyBetterThanItsRivals) {
  const std::string dir = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/";
  if (!std::filesystem::exists(dir + "calibration.yml")) GTEST_SKIP() << "no rig-a data at " << dir;
  const RigCalibration rig = load_rig(dir + "calibration.yml").rig;
  const RigAWarp warp = rig_a_eval_warp(dir, rig, 22, 4, 107);
  EXPECT_NEAR(warp.in_view, 0.33, 0.01);
  const FrameResult r = rig_a_session(dir, rig, 4, PoseEstimatorOptions{})->track(warp.frame);
  EXPECT_TRUE(r.cluster_seed_kept);
  EXPECT_TRUE(r.appearance_aligned) << "no longer the aligned alias this test is about";
  EXPECT_GT(r.rival_appearance.fraction(), r.appearance.fraction() - PoseEstimatorOptions{}.appearance_rival_margin);
  EXPECT_FALSE(r.has_pose());
  EXPECT_EQ(r.reason, TrackingReason::kAmbiguousPose);
}

// ... and its rivals and twin are aligned too before they are compared with it: unaligned they
// stand on the same few keypoints and look worse than they are. Rig-a view 07, seed 13, warp 78
// at 120 per view (a third of the reference in view): a clustered seed 5 % off aligned to a pose
// 5.3 % off that agreed on 77 % of its patches against its unaligned rivals' 72 %.
TEST(Session, AnAlignedPoseIsComparedWithAlignedRivals) {
  const std::string dir = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/";
  if (!std::filesystem::exists(dir + "calibration.yml")) GTEST_SKIP() << "no rig-a data at " << dir;
  const RigCalibration rig = load_rig(dir + "calibration.yml").rig;
  const RigAWarp warp = rig_a_eval_warp(dir, rig, 13, 7, 78);
  EXPECT_NEAR(warp.in_view, 0.31, 0.01);
  // At the 1.25 % strict limit it was found at: at today's 1.0 % its aligned pose (1.22 % sigma)
  // is refused before its rivals are looked at.
  PoseEstimatorOptions found_at;
  found_at.strict_max_position_sigma_percent = 1.25;
  const std::unique_ptr<Session> s = rig_a_session(dir, rig, 7, found_at);
  const double distance = median_map_depth(*s);
  const FrameResult r = s->track(warp.frame);
  EXPECT_TRUE(r.appearance_aligned) << "no longer the aligned pose this test is about";
  if (r.has_pose()) {
    EXPECT_LT(100.0 * cv::norm(r.cam_from_world->inverse().t) / distance, 5.0);
  } else {
    EXPECT_EQ(r.reason, TrackingReason::kAmbiguousPose);
  }
}

// Step 3d's swap takes a refuted winner's rival only when that rival alone leads it. Rig-a view
// 01 turned by yaw 9.81, pitch -7.56, roll -26.55 deg (warp 80 of seed 14 at 120 per view), half
// the reference in view: the clustered seed's pose, 0.4 deg but 5 % off, is led by its shifted
// rival (the true pose) and, further, by its quarter turn (an alias). Swapped in, the alias led
// its own rivals and was posed 90 deg off.
TEST(Session, ARefutedPoseIsSwappedOnlyForItsSoleLeadingRival) {
  const std::string dir = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/";
  if (!std::filesystem::exists(dir + "calibration.yml")) GTEST_SKIP() << "no rig-a data at " << dir;
  const RigCalibration rig = load_rig(dir + "calibration.yml").rig;
  const RigAWarp warp = rig_a_warp(dir, rig, 1, 9.80949, -7.5561, -26.5532);
  EXPECT_NEAR(warp.in_view, 0.50, 0.01);
  auto track = [&](bool sole) {
    PoseEstimatorOptions pose;
    pose.rival_swap_needs_sole_leader = sole;
    return rig_a_session(dir, rig, 1, pose)->track(warp.frame);
  };
  const FrameResult any = track(false);
  ASSERT_TRUE(any.has_pose()) << to_string(any.reason);
  EXPECT_TRUE(any.rival_swapped);
  EXPECT_GT(rotation_error_deg(*any.cam_from_world, RigidTransform{warp.R, {0, 0, 0}}), 45.0)
      << "no longer the alias this test is about";
  const FrameResult sole = track(true);
  EXPECT_FALSE(sole.has_pose());
  EXPECT_EQ(sole.reason, TrackingReason::kAmbiguousPose);
}

// A rig-a warp of `view` tracked without and with the appearance check (step 3e), and its truth.
struct AppearanceCase {
  RigidTransform truth;
  FrameResult without, with;
};
AppearanceCase track_without_and_with_appearance(const std::string& dir, int view, double yaw_deg, double pitch_deg,
                                                 double roll_deg, const PoseEstimatorOptions& base = {}) {
  const RigCalibration rig = load_rig(dir + "calibration.yml").rig;
  const RigAWarp warp = rig_a_warp(dir, rig, view, yaw_deg, pitch_deg, roll_deg);
  PoseEstimatorOptions blind = base;
  blind.appearance_check = false;
  return {RigidTransform{warp.R, {0, 0, 0}}, rig_a_session(dir, rig, view, blind)->track(warp.frame),
          rig_a_session(dir, rig, view, base)->track(warp.frame)};
}

// Step 3e: the rig-a board's checkerboard maps onto itself under a half turn, so keypoints cannot
// tell a pose from that alias; the faint marks around it can. View 01 turned by yaw 5.86, pitch
// -10.46, roll -120.82 deg (warp 116 of seed 14 at 120 per view, 46 % in view): the clustered
// seed's pose is the half-turn alias, and its best rival, the true pose, only ties it on the
// keypoints (-0.4 sigmas). Its patches agree with the frame on 100 %, the alias's on 88 %: the
// rival is swapped in. The alias's predicted sigma (1.05 %) is over today's strict limit (1.0 %),
// so the case is rebuilt at the 1.25 % it was found at; with the defaults it must not be posed.
TEST(Session, AHalfTurnAliasIsToldFromItsTruePoseByAppearance) {
  const std::string dir = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/";
  if (!std::filesystem::exists(dir + "calibration.yml")) GTEST_SKIP() << "no rig-a data at " << dir;
  PoseEstimatorOptions found_at;
  found_at.strict_max_position_sigma_percent = 1.25;
  const AppearanceCase c = track_without_and_with_appearance(dir, 1, 5.86102, -10.4649, -120.822, found_at);
  ASSERT_TRUE(c.without.has_pose()) << to_string(c.without.reason);
  EXPECT_GT(rotation_error_deg(*c.without.cam_from_world, c.truth), 170.0) << "no longer the alias this test is about";
  ASSERT_TRUE(c.with.has_pose()) << to_string(c.with.reason);
  EXPECT_TRUE(c.with.rival_swapped);
  EXPECT_LT(rotation_error_deg(*c.with.cam_from_world, c.truth), 1.0);
  EXPECT_GT(c.with.appearance.fraction(), c.with.rival_appearance.fraction() + 0.05);
  const AppearanceCase d = track_without_and_with_appearance(dir, 1, 5.86102, -10.4649, -120.822);
  if (d.with.has_pose()) {
    EXPECT_LT(rotation_error_deg(*d.with.cam_from_world, d.truth), 1.0);
  }
}

// Step 3e on step 3c's twin: a small planar patch of right correspondences fits a pose far off.
// View 05 turned by yaw -3.77, pitch -6.29, roll -18.13 deg (warp 31 of seed 44 at 120 per view):
// a ratio-test pose 80 deg off on 35 inliers, 34 of them right, whose twin (the true pose) fits
// them worse but agrees with the frame on 94 % of its patches against the pose's 67 %.
TEST(Session, APoseFarOffIsRefusedWhenItsPlanarTwinLooksRight) {
  const std::string dir = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/";
  if (!std::filesystem::exists(dir + "calibration.yml")) GTEST_SKIP() << "no rig-a data at " << dir;
  const AppearanceCase c = track_without_and_with_appearance(dir, 5, -3.76864, -6.28879, -18.1295);
  ASSERT_TRUE(c.without.has_pose()) << to_string(c.without.reason);
  EXPECT_GT(rotation_error_deg(*c.without.cam_from_world, c.truth), 45.0) << "no longer the pose this test is about";
  EXPECT_FALSE(c.with.has_pose());
  EXPECT_EQ(c.with.reason, TrackingReason::kAmbiguousPose);
  EXPECT_GT(c.with.twin_appearance.fraction(), c.with.appearance.fraction() + 0.05);
}

// The plane extension on the Scanner's scan of the head scene: keypoints just outside the mesh
// get the depth of a local plane of scanned nodes. Measured against the renderer's depth (decoder
// fc3e9bd): 37 extended points, median 0.009 %, max 0.040 % of depth (mesh points: median 0.036 %,
// max 0.30 %). With a gap of 1.5-2 spacings some cross the head's silhouette (22-25 % off).
// With the decoder's creases (one more node on the cheek), the former flatness bound (0.2 % of
// depth) let a curved patch there (0.19 %) put one point 0.53 % off; at 0.15 % it is not used.
TEST(SurfaceMap, PlaneExtensionOfTheScannedHeadSceneIsAccurate) {
  const auto session = tracking_testing::make_scanned_session(world(), {}, tracking_testing::MapSource::kScanner);
  SessionOptions off;
  off.map.extension_gap_spacings = 0;
  const auto plain = tracking_testing::make_scanned_session(world(), off, tracking_testing::MapSource::kScanner);
  EXPECT_EQ(plain->map_stats().extended, 0);
  EXPECT_GE(session->map_stats().extended, 25);
  EXPECT_EQ(session->map().size(), plain->map().size() + static_cast<std::size_t>(session->map_stats().extended));
  const cv::Mat& truth = reference().truth.depth;
  int extended = 0;
  for (std::size_t i = 0; i < session->map().size(); ++i) {
    const cv::KeyPoint& kp = session->map().keypoints[i];
    bool in_plain = false;
    for (const cv::KeyPoint& q : plain->map().keypoints) in_plain = in_plain || (q.pt == kp.pt && q.size == kp.size);
    if (in_plain) continue;
    ++extended;
    double zt = 0;
    ASSERT_TRUE(interpolate_depth(truth, kp.pt, &zt));
    EXPECT_LT(std::abs(session->map().points[i].z - zt), 0.005 * zt) << kp.pt;
  }
  EXPECT_EQ(extended, session->map_stats().extended);
}

TEST(Session, WrongFramesAreInvalidArguments) {
  Session s(world().rig(), {}, truth_scanner());
  s.scan(reference().image, reference().image);
  cv::Mat small;
  cv::resize(reference().image, small, {320, 240});
  EXPECT_THROW(s.track(small), InvalidArgument);
  cv::Mat wide;
  reference().image.convertTo(wide, CV_16UC3, 256);
  EXPECT_THROW(s.track(wide), InvalidArgument);
  EXPECT_THROW(s.track(cv::Mat()), InvalidArgument);
  cv::Mat two(reference().image.size(), CV_8UC2, cv::Scalar::all(100));
  EXPECT_THROW(s.track(two), InvalidArgument);
  EXPECT_THROW(s.scan(small, reference().image), InvalidArgument);
  // Grey and BGRA frames of the right size are fine.
  cv::Mat grey, bgra;
  cv::cvtColor(reference().image, grey, cv::COLOR_BGR2GRAY);
  cv::cvtColor(reference().image, bgra, cv::COLOR_BGR2BGRA);
  EXPECT_TRUE(s.track(grey).has_pose());
  EXPECT_TRUE(s.track(bgra).has_pose());
}

TEST(Session, ScanWithTooFewPointsIsRefusedAndKeepsThePreviousMap) {
  ScanResult tiny = world().ground_truth_scan();
  cv::Mat keep = cv::Mat::zeros(tiny.depth.size(), CV_8U);
  keep(cv::Rect(300, 200, 16, 16)).setTo(1);
  tiny.depth.setTo(0, keep == 0);
  bool use_tiny = false;
  Session s(world().rig(), {}, [&](const cv::Mat&) { return use_tiny ? tiny : world().ground_truth_scan(); });
  s.scan(reference().image, reference().image);
  const std::size_t points = s.map().size();
  use_tiny = true;
  EXPECT_THROW(s.scan(reference().image, reference().image), InvalidArgument);
  EXPECT_EQ(s.map().size(), points);
  ScanResult none;
  none.reason = "no stripes found";
  EXPECT_THROW(s.build_map(none, reference().image), InvalidArgument);
}

TEST(Session, ReferenceFramePosesAtIdentityAndStatesStartInitializing) {
  Session s(world().rig(), {}, truth_scanner());
  s.scan(reference().image, reference().image);
  const FrameResult r = s.track(world().render(world().plan(SequenceKind::kOrbit, 10), SequenceKind::kOrbit, 0).image);
  ASSERT_TRUE(r.has_pose());
  EXPECT_EQ(r.state, TrackingState::kTracking);
  EXPECT_EQ(r.reason, TrackingReason::kNone);
  EXPECT_LT(rotation_error_deg(*r.cam_from_world, {}), 0.2);
  EXPECT_LT(cv::norm(r.cam_from_world->t), 3.0);  // mm, at ~1 m
  EXPECT_GE(r.inliers, 30);
  EXPECT_GT(r.rms_px, 0.0);
  EXPECT_LT(r.rms_px, 1.5);
  EXPECT_GT(r.timings.get("detect"), 0.0);
  EXPECT_GT(r.timings.get("total"), 0.0);

  // A black frame: too dark, no pose, LOST (it tracked before); after reset(): INITIALIZING.
  const cv::Mat black(reference().image.size(), CV_8UC3, cv::Scalar::all(3));
  FrameResult dark = s.track(black);
  EXPECT_FALSE(dark.has_pose());
  EXPECT_EQ(dark.state, TrackingState::kLost);
  EXPECT_EQ(dark.reason, TrackingReason::kTooDark);
  s.reset();
  dark = s.track(black);
  EXPECT_EQ(dark.state, TrackingState::kInitializing);
  EXPECT_EQ(dark.frame_index, 0);
}

TEST(Session, BlurredAndFeaturelessFramesSayWhy) {
  Session s(world().rig(), {}, truth_scanner());
  s.scan(reference().image, reference().image);
  cv::Mat blurred;
  cv::GaussianBlur(reference().image, blurred, cv::Size(), 25);
  const FrameResult b = s.track(blurred);
  EXPECT_FALSE(b.has_pose());
  EXPECT_EQ(b.reason, TrackingReason::kTooBlurred);
  const cv::Mat grey(reference().image.size(), CV_8UC3, cv::Scalar::all(128));
  cv::Mat noisy = grey.clone();
  cv::randn(noisy, cv::Scalar::all(128), cv::Scalar::all(1.5));  // sharp enough, but nothing to detect
  const FrameResult f = s.track(noisy);
  EXPECT_FALSE(f.has_pose());
  EXPECT_TRUE(f.reason == TrackingReason::kTooFewFeatures || f.reason == TrackingReason::kTooBlurred ||
              f.reason == TrackingReason::kTooFewMatches)
      << to_string(f.reason);
}

TEST(Session, AMapFileRelocalisesAnotherSession) {
  Session a(world().rig(), {}, truth_scanner());
  a.scan(reference().image, reference().image);
  const std::string path =
      (std::filesystem::temp_directory_path() / ("gridlight_session_map_" + std::to_string(::getpid()) + ".yml.gz"))
          .string();
  save_surface_map(path, a.map());
  Session b(world().rig());
  b.set_map(load_surface_map(path));
  std::filesystem::remove(path);
  const auto plan = world().plan(SequenceKind::kOrbit, 20);
  const auto frame = world().render(plan, SequenceKind::kOrbit, 3);
  const FrameResult ra = a.track(frame.image), rb = b.track(frame.image);
  ASSERT_TRUE(ra.has_pose());
  ASSERT_TRUE(rb.has_pose());
  EXPECT_LT(rotation_error_deg(*rb.cam_from_world, *frame.truth), 0.3);
  EXPECT_EQ(rb.inliers, ra.inliers);

  // A map of another camera is refused.
  SurfaceMap other = a.map();
  other.camera.fx *= 1.1;
  EXPECT_THROW(b.set_map(other), InvalidArgument);
}

TEST(Session, KltCarriesTheSlowFramesBetweenDetections) {
  SessionOptions o;
  o.tracker.klt.enabled = true;
  o.tracker.klt.detection_interval = 5;
  Session s(world().rig(), o, truth_scanner());
  s.scan(reference().image, reference().image);
  // The first frames of the 300-frame orbit: ~0.3 deg per frame, what KLT is for.
  const auto plan = world().plan(SequenceKind::kOrbit, 300);
  int klt = 0, detections = 0, run = 0, longest_run = 0;
  for (int i = 0; i < 12; ++i) {
    const auto frame = world().render(plan, SequenceKind::kOrbit, i);
    const FrameResult r = s.track(frame.image);
    ASSERT_TRUE(r.has_pose()) << i << ": " << to_string(r.reason);
    EXPECT_LT(rotation_error_deg(*r.cam_from_world, *frame.truth), 0.3) << i;
    if (r.source == PoseSource::kKlt) {
      ++klt;
      EXPECT_EQ(r.keypoints, 0);
      EXPECT_EQ(r.timings.get("detect"), 0.0);
      longest_run = std::max(longest_run, ++run);
    } else {
      ++detections;
      run = 0;
    }
  }
  EXPECT_GE(klt, 7);
  EXPECT_GE(detections, 3);  // frames 0, 5, 10 at least: the interval is honoured
  EXPECT_LE(longest_run, 4);
}

TEST(Session, OptionsAreChecked) {
  EXPECT_THROW(Session(world().rig(), make_pattern({800, 600})), InvalidArgument);  // another projector
  SessionOptions o;
  o.tracker.pose.ratio = 1.5;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
  o = {};
  o.tracker.pose.good_inliers = 3;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
  o = {};
  o.tracker.klt.window_px = 4;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
  o = {};
  o.tracker.klt.max_position_sigma_percent = 0;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
  o = {};
  o.tracker.klt.max_frames_without_detection = o.tracker.klt.detection_interval - 1;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
  o = {};
  o.frame_features.extended = true;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
  o = {};
  o.map.min_points = 2;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
  o = {};
  o.tracker.pose.seed_inliers = o.tracker.pose.min_inliers + 1;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
  o = {};
  o.tracker.pose.min_support_inliers = o.tracker.pose.min_inliers - 1;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
  o = {};
  o.tracker.pose.candidate_k = -1;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
  o = {};
  o.tracker.pose.max_position_sigma_percent = -1;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
  o = {};
  o.tracker.pose.rival_sigmas = -1;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
  o = {};
  o.tracker.pose.rival_k = 0;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
  o = {};
  o.tracker.pose.evidence_radius_px = 0;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
  o = {};
  o.tracker.growth.min_parallax_deg = 0;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
  o = {};
  o.tracker.growth.ratio = 1.5;
  EXPECT_THROW(Session(world().rig(), o), InvalidArgument);
}

// The conditioning check: the same pixel noise pins a pose from a wide spread of points much
// better than from a small patch of them, and a patch too small for the limit is no pose.
TEST(PoseSigma, ShrinksWithTheSpreadOfTheInliers) {
  const CameraIntrinsics& camera = world().rig().camera;
  auto sigma_for = [&](double half_side) {
    std::vector<cv::Point3f> points;
    RefinedPose pose;
    for (int y = -3; y <= 3; ++y) {
      for (int x = -3; x <= 3; ++x) {
        pose.inliers.push_back(static_cast<int>(points.size()));
        points.emplace_back(static_cast<float>(half_side * x / 3), static_cast<float>(half_side * y / 3),
                            static_cast<float>(1000.0 + 0.1 * half_side * ((x + y) % 2)));
      }
    }
    return pose_sigma(pose, points, camera);
  };
  const PoseSigma wide = sigma_for(300), narrow = sigma_for(10);
  EXPECT_GT(narrow.position_percent, 5 * wide.position_percent);
  EXPECT_GT(narrow.rotation_deg, 5 * wide.rotation_deg);
  EXPECT_LT(wide.position_percent, PoseEstimatorOptions{}.max_position_sigma_percent);
  EXPECT_GT(narrow.position_percent, PoseEstimatorOptions{}.max_position_sigma_percent);
  RefinedPose too_few;
  too_few.inliers = {0, 1, 2};
  EXPECT_FALSE(std::isfinite(pose_sigma(too_few, {{0, 0, 1000}, {1, 0, 1000}, {0, 1, 1000}}, camera).rotation_deg));
}

// Through the shake's jerks (up to ~10 px of median flow a frame) only a few bunched points lie
// within KLT's 3 px of the last pose; the KLT pose starts from all the followed points instead.
// Refined from the last pose, frames 40 and 164 of the 300-frame shake were posed 1.6 and 3.0 deg
// (3.4 and 6.4 %) off on the Scanner's map.
TEST(Session, KltPosesThroughTheShakesJerksStayRight) {
  SessionOptions o;
  o.tracker.klt.enabled = true;
  const auto session = tracking_testing::make_scanned_session(world(), o, tracking_testing::MapSource::kScanner);
  const auto plan = world().plan(SequenceKind::kShake, 300);
  int klt = 0;
  for (int first : {34, 158}) {
    session->reset();
    for (int i = first; i < first + 10; ++i) {
      const auto frame = world().render(plan, SequenceKind::kShake, i);
      const FrameResult r = session->track(frame.image);
      if (!r.has_pose() || r.source != PoseSource::kKlt) continue;
      ++klt;
      const RigidTransform& truth = *frame.truth;
      const double position_percent =
          100.0 * cv::norm(r.cam_from_world->inverse().t - truth.inverse().t) / frame.distance;
      EXPECT_LT(rotation_error_deg(*r.cam_from_world, truth), 1.0) << "frame " << i;
      EXPECT_LT(position_percent, 2.0) << "frame " << i;
    }
  }
  EXPECT_GE(klt, 8);
}

// A detector that finds nothing after its first `working_calls` calls: the scheduled detections
// then fail while the frames themselves stay easy to follow.
class DetectorThatGoesBlind : public cv::Feature2D {
 public:
  DetectorThatGoesBlind(cv::Ptr<cv::Feature2D> inner, int working_calls)
      : inner_(std::move(inner)), working_calls_(working_calls) {}
  void detectAndCompute(cv::InputArray image, cv::InputArray mask, std::vector<cv::KeyPoint>& keypoints,
                        cv::OutputArray descriptors, bool use_provided) override {
    if (calls_++ < working_calls_) {
      inner_->detectAndCompute(image, mask, keypoints, descriptors, use_provided);
    } else {
      keypoints.clear();
      descriptors.release();
    }
  }
  cv::String getDefaultName() const override { return inner_->getDefaultName(); }
  int descriptorSize() const override { return inner_->descriptorSize(); }
  int descriptorType() const override { return inner_->descriptorType(); }
  int defaultNorm() const override { return inner_->defaultNorm(); }

 private:
  cv::Ptr<cv::Feature2D> inner_;
  int working_calls_;
  int calls_ = 0;
};

TEST(Tracker, KltCarriesAFailedScheduledDetectionForABoundedRun) {
  const cv::Ptr<cv::Feature2D> surf = Surf::create();
  const SurfaceMap map = build_surface_map(reference().image, world().ground_truth_scan(), world().rig().camera, *surf);
  TrackerOptions o;
  o.klt.enabled = true;
  o.klt.detection_interval = 4;
  o.klt.max_frames_without_detection = 8;
  Tracker t(map, cv::makePtr<DetectorThatGoesBlind>(surf, 1), o);
  const auto plan = world().plan(SequenceKind::kOrbit, 300);
  for (int i = 0; i < 10; ++i) {
    const auto frame = world().render(plan, SequenceKind::kOrbit, i);
    const FrameResult r = t.track(frame.image);
    if (i == 0) {
      ASSERT_TRUE(r.has_pose());
      EXPECT_EQ(r.source, PoseSource::kDetection);
    } else if (i < 8) {
      // Frames 4-7: the detection was due, found nothing, and KLT posed the frame all the same.
      ASSERT_TRUE(r.has_pose()) << i << ": " << to_string(r.reason);
      EXPECT_EQ(r.source, PoseSource::kKlt) << i;
      EXPECT_LT(rotation_error_deg(*r.cam_from_world, *frame.truth), 0.3) << i;
      const bool detection_tried = std::any_of(r.timings.stages.begin(), r.timings.stages.end(),
                                               [](const StageTiming& s) { return s.stage == "detect"; });
      EXPECT_EQ(detection_tried, i >= 4) << i;
    } else {
      // 8 frames after the last detection the track is given up, with the detection's reason.
      EXPECT_FALSE(r.has_pose()) << i;
      EXPECT_EQ(r.reason, TrackingReason::kTooFewFeatures) << i;
    }
  }
}

// A camera sliding sideways off the scanned part of the view: the map covers the left half of the
// reference only, and 300 mm later (~350 px at the backdrop) none of it is in view.
TEST(Tracker, GrownPointsCarryTheTrackPastTheScannedArea) {
  ScanResult half = world().ground_truth_scan();
  half.depth.colRange(half.depth.cols / 2, half.depth.cols).setTo(0.0f);
  const cv::Ptr<cv::Feature2D> surf = Surf::create(SessionOptions::default_frame_features());
  const SurfaceMap map = build_surface_map(reference().image, half, world().rig().camera,
                                           *Surf::create(SessionOptions::default_map_features()));
  SyntheticWorld::Plan plan;
  const int frames = 24;
  for (int i = 0; i < frames; ++i) {
    plan.poses.push_back(RigidTransform{cv::Matx33d::eye(), {-300.0 * i / (frames - 1), 0, 0}});
    plan.occluded.push_back(false);
    plan.blur_px.push_back(0.0);
    plan.blur_dir.push_back({1, 0});
  }
  auto position_percent = [](const RigidTransform& a, const RigidTransform& b, double distance) {
    return 100.0 * cv::norm(a.inverse().t - b.inverse().t) / distance;
  };
  const int probe = 10;  // ~140 mm along: few of the scan's points are left in view
  Tracker plain(map, surf);
  const FrameResult without = plain.track(world().render(plan, SequenceKind::kOrbit, probe).image);

  TrackerOptions o;
  o.growth.enabled = true;
  Tracker grown(map, surf, o);
  int grown_total = 0;
  std::vector<double> depth_error;
  for (int i = 0; i < frames; ++i) {
    const auto frame = world().render(plan, SequenceKind::kOrbit, i);
    const FrameResult r = grown.track(frame.image);
    if (i <= probe) {
      ASSERT_TRUE(r.has_pose()) << i << ": " << to_string(r.reason);
    }
    if (i == probe) {
      EXPECT_GE(r.inliers, 3 * without.inliers);
    }
    // Further on only grown points on the flat backdrop are left: poorly conditioned poses, which
    // must be refused rather than reported off.
    if (r.has_pose()) {
      EXPECT_LT(rotation_error_deg(*r.cam_from_world, *frame.truth), 0.5) << i;
      EXPECT_LT(position_percent(*r.cam_from_world, *frame.truth, frame.distance), 1.0) << i;
    }
    grown_total += r.grown_points;
  }
  EXPECT_GT(grown_total, 50);
  EXPECT_EQ(grown.grown_points(), grown_total);
  // The grown points lie where the surface is (depth against the renderer's, in the reference view).
  const SurfaceMap& working = grown.working_map();
  for (std::size_t k = map.size(); k < working.size(); ++k) {
    double z = 0;
    if (interpolate_depth(reference().truth.depth, working.keypoints[k].pt, &z))
      depth_error.push_back(std::abs(working.points[k].z - z) / z);
  }
  ASSERT_GT(depth_error.size(), 30u);
  std::nth_element(depth_error.begin(), depth_error.begin() + depth_error.size() / 2, depth_error.end());
  EXPECT_LT(depth_error[depth_error.size() / 2], 0.01);
  // The working map saves like any map: a tracker loading it relocalises where only grown points
  // are left, as well as the one that grew them.
  const std::string saved = (std::filesystem::temp_directory_path() / "gridlight-working-map.yml.gz").string();
  save_surface_map(saved, working);
  const SurfaceMap loaded = load_surface_map(saved);
  std::filesystem::remove(saved);
  ASSERT_EQ(loaded.size(), working.size());
  Tracker relocalised(loaded, surf);
  const auto at_probe = world().render(plan, SequenceKind::kOrbit, probe);
  const FrameResult again = relocalised.track(at_probe.image);
  ASSERT_TRUE(again.has_pose()) << to_string(again.reason);
  EXPECT_GE(again.inliers, 3 * without.inliers);
  EXPECT_LT(rotation_error_deg(*again.cam_from_world, *at_probe.truth), 0.5);
  // map() is the scan's; reset() forgets what was grown.
  EXPECT_EQ(grown.map().size(), map.size());
  grown.reset();
  EXPECT_EQ(grown.grown_points(), 0);
  EXPECT_EQ(grown.working_map().size(), map.size());
}

TEST(Tracker, WorksWithAnyFeature2D) {
  // The tracker is written against cv::Feature2D: SIFT (float) and ORB (binary) maps track too.
  for (cv::Ptr<cv::Feature2D> det : {cv::Ptr<cv::Feature2D>(cv::SIFT::create(1500)),
                                     cv::Ptr<cv::Feature2D>(cv::ORB::create(1500))}) {
    const SurfaceMap map = build_surface_map(reference().image, world().ground_truth_scan(), world().rig().camera, *det);
    Tracker t(map, det);
    const auto plan = world().plan(SequenceKind::kOrbit, 20);
    const auto frame = world().render(plan, SequenceKind::kOrbit, 2);
    const FrameResult r = t.track(frame.image);
    ASSERT_TRUE(r.has_pose()) << det->getDefaultName() << ": " << to_string(r.reason);
    EXPECT_LT(rotation_error_deg(*r.cam_from_world, *frame.truth), 0.5) << det->getDefaultName();
  }
  // A map built by one detector cannot be tracked with another.
  auto sift = cv::SIFT::create(1500);
  const SurfaceMap map = build_surface_map(reference().image, world().ground_truth_scan(), world().rig().camera, *sift);
  EXPECT_THROW(Tracker(map, Surf::create()), InvalidArgument);
}

}  // namespace
}  // namespace gridlight

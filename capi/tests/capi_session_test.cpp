// The session entry points of the C ABI on the virtual rig: scan, track, maps, and every error.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <cstring>
#include <fstream>
#include <thread>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "gridlight/gridlight.h"
#include "gridlight/sim/trajectory.hpp"
#include "gridlight/geometry/rigid_transform.hpp"

namespace {

namespace fs = std::filesystem;
using namespace gridlight;

std::string last_error() { return gridlight_last_error_message(); }

gridlight_image_view view_of(const cv::Mat& bgr, double timestamp = 0.0) {
  return {bgr.data, bgr.cols, bgr.rows, static_cast<int32_t>(bgr.step[0]), GRIDLIGHT_PIXEL_BGR8, timestamp};
}

// Frames rendered once for the whole suite through the C ABI's own virtual rig (the slow part).
struct Frames {
  cv::Mat pattern, reference;
  std::vector<cv::Mat> sequence;
  std::vector<RigidTransform> poses;
  std::vector<cv::Mat> still;  // the scan pose again, each with its own sensor noise
};

cv::Mat render(gridlight_virtual_rig* vr, int32_t what, const RigidTransform* pose, uint64_t index) {
  cv::Mat img(480, 640, CV_8UC3);
  gridlight_pose p;
  if (pose) {
    for (int i = 0; i < 9; ++i) p.rotation[i] = pose->R.val[i];
    for (int i = 0; i < 3; ++i) p.translation[i] = pose->t[i];
  }
  EXPECT_EQ(gridlight_virtual_rig_render(vr, what, pose ? &p : nullptr, index, img.data, img.total() * 3,
                                         static_cast<int32_t>(img.step[0])),
            GRIDLIGHT_OK)
      << last_error();
  return img;
}

const Frames& frames() {
  static const Frames f = [] {
    Frames out;
    gridlight_rig* rig = nullptr;
    gridlight_virtual_rig* vr = nullptr;
    EXPECT_EQ(gridlight_rig_create_default(&rig), GRIDLIGHT_OK);
    EXPECT_EQ(gridlight_virtual_rig_create(rig, nullptr, &vr), GRIDLIGHT_OK) << last_error();
    out.pattern = render(vr, GRIDLIGHT_PROJECT_PATTERN, nullptr, 0);
    out.reference = render(vr, GRIDLIGHT_PROJECT_WHITE, nullptr, 1);
    sim::OrbitOptions orbit;
    orbit.frames = 4;
    orbit.yaw_amplitude_rad = 0.05;
    for (const auto& p : sim::orbit_trajectory({0, 0, 1050}, orbit)) {
      out.sequence.push_back(render(vr, GRIDLIGHT_PROJECT_WHITE, &p.cam_from_world, 10 + out.sequence.size()));
      out.poses.push_back(p.cam_from_world);
    }
    const RigidTransform scan_pose;
    for (uint64_t i = 0; i < 5; ++i) out.still.push_back(render(vr, GRIDLIGHT_PROJECT_WHITE, &scan_pose, 100 + i));
    gridlight_virtual_rig_destroy(vr);
    gridlight_rig_destroy(rig);
    return out;
  }();
  return f;
}

class CApiSession : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(gridlight_rig_create_default(&rig_), GRIDLIGHT_OK);
    ASSERT_EQ(gridlight_session_create(rig_, nullptr, &session_), GRIDLIGHT_OK) << last_error();
  }
  void TearDown() override {
    gridlight_session_destroy(session_);
    gridlight_rig_destroy(rig_);
  }
  gridlight_rig* rig_ = nullptr;
  gridlight_session* session_ = nullptr;
};

TEST_F(CApiSession, TrackBeforeScanIsAnInvalidState) {
  gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
  const gridlight_image_view v = view_of(frames().reference);
  EXPECT_EQ(gridlight_session_track(session_, &v, &r), GRIDLIGHT_ERROR_INVALID_STATE);
  EXPECT_FALSE(last_error().empty());
}

TEST_F(CApiSession, ScansTracksAndExports) {
  const gridlight_image_view p = view_of(frames().pattern), ref = view_of(frames().reference);
  gridlight_scan* scan = nullptr;
  ASSERT_EQ(gridlight_session_scan(session_, &p, &ref, nullptr, &scan), GRIDLIGHT_OK) << last_error();
  gridlight_scan_info info = GRIDLIGHT_SCAN_INFO_INIT;
  ASSERT_EQ(gridlight_scan_get_info(scan, &info), GRIDLIGHT_OK);
  EXPECT_GT(info.decoded, 100);
  EXPECT_GT(info.triangulated, 100);
  EXPECT_GT(info.map_points, 30);
  const fs::path ply = fs::temp_directory_path() / "gridlight-capi-scan.ply";
  EXPECT_EQ(gridlight_scan_export_ply(scan, ply.c_str(), GRIDLIGHT_PLY_MESH), GRIDLIGHT_OK) << last_error();
  EXPECT_GT(fs::file_size(ply), 1000u);
  EXPECT_EQ(gridlight_scan_export_ply(scan, ply.c_str(), 7), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  fs::remove(ply);
  gridlight_scan_destroy(scan);

  int posed = 0;
  for (size_t i = 0; i < frames().sequence.size(); ++i) {
    const gridlight_image_view v = view_of(frames().sequence[i], 0.1 * i);
    gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
    ASSERT_EQ(gridlight_session_track(session_, &v, &r), GRIDLIGHT_OK) << last_error();
    EXPECT_DOUBLE_EQ(r.timestamp, 0.1 * i);
    EXPECT_EQ(r.map_points, info.map_points);  // no map growth by default
    EXPECT_EQ(r.grown_points, 0);
    if (!r.has_pose) {
      EXPECT_EQ(r.pose_source, GRIDLIGHT_POSE_SOURCE_NONE);
      continue;
    }
    ++posed;
    EXPECT_NE(r.pose_source, GRIDLIGHT_POSE_SOURCE_NONE) << "frame " << i;
    EXPECT_GE(r.seed, GRIDLIGHT_SEED_RATIO_TEST);
    EXPECT_LE(r.seed, GRIDLIGHT_SEED_CLUSTER);
    EXPECT_GT(r.rotation_sigma_deg, 0.0) << "frame " << i;
    EXPECT_GT(r.position_sigma_percent, 0.0) << "frame " << i;
    cv::Matx33d R;
    for (int k = 0; k < 9; ++k) R.val[k] = r.cam_from_world.rotation[k];
    EXPECT_LT(rotation_angle_between(R, frames().poses[i].R) * 180 / CV_PI, 1.0) << "frame " << i;
  }
  EXPECT_GE(posed, 3);
}

TEST_F(CApiSession, BadFramesAndStructsAreRefused) {
  const gridlight_image_view p = view_of(frames().pattern), ref = view_of(frames().reference);
  ASSERT_EQ(gridlight_session_scan(session_, &p, &ref, nullptr, nullptr), GRIDLIGHT_OK) << last_error();
  gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
  cv::Mat small(240, 320, CV_8UC3, cv::Scalar::all(0));
  const gridlight_image_view wrong_size = view_of(small);
  EXPECT_EQ(gridlight_session_track(session_, &wrong_size, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_image_view short_stride = view_of(frames().reference);
  short_stride.stride_bytes = 10;
  EXPECT_EQ(gridlight_session_track(session_, &short_stride, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("stride_bytes"), std::string::npos) << last_error();
  gridlight_image_view bad_format = view_of(frames().reference);
  bad_format.pixel_format = 99;
  EXPECT_EQ(gridlight_session_track(session_, &bad_format, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_image_view null_data = view_of(frames().reference);
  null_data.data = nullptr;
  EXPECT_EQ(gridlight_session_track(session_, &null_data, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_image_view giant = view_of(frames().reference);
  giant.width = 100000;
  EXPECT_EQ(gridlight_session_track(session_, &giant, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_image_view nan_time = view_of(frames().reference, std::nan(""));
  EXPECT_EQ(gridlight_session_track(session_, &nan_time, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_session_track(session_, nullptr, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  const gridlight_image_view ok = view_of(frames().reference);
  EXPECT_EQ(gridlight_session_track(nullptr, &ok, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_session_track(session_, &ok, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_frame_result tiny{};
  tiny.struct_size = 4;
  EXPECT_EQ(gridlight_session_track(session_, &ok, &tiny), GRIDLIGHT_ERROR_STRUCT_SIZE);
  // A 0.1-0.3 caller's struct ends before pose_source: it is filled up to there, nothing beyond.
  {
    gridlight_frame_result old;
    std::memset(&old, 0xAB, sizeof(old));
    old.struct_size = static_cast<uint32_t>(offsetof(gridlight_frame_result, pose_source));
    ASSERT_EQ(gridlight_session_track(session_, &ok, &old), GRIDLIGHT_OK) << last_error();
    EXPECT_EQ(old.struct_size, offsetof(gridlight_frame_result, pose_source));
    EXPECT_EQ(old.has_pose, 1);
    const auto* tail = reinterpret_cast<const unsigned char*>(&old) + offsetof(gridlight_frame_result, pose_source);
    for (size_t k = 0; k < sizeof(old) - offsetof(gridlight_frame_result, pose_source); ++k) {
      ASSERT_EQ(tail[k], 0xAB) << "byte " << k << " past a 0.3 struct was written";
    }
  }
  // A grey frame of the right size is fine: tracked (or not) with a state and a reason.
  cv::Mat grey;
  cv::cvtColor(frames().reference, grey, cv::COLOR_BGR2GRAY);
  const gridlight_image_view g = {grey.data, grey.cols, grey.rows, static_cast<int32_t>(grey.step[0]), GRIDLIGHT_PIXEL_GRAY8, 0};
  EXPECT_EQ(gridlight_session_track(session_, &g, &r), GRIDLIGHT_OK) << last_error();
  EXPECT_STRNE(gridlight_tracking_state_string(r.state), "unknown state");
  EXPECT_STRNE(gridlight_tracking_reason_string(r.reason), "unknown reason");
}

// The error cases that need a scan: bad output structs and paths for the scan handle, bad frames
// once tracking runs, and failed rescans that must leave the map in place.
TEST_F(CApiSession, ErrorsAfterAScanLeaveTheMapInPlace) {
  const gridlight_image_view p = view_of(frames().pattern), ref = view_of(frames().reference);
  gridlight_scan* scan = nullptr;
  ASSERT_EQ(gridlight_session_scan(session_, &p, &ref, nullptr, &scan), GRIDLIGHT_OK) << last_error();
  gridlight_scan_info info = GRIDLIGHT_SCAN_INFO_INIT;
  EXPECT_EQ(gridlight_scan_get_info(scan, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  info.struct_size = 4;
  EXPECT_EQ(gridlight_scan_get_info(scan, &info), GRIDLIGHT_ERROR_STRUCT_SIZE);
  info.struct_size = 1u << 20;
  EXPECT_EQ(gridlight_scan_get_info(scan, &info), GRIDLIGHT_ERROR_STRUCT_SIZE);
  EXPECT_EQ(gridlight_scan_export_ply(scan, nullptr, GRIDLIGHT_PLY_MESH), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_scan_export_ply(scan, "/nonexistent-folder/scan.ply", GRIDLIGHT_PLY_POINTS), GRIDLIGHT_ERROR_FILE);
  EXPECT_EQ(gridlight_scan_export_ply(scan, "/tmp/x.ply", 0), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_scan_destroy(scan);
  EXPECT_EQ(gridlight_session_save_map(session_, "/nonexistent-folder/x.map.yml"), GRIDLIGHT_ERROR_FILE);

  // Rescans that fail: frames of the wrong size, and black frames (nothing decoded).
  const cv::Mat small(240, 320, CV_8UC3, cv::Scalar::all(0));
  const gridlight_image_view sv = view_of(small);
  scan = reinterpret_cast<gridlight_scan*>(0x1);
  EXPECT_EQ(gridlight_session_scan(session_, &sv, &sv, nullptr, &scan), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(scan, nullptr);
  const cv::Mat black(480, 640, CV_8UC3, cv::Scalar::all(0));
  const gridlight_image_view bv = view_of(black);
  EXPECT_NE(gridlight_session_scan(session_, &bv, &bv, nullptr, nullptr), GRIDLIGHT_OK);
  EXPECT_FALSE(last_error().empty());
  EXPECT_EQ(gridlight_session_scan(session_, &p, &sv, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
  ASSERT_EQ(gridlight_session_track(session_, &ref, &r), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(r.has_pose, 1);  // the first map is still there

  // Frames: zero, negative and odd sizes, short strides per format, non-finite time stamps.
  gridlight_image_view v = ref;
  v.width = 0;
  EXPECT_EQ(gridlight_session_track(session_, &v, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  v = ref;
  v.height = -480;
  EXPECT_EQ(gridlight_session_track(session_, &v, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  v = ref;
  v.stride_bytes = -v.stride_bytes;
  EXPECT_EQ(gridlight_session_track(session_, &v, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  v = ref;
  v.pixel_format = GRIDLIGHT_PIXEL_RGBA8;  // 4 bytes a pixel: the BGR stride is too short
  EXPECT_EQ(gridlight_session_track(session_, &v, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("stride_bytes"), std::string::npos) << last_error();
  v = ref;
  v.pixel_format = GRIDLIGHT_PIXEL_YUYV;
  v.width = 639;
  EXPECT_EQ(gridlight_session_track(session_, &v, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  v = ref;
  v.timestamp = -INFINITY;
  EXPECT_EQ(gridlight_session_track(session_, &v, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  // A valid YUYV frame of the camera's size is tracked (or not) without an error.
  std::vector<uint8_t> yuyv(640 * 480 * 2, 128);
  const gridlight_image_view yv = {yuyv.data(), 640, 480, 640 * 2, GRIDLIGHT_PIXEL_YUYV, 0.5};
  EXPECT_EQ(gridlight_session_track(session_, &yv, &r), GRIDLIGHT_OK) << last_error();
  EXPECT_DOUBLE_EQ(r.timestamp, 0.5);
  EXPECT_EQ(gridlight_session_reset(session_), GRIDLIGHT_OK);
}

TEST_F(CApiSession, CancelledScanLeavesTheSessionAsItWas) {
  const gridlight_image_view p = view_of(frames().pattern), ref = view_of(frames().reference);
  gridlight_scan_options o = GRIDLIGHT_SCAN_OPTIONS_INIT;
  o.progress = [](float fraction, const char*, void*) -> int32_t { return fraction >= 0.5f ? 1 : 0; };
  gridlight_scan* scan = reinterpret_cast<gridlight_scan*>(0x1);
  EXPECT_EQ(gridlight_session_scan(session_, &p, &ref, &o, &scan), GRIDLIGHT_ERROR_CANCELLED);
  EXPECT_EQ(scan, nullptr);
  gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
  EXPECT_EQ(gridlight_session_track(session_, &ref, &r), GRIDLIGHT_ERROR_INVALID_STATE);  // still no map
}

TEST_F(CApiSession, MapsSaveAndLoadAndCorruptFilesAreFileErrors) {
  const gridlight_image_view p = view_of(frames().pattern), ref = view_of(frames().reference);
  EXPECT_EQ(gridlight_session_save_map(session_, "/tmp/x.map"), GRIDLIGHT_ERROR_INVALID_STATE);
  ASSERT_EQ(gridlight_session_scan(session_, &p, &ref, nullptr, nullptr), GRIDLIGHT_OK) << last_error();
  const fs::path map = fs::temp_directory_path() / "gridlight-capi.map.yml.gz";
  ASSERT_EQ(gridlight_session_save_map(session_, map.c_str()), GRIDLIGHT_OK) << last_error();
  gridlight_session* other = nullptr;
  ASSERT_EQ(gridlight_session_create(rig_, nullptr, &other), GRIDLIGHT_OK);
  ASSERT_EQ(gridlight_session_load_map(other, map.c_str()), GRIDLIGHT_OK) << last_error();
  gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
  EXPECT_EQ(gridlight_session_track(other, &ref, &r), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(r.has_pose, 1);
  const fs::path corrupt = fs::temp_directory_path() / "gridlight-capi-corrupt.yml";
  { std::ofstream(corrupt) << "%YAML:1.0\n---\nfoo: [1, 2\n"; }
  EXPECT_EQ(gridlight_session_load_map(other, corrupt.c_str()), GRIDLIGHT_ERROR_FILE);
  EXPECT_EQ(gridlight_session_load_map(other, "/nonexistent.map"), GRIDLIGHT_ERROR_FILE);
  gridlight_session_destroy(other);
  fs::remove(map);
  fs::remove(corrupt);
}

// The working map (the scan's points and those grown from keyframes) saves like the scan's map and
// loads into another session, which then matches against all of it.
TEST_F(CApiSession, TheWorkingMapSavesWithItsGrownPoints) {
  const gridlight_image_view p = view_of(frames().pattern), ref = view_of(frames().reference);
  gridlight_session_options o = GRIDLIGHT_SESSION_OPTIONS_INIT;
  o.grow_map = 1;
  gridlight_session* grower = nullptr;
  ASSERT_EQ(gridlight_session_create(rig_, &o, &grower), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(gridlight_session_save_working_map(grower, "/tmp/x.map"), GRIDLIGHT_ERROR_INVALID_STATE);
  ASSERT_EQ(gridlight_session_scan(grower, &p, &ref, nullptr, nullptr), GRIDLIGHT_OK) << last_error();
  int working = 0, grown = 0;
  for (const cv::Mat& f : frames().sequence) {
    const gridlight_image_view v = view_of(f);
    gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
    ASSERT_EQ(gridlight_session_track(grower, &v, &r), GRIDLIGHT_OK) << last_error();
    grown += r.grown_points;
    working = r.map_points;
  }
  ASSERT_GT(grown, 0);  // the sequence moves enough to make keyframes
  const fs::path path = fs::temp_directory_path() / "gridlight-capi-working.map.yml.gz";
  ASSERT_EQ(gridlight_session_save_working_map(grower, path.c_str()), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(gridlight_session_save_working_map(nullptr, path.c_str()), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_session_save_working_map(grower, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_session_save_working_map(grower, "/nonexistent-folder/x.map.yml"), GRIDLIGHT_ERROR_FILE);
  gridlight_session* other = nullptr;
  ASSERT_EQ(gridlight_session_create(rig_, nullptr, &other), GRIDLIGHT_OK);
  ASSERT_EQ(gridlight_session_load_map(other, path.c_str()), GRIDLIGHT_OK) << last_error();
  gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
  ASSERT_EQ(gridlight_session_track(other, &ref, &r), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(r.map_points, working);  // every point the grower matched against, grown ones too
  EXPECT_EQ(r.grown_points, 0);
  std::printf("working map: %d points, %d of them grown\n", working, grown);
  gridlight_session_destroy(other);
  gridlight_session_destroy(grower);
  fs::remove(path);
}

// Sessions share nothing: four sessions on four threads give what one session gives alone.
TEST(CApiSessionThreads, FourSessionsOnFourThreadsMatchASingleSession) {
  const gridlight_image_view p = view_of(frames().pattern), ref = view_of(frames().reference);
  gridlight_rig* rig = nullptr;
  ASSERT_EQ(gridlight_rig_create_default(&rig), GRIDLIGHT_OK);
  auto run = [&](std::vector<gridlight_frame_result>& results) {
    gridlight_session* s = nullptr;
    if (gridlight_session_create(rig, nullptr, &s) != GRIDLIGHT_OK) return;
    if (gridlight_session_scan(s, &p, &ref, nullptr, nullptr) == GRIDLIGHT_OK) {
      for (const cv::Mat& f : frames().sequence) {
        const gridlight_image_view v = view_of(f);
        gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
        gridlight_session_track(s, &v, &r);
        r.milliseconds = 0;  // the only field allowed to differ
        results.push_back(r);
      }
    }
    gridlight_session_destroy(s);
  };
  std::vector<gridlight_frame_result> alone;
  run(alone);
  ASSERT_EQ(alone.size(), frames().sequence.size());
  std::vector<std::vector<gridlight_frame_result>> parallel(4);
  std::vector<std::thread> threads;
  for (auto& results : parallel) threads.emplace_back(run, std::ref(results));
  for (auto& t : threads) t.join();
  for (const auto& results : parallel) {
    ASSERT_EQ(results.size(), alone.size());
    for (size_t i = 0; i < alone.size(); ++i) {
      EXPECT_EQ(std::memcmp(&results[i], &alone[i], sizeof(gridlight_frame_result)), 0) << "frame " << i;
    }
  }
  gridlight_rig_destroy(rig);
}

// Tracks the still frames with a session made with `options`; the poses as matrices.
std::vector<cv::Matx44d> still_poses(const gridlight_session_options& options) {
  gridlight_rig* rig = nullptr;
  gridlight_session* session = nullptr;
  EXPECT_EQ(gridlight_rig_create_default(&rig), GRIDLIGHT_OK);
  EXPECT_EQ(gridlight_session_create(rig, &options, &session), GRIDLIGHT_OK) << last_error();
  const gridlight_image_view p = view_of(frames().pattern), ref = view_of(frames().reference);
  EXPECT_EQ(gridlight_session_scan(session, &p, &ref, nullptr, nullptr), GRIDLIGHT_OK) << last_error();
  std::vector<cv::Matx44d> out;
  for (const cv::Mat& f : frames().still) {
    const gridlight_image_view v = view_of(f);
    gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
    EXPECT_EQ(gridlight_session_track(session, &v, &r), GRIDLIGHT_OK) << last_error();
    if (!r.has_pose) continue;
    cv::Matx44d m = cv::Matx44d::eye();
    for (int k = 0; k < 9; ++k) m(k / 3, k % 3) = r.cam_from_world.rotation[k];
    for (int k = 0; k < 3; ++k) m(k, 3) = r.cam_from_world.translation[k];
    out.push_back(m);
  }
  gridlight_session_destroy(session);
  gridlight_rig_destroy(rig);
  return out;
}

TEST(CApiSessionSmoothing, SmoothPoseChangesTheJitterNotTheAnswer) {
  gridlight_session_options o = GRIDLIGHT_SESSION_OPTIONS_INIT;
  o.use_klt = 0;  // detection poses are the ones smoothed
  const std::vector<cv::Matx44d> raw = still_poses(o);
  o.smooth_pose = 1;
  const std::vector<cv::Matx44d> smoothed = still_poses(o);
  ASSERT_EQ(raw.size(), frames().still.size());
  ASSERT_EQ(smoothed.size(), raw.size());
  // The first pose passes through; later ones are pulled toward the filter's prediction.
  EXPECT_EQ(cv::norm(raw[0] - smoothed[0], cv::NORM_INF), 0.0);
  double moved = 0.0;
  for (size_t i = 0; i < raw.size(); ++i) {
    moved = std::max(moved, cv::norm(raw[i] - smoothed[i], cv::NORM_INF));
    cv::Matx33d R;
    for (int k = 0; k < 9; ++k) R.val[k] = smoothed[i](k / 3, k % 3);
    EXPECT_LT(rotation_angle_between(R, cv::Matx33d::eye()) * 180 / CV_PI, 0.5) << "frame " << i;
  }
  EXPECT_GT(moved, 1e-9);
}

TEST(CApiSessionCreate, OptionsAreValidated) {
  gridlight_rig* rig = nullptr;
  ASSERT_EQ(gridlight_rig_create_default(&rig), GRIDLIGHT_OK);
  gridlight_session* s = nullptr;
  gridlight_session_options o = GRIDLIGHT_SESSION_OPTIONS_INIT;
  o.ratio_test = 1.5f;
  EXPECT_EQ(gridlight_session_create(rig, &o, &s), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_SESSION_OPTIONS_INIT;
  o.use_klt = 5;
  EXPECT_EQ(gridlight_session_create(rig, &o, &s), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_SESSION_OPTIONS_INIT;
  o.smooth_pose = 2;
  EXPECT_EQ(gridlight_session_create(rig, &o, &s), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("smooth_pose"), std::string::npos) << last_error();
  o = GRIDLIGHT_SESSION_OPTIONS_INIT;
  o.grow_map = -2;
  EXPECT_EQ(gridlight_session_create(rig, &o, &s), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("grow_map"), std::string::npos) << last_error();
  o = GRIDLIGHT_SESSION_OPTIONS_INIT;
  o.grow_map = 1;
  ASSERT_EQ(gridlight_session_create(rig, &o, &s), GRIDLIGHT_OK) << last_error();
  gridlight_session_destroy(s);
  s = nullptr;
  // Older structs (0.1.0 ends before smooth_pose, 0.2.0 before grow_map) are accepted and the
  // fields they lack get their defaults: what lies beyond them is never read.
  for (const size_t old_size : {offsetof(gridlight_session_options, smooth_pose), offsetof(gridlight_session_options, grow_map)}) {
    o = GRIDLIGHT_SESSION_OPTIONS_INIT;
    o.struct_size = static_cast<uint32_t>(old_size);
    if (old_size <= offsetof(gridlight_session_options, smooth_pose)) o.smooth_pose = 7;
    o.grow_map = 7;
    ASSERT_EQ(gridlight_session_create(rig, &o, &s), GRIDLIGHT_OK) << old_size << ": " << last_error();
    gridlight_session_destroy(s);
    s = nullptr;
  }
  o = GRIDLIGHT_SESSION_OPTIONS_INIT;
  o.canvas_width = 10;
  EXPECT_EQ(gridlight_session_create(rig, &o, &s), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_session_create(nullptr, nullptr, &s), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_session_create(rig, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(s, nullptr);
  gridlight_session_destroy(nullptr);
  gridlight_scan_destroy(nullptr);
  gridlight_rig_destroy(rig);
}

}  // namespace

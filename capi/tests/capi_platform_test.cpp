// Frame sources and recordings through the C ABI: every entry point, its outcomes and its errors.

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "gridlight/gridlight.h"

namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("gridlight_capi_platform_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

std::string last_error() { return gridlight_last_error_message(); }

// Three 64x48 frames, each a different grey level, named so that byte order is frame order.
fs::path make_image_folder(const std::string& name) {
  const fs::path dir = scratch(name);
  fs::create_directories(dir);
  for (int i = 0; i < 3; ++i) {
    cv::Mat m(48, 64, CV_8UC3, cv::Scalar(10 + 50 * i, 20, 30));
    cv::imwrite((dir / ("frame_" + std::to_string(i) + ".png")).string(), m);
  }
  return dir;
}

cv::Mat view_to_mat(const gridlight_image_view& v) {
  return cv::Mat(v.height, v.width, CV_8UC3, const_cast<void*>(v.data), static_cast<size_t>(v.stride_bytes)).clone();
}

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

// A small, fast virtual-rig source: 2 scan frames and `frames` orbit frames, one sample per pixel.
gridlight_source* open_virtual(const gridlight_rig* rig, int frames, int32_t pacing = GRIDLIGHT_PACING_AS_FAST_AS_POSSIBLE,
                               double fps = 0.0) {
  gridlight_virtual_rig_options vr = GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT;
  vr.supersampling = 1;
  gridlight_virtual_rig_source_options o = GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT;
  o.virtual_rig = &vr;
  o.frames = frames;
  o.pacing = pacing;
  o.fps = fps;
  gridlight_source* source = nullptr;
  EXPECT_EQ(gridlight_source_open_virtual_rig(rig, &o, &source), GRIDLIGHT_OK) << last_error();
  return source;
}

class CApiPlatform : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_EQ(gridlight_rig_create_default(&rig_), GRIDLIGHT_OK) << last_error(); }
  void TearDown() override { gridlight_rig_destroy(rig_); }
  gridlight_rig* rig_ = nullptr;
};

}  // namespace

TEST(CApiPlatformStatus, NewStatusCodesHaveFixedValuesAndNames) {
  EXPECT_EQ(GRIDLIGHT_ERROR_TIMEOUT, 10);
  EXPECT_EQ(GRIDLIGHT_ERROR_END_OF_STREAM, 11);
  EXPECT_EQ(GRIDLIGHT_ERROR_DEVICE_LOST, 12);
  EXPECT_STREQ(gridlight_status_string(GRIDLIGHT_ERROR_TIMEOUT), "timeout");
  EXPECT_STREQ(gridlight_status_string(GRIDLIGHT_ERROR_END_OF_STREAM), "end of stream");
  EXPECT_STREQ(gridlight_status_string(GRIDLIGHT_ERROR_DEVICE_LOST), "device lost");
}

TEST(CApiPlatformStatus, DestroyNullIsANoOp) {
  gridlight_source_destroy(nullptr);
  gridlight_recorder_destroy(nullptr);
}

TEST(CApiCamera, MissingDeviceIsAFileErrorWithAHint) {
  gridlight_camera_options o = GRIDLIGHT_CAMERA_OPTIONS_INIT;
  o.device = "/dev/video-gridlight-test-missing";
  gridlight_source* source = reinterpret_cast<gridlight_source*>(0x1);
  EXPECT_EQ(gridlight_source_open_camera(&o, &source), GRIDLIGHT_ERROR_FILE);
  EXPECT_EQ(source, nullptr);
  EXPECT_NE(last_error().find("/dev/video-gridlight-test-missing"), std::string::npos) << last_error();
  EXPECT_NE(last_error().find("gridlight_source_open_camera"), std::string::npos) << last_error();
}

TEST(CApiCamera, NonCameraNodeIsRefused) {
  gridlight_camera_options o = GRIDLIGHT_CAMERA_OPTIONS_INIT;
  o.device = "/dev/null";
  gridlight_source* source = nullptr;
  EXPECT_EQ(gridlight_source_open_camera(&o, &source), GRIDLIGHT_ERROR_FILE);
  EXPECT_EQ(source, nullptr);
  EXPECT_NE(last_error().find("not a V4L2 device"), std::string::npos) << last_error();
}

TEST(CApiCamera, BadArgumentsAreRefusedBeforeTouchingTheDevice) {
  gridlight_source* source = nullptr;
  EXPECT_EQ(gridlight_source_open_camera(nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_camera_options o = GRIDLIGHT_CAMERA_OPTIONS_INIT;
  o.device = "/dev/null";
  o.width = 640;  // height missing
  EXPECT_EQ(gridlight_source_open_camera(&o, &source), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("width and height"), std::string::npos) << last_error();
  o = GRIDLIGHT_CAMERA_OPTIONS_INIT;
  o.pixel_format = 9;
  EXPECT_EQ(gridlight_source_open_camera(&o, &source), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_CAMERA_OPTIONS_INIT;
  o.fps = NAN;
  EXPECT_EQ(gridlight_source_open_camera(&o, &source), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_CAMERA_OPTIONS_INIT;
  o.exposure_ms = -3;
  EXPECT_EQ(gridlight_source_open_camera(&o, &source), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_CAMERA_OPTIONS_INIT;
  o.gain = -5;
  EXPECT_EQ(gridlight_source_open_camera(&o, &source), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_CAMERA_OPTIONS_INIT;
  o.buffer_count = 1;
  EXPECT_EQ(gridlight_source_open_camera(&o, &source), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_CAMERA_OPTIONS_INIT;
  o.struct_size = 8;
  EXPECT_EQ(gridlight_source_open_camera(&o, &source), GRIDLIGHT_ERROR_STRUCT_SIZE);
  EXPECT_EQ(source, nullptr);
}

TEST(CApiCamera, NewerStructWithUnknownTailIsRefused) {
  struct Newer {
    gridlight_camera_options base;
    int64_t future;
  } n;
  std::memset(&n, 0, sizeof(n));
  n.base = GRIDLIGHT_CAMERA_OPTIONS_INIT;
  n.base.struct_size = sizeof(n);
  n.base.device = "/dev/null";
  n.future = 7;
  gridlight_source* source = nullptr;
  EXPECT_EQ(gridlight_source_open_camera(&n.base, &source), GRIDLIGHT_ERROR_STRUCT_SIZE);
  n.future = 0;  // a zero tail is accepted: the call goes on to the device
  EXPECT_EQ(gridlight_source_open_camera(&n.base, &source), GRIDLIGHT_ERROR_FILE) << last_error();
}

TEST(CApiFileSource, ImageFolderDeliversEveryFrameThenEndOfStream) {
  const fs::path dir = make_image_folder("folder");
  gridlight_source* source = nullptr;
  ASSERT_EQ(gridlight_source_open_file(dir.c_str(), nullptr, &source), GRIDLIGHT_OK) << last_error();
  gridlight_source_info info = GRIDLIGHT_SOURCE_INFO_INIT;
  ASSERT_EQ(gridlight_source_get_info(source, &info), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(info.kind, GRIDLIGHT_SOURCE_IMAGE_FOLDER);
  EXPECT_EQ(info.width, 64);
  EXPECT_EQ(info.height, 48);
  EXPECT_EQ(info.pixel_format, GRIDLIGHT_PIXEL_BGR8);
  EXPECT_EQ(info.frame_count, 3);
  EXPECT_DOUBLE_EQ(info.fps, 30.0);
  ASSERT_NE(info.description, nullptr);
  EXPECT_GT(std::strlen(info.description), 0u);
  for (int i = 0; i < 3; ++i) {
    gridlight_image_view v;
    gridlight_frame_info fi = GRIDLIGHT_FRAME_INFO_INIT;
    ASSERT_EQ(gridlight_source_read(source, 100, &v, &fi), GRIDLIGHT_OK) << last_error();
    EXPECT_EQ(v.pixel_format, GRIDLIGHT_PIXEL_BGR8);
    EXPECT_EQ(v.width, 64);
    EXPECT_GE(v.stride_bytes, 64 * 3);
    EXPECT_EQ(static_cast<const uint8_t*>(v.data)[0], 10 + 50 * i);
    EXPECT_EQ(fi.sequence, static_cast<uint64_t>(i));
    EXPECT_DOUBLE_EQ(fi.timestamp, i / 30.0);
    EXPECT_DOUBLE_EQ(v.timestamp, fi.timestamp);
    EXPECT_EQ(fi.has_pose, 0);
  }
  gridlight_image_view v;
  EXPECT_EQ(gridlight_source_read(source, 100, &v, nullptr), GRIDLIGHT_ERROR_END_OF_STREAM);
  EXPECT_EQ(v.data, nullptr);
  EXPECT_EQ(gridlight_source_read(source, 100, &v, nullptr), GRIDLIGHT_ERROR_END_OF_STREAM);
  // Reopen starts over.
  ASSERT_EQ(gridlight_source_reopen(source), GRIDLIGHT_OK) << last_error();
  ASSERT_EQ(gridlight_source_read(source, 100, &v, nullptr), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(static_cast<const uint8_t*>(v.data)[0], 10);
  gridlight_source_destroy(source);
  fs::remove_all(dir);
}

TEST(CApiFileSource, VideoFileDeliversEveryFrameAtItsRate) {
  const fs::path dir = scratch("video");
  fs::create_directories(dir);
  const std::string path = (dir / "clip.avi").string();
  {
    cv::VideoWriter writer(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 12.5, cv::Size(64, 48));
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < 4; ++i) writer.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(40 + 50 * i)));
  }
  gridlight_source* source = nullptr;
  ASSERT_EQ(gridlight_source_open_file(path.c_str(), nullptr, &source), GRIDLIGHT_OK) << last_error();
  gridlight_source_info info = GRIDLIGHT_SOURCE_INFO_INIT;
  ASSERT_EQ(gridlight_source_get_info(source, &info), GRIDLIGHT_OK);
  EXPECT_EQ(info.kind, GRIDLIGHT_SOURCE_VIDEO_FILE);
  EXPECT_NEAR(info.fps, 12.5, 1e-6);
  for (int i = 0; i < 4; ++i) {
    gridlight_image_view v;
    gridlight_frame_info fi = GRIDLIGHT_FRAME_INFO_INIT;
    ASSERT_EQ(gridlight_source_read(source, 100, &v, &fi), GRIDLIGHT_OK) << last_error();
    EXPECT_EQ(v.width, 64);
    EXPECT_NEAR(static_cast<const uint8_t*>(v.data)[0], 40 + 50 * i, 6);  // JPEG
    EXPECT_NEAR(fi.timestamp, i / 12.5, 1e-9);
  }
  gridlight_image_view v;
  EXPECT_EQ(gridlight_source_read(source, 100, &v, nullptr), GRIDLIGHT_ERROR_END_OF_STREAM);
  gridlight_source_destroy(source);
  fs::remove_all(dir);
}

TEST(CApiFileSource, FolderRateAndExplicitKind) {
  const fs::path dir = make_image_folder("folder_rate");
  gridlight_file_source_options o = GRIDLIGHT_FILE_SOURCE_OPTIONS_INIT;
  o.kind = GRIDLIGHT_SOURCE_IMAGE_FOLDER;
  o.fps = 10.0;
  gridlight_source* source = nullptr;
  ASSERT_EQ(gridlight_source_open_file(dir.c_str(), &o, &source), GRIDLIGHT_OK) << last_error();
  gridlight_image_view v;
  gridlight_frame_info fi = GRIDLIGHT_FRAME_INFO_INIT;
  ASSERT_EQ(gridlight_source_read(source, 0, &v, &fi), GRIDLIGHT_OK);
  ASSERT_EQ(gridlight_source_read(source, 0, &v, &fi), GRIDLIGHT_OK);
  EXPECT_DOUBLE_EQ(fi.timestamp, 0.1);
  gridlight_source_destroy(source);
  fs::remove_all(dir);
}

TEST(CApiFileSource, ErrorsNameWhatIsWrong) {
  gridlight_source* source = reinterpret_cast<gridlight_source*>(0x1);
  EXPECT_EQ(gridlight_source_open_file("/nonexistent/gridlight/folder", nullptr, &source), GRIDLIGHT_ERROR_FILE);
  EXPECT_EQ(source, nullptr);
  EXPECT_NE(last_error().find("/nonexistent/gridlight/folder"), std::string::npos) << last_error();
  EXPECT_EQ(gridlight_source_open_file(nullptr, nullptr, &source), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_source_open_file("", nullptr, &source), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_source_open_file("/tmp", nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_source_open_file("/dev/video0", nullptr, &source), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("gridlight_source_open_camera"), std::string::npos) << last_error();

  const fs::path empty = scratch("empty");
  fs::create_directories(empty);
  EXPECT_EQ(gridlight_source_open_file(empty.c_str(), nullptr, &source), GRIDLIGHT_ERROR_FILE);
  gridlight_file_source_options o = GRIDLIGHT_FILE_SOURCE_OPTIONS_INIT;
  o.kind = 42;
  EXPECT_EQ(gridlight_source_open_file(empty.c_str(), &o, &source), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_FILE_SOURCE_OPTIONS_INIT;
  o.pacing = 3;
  EXPECT_EQ(gridlight_source_open_file(empty.c_str(), &o, &source), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_FILE_SOURCE_OPTIONS_INIT;
  o.fps = -1;
  EXPECT_EQ(gridlight_source_open_file(empty.c_str(), &o, &source), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_FILE_SOURCE_OPTIONS_INIT;
  o.kind = GRIDLIGHT_SOURCE_REPLAY;  // a folder without a manifest is no recording
  EXPECT_EQ(gridlight_source_open_file(empty.c_str(), &o, &source), GRIDLIGHT_ERROR_FILE);
  EXPECT_NE(last_error().find("manifest"), std::string::npos) << last_error();
  o = GRIDLIGHT_FILE_SOURCE_OPTIONS_INIT;
  o.struct_size = 4;
  EXPECT_EQ(gridlight_source_open_file(empty.c_str(), &o, &source), GRIDLIGHT_ERROR_STRUCT_SIZE);

  const fs::path not_video = empty / "not_a_video.avi";
  std::ofstream(not_video) << "this is no video";
  o = GRIDLIGHT_FILE_SOURCE_OPTIONS_INIT;
  EXPECT_EQ(gridlight_source_open_file(not_video.c_str(), &o, &source), GRIDLIGHT_ERROR_FILE);
  EXPECT_EQ(source, nullptr);
  fs::remove_all(empty);
}

TEST(CApiFileSource, ReadAndInfoValidateTheirArguments) {
  const fs::path dir = make_image_folder("read_args");
  gridlight_source* source = nullptr;
  ASSERT_EQ(gridlight_source_open_file(dir.c_str(), nullptr, &source), GRIDLIGHT_OK) << last_error();
  gridlight_image_view v;
  EXPECT_EQ(gridlight_source_read(nullptr, 0, &v, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_source_read(source, 0, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_frame_info bad = GRIDLIGHT_FRAME_INFO_INIT;
  bad.struct_size = 3;
  EXPECT_EQ(gridlight_source_read(source, 0, &v, &bad), GRIDLIGHT_ERROR_STRUCT_SIZE);
  // The refused call did not consume a frame.
  gridlight_frame_info fi = GRIDLIGHT_FRAME_INFO_INIT;
  ASSERT_EQ(gridlight_source_read(source, 0, &v, &fi), GRIDLIGHT_OK);
  EXPECT_EQ(fi.sequence, 0u);
  gridlight_source_info info = GRIDLIGHT_SOURCE_INFO_INIT;
  EXPECT_EQ(gridlight_source_get_info(nullptr, &info), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_source_get_info(source, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  info.struct_size = 2;
  EXPECT_EQ(gridlight_source_get_info(source, &info), GRIDLIGHT_ERROR_STRUCT_SIZE);
  EXPECT_EQ(gridlight_source_reopen(nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_source_set_projector(source, GRIDLIGHT_PROJECT_PATTERN), GRIDLIGHT_ERROR_INVALID_STATE);
  EXPECT_EQ(gridlight_source_set_projector(nullptr, GRIDLIGHT_PROJECT_PATTERN), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_rig* rig = reinterpret_cast<gridlight_rig*>(0x1);
  EXPECT_EQ(gridlight_source_get_rig(source, &rig), GRIDLIGHT_ERROR_INVALID_STATE);
  EXPECT_EQ(rig, nullptr);
  EXPECT_EQ(gridlight_source_get_rig(nullptr, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_source_get_rig(source, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_source_destroy(source);
  fs::remove_all(dir);
}

TEST_F(CApiPlatform, VirtualRigGivesScanFramesThenTheOrbitWithGroundTruth) {
  gridlight_source* source = open_virtual(rig_, 3);
  ASSERT_NE(source, nullptr);
  gridlight_source_info info = GRIDLIGHT_SOURCE_INFO_INIT;
  ASSERT_EQ(gridlight_source_get_info(source, &info), GRIDLIGHT_OK);
  EXPECT_EQ(info.kind, GRIDLIGHT_SOURCE_VIRTUAL_RIG);
  EXPECT_EQ(info.frame_count, 5);
  gridlight_intrinsics cam;
  ASSERT_EQ(gridlight_rig_get(rig_, &cam, nullptr, nullptr), GRIDLIGHT_OK);
  EXPECT_EQ(info.width, cam.width);
  EXPECT_EQ(info.height, cam.height);

  std::vector<gridlight_frame_info> infos;
  std::vector<cv::Mat> images;
  gridlight_image_view v;
  for (int i = 0; i < 5; ++i) {
    if (i == 1) {
      ASSERT_EQ(gridlight_source_set_projector(source, GRIDLIGHT_PROJECT_PATTERN), GRIDLIGHT_OK);
    }
    if (i == 2) {
      ASSERT_EQ(gridlight_source_set_projector(source, GRIDLIGHT_PROJECT_WHITE), GRIDLIGHT_OK);
    }
    gridlight_frame_info fi = GRIDLIGHT_FRAME_INFO_INIT;
    ASSERT_EQ(gridlight_source_read(source, -1, &v, &fi), GRIDLIGHT_OK) << last_error();
    infos.push_back(fi);
    images.push_back(view_to_mat(v));
  }
  EXPECT_EQ(gridlight_source_read(source, -1, &v, nullptr), GRIDLIGHT_ERROR_END_OF_STREAM);
  // Scan frames and the orbit's first frame stand at the scan-time pose (identity).
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(infos[i].has_pose, 1);
    for (int k = 0; k < 9; ++k) EXPECT_DOUBLE_EQ(infos[i].cam_from_world.rotation[k], k % 4 == 0 ? 1.0 : 0.0);
    EXPECT_DOUBLE_EQ(infos[i].timestamp, i / 30.0);
  }
  // The orbit's second frame has turned away (its yaw is at the half period's zero, its pitch
  // at the top).
  ASSERT_EQ(infos[3].has_pose, 1);
  EXPECT_GT(std::fabs(infos[3].cam_from_world.rotation[5]) + std::fabs(infos[3].cam_from_world.translation[1]), 1e-3);
  // The projector changes what the camera sees: frame 1 shows the colour grid, frames 0 and 2
  // white light (they differ by their noise only).
  const double pattern_vs_white = cv::norm(images[0], images[1], cv::NORM_L1);
  const double white_vs_white = cv::norm(images[0], images[2], cv::NORM_L1);
  EXPECT_GT(pattern_vs_white, 4 * white_vs_white) << pattern_vs_white << " vs " << white_vs_white;
  EXPECT_EQ(gridlight_source_set_projector(source, 99), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_source_destroy(source);
}

TEST_F(CApiPlatform, VirtualRigRunsTheSameFramesEveryTime) {
  gridlight_source* a = open_virtual(rig_, 1);
  gridlight_source* b = open_virtual(rig_, 1);
  ASSERT_TRUE(a && b);
  for (int i = 0; i < 3; ++i) {
    gridlight_image_view va, vb;
    ASSERT_EQ(gridlight_source_read(a, -1, &va, nullptr), GRIDLIGHT_OK);
    ASSERT_EQ(gridlight_source_read(b, -1, &vb, nullptr), GRIDLIGHT_OK);
    EXPECT_TRUE(same_pixels(view_to_mat(va), view_to_mat(vb))) << "frame " << i;
  }
  gridlight_source_destroy(a);
  gridlight_source_destroy(b);
}

TEST_F(CApiPlatform, VirtualRigWithExplicitPosesAndRecordedPacing) {
  gridlight_pose poses[2];
  std::memset(poses, 0, sizeof(poses));
  for (auto& p : poses) p.rotation[0] = p.rotation[4] = p.rotation[8] = 1.0;
  poses[1].translation[0] = 12.5;
  gridlight_virtual_rig_options vr = GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT;
  vr.supersampling = 1;
  gridlight_virtual_rig_source_options o = GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT;
  o.virtual_rig = &vr;
  o.scan_frames = 0;
  o.poses = poses;
  o.pose_count = 2;
  o.fps = 0.25;  // 4 s apart: the second frame is not due for a while
  o.pacing = GRIDLIGHT_PACING_RECORDED;
  gridlight_source* source = nullptr;
  ASSERT_EQ(gridlight_source_open_virtual_rig(rig_, &o, &source), GRIDLIGHT_OK) << last_error();
  gridlight_image_view v;
  gridlight_frame_info fi = GRIDLIGHT_FRAME_INFO_INIT;
  ASSERT_EQ(gridlight_source_read(source, 1000, &v, &fi), GRIDLIGHT_OK) << last_error();
  EXPECT_DOUBLE_EQ(fi.cam_from_world.translation[0], 0.0);
  EXPECT_EQ(gridlight_source_read(source, 0, &v, &fi), GRIDLIGHT_ERROR_TIMEOUT);
  EXPECT_EQ(v.data, nullptr);
  EXPECT_NE(last_error().find("no frame within 0 ms"), std::string::npos) << last_error();
  gridlight_source_destroy(source);

  o.pacing = GRIDLIGHT_PACING_AS_FAST_AS_POSSIBLE;
  ASSERT_EQ(gridlight_source_open_virtual_rig(rig_, &o, &source), GRIDLIGHT_OK) << last_error();
  ASSERT_EQ(gridlight_source_read(source, 0, &v, &fi), GRIDLIGHT_OK);
  ASSERT_EQ(gridlight_source_read(source, 0, &v, &fi), GRIDLIGHT_OK);
  EXPECT_DOUBLE_EQ(fi.cam_from_world.translation[0], 12.5);
  EXPECT_DOUBLE_EQ(fi.timestamp, 4.0);
  gridlight_source_destroy(source);
}

TEST_F(CApiPlatform, VirtualRigOptionsAreChecked) {
  gridlight_source* source = reinterpret_cast<gridlight_source*>(0x1);
  EXPECT_EQ(gridlight_source_open_virtual_rig(nullptr, nullptr, &source), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(source, nullptr);
  EXPECT_EQ(gridlight_source_open_virtual_rig(rig_, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  const auto refused = [&](gridlight_virtual_rig_source_options o, int32_t status, const char* text) {
    gridlight_source* s = nullptr;
    EXPECT_EQ(gridlight_source_open_virtual_rig(rig_, &o, &s), status) << text << ": " << last_error();
    EXPECT_EQ(s, nullptr) << text;
    if (status == GRIDLIGHT_ERROR_INVALID_ARGUMENT) {
      EXPECT_NE(last_error().find(text), std::string::npos) << last_error();
    }
  };
  gridlight_virtual_rig_source_options o = GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT;
  o.scan_frames = -2;
  refused(o, GRIDLIGHT_ERROR_INVALID_ARGUMENT, "scan_frames");
  o = GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT;
  o.frames = -1;
  refused(o, GRIDLIGHT_ERROR_INVALID_ARGUMENT, "frames");
  o = GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT;
  o.fps = NAN;
  refused(o, GRIDLIGHT_ERROR_INVALID_ARGUMENT, "fps");
  o = GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT;
  o.projector = 17;
  refused(o, GRIDLIGHT_ERROR_INVALID_ARGUMENT, "projector");
  o = GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT;
  o.pacing = -4;
  refused(o, GRIDLIGHT_ERROR_INVALID_ARGUMENT, "pacing");
  o = GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT;
  o.yaw_amplitude_deg = INFINITY;
  refused(o, GRIDLIGHT_ERROR_INVALID_ARGUMENT, "amplitude");
  o = GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT;
  o.distance_min = -2;
  refused(o, GRIDLIGHT_ERROR_INVALID_ARGUMENT, "distance");
  o = GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT;
  o.pose_count = 3;  // without poses
  refused(o, GRIDLIGHT_ERROR_INVALID_ARGUMENT, "pose_count");
  gridlight_pose bad;
  std::memset(&bad, 0, sizeof(bad));
  bad.rotation[0] = 2.0;  // not a rotation
  o = GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT;
  o.poses = &bad;
  o.pose_count = 1;
  refused(o, GRIDLIGHT_ERROR_INVALID_ARGUMENT, "options.poses[0]");
  o = GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT;
  o.struct_size = 12;
  refused(o, GRIDLIGHT_ERROR_STRUCT_SIZE, "struct_size");
  gridlight_virtual_rig_options vr = GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT;
  vr.supersampling = 20;
  o = GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT;
  o.virtual_rig = &vr;
  refused(o, GRIDLIGHT_ERROR_INVALID_ARGUMENT, "supersampling");
  vr = GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT;
  vr.scene_path = "/nonexistent/scene.yml";
  refused(o, GRIDLIGHT_ERROR_FILE, "scene");
}

TEST_F(CApiPlatform, RecordingReplaysTheSameFramesTimesPosesAndRig) {
  const fs::path dir = scratch("recording");
  const fs::path pattern = scratch("pattern.yml");
  std::ofstream(pattern) << "%YAML:1.0\n---\nnote: test descriptor\n";
  gridlight_recorder_options ro = GRIDLIGHT_RECORDER_OPTIONS_INIT;
  const std::string folder = dir.string();
  ro.folder = folder.c_str();
  ro.source_description = "capi test";
  ro.rig = rig_;
  ro.pattern_descriptor = pattern.c_str();
  gridlight_recorder* recorder = nullptr;
  ASSERT_EQ(gridlight_recorder_create(&ro, &recorder), GRIDLIGHT_OK) << last_error();

  gridlight_source* source = open_virtual(rig_, 2);
  ASSERT_NE(source, nullptr);
  std::vector<cv::Mat> images;
  std::vector<gridlight_frame_info> infos;
  for (int i = 0; i < 4; ++i) {
    gridlight_image_view v;
    gridlight_frame_info fi = GRIDLIGHT_FRAME_INFO_INIT;
    ASSERT_EQ(gridlight_source_read(source, -1, &v, &fi), GRIDLIGHT_OK) << last_error();
    gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
    r.state = GRIDLIGHT_TRACKING_TRACKING;
    r.has_pose = 1;
    r.inliers = 100 + i;
    r.cam_from_world = fi.cam_from_world;
    fi.timestamp += 1.0 / 3.0;  // a time that needs all 17 digits
    ASSERT_EQ(gridlight_recorder_write(recorder, &v, &fi, i == 3 ? nullptr : &r), GRIDLIGHT_OK) << last_error();
    images.push_back(view_to_mat(v));
    infos.push_back(fi);
  }
  ASSERT_EQ(gridlight_recorder_finish(recorder), GRIDLIGHT_OK) << last_error();
  gridlight_image_view v;
  EXPECT_EQ(gridlight_source_read(source, -1, &v, nullptr), GRIDLIGHT_ERROR_END_OF_STREAM);
  EXPECT_EQ(gridlight_recorder_write(recorder, &v, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);  // v is empty
  gridlight_image_view still = {images[0].data, images[0].cols, images[0].rows, static_cast<int32_t>(images[0].step[0]),
                                GRIDLIGHT_PIXEL_BGR8, 0.0};
  EXPECT_EQ(gridlight_recorder_write(recorder, &still, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_STATE);
  gridlight_recorder_destroy(recorder);
  gridlight_source_destroy(source);

  // tracking.csv: a header and one row per frame given a result.
  std::ifstream tracking(dir / "tracking.csv");
  std::string line;
  int rows = 0;
  std::getline(tracking, line);
  EXPECT_EQ(line.rfind("index,timestamp,state,reason,has_pose,keypoints,matches,inliers", 0), 0u) << line;
  while (std::getline(tracking, line)) ++rows;
  EXPECT_EQ(rows, 3);

  for (int32_t pacing : {GRIDLIGHT_PACING_AS_FAST_AS_POSSIBLE, GRIDLIGHT_PACING_RECORDED}) {
    gridlight_file_source_options fo = GRIDLIGHT_FILE_SOURCE_OPTIONS_INIT;
    fo.pacing = pacing;
    gridlight_source* replay = nullptr;
    ASSERT_EQ(gridlight_source_open_file(folder.c_str(), &fo, &replay), GRIDLIGHT_OK) << last_error();
    gridlight_source_info info = GRIDLIGHT_SOURCE_INFO_INIT;
    ASSERT_EQ(gridlight_source_get_info(replay, &info), GRIDLIGHT_OK);
    EXPECT_EQ(info.kind, GRIDLIGHT_SOURCE_REPLAY);
    EXPECT_EQ(info.frame_count, 4);
    for (int i = 0; i < 4; ++i) {
      gridlight_frame_info fi = GRIDLIGHT_FRAME_INFO_INIT;
      ASSERT_EQ(gridlight_source_read(replay, 2000, &v, &fi), GRIDLIGHT_OK) << last_error();
      EXPECT_TRUE(same_pixels(view_to_mat(v), images[i])) << "frame " << i;
      EXPECT_EQ(fi.timestamp, infos[i].timestamp);  // bit for bit
      EXPECT_EQ(fi.sequence, infos[i].sequence);
      ASSERT_EQ(fi.has_pose, 1);
      EXPECT_EQ(std::memcmp(&fi.cam_from_world, &infos[i].cam_from_world, sizeof(gridlight_pose)), 0) << "frame " << i;
    }
    EXPECT_EQ(gridlight_source_read(replay, 0, &v, nullptr), GRIDLIGHT_ERROR_END_OF_STREAM);
    gridlight_rig* recorded = nullptr;
    ASSERT_EQ(gridlight_source_get_rig(replay, &recorded), GRIDLIGHT_OK) << last_error();
    gridlight_intrinsics a, b;
    ASSERT_EQ(gridlight_rig_get(recorded, &a, nullptr, nullptr), GRIDLIGHT_OK);
    ASSERT_EQ(gridlight_rig_get(rig_, &b, nullptr, nullptr), GRIDLIGHT_OK);
    EXPECT_EQ(a.width, b.width);
    EXPECT_DOUBLE_EQ(a.fx, b.fx);
    gridlight_rig_destroy(recorded);
    gridlight_source_destroy(replay);
  }
  EXPECT_TRUE(fs::exists(dir / "pattern.yml"));
  EXPECT_TRUE(fs::exists(dir / "rig.yml"));
  fs::remove_all(dir);
  fs::remove(pattern);
}

TEST_F(CApiPlatform, RecorderErrors) {
  gridlight_recorder* recorder = reinterpret_cast<gridlight_recorder*>(0x1);
  EXPECT_EQ(gridlight_recorder_create(nullptr, &recorder), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(recorder, nullptr);
  gridlight_recorder_options ro = GRIDLIGHT_RECORDER_OPTIONS_INIT;
  EXPECT_EQ(gridlight_recorder_create(&ro, &recorder), GRIDLIGHT_ERROR_INVALID_ARGUMENT);  // no folder
  EXPECT_NE(last_error().find("folder"), std::string::npos) << last_error();
  const fs::path dir = scratch("recorder_errors");
  const std::string folder = dir.string();
  ro.folder = folder.c_str();
  EXPECT_EQ(gridlight_recorder_create(&ro, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  ro.png_compression = 11;
  EXPECT_EQ(gridlight_recorder_create(&ro, &recorder), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  ro.png_compression = -1;
  ro.overwrite = 2;
  EXPECT_EQ(gridlight_recorder_create(&ro, &recorder), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  ro.overwrite = 0;
  ro.struct_size = 6;
  EXPECT_EQ(gridlight_recorder_create(&ro, &recorder), GRIDLIGHT_ERROR_STRUCT_SIZE);
  ro.struct_size = sizeof(ro);
  ro.pattern_descriptor = "/nonexistent/pattern.yml";
  EXPECT_EQ(gridlight_recorder_create(&ro, &recorder), GRIDLIGHT_ERROR_FILE);
  fs::remove_all(dir);
  ro.pattern_descriptor = nullptr;
  // A folder with other files in it is refused (a recording there could be mistaken for it).
  fs::create_directories(dir);
  std::ofstream(dir / "notes.txt") << "keep me";
  EXPECT_EQ(gridlight_recorder_create(&ro, &recorder), GRIDLIGHT_ERROR_FILE);
  EXPECT_EQ(recorder, nullptr);
  EXPECT_TRUE(fs::exists(dir / "notes.txt"));
  fs::remove_all(dir);

  ASSERT_EQ(gridlight_recorder_create(&ro, &recorder), GRIDLIGHT_OK) << last_error();
  cv::Mat a(8, 8, CV_8UC3, cv::Scalar::all(9)), b(6, 8, CV_8UC3, cv::Scalar::all(9));
  gridlight_image_view va = {a.data, 8, 8, 24, GRIDLIGHT_PIXEL_BGR8, 0.0};
  gridlight_image_view vb = {b.data, 8, 6, 24, GRIDLIGHT_PIXEL_BGR8, 0.1};
  EXPECT_EQ(gridlight_recorder_write(nullptr, &va, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_recorder_write(recorder, nullptr, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_image_view short_stride = va;
  short_stride.stride_bytes = 10;
  EXPECT_EQ(gridlight_recorder_write(recorder, &short_stride, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_frame_info fi = GRIDLIGHT_FRAME_INFO_INIT;
  fi.struct_size = 5;
  EXPECT_EQ(gridlight_recorder_write(recorder, &va, &fi, nullptr), GRIDLIGHT_ERROR_STRUCT_SIZE);
  fi = GRIDLIGHT_FRAME_INFO_INIT;
  fi.timestamp = NAN;
  EXPECT_EQ(gridlight_recorder_write(recorder, &va, &fi, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  fi = GRIDLIGHT_FRAME_INFO_INIT;
  fi.has_pose = 1;  // the zero matrix is no rotation
  EXPECT_EQ(gridlight_recorder_write(recorder, &va, &fi, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
  r.struct_size = 16;
  EXPECT_EQ(gridlight_recorder_write(recorder, &va, nullptr, &r), GRIDLIGHT_ERROR_STRUCT_SIZE);
  EXPECT_EQ(gridlight_recorder_write(recorder, &va, nullptr, nullptr), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(gridlight_recorder_write(recorder, &vb, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);  // size changed
  // A grey frame is stored as BGR8.
  cv::Mat g(8, 8, CV_8UC1, cv::Scalar::all(77));
  gridlight_image_view vg = {g.data, 8, 8, 8, GRIDLIGHT_PIXEL_GRAY8, 0.2};
  EXPECT_EQ(gridlight_recorder_write(recorder, &vg, nullptr, nullptr), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(gridlight_recorder_finish(nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_recorder_finish(recorder), GRIDLIGHT_OK) << last_error();
  gridlight_recorder_destroy(recorder);

  gridlight_source* replay = nullptr;
  ASSERT_EQ(gridlight_source_open_file(folder.c_str(), nullptr, &replay), GRIDLIGHT_OK) << last_error();
  gridlight_image_view v;
  ASSERT_EQ(gridlight_source_read(replay, 0, &v, &fi), GRIDLIGHT_OK);
  EXPECT_EQ(fi.has_pose, 0);
  ASSERT_EQ(gridlight_source_read(replay, 0, &v, &fi), GRIDLIGHT_OK);
  EXPECT_EQ(static_cast<const uint8_t*>(v.data)[0], 77);
  EXPECT_EQ(fi.sequence, 1u);
  EXPECT_DOUBLE_EQ(fi.timestamp, 0.2);
  gridlight_rig* none = nullptr;
  EXPECT_EQ(gridlight_source_get_rig(replay, &none), GRIDLIGHT_ERROR_INVALID_STATE);  // recorded without a rig
  gridlight_source_destroy(replay);

  // overwrite = 1 replaces a recording.
  ro.overwrite = 1;
  ASSERT_EQ(gridlight_recorder_create(&ro, &recorder), GRIDLIGHT_OK) << last_error();
  gridlight_recorder_destroy(recorder);  // finishes it: an empty, complete recording
  ASSERT_EQ(gridlight_source_open_file(folder.c_str(), nullptr, &replay), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(gridlight_source_read(replay, 0, &v, nullptr), GRIDLIGHT_ERROR_END_OF_STREAM);
  gridlight_source_destroy(replay);
  fs::remove_all(dir);
}

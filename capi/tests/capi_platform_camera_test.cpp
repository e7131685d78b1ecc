// The C ABI's camera path against platform's emulated V4L2 device: frames, a stall, an unplug
// mid-stream and the reconnect, as an app sees them through gridlight_source_*.
//
// libgridlight hides everything but gridlight_*, so the device cannot be injected into the shared
// library; this test compiles the same entry-point sources in and opens the camera through
// capi::open_camera_source() (what gridlight_source_open_camera() calls with the kernel).

#include <gtest/gtest.h>

#include <cerrno>
#include <string>

#include "c_api_platform.hpp"
#include "c_api_support.hpp"
#include "emulated_v4l2_device.hpp"
#include "gridlight/gridlight.h"

namespace {

using gridlight::testing::EmulatedDeviceConfig;
using gridlight::testing::EmulatedV4l2Device;
using gridlight::testing::Event;

std::string last_error() { return gridlight_last_error_message(); }

class CApiCameraEmulated : public ::testing::Test {
 protected:
  int32_t open(int32_t width = 640, int32_t height = 480, int32_t format = GRIDLIGHT_V4L2_FORMAT_ANY) {
    gridlight_camera_options o = GRIDLIGHT_CAMERA_OPTIONS_INIT;
    o.device = "/dev/video7";
    o.width = width;
    o.height = height;
    o.pixel_format = format;
    return gridlight::capi::guarded("gridlight_source_open_camera",
                                    [&] { return gridlight::capi::open_camera_source(&o, device_, &source_); });
  }
  void TearDown() override {
    gridlight_source_destroy(source_);
    // Nothing left open or mapped in the emulated kernel.
    EXPECT_EQ(device_->open_files(), 0);
    EXPECT_EQ(device_->live_mappings(), 0);
  }
  std::shared_ptr<EmulatedV4l2Device> device_ = std::make_shared<EmulatedV4l2Device>(EmulatedDeviceConfig::webcam());
  gridlight_source* source_ = nullptr;
};

TEST_F(CApiCameraEmulated, StreamsFramesWithDriverTimeStampsAndSequence) {
  ASSERT_EQ(open(), GRIDLIGHT_OK) << last_error();
  gridlight_source_info info = GRIDLIGHT_SOURCE_INFO_INIT;
  ASSERT_EQ(gridlight_source_get_info(source_, &info), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(info.kind, GRIDLIGHT_SOURCE_V4L2);
  EXPECT_EQ(info.width, 640);
  EXPECT_EQ(info.height, 480);
  EXPECT_EQ(info.frame_count, -1);
  EXPECT_DOUBLE_EQ(info.fps, 30.0);
  EXPECT_NE(std::string(info.description).find("Emulated Webcam"), std::string::npos) << info.description;
  EXPECT_NE(std::string(info.description).find("YUYV"), std::string::npos) << info.description;
  for (int i = 0; i < 3; ++i) {
    gridlight_image_view v;
    gridlight_frame_info fi = GRIDLIGHT_FRAME_INFO_INIT;
    ASSERT_EQ(gridlight_source_read(source_, 1000, &v, &fi), GRIDLIGHT_OK) << last_error();
    EXPECT_EQ(v.width, 640);
    EXPECT_EQ(v.pixel_format, GRIDLIGHT_PIXEL_BGR8);
    EXPECT_EQ(fi.sequence, static_cast<uint64_t>(i));
    EXPECT_NEAR(fi.timestamp, 1000.0 + i / 30.0, 1e-6);  // the driver stamps whole microseconds
    EXPECT_EQ(fi.has_pose, 0);
  }
  EXPECT_EQ(gridlight_source_set_projector(source_, GRIDLIGHT_PROJECT_PATTERN), GRIDLIGHT_ERROR_INVALID_STATE);
  gridlight_rig* rig = nullptr;
  EXPECT_EQ(gridlight_source_get_rig(source_, &rig), GRIDLIGHT_ERROR_INVALID_STATE);
}

TEST_F(CApiCameraEmulated, MjpegAtTheSizeThatNeedsIt) {
  ASSERT_EQ(open(1280, 720, GRIDLIGHT_V4L2_FORMAT_MJPEG), GRIDLIGHT_OK) << last_error();
  gridlight_image_view v;
  ASSERT_EQ(gridlight_source_read(source_, 1000, &v, nullptr), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(v.width, 1280);
  EXPECT_EQ(v.height, 720);
  gridlight_source_info info = GRIDLIGHT_SOURCE_INFO_INIT;
  ASSERT_EQ(gridlight_source_get_info(source_, &info), GRIDLIGHT_OK);
  EXPECT_NE(std::string(info.description).find("MJPG"), std::string::npos) << info.description;
}

TEST_F(CApiCameraEmulated, SizeTheCameraLacksListsItsModes) {
  EXPECT_EQ(open(1024, 768), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(source_, nullptr);
  EXPECT_NE(last_error().find("640x480"), std::string::npos) << last_error();
}

TEST_F(CApiCameraEmulated, StallIsATimeoutAndTheStreamGoesOn) {
  ASSERT_EQ(open(), GRIDLIGHT_OK) << last_error();
  device_->script({Event::kStall, Event::kFrame});
  gridlight_image_view v;
  EXPECT_EQ(gridlight_source_read(source_, 50, &v, nullptr), GRIDLIGHT_ERROR_TIMEOUT);
  EXPECT_EQ(v.data, nullptr);
  EXPECT_NE(last_error().find("no frame within 50 ms"), std::string::npos) << last_error();
  EXPECT_EQ(gridlight_source_read(source_, 50, &v, nullptr), GRIDLIGHT_OK) << last_error();
}

TEST_F(CApiCameraEmulated, UnplugIsDeviceLostThenReopenReconnects) {
  ASSERT_EQ(open(), GRIDLIGHT_OK) << last_error();
  device_->script({Event::kFrame, Event::kUnplug});
  gridlight_image_view v;
  gridlight_frame_info fi = GRIDLIGHT_FRAME_INFO_INIT;
  ASSERT_EQ(gridlight_source_read(source_, 1000, &v, &fi), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(gridlight_source_read(source_, 1000, &v, &fi), GRIDLIGHT_ERROR_DEVICE_LOST);
  EXPECT_EQ(v.data, nullptr);
  EXPECT_NE(last_error().find("device was lost"), std::string::npos) << last_error();
  EXPECT_NE(last_error().find("gridlight_source_reopen"), std::string::npos) << last_error();
  // Everything is released at once, not at destroy.
  EXPECT_EQ(device_->open_files(), 0);
  EXPECT_EQ(device_->live_mappings(), 0);
  gridlight_source_info info = GRIDLIGHT_SOURCE_INFO_INIT;
  EXPECT_EQ(gridlight_source_get_info(source_, &info), GRIDLIGHT_ERROR_INVALID_STATE);
  EXPECT_EQ(gridlight_source_read(source_, 1000, &v, &fi), GRIDLIGHT_ERROR_INVALID_STATE);
  // Still unplugged: the reopen says so; once it is back, the stream runs again.
  EXPECT_EQ(gridlight_source_reopen(source_), GRIDLIGHT_ERROR_FILE);
  EXPECT_NE(last_error().find("/dev/video7"), std::string::npos) << last_error();
  device_->replug();
  ASSERT_EQ(gridlight_source_reopen(source_), GRIDLIGHT_OK) << last_error();
  ASSERT_EQ(gridlight_source_read(source_, 1000, &v, &fi), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(v.width, 640);
  ASSERT_EQ(gridlight_source_get_info(source_, &info), GRIDLIGHT_OK) << last_error();
}

TEST_F(CApiCameraEmulated, FailedStartLeavesNothingOpen) {
  device_->fail_next("VIDIOC_STREAMON", ENOSPC);
  EXPECT_NE(open(), GRIDLIGHT_OK);
  EXPECT_EQ(source_, nullptr);
  EXPECT_NE(last_error().find("MJPEG"), std::string::npos) << last_error();  // the ENOSPC hint
}

}  // namespace

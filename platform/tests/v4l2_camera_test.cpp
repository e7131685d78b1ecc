// The V4L2 camera's protocol on a well-behaved emulated webcam: negotiation, streaming, controls,
// and the set of calls it makes.

#include <gtest/gtest.h>

#include <set>

#include "gridlight/core/error.hpp"
#include "v4l2_test_support.hpp"

namespace gridlight::testing {
namespace {

using std::chrono::milliseconds;

// Delivers `count` frames and checks pixels, sequence numbers and driver time stamps.
void expect_frames(V4l2Camera& camera, int count, double fps, double max_mean_diff) {
  for (int n = 0; n < count; ++n) {
    Frame frame;
    ASSERT_EQ(camera.next(frame, milliseconds(10000)), FrameStatus::kFrame) << "frame " << n;
    EXPECT_EQ(frame.sequence, std::uint64_t(n));
    EXPECT_NEAR(frame.timestamp, 1000.0 + n / fps, 2e-6);
    ASSERT_EQ(frame.image.type(), CV_8UC3);
    ASSERT_EQ(frame.image.size(), camera.info().image_size);
    const cv::Mat expected = EmulatedV4l2Device::expected_image(frame.image.size(), frame.sequence);
    EXPECT_LT(mean_abs_diff(frame.image, expected), max_mean_diff) << "frame " << n;
    // A different frame's picture must not match as well: the comparison can fail.
    const cv::Mat other = EmulatedV4l2Device::expected_image(frame.image.size(), frame.sequence + 1);
    EXPECT_GT(mean_abs_diff(frame.image, other), 4.0);
  }
}

TEST(V4l2Camera, StreamsYuyvAt640x480) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  V4l2Camera camera(emulated_options(), device);
  EXPECT_FALSE(camera.is_open());
  camera.open();
  const auto& n = camera.negotiation();
  EXPECT_EQ(fourcc_to_string(n.fourcc), "YUYV");
  EXPECT_EQ(n.size, cv::Size(640, 480));
  EXPECT_EQ(n.bytes_per_line, 1280u);
  EXPECT_EQ(n.interval.numerator, 1u);
  EXPECT_EQ(n.interval.denominator, 30u);
  EXPECT_EQ(n.buffer_count, 4);
  EXPECT_EQ(device->buffers_allocated(), 4u);
  EXPECT_EQ(device->live_mappings(), 4);
  EXPECT_NE(camera.info().description.find("YUYV"), std::string::npos);
  EXPECT_DOUBLE_EQ(camera.info().fps, 30.0);
  camera.start();
  EXPECT_TRUE(device->streaming());
  expect_frames(camera, 6, 30.0, 2.0);
  EXPECT_EQ(camera.stats().frames, 6u);
  camera.close();
  EXPECT_FALSE(camera.is_open());
  EXPECT_EQ(device->open_files(), 0);
  EXPECT_EQ(device->live_mappings(), 0);
  EXPECT_EQ(device->buffers_allocated(), 0u);
}

TEST(V4l2Camera, PrefersMjpegWhenYuyvIsTooSlowAtTheSize) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  V4l2Camera camera(emulated_options({1280, 720}, 30.0), device);
  camera.open();
  EXPECT_EQ(fourcc_to_string(camera.negotiation().fourcc), "MJPG");
  EXPECT_EQ(camera.negotiation().interval.denominator, 30u);
  camera.start();
  expect_frames(camera, 3, 30.0, 2.0);
}

TEST(V4l2Camera, KeepsYuyvWhenItReachesTheRate) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  V4l2Camera camera(emulated_options({1280, 720}, 10.0), device);
  camera.open();
  EXPECT_EQ(fourcc_to_string(camera.negotiation().fourcc), "YUYV");
  EXPECT_DOUBLE_EQ(camera.info().fps, 10.0);
}

TEST(V4l2Camera, ForcedFormatTakesTheNearestRate) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  V4l2Camera camera(emulated_options({1280, 720}, 30.0, V4l2PixelFormat::kYuyv), device);
  camera.open();
  EXPECT_EQ(fourcc_to_string(camera.negotiation().fourcc), "YUYV");
  EXPECT_DOUBLE_EQ(camera.info().fps, 10.0);
  camera.start();
  expect_frames(camera, 2, 10.0, 2.0);
}

TEST(V4l2Camera, ForcedMjpegAtTheSlowerRate) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  V4l2Camera camera(emulated_options({640, 480}, 15.0, V4l2PixelFormat::kMjpeg), device);
  camera.open();
  EXPECT_EQ(fourcc_to_string(camera.negotiation().fourcc), "MJPG");
  EXPECT_EQ(device->current_interval().denominator, 15u);
  camera.start();
  expect_frames(camera, 3, 15.0, 2.0);
}

TEST(V4l2Camera, HonoursAPaddedYuyvStride) {
  auto config = EmulatedDeviceConfig::webcam();
  config.yuyv_padding = 64;
  auto device = std::make_shared<EmulatedV4l2Device>(config);
  V4l2Camera camera(emulated_options({320, 240}), device);
  camera.open();
  EXPECT_EQ(camera.negotiation().bytes_per_line, 320u * 2 + 64);
  camera.start();
  expect_frames(camera, 3, 30.0, 2.0);
}

TEST(V4l2Camera, AcceptsAStepwiseSizeRange) {
  EmulatedDeviceConfig config = EmulatedDeviceConfig::webcam();
  EmulatedFormat yuyv;
  yuyv.fourcc = V4L2_PIX_FMT_YUYV;
  yuyv.stepwise = true;
  yuyv.min_size = {160, 120};
  yuyv.max_size = {1920, 1080};
  yuyv.step = {16, 8};
  yuyv.stepwise_intervals = {{1, 60}, {1, 30}};
  config.formats = {yuyv};
  auto device = std::make_shared<EmulatedV4l2Device>(config);
  V4l2Camera camera(emulated_options({800, 600}, 30.0), device);
  camera.open();
  EXPECT_EQ(camera.negotiation().size, cv::Size(800, 600));
  EXPECT_EQ(camera.negotiation().interval.denominator, 30u);
  camera.start();
  expect_frames(camera, 2, 30.0, 2.0);

  V4l2Camera off_step(emulated_options({810, 600}, 30.0), device);
  EXPECT_THROW(off_step.open(), InvalidArgument);
}

TEST(V4l2Camera, SizeTheDeviceLacksIsAnErrorListingItsModes) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  V4l2Camera camera(emulated_options({1920, 1080}), device);
  try {
    camera.open();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("1920x1080"), std::string::npos) << message;
    EXPECT_NE(message.find("MJPG"), std::string::npos) << message;
    EXPECT_NE(message.find("1280x720"), std::string::npos) << message;
  }
  EXPECT_FALSE(camera.is_open());
  EXPECT_EQ(device->open_files(), 0);
}

TEST(V4l2Camera, SetsManualExposureAndGain) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  auto options = emulated_options();
  options.exposure_ms = 15.0;
  options.gain = 32;
  V4l2Camera camera(options, device);
  camera.open();
  EXPECT_EQ(device->control_value(V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_MANUAL);
  EXPECT_EQ(device->control_value(V4L2_CID_EXPOSURE_ABSOLUTE), 150);  // 100 us units
  EXPECT_EQ(device->control_value(V4L2_CID_GAIN), 32);
  ASSERT_TRUE(camera.negotiation().exposure_ms);
  EXPECT_DOUBLE_EQ(*camera.negotiation().exposure_ms, 15.0);
  EXPECT_EQ(camera.negotiation().gain, 32);
  EXPECT_TRUE(camera.negotiation().notes.empty());
}

TEST(V4l2Camera, LeavesExposureAloneUnlessAsked) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  V4l2Camera camera(emulated_options(), device);
  camera.open();
  EXPECT_EQ(device->control_value(V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_APERTURE_PRIORITY);
  EXPECT_FALSE(camera.negotiation().exposure_ms);
  EXPECT_EQ(camera.device_info().exposure_absolute.maximum, 5000);
}

TEST(V4l2Camera, ClampsExposureToTheDeviceRangeWithANote) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  auto options = emulated_options();
  options.exposure_ms = 900.0;
  V4l2Camera camera(options, device);
  camera.open();
  EXPECT_EQ(device->control_value(V4L2_CID_EXPOSURE_ABSOLUTE), 5000);
  EXPECT_DOUBLE_EQ(*camera.negotiation().exposure_ms, 500.0);
  ASSERT_EQ(camera.negotiation().notes.size(), 1u);
  EXPECT_NE(camera.negotiation().notes[0].find("500"), std::string::npos);
}

TEST(V4l2Camera, MissingControlsAreNotesOrErrorsAsAsked) {
  auto config = EmulatedDeviceConfig::webcam();
  config.controls.clear();
  auto device = std::make_shared<EmulatedV4l2Device>(config);
  auto options = emulated_options();
  options.exposure_ms = 15.0;
  options.gain = 10;
  {
    V4l2Camera camera(options, device);
    camera.open();
    EXPECT_EQ(camera.negotiation().notes.size(), 2u);
    EXPECT_FALSE(camera.negotiation().exposure_ms);
    EXPECT_FALSE(camera.negotiation().gain);
    camera.start();
    Frame frame;
    EXPECT_EQ(camera.next(frame, milliseconds(10000)), FrameStatus::kFrame);
  }
  options.require_controls = true;
  V4l2Camera strict(options, device);
  EXPECT_THROW(strict.open(), InvalidArgument);
  EXPECT_EQ(device->open_files(), 0);
}

TEST(V4l2Camera, AutoExposureWithoutAManualModeIsANote) {
  auto config = EmulatedDeviceConfig::webcam();
  config.controls[0].menu = {V4L2_EXPOSURE_APERTURE_PRIORITY};
  auto device = std::make_shared<EmulatedV4l2Device>(config);
  auto options = emulated_options();
  options.exposure_ms = 15.0;
  V4l2Camera camera(options, device);
  camera.open();
  ASSERT_EQ(camera.negotiation().notes.size(), 1u);
  EXPECT_NE(camera.negotiation().notes[0].find("manual"), std::string::npos);
  EXPECT_EQ(device->control_value(V4L2_CID_EXPOSURE_ABSOLUTE), 156);  // untouched
}

TEST(V4l2Camera, DriverWithoutFrameRateControlStillStreams) {
  auto config = EmulatedDeviceConfig::webcam();
  config.has_timeperframe = false;
  auto device = std::make_shared<EmulatedV4l2Device>(config);
  V4l2Camera camera(emulated_options({640, 480}, 15.0), device);
  camera.open();
  ASSERT_EQ(camera.negotiation().notes.size(), 1u);
  EXPECT_DOUBLE_EQ(camera.info().fps, 30.0);  // what the driver runs at
  camera.start();
  expect_frames(camera, 2, 30.0, 2.0);
}

TEST(V4l2Camera, StopAndStartResumeTheStream) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  V4l2Camera camera(emulated_options(), device);
  camera.open();
  camera.start();
  camera.start();  // idempotent
  Frame frame;
  ASSERT_EQ(camera.next(frame, milliseconds(10000)), FrameStatus::kFrame);
  camera.stop();
  EXPECT_FALSE(device->streaming());
  EXPECT_FALSE(camera.is_started());
  EXPECT_THROW(camera.next(frame, milliseconds(10000)), InvalidState);
  camera.start();
  ASSERT_EQ(camera.next(frame, milliseconds(10000)), FrameStatus::kFrame);
  EXPECT_EQ(frame.sequence, 0u);  // the driver counts from 0 again
  EXPECT_EQ(camera.stats().frames, 2u);
}

TEST(V4l2Camera, LifeCycleMisuseIsInvalidState) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  V4l2Camera camera(emulated_options(), device);
  Frame frame;
  EXPECT_THROW(camera.start(), InvalidState);
  EXPECT_THROW(camera.next(frame, milliseconds(1)), InvalidState);
  EXPECT_THROW(camera.info(), InvalidState);
  camera.stop();   // harmless
  camera.close();  // harmless
  camera.open();
  EXPECT_THROW(camera.open(), InvalidState);
}

TEST(V4l2Camera, OptionsAreChecked) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  auto options = emulated_options();
  options.size = {641, 480};
  EXPECT_THROW(V4l2Camera(options, device), InvalidArgument);
  options = emulated_options();
  options.buffer_count = 1;
  EXPECT_THROW(V4l2Camera(options, device), InvalidArgument);
  options = emulated_options();
  options.exposure_ms = -1.0;
  EXPECT_THROW(V4l2Camera(options, device), InvalidArgument);
  options = emulated_options();
  options.fps = 0.0;
  EXPECT_THROW(V4l2Camera(options, device), InvalidArgument);
  EXPECT_THROW(V4l2Camera(emulated_options(), nullptr), InvalidArgument);
}

TEST(V4l2Camera, QueryListsTheDevice) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  const V4l2DeviceInfo info = query_v4l2_device("/dev/video7", device);
  EXPECT_EQ(info.card, "Emulated Webcam");
  EXPECT_EQ(info.driver, "uvcvideo");
  ASSERT_EQ(info.formats.size(), 2u);
  EXPECT_FALSE(info.formats[0].compressed);
  EXPECT_TRUE(info.formats[1].compressed);
  ASSERT_EQ(info.formats[0].sizes.discrete.size(), 3u);
  EXPECT_EQ(info.formats[0].sizes.discrete[2].rates.max_fps(), 10.0);
  EXPECT_TRUE(info.exposure_auto.present);
  EXPECT_EQ(info.exposure_auto.menu_items, (std::vector<int>{V4L2_EXPOSURE_MANUAL, V4L2_EXPOSURE_APERTURE_PRIORITY}));
  EXPECT_EQ(info.gain.value, 64);
  const std::string text = info.to_text();
  EXPECT_NE(text.find("MJPG (Motion-JPEG)"), std::string::npos) << text;
  EXPECT_NE(text.find("1280x720: 10 fps"), std::string::npos) << text;
  EXPECT_EQ(device->open_files(), 0);
}

// Every call the camera makes in a full session, and no other: when the code starts using a new
// call this fails, so that the emulator and the fault tests learn it too.
TEST(V4l2Camera, MakesExactlyTheCallsTheEmulatorCovers) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  auto options = emulated_options();
  options.exposure_ms = 15.0;
  options.gain = 20;
  V4l2Camera camera(options, device);
  camera.open();
  camera.start();
  Frame frame;
  ASSERT_EQ(camera.next(frame, milliseconds(10000)), FrameStatus::kFrame);
  camera.stop();
  camera.close();
  const std::set<std::string> expected = {
      "open", "close", "mmap", "munmap", "poll", "VIDIOC_QUERYCAP", "VIDIOC_ENUM_FMT", "VIDIOC_ENUM_FRAMESIZES",
      "VIDIOC_ENUM_FRAMEINTERVALS", "VIDIOC_S_FMT", "VIDIOC_G_FMT", "VIDIOC_G_PARM", "VIDIOC_S_PARM",
      "VIDIOC_QUERYCTRL", "VIDIOC_QUERYMENU", "VIDIOC_G_CTRL", "VIDIOC_S_CTRL", "VIDIOC_REQBUFS",
      "VIDIOC_QUERYBUF", "VIDIOC_QBUF", "VIDIOC_DQBUF", "VIDIOC_STREAMON", "VIDIOC_STREAMOFF"};
  std::set<std::string> made;
  for (const auto& [name, count] : device->call_counts())
    if (count > 0) made.insert(name);
  EXPECT_EQ(made, expected);
  EXPECT_EQ(device->calls("open"), device->calls("close"));
  EXPECT_EQ(device->calls("mmap"), device->calls("munmap"));
}

}  // namespace
}  // namespace gridlight::testing

// The V4L2 camera against a misbehaving device: every failure the kernel can hand it, and that
// each one ends in a clean error or status with nothing leaked.

#include <fcntl.h>

#include <gtest/gtest.h>

#include <cerrno>

#include "gridlight/core/error.hpp"
#include "v4l2_test_support.hpp"

namespace gridlight::testing {
namespace {

using std::chrono::milliseconds;

class V4l2Faults : public ::testing::Test {
 protected:
  void make(EmulatedDeviceConfig config = EmulatedDeviceConfig::webcam(), V4l2CameraOptions options = emulated_options()) {
    device_ = std::make_shared<EmulatedV4l2Device>(config);
    camera_ = std::make_unique<V4l2Camera>(options, device_);
  }
  void open_and_start() {
    camera_->open();
    camera_->start();
  }
  // The emulator never makes anyone wait, so a long timeout costs nothing and rules out timing.
  FrameStatus next() { return camera_->next(frame_, milliseconds(10000)); }
  // Nothing held in the emulated kernel.
  void expect_released() {
    EXPECT_EQ(device_->open_files(), 0);
    EXPECT_EQ(device_->live_mappings(), 0);
    EXPECT_FALSE(camera_->is_open());
  }
  template <typename E>
  std::string open_error() {
    try {
      camera_->open();
    } catch (const E& e) {
      return e.what();
    }
    ADD_FAILURE() << "open() did not throw";
    return {};
  }

  std::shared_ptr<EmulatedV4l2Device> device_;
  std::unique_ptr<V4l2Camera> camera_;
  Frame frame_;
};

// --- open() ---------------------------------------------------------------------------------

TEST_F(V4l2Faults, MissingDeviceIsAFileErrorWithAHint) {
  make(EmulatedDeviceConfig::webcam(), emulated_options());
  device_->unplug();
  const std::string message = open_error<FileError>();
  EXPECT_NE(message.find("/dev/video7"), std::string::npos) << message;
  EXPECT_NE(message.find("v4l2-ctl --list-devices"), std::string::npos) << message;
}

TEST_F(V4l2Faults, PermissionDeniedNamesTheVideoGroup) {
  make();
  device_->fail_next("open", EACCES);
  EXPECT_NE(open_error<FileError>().find("video"), std::string::npos);
}

TEST_F(V4l2Faults, InterruptedOpenIsRetried) {
  make();
  device_->fail_next("open", EINTR);
  camera_->open();
  EXPECT_EQ(device_->calls("open"), 2);
}

TEST_F(V4l2Faults, NodeWithoutQuerycapIsNotAV4l2Device) {
  make();
  device_->fail_next("VIDIOC_QUERYCAP", ENOTTY);
  EXPECT_NE(open_error<FileError>().find("not a V4L2 device"), std::string::npos);
  expect_released();
}

TEST_F(V4l2Faults, MetadataNodeIsNotACaptureDevice) {
  auto config = EmulatedDeviceConfig::webcam();
  config.device_caps = V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING;  // uvcvideo's second node
  make(config);
  EXPECT_NE(open_error<FileError>().find("not a single-planar video capture device"), std::string::npos);
  expect_released();
}

TEST_F(V4l2Faults, MultiPlanarOnlyDeviceIsNamed) {
  auto config = EmulatedDeviceConfig::webcam();
  config.device_caps = V4L2_CAP_VIDEO_CAPTURE_MPLANE | V4L2_CAP_STREAMING;
  make(config);
  EXPECT_NE(open_error<FileError>().find("multi-planar"), std::string::npos);
}

TEST_F(V4l2Faults, DeviceWithoutStreamingIsRefused) {
  auto config = EmulatedDeviceConfig::webcam();
  config.device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_READWRITE;
  make(config);
  EXPECT_NE(open_error<FileError>().find("streaming"), std::string::npos);
  expect_released();
}

TEST_F(V4l2Faults, DeviceGoneDuringEnumerationIsAFileError) {
  make();
  device_->fail_next("VIDIOC_ENUM_FMT", ENODEV);
  EXPECT_NE(open_error<FileError>().find("went away"), std::string::npos);
  expect_released();
}

TEST_F(V4l2Faults, SFmtEinvalIsAnInvalidArgument) {
  make();
  device_->fail_next("VIDIOC_S_FMT", EINVAL);
  const std::string message = open_error<InvalidArgument>();
  EXPECT_NE(message.find("refused YUYV 640x480"), std::string::npos) << message;
  EXPECT_NE(message.find("EINVAL"), std::string::npos) << message;
  expect_released();
}

TEST_F(V4l2Faults, SFmtThatAdjustsTheSizeIsCaught) {
  auto config = EmulatedDeviceConfig::webcam();
  config.s_fmt_keeps_size = true;  // stays at its default 640x480
  make(config, emulated_options({320, 240}));
  const std::string message = open_error<InvalidArgument>();
  EXPECT_NE(message.find("the driver set YUYV 640x480"), std::string::npos) << message;
  expect_released();
}

TEST_F(V4l2Faults, BusyDeviceIsInvalidState) {
  make();
  device_->fail_next("VIDIOC_S_FMT", EBUSY);
  EXPECT_NE(open_error<InvalidState>().find("another program"), std::string::npos);
  expect_released();
}

TEST_F(V4l2Faults, AnotherOwnerOfTheBuffersIsInvalidState) {
  make();
  // Another process holds the queue.
  const int other = device_->open("/dev/video7", O_RDWR);
  v4l2_requestbuffers request{};
  request.count = 2;
  request.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  request.memory = V4L2_MEMORY_MMAP;
  ASSERT_EQ(device_->ioctl(other, VIDIOC_REQBUFS, &request), 0);
  EXPECT_NE(open_error<InvalidState>().find("busy"), std::string::npos);
  EXPECT_EQ(device_->open_files(), 1);  // only the other one
  device_->close(other);
}

TEST_F(V4l2Faults, InterruptedIoctlIsRetried) {
  make();
  device_->fail_next("VIDIOC_S_FMT", EINTR);
  device_->fail_next("VIDIOC_REQBUFS", EINTR);
  camera_->open();
  EXPECT_EQ(camera_->stats().interrupted_calls, 2u);
  EXPECT_EQ(device_->calls("VIDIOC_S_FMT"), 2);
}

TEST_F(V4l2Faults, ReqbufsOutOfMemoryIsAnError) {
  make();
  device_->fail_next("VIDIOC_REQBUFS", ENOMEM);
  EXPECT_NE(open_error<Error>().find("VIDIOC_REQBUFS"), std::string::npos);
  expect_released();
}

TEST_F(V4l2Faults, ASingleBufferCannotStream) {
  auto config = EmulatedDeviceConfig::webcam();
  config.min_buffers = 1;
  config.max_buffers = 1;
  make(config);
  EXPECT_NE(open_error<Error>().find("at least 2"), std::string::npos);
  expect_released();
  EXPECT_EQ(device_->buffers_allocated(), 0u);
}

TEST_F(V4l2Faults, QuerybufFailureUnmapsWhatWasMapped) {
  make();
  device_->fail_next("VIDIOC_QUERYBUF", EINVAL);
  EXPECT_NE(open_error<Error>().find("VIDIOC_QUERYBUF"), std::string::npos);
  expect_released();
}

TEST_F(V4l2Faults, MmapFailureIsAnError) {
  make();
  device_->fail_next("mmap", ENOMEM);
  EXPECT_NE(open_error<Error>().find("mmap"), std::string::npos);
  expect_released();
  EXPECT_EQ(device_->buffers_allocated(), 0u);
}

TEST_F(V4l2Faults, MmapFailureAfterSomeBuffersUnmapsThem) {
  make();
  device_->fail_next("mmap", ENOMEM, 2);
  EXPECT_THROW(camera_->open(), Error);
  EXPECT_EQ(device_->calls("munmap"), 2);
  expect_released();
}

TEST_F(V4l2Faults, RefusedControlIsANoteOrAnError) {
  auto options = emulated_options();
  options.gain = 10;
  make(EmulatedDeviceConfig::webcam(), options);
  device_->fail_next("VIDIOC_S_CTRL", EBUSY);
  camera_->open();
  ASSERT_EQ(camera_->negotiation().notes.size(), 1u);
  EXPECT_NE(camera_->negotiation().notes[0].find("EBUSY"), std::string::npos);
  camera_->close();

  options.require_controls = true;
  make(EmulatedDeviceConfig::webcam(), options);
  device_->fail_next("VIDIOC_S_CTRL", EBUSY);
  EXPECT_NE(open_error<InvalidArgument>().find("gain"), std::string::npos);
  expect_released();
}

// --- start() --------------------------------------------------------------------------------

TEST_F(V4l2Faults, StreamonWithoutBandwidthCanBeRetried) {
  make();
  camera_->open();
  device_->fail_next("VIDIOC_STREAMON", ENOSPC);
  try {
    camera_->start();
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bandwidth"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(camera_->is_started());
  camera_->start();
  EXPECT_EQ(next(), FrameStatus::kFrame);
}

TEST_F(V4l2Faults, DeviceGoneAtStartIsAFileErrorAndCloses) {
  make();
  camera_->open();
  device_->fail_next("VIDIOC_QBUF", ENODEV);
  EXPECT_THROW(camera_->start(), FileError);
  expect_released();
}

TEST_F(V4l2Faults, RefusedQbufAtStartCanBeRetried) {
  make();
  camera_->open();
  device_->fail_next("VIDIOC_QBUF", EINVAL, 2);  // two buffers are queued by then
  EXPECT_THROW(camera_->start(), Error);
  EXPECT_TRUE(camera_->is_open());
  camera_->start();  // every buffer was handed back, so all can be queued again
  EXPECT_EQ(next(), FrameStatus::kFrame);
}

// --- next() ---------------------------------------------------------------------------------

TEST_F(V4l2Faults, InterruptedPollAndDqbufAreRetried) {
  make();
  open_and_start();
  device_->script({Event::kPollInterrupted, Event::kDqbufInterrupted, Event::kFrame});
  ASSERT_EQ(next(), FrameStatus::kFrame);
  EXPECT_EQ(frame_.sequence, 0u);
  EXPECT_EQ(camera_->stats().interrupted_calls, 2u);
}

TEST_F(V4l2Faults, SpuriousWakeupWaitsAgain) {
  make();
  open_and_start();
  device_->script({Event::kSpuriousWakeup, Event::kFrame});
  ASSERT_EQ(next(), FrameStatus::kFrame);
  EXPECT_EQ(camera_->stats().spurious_wakeups, 1u);
  EXPECT_EQ(device_->calls("VIDIOC_DQBUF"), 2);
}

TEST_F(V4l2Faults, StallIsATimeoutAndTheStreamGoesOn) {
  make();
  open_and_start();
  device_->script({Event::kStall, Event::kFrame});
  EXPECT_EQ(next(), FrameStatus::kTimeout);
  EXPECT_TRUE(camera_->is_started());
  EXPECT_EQ(next(), FrameStatus::kFrame);
  EXPECT_EQ(camera_->stats().timeouts, 1u);
}

TEST_F(V4l2Faults, StalledStreamRestartsWithStopAndStart) {
  make();
  open_and_start();
  device_->script({Event::kStall, Event::kStall});
  EXPECT_EQ(next(), FrameStatus::kTimeout);
  camera_->stop();
  device_->script({});
  camera_->start();
  EXPECT_EQ(next(), FrameStatus::kFrame);
}

TEST_F(V4l2Faults, ShortAndCorruptMjpegFramesAreDropped) {
  make(EmulatedDeviceConfig::webcam(), emulated_options({1280, 720}));
  open_and_start();
  ASSERT_EQ(fourcc_to_string(camera_->negotiation().fourcc), "MJPG");
  device_->script({Event::kShortFrame, Event::kCorruptJpeg, Event::kEmptyFrame, Event::kErrorFlag, Event::kFrame});
  ASSERT_EQ(next(), FrameStatus::kFrame);
  EXPECT_EQ(frame_.sequence, 4u);  // the four broken ones were dropped
  const cv::Mat expected = EmulatedV4l2Device::expected_image({1280, 720}, 4);
  EXPECT_LT(mean_abs_diff(frame_.image, expected), 2.0);
  const auto& stats = camera_->stats();
  // A truncated JPEG decodes with a warning: it counts as corrupt, like garbage does.
  EXPECT_EQ(stats.dropped_corrupt, 2u);
  EXPECT_EQ(stats.dropped_short, 1u);
  EXPECT_EQ(stats.dropped_error_flag, 1u);
  EXPECT_EQ(stats.frames, 1u);
  EXPECT_EQ(device_->calls("VIDIOC_QBUF"), 4 + 5);  // every dropped buffer went back to the driver
}

TEST_F(V4l2Faults, ShortYuyvFrameIsDropped) {
  make();
  open_and_start();
  device_->script({Event::kShortFrame, Event::kFrame});
  ASSERT_EQ(next(), FrameStatus::kFrame);
  EXPECT_EQ(frame_.sequence, 1u);
  EXPECT_EQ(camera_->stats().dropped_short, 1u);
}

TEST_F(V4l2Faults, OnlyBrokenFramesMeanATimeout) {
  make(EmulatedDeviceConfig::webcam(), emulated_options({1280, 720}));
  open_and_start();
  device_->script({Event::kCorruptJpeg, Event::kCorruptJpeg, Event::kCorruptJpeg});
  // With no time to wait, one broken frame uses up the timeout.
  EXPECT_EQ(camera_->next(frame_, milliseconds(0)), FrameStatus::kTimeout);
  EXPECT_GE(camera_->stats().dropped_corrupt, 1u);
  EXPECT_EQ(camera_->stats().frames, 0u);
}

TEST_F(V4l2Faults, SkippedSequenceNumbersCountAsGaps) {
  make();
  open_and_start();
  device_->script({Event::kFrame, Event::kSkipSequence, Event::kFrame});
  ASSERT_EQ(next(), FrameStatus::kFrame);
  ASSERT_EQ(next(), FrameStatus::kFrame);
  EXPECT_EQ(frame_.sequence, 2u);
  EXPECT_EQ(camera_->stats().sequence_gaps, 1u);
}

TEST_F(V4l2Faults, UnplugMidStreamIsDeviceLostAndTheCameraReopens) {
  make();
  open_and_start();
  device_->script({Event::kFrame, Event::kFrame, Event::kUnplug});
  ASSERT_EQ(next(), FrameStatus::kFrame);
  ASSERT_EQ(next(), FrameStatus::kFrame);
  EXPECT_EQ(next(), FrameStatus::kDeviceLost);
  EXPECT_NE(camera_->last_error().find("hung up"), std::string::npos) << camera_->last_error();
  expect_released();
  EXPECT_THROW(camera_->next(frame_, milliseconds(1)), InvalidState);
  EXPECT_THROW(camera_->open(), FileError);  // still unplugged

  device_->replug();
  open_and_start();
  ASSERT_EQ(next(), FrameStatus::kFrame) << camera_->last_error();
  EXPECT_EQ(frame_.sequence, 0u);
  EXPECT_TRUE(camera_->last_error().empty());
}

TEST_F(V4l2Faults, DqbufEnodevIsDeviceLost) {
  make();
  open_and_start();
  device_->fail_next("VIDIOC_DQBUF", ENODEV);
  EXPECT_EQ(next(), FrameStatus::kDeviceLost);
  EXPECT_NE(camera_->last_error().find("ENODEV"), std::string::npos);
  expect_released();
}

TEST_F(V4l2Faults, DqbufEioIsDeviceLost) {
  make();
  open_and_start();
  device_->fail_next("VIDIOC_DQBUF", EIO);
  EXPECT_EQ(next(), FrameStatus::kDeviceLost);
  expect_released();
}

TEST_F(V4l2Faults, RequeueEnodevIsDeviceLost) {
  make();
  open_and_start();
  device_->fail_next("VIDIOC_QBUF", ENODEV);
  EXPECT_EQ(next(), FrameStatus::kDeviceLost);
  EXPECT_NE(camera_->last_error().find("VIDIOC_QBUF"), std::string::npos);
  expect_released();
}

TEST_F(V4l2Faults, ProtocolViolationIsAnErrorNamingTheCall) {
  make();
  open_and_start();
  device_->fail_next("VIDIOC_DQBUF", EINVAL);
  try {
    next();
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("VIDIOC_DQBUF"), std::string::npos);
  }
  camera_->close();
  expect_released();
}

TEST_F(V4l2Faults, PollFailureIsAnError) {
  make();
  open_and_start();
  device_->fail_next("poll", ENOMEM);
  EXPECT_THROW(next(), Error);
  EXPECT_TRUE(camera_->is_open());
}

// --- stop() and close() ---------------------------------------------------------------------

TEST_F(V4l2Faults, StreamoffOnAGoneDeviceCloses) {
  make();
  open_and_start();
  device_->fail_next("VIDIOC_STREAMOFF", ENODEV);
  camera_->stop();
  expect_released();
}

TEST_F(V4l2Faults, CloseAfterUnplugReleasesEverything) {
  make();
  open_and_start();
  device_->unplug();
  camera_->close();
  expect_released();
}

TEST_F(V4l2Faults, DestructorReleasesAStreamingCamera) {
  make();
  open_and_start();
  camera_.reset();
  EXPECT_EQ(device_->open_files(), 0);
  EXPECT_EQ(device_->live_mappings(), 0);
  EXPECT_FALSE(device_->streaming());
}

}  // namespace
}  // namespace gridlight::testing

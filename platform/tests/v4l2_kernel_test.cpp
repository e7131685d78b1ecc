// The real kernel path, on what every Linux machine has. With GRIDLIGHT_TEST_V4L2_DEVICE set
// (e.g. /dev/video0) it also streams from that camera: the check for a machine with a webcam.

#include <gtest/gtest.h>

#include <cstdlib>

#include "gridlight/core/error.hpp"
#include "gridlight/platform/v4l2_camera.hpp"

namespace gridlight {
namespace {

TEST(V4l2Kernel, NonV4l2NodeIsRefused) {
  try {
    query_v4l2_device("/dev/null");
    FAIL() << "expected FileError";
  } catch (const FileError& e) {
    EXPECT_EQ(e.path(), "/dev/null");
    EXPECT_NE(std::string(e.what()).find("not a V4L2 device"), std::string::npos) << e.what();
  }
}

TEST(V4l2Kernel, MissingNodeIsAFileError) {
  V4l2CameraOptions options;
  options.device = "/dev/gridlight-no-such-camera";
  V4l2Camera camera(options);
  EXPECT_THROW(camera.open(), FileError);
  EXPECT_FALSE(camera.is_open());
}

TEST(V4l2Kernel, RealCameraStreams) {
  const char* path = std::getenv("GRIDLIGHT_TEST_V4L2_DEVICE");
  if (!path) GTEST_SKIP() << "set GRIDLIGHT_TEST_V4L2_DEVICE=/dev/videoN to test a real camera";
  const V4l2DeviceInfo info = query_v4l2_device(path);
  std::cout << info.to_text();
  V4l2CameraOptions options;
  options.device = path;
  if (const char* size = std::getenv("GRIDLIGHT_TEST_V4L2_SIZE")) {
    int w = 0, h = 0;
    ASSERT_EQ(std::sscanf(size, "%dx%d", &w, &h), 2) << "GRIDLIGHT_TEST_V4L2_SIZE=WIDTHxHEIGHT";
    options.size = {w, h};
  }
  options.exposure_ms = 15.0;
  V4l2Camera camera(options);
  camera.open();
  std::cout << camera.info().description << "\n";
  for (const auto& note : camera.negotiation().notes) std::cout << "note: " << note << "\n";
  camera.start();
  Frame frame;
  double previous = -1.0;
  for (int n = 0; n < 30; ++n) {
    ASSERT_EQ(camera.next(frame, std::chrono::milliseconds(2000)), FrameStatus::kFrame) << camera.last_error();
    EXPECT_EQ(frame.image.size(), options.size);
    EXPECT_GT(frame.timestamp, previous);
    previous = frame.timestamp;
  }
  const auto& stats = camera.stats();
  std::cout << "frames " << stats.frames << ", dropped " << stats.dropped_corrupt + stats.dropped_short + stats.dropped_error_flag
            << ", sequence gaps " << stats.sequence_gaps << "\n";
}

}  // namespace
}  // namespace gridlight

// Frame sequences to video through the C ABI: the file reads back, and every misuse is refused.

#include <gtest/gtest.h>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include "gridlight/gridlight.h"

namespace fs = std::filesystem;

namespace {

std::string last_error() { return gridlight_last_error_message(); }

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("gridlight_capi_video_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

TEST(CapiVideoWriter, WritesFramesThatReadBackInOrder) {
  const fs::path dir = scratch("ok");
  const std::string path = (dir / "out.avi").string();
  gridlight_video_writer* writer = nullptr;
  ASSERT_EQ(gridlight_video_writer_create(path.c_str(), 64, 48, 10.0, &writer), GRIDLIGHT_OK) << last_error();
  std::vector<uint8_t> grey(64 * 48);
  for (int i = 0; i < 5; ++i) {
    std::fill(grey.begin(), grey.end(), static_cast<uint8_t>(40 * i + 20));
    const gridlight_image_view v = {grey.data(), 64, 48, 64, GRIDLIGHT_PIXEL_GRAY8, 0.1 * i};
    ASSERT_EQ(gridlight_video_writer_write(writer, &v), GRIDLIGHT_OK) << last_error();
  }
  ASSERT_EQ(gridlight_video_writer_finish(writer), GRIDLIGHT_OK) << last_error();
  const gridlight_image_view late = {grey.data(), 64, 48, 64, GRIDLIGHT_PIXEL_GRAY8, 0.0};
  EXPECT_EQ(gridlight_video_writer_write(writer, &late), GRIDLIGHT_ERROR_INVALID_STATE);
  EXPECT_EQ(gridlight_video_writer_finish(writer), GRIDLIGHT_ERROR_INVALID_STATE);
  gridlight_video_writer_destroy(writer);

  cv::VideoCapture capture(path);
  ASSERT_TRUE(capture.isOpened());
  cv::Mat frame;
  int n = 0;
  while (capture.read(frame)) {
    ASSERT_EQ(frame.cols, 64);
    ASSERT_EQ(frame.rows, 48);
    // Motion JPEG is lossy, but a flat grey survives within a few levels.
    EXPECT_NEAR(cv::mean(frame)[1], 40 * n + 20, 3.0) << "frame " << n;
    ++n;
  }
  EXPECT_EQ(n, 5);
  fs::remove_all(dir);
}

TEST(CapiVideoWriter, RefusesBadArguments) {
  const fs::path dir = scratch("bad");
  const std::string path = (dir / "out.avi").string();
  gridlight_video_writer* writer = reinterpret_cast<gridlight_video_writer*>(&writer);
  EXPECT_EQ(gridlight_video_writer_create(nullptr, 64, 48, 10.0, &writer), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(writer, nullptr);
  EXPECT_EQ(gridlight_video_writer_create("", 64, 48, 10.0, &writer), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_video_writer_create(path.c_str(), 64, 48, 10.0, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_video_writer_create(path.c_str(), 0, 48, 10.0, &writer), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_video_writer_create(path.c_str(), 100000, 100000, 10.0, &writer), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("100000x100000"), std::string::npos) << last_error();
  EXPECT_EQ(gridlight_video_writer_create(path.c_str(), 64, 48, 0.0, &writer), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_video_writer_create(path.c_str(), 64, 48, std::nan(""), &writer), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  const std::string missing = (dir / "no" / "such" / "folder" / "out.avi").string();
  EXPECT_EQ(gridlight_video_writer_create(missing.c_str(), 64, 48, 10.0, &writer), GRIDLIGHT_ERROR_FILE);
  EXPECT_NE(last_error().find(missing), std::string::npos) << last_error();

  ASSERT_EQ(gridlight_video_writer_create(path.c_str(), 64, 48, 10.0, &writer), GRIDLIGHT_OK) << last_error();
  std::vector<uint8_t> bgr(32 * 24 * 3);
  const gridlight_image_view small = {bgr.data(), 32, 24, 32 * 3, GRIDLIGHT_PIXEL_BGR8, 0.0};
  EXPECT_EQ(gridlight_video_writer_write(writer, &small), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("32x24"), std::string::npos) << last_error();
  EXPECT_EQ(gridlight_video_writer_write(writer, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  const gridlight_image_view short_stride = {bgr.data(), 64, 48, 10, GRIDLIGHT_PIXEL_BGR8, 0.0};
  EXPECT_EQ(gridlight_video_writer_write(writer, &short_stride), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_video_writer_write(nullptr, &small), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_video_writer_finish(nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  // destroy() closes an unfinished writer; destroy(NULL) does nothing.
  gridlight_video_writer_destroy(writer);
  gridlight_video_writer_destroy(nullptr);
  fs::remove_all(dir);
}

}  // namespace

#include <gtest/gtest.h>

#include <opencv2/videoio.hpp>

#include "gridlight/core/error.hpp"
#include "gridlight/platform/video_file_source.hpp"
#include "platform_test_support.hpp"

namespace gridlight::testing {
namespace {

using std::chrono::milliseconds;

cv::Mat picture(int n) {
  cv::Mat image(48, 64, CV_8UC3);
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x)
      image.at<cv::Vec3b>(y, x) = cv::Vec3b(std::uint8_t(x * 4), std::uint8_t(y * 5), std::uint8_t((40 * n) % 256));
  return image;
}

double mean_diff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  const cv::Scalar m = cv::mean(d);
  return (m[0] + m[1] + m[2]) / 3;
}

// Motion-JPEG in AVI: FFmpeg always has it.
std::string write_video(const ScratchFolder& folder, int frames, double fps) {
  const std::string path = folder / "clip.avi";
  cv::VideoWriter writer(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, cv::Size(64, 48));
  if (!writer.isOpened()) return {};
  for (int n = 0; n < frames; ++n) writer.write(picture(n));
  return path;
}

TEST(VideoFileSource, DecodesEveryFrameThenEndsTheStream) {
  ScratchFolder folder("video");
  const std::string path = write_video(folder, 8, 25.0);
  ASSERT_FALSE(path.empty()) << "OpenCV's FFmpeg backend cannot write MJPG/AVI";
  VideoFileOptions options;
  options.path = path;
  VideoFileSource source(options);
  source.open();
  const SourceInfo info = source.info();
  EXPECT_EQ(info.image_size, cv::Size(64, 48));
  EXPECT_DOUBLE_EQ(info.fps, 25.0);
  EXPECT_EQ(info.frame_count, 8);
  source.start();
  for (int n = 0; n < 8; ++n) {
    Frame frame;
    ASSERT_EQ(source.next(frame, milliseconds(-1)), FrameStatus::kFrame) << n;
    EXPECT_EQ(frame.sequence, std::uint64_t(n));
    EXPECT_DOUBLE_EQ(frame.timestamp, n / 25.0);
    ASSERT_EQ(frame.image.type(), CV_8UC3);
    EXPECT_LT(mean_diff(frame.image, picture(n)), 3.0) << n;
    EXPECT_GT(mean_diff(frame.image, picture(n + 1)), 8.0) << n;  // the comparison can fail
  }
  Frame frame;
  EXPECT_EQ(source.next(frame, milliseconds(0)), FrameStatus::kEndOfStream);
}

TEST(VideoFileSource, RateCanBeOverridden) {
  ScratchFolder folder("video-rate");
  const std::string path = write_video(folder, 2, 25.0);
  ASSERT_FALSE(path.empty());
  VideoFileOptions options;
  options.path = path;
  options.fps = 5.0;
  VideoFileSource source(options);
  source.open();
  source.start();
  Frame frame;
  ASSERT_EQ(source.next(frame, milliseconds(-1)), FrameStatus::kFrame);
  ASSERT_EQ(source.next(frame, milliseconds(-1)), FrameStatus::kFrame);
  EXPECT_DOUBLE_EQ(frame.timestamp, 0.2);
}

TEST(VideoFileSource, MissingOrBrokenFileIsAFileError) {
  ScratchFolder folder("video-bad");
  VideoFileOptions options;
  options.path = folder / "missing.mp4";
  VideoFileSource missing(options);
  EXPECT_THROW(missing.open(), FileError);
  write_text(folder / "broken.mp4", "no video in here");
  options.path = folder / "broken.mp4";
  VideoFileSource broken(options);
  EXPECT_THROW(broken.open(), FileError);
  EXPECT_FALSE(broken.is_open());
  options.fps = -1.0;
  EXPECT_THROW(VideoFileSource{options}, InvalidArgument);
}

}  // namespace
}  // namespace gridlight::testing

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "gridlight/core/error.hpp"
#include "gridlight/platform/recording.hpp"
#include "gridlight/platform/source_factory.hpp"
#include "platform_test_support.hpp"

namespace gridlight::testing {
namespace {

TEST(SourceFactory, ClassifiesByWhatThePathIs) {
  ScratchFolder scratch("factory");
  std::filesystem::create_directories(scratch / "images");
  cv::imwrite(scratch / "images/0.png", cv::Mat(4, 4, CV_8UC3, cv::Scalar::all(9)));
  write_text(scratch / "clip.mp4", "x");
  {
    RecordingOptions options;
    options.folder = scratch / "session";
    SessionRecorder recorder(options);
  }
  EXPECT_EQ(classify_source("/dev/video0"), SourceKind::kV4l2Camera);  // need not exist yet
  EXPECT_EQ(classify_source("/dev/null"), SourceKind::kV4l2Camera);    // a character device
  EXPECT_EQ(classify_source(scratch / "images"), SourceKind::kImageFolder);
  EXPECT_EQ(classify_source(scratch / "session"), SourceKind::kReplay);
  EXPECT_EQ(classify_source(scratch / "clip.mp4"), SourceKind::kVideoFile);
  EXPECT_THROW(classify_source(scratch / "nothing"), FileError);
  EXPECT_THROW(classify_source(""), InvalidArgument);
}

TEST(SourceFactory, BuildsASourceThatOpens) {
  ScratchFolder scratch("factory-open");
  cv::imwrite(scratch / "0.png", cv::Mat(6, 8, CV_8UC3, cv::Scalar::all(9)));
  SourceRequest request;
  request.spec = scratch.path();
  request.fps = 12.0;
  auto source = make_frame_source(request);
  source->open();
  EXPECT_EQ(source->info().image_size, cv::Size(8, 6));
  EXPECT_DOUBLE_EQ(source->info().fps, 12.0);

  request.spec = "/dev/gridlight-no-such-camera";
  auto camera = make_frame_source(request);
  EXPECT_THROW(camera->open(), FileError);
}

}  // namespace
}  // namespace gridlight::testing

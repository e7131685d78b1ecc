#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "gridlight/core/error.hpp"
#include "gridlight/platform/image_folder_source.hpp"
#include "platform_test_support.hpp"

namespace gridlight::testing {
namespace {

using std::chrono::milliseconds;

cv::Mat solid(cv::Size size, int level) { return cv::Mat(size, CV_8UC3, cv::Scalar(level, 255 - level, 7)); }

ImageFolderOptions options_for(const std::string& folder, double fps = 10.0) {
  ImageFolderOptions options;
  options.folder = folder;
  options.fps = fps;
  return options;
}

TEST(ImageFolderSource, DeliversImagesInNameOrderWithTimestampsFromTheRate) {
  ScratchFolder folder("folder-order");
  cv::imwrite(folder / "000010.png", solid({32, 24}, 30));
  cv::imwrite(folder / "000001.png", solid({32, 24}, 10));
  cv::imwrite(folder / "000002.PNG", solid({32, 24}, 20));
  write_text(folder / "notes.txt", "not an image");
  ImageFolderSource source(options_for(folder.path(), 10.0));
  source.open();
  EXPECT_EQ(source.info().frame_count, 3);
  EXPECT_EQ(source.info().image_size, cv::Size(32, 24));
  source.start();
  const int levels[] = {10, 20, 30};
  for (int n = 0; n < 3; ++n) {
    Frame frame;
    ASSERT_EQ(source.next(frame, milliseconds(-1)), FrameStatus::kFrame);
    EXPECT_EQ(frame.sequence, std::uint64_t(n));
    EXPECT_DOUBLE_EQ(frame.timestamp, n / 10.0);
    EXPECT_TRUE(identical(frame.image, solid({32, 24}, levels[n]))) << "frame " << n;
    EXPECT_FALSE(frame.cam_from_world);
  }
  Frame frame;
  EXPECT_EQ(source.next(frame, milliseconds(0)), FrameStatus::kEndOfStream);
  EXPECT_EQ(source.next(frame, milliseconds(0)), FrameStatus::kEndOfStream);
}

TEST(ImageFolderSource, GreyImagesBecomeBgr) {
  ScratchFolder folder("folder-grey");
  cv::imwrite(folder / "a.png", cv::Mat(8, 8, CV_8UC1, cv::Scalar(77)));
  ImageFolderSource source(options_for(folder.path()));
  source.open();
  source.start();
  Frame frame;
  ASSERT_EQ(source.next(frame, milliseconds(0)), FrameStatus::kFrame);
  EXPECT_TRUE(identical(frame.image, cv::Mat(8, 8, CV_8UC3, cv::Scalar(77, 77, 77))));
}

TEST(ImageFolderSource, StopAndStartResumeWhereItWas) {
  ScratchFolder folder("folder-resume");
  for (int i = 0; i < 3; ++i) cv::imwrite(folder / ("f" + std::to_string(i) + ".png"), solid({4, 4}, i));
  ImageFolderSource source(options_for(folder.path()));
  source.open();
  source.start();
  Frame frame;
  ASSERT_EQ(source.next(frame, milliseconds(0)), FrameStatus::kFrame);
  source.stop();
  EXPECT_THROW(source.next(frame, milliseconds(0)), InvalidState);
  source.start();
  ASSERT_EQ(source.next(frame, milliseconds(0)), FrameStatus::kFrame);
  EXPECT_EQ(frame.sequence, 1u);
  source.close();
  source.open();  // open again starts from the first image
  source.start();
  ASSERT_EQ(source.next(frame, milliseconds(0)), FrameStatus::kFrame);
  EXPECT_EQ(frame.sequence, 0u);
}

TEST(ImageFolderSource, MissingOrEmptyFolderIsAFileError) {
  ScratchFolder folder("folder-empty");
  ImageFolderSource missing(options_for(folder / "nope"));
  EXPECT_THROW(missing.open(), FileError);
  write_text(folder / "readme.txt", "x");
  ImageFolderSource empty(options_for(folder.path()));
  try {
    empty.open();
    FAIL() << "expected FileError";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("no images"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(empty.is_open());
}

TEST(ImageFolderSource, UndecodableOrOddSizedImagesAreFileErrors) {
  ScratchFolder folder("folder-bad");
  write_text(folder / "0.png", "this is no png");
  ImageFolderSource first_bad(options_for(folder.path()));
  EXPECT_THROW(first_bad.open(), FileError);

  write_text(folder / "0.png", "");
  std::filesystem::remove(folder / "0.png");
  cv::imwrite(folder / "1.png", solid({16, 16}, 1));
  cv::imwrite(folder / "2.png", solid({8, 8}, 2));
  write_text(folder / "3.png", "broken");
  ImageFolderSource source(options_for(folder.path()));
  source.open();
  source.start();
  Frame frame;
  ASSERT_EQ(source.next(frame, milliseconds(0)), FrameStatus::kFrame);
  try {
    source.next(frame, milliseconds(0));
    FAIL() << "expected FileError";
  } catch (const FileError& e) {
    EXPECT_NE(e.path().find("2.png"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("8x8"), std::string::npos) << e.what();
  }
}

TEST(ImageFolderSource, OptionsAreChecked) {
  EXPECT_THROW(ImageFolderSource(options_for("")), InvalidArgument);
  EXPECT_THROW(ImageFolderSource(options_for("/tmp", 0.0)), InvalidArgument);
  ImageFolderSource source(options_for("/tmp"));
  Frame frame;
  EXPECT_THROW(source.start(), InvalidState);
  EXPECT_THROW(source.info(), InvalidState);
}

}  // namespace
}  // namespace gridlight::testing

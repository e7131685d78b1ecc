// A damaged recording gives a FileError that names the file and the key, never a half replay.

#include <gtest/gtest.h>

#include <filesystem>

#include "gridlight/core/error.hpp"
#include "gridlight/platform/recording.hpp"
#include "gridlight/platform/replay_source.hpp"
#include "platform_test_support.hpp"

namespace gridlight::testing {
namespace {

using std::chrono::milliseconds;

class ReplayErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    RecordingOptions options;
    options.folder = folder();
    SessionRecorder recorder(options);
    for (int n = 0; n < 2; ++n) {
      Frame frame;
      frame.image = cv::Mat(4, 4, CV_8UC3, cv::Scalar::all(n));
      frame.timestamp = n * 0.5;
      frame.sequence = std::uint64_t(n);
      frame.cam_from_world = RigidTransform();
      recorder.write(frame);
    }
  }
  std::string folder() const { return scratch_ / "s"; }
  std::string file(const std::string& name) const { return folder() + "/" + name; }
  // The FileError open() throws.
  FileError open_error() {
    ReplayOptions options;
    options.folder = folder();
    ReplaySource replay(options);
    try {
      replay.open();
    } catch (const FileError& e) {
      EXPECT_FALSE(replay.is_open());
      return e;
    }
    ADD_FAILURE() << "open() did not throw";
    return FileError("", "", "");
  }
  void edit_manifest(const std::string& from, const std::string& to) {
    std::string text = read_text(file("manifest.yml"));
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from << " not in\n" << text;
    text.replace(at, from.size(), to);
    write_text(file("manifest.yml"), text);
  }
  ScratchFolder scratch_{"replay-errors"};
};

TEST_F(ReplayErrors, TheUndamagedRecordingReplays) {
  ReplayOptions options;
  options.folder = folder();
  ReplaySource replay(options);
  replay.open();
  EXPECT_EQ(replay.info().frame_count, 2);
}

TEST_F(ReplayErrors, MissingManifest) {
  std::filesystem::remove(file("manifest.yml"));
  const FileError e = open_error();
  EXPECT_EQ(e.path(), file("manifest.yml"));
  EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos);
}

TEST_F(ReplayErrors, ManifestThatIsNotYaml) {
  write_text(file("manifest.yml"), "%YAML:1.0\n---\nformat: [ unclosed\n  : : :\n");
  EXPECT_EQ(open_error().path(), file("manifest.yml"));
}

TEST_F(ReplayErrors, EmptyManifest) {
  write_text(file("manifest.yml"), "");
  EXPECT_EQ(open_error().path(), file("manifest.yml"));
}

TEST_F(ReplayErrors, ManifestOfAnotherFormat) {
  edit_manifest("gridlight-recording", "gridlight-rig");
  EXPECT_EQ(open_error().key(), "format");
}

TEST_F(ReplayErrors, ManifestOfANewerVersion) {
  edit_manifest("version: 1", "version: 7");
  const FileError e = open_error();
  EXPECT_EQ(e.key(), "version");
  EXPECT_NE(std::string(e.what()).find("newer"), std::string::npos);
}

TEST_F(ReplayErrors, ManifestWithoutImageSize) {
  edit_manifest("image_size", "image_sighs");
  EXPECT_EQ(open_error().key(), "image_size");
}

TEST_F(ReplayErrors, FrameCountThatDisagreesWithTheRows) {
  edit_manifest("frame_count: 2", "frame_count: 3");
  EXPECT_EQ(open_error().key(), "frame_count");
}

TEST_F(ReplayErrors, MissingTimestamps) {
  std::filesystem::remove(file("timestamps.csv"));
  EXPECT_EQ(open_error().path(), file("timestamps.csv"));
}

TEST_F(ReplayErrors, TimestampRowThatIsNotANumber) {
  write_text(file("timestamps.csv"), "index,sequence,timestamp\n0,0,0\n1,1,half past\n");
  const FileError e = open_error();
  EXPECT_EQ(e.path(), file("timestamps.csv"));
  EXPECT_EQ(e.key(), "line 3");
}

TEST_F(ReplayErrors, TimestampRowsOutOfOrder) {
  write_text(file("timestamps.csv"), "index,sequence,timestamp\n1,0,0\n0,1,0.5\n");
  EXPECT_EQ(open_error().key(), "line 2");
}

TEST_F(ReplayErrors, CompleteRecordingWithACutLine) {
  write_text(file("timestamps.csv"), "index,sequence,timestamp\n0,0,0\n1,1,0.5");
  EXPECT_EQ(open_error().key(), "line 3");
}

TEST_F(ReplayErrors, PoseRowWithTooFewFields) {
  write_text(file("poses.csv"), std::string(read_text(file("poses.csv"))) + "1,0.5,1,0,0\n");
  EXPECT_EQ(open_error().path(), file("poses.csv"));
}

TEST_F(ReplayErrors, RigFileThatDoesNotLoad) {
  edit_manifest("rig: \"\"", "rig: \"rig.yml\"");
  write_text(file("rig.yml"), "%YAML:1.0\n---\nformat: gridlight-rig\n");
  EXPECT_NE(open_error().path().find("rig.yml"), std::string::npos);
}

TEST_F(ReplayErrors, MissingFrameImageIsAFileErrorWhenItsTurnComes) {
  std::filesystem::remove(file("frames/000001.png"));
  ReplayOptions options;
  options.folder = folder();
  ReplaySource replay(options);
  replay.open();
  replay.start();
  Frame frame;
  ASSERT_EQ(replay.next(frame, milliseconds(0)), FrameStatus::kFrame);
  try {
    replay.next(frame, milliseconds(0));
    FAIL() << "expected FileError";
  } catch (const FileError& e) {
    EXPECT_NE(e.path().find("000001.png"), std::string::npos);
  }
}

}  // namespace
}  // namespace gridlight::testing

// Recording a session and replaying it: the same frames, time stamps, sequence numbers, poses,
// rig and pattern come back.

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <fstream>

#include "gridlight/core/error.hpp"
#include "gridlight/platform/recording.hpp"
#include "gridlight/platform/replay_source.hpp"
#include "gridlight/platform/virtual_rig_source.hpp"
#include "gridlight/sim/trajectory.hpp"
#include "platform_test_support.hpp"

namespace gridlight::testing {
namespace {

using std::chrono::milliseconds;

RecordingOptions recording_at(const std::string& folder) {
  RecordingOptions options;
  options.folder = folder;
  options.source_description = "virtual rig (test)";
  return options;
}

std::vector<Frame> replay_all(const std::string& folder, Pacing pacing = Pacing::kAsFastAsPossible) {
  ReplayOptions options;
  options.folder = folder;
  options.pacing = pacing;
  ReplaySource replay(options);
  replay.open();
  replay.start();
  std::vector<Frame> frames;
  for (;;) {
    Frame frame;
    const FrameStatus status = replay.next(frame, milliseconds(-1));
    if (status == FrameStatus::kEndOfStream) break;
    EXPECT_EQ(status, FrameStatus::kFrame);
    frames.push_back(frame);
  }
  return frames;
}

TEST(Recording, VirtualRigRunReplaysIdentically) {
  ScratchFolder scratch("record-replay");
  const auto rig = small_virtual_rig();
  sim::OrbitOptions orbit;
  orbit.frames = 6;
  VirtualRigSource source(rig, sim::orbit_trajectory(cv::Vec3d(0, 0, 1150), orbit));
  write_text(scratch / "pattern.yml", "%YAML:1.0\n---\nformat: gridlight-pattern\nstripe_width: 3\n");

  std::vector<Frame> recorded;
  {
    SessionRecorder recorder(recording_at(scratch / "session"));
    recorder.save_rig(rig->rig());
    recorder.copy_pattern_descriptor(scratch / "pattern.yml");
    source.open();
    source.start();
    Frame frame;
    while (source.next(frame, milliseconds(-1)) == FrameStatus::kFrame) {
      recorder.write(frame);
      recorded.push_back(frame);
      frame = Frame();  // the recorder must not rely on the caller keeping the pixels
    }
    EXPECT_EQ(recorder.frame_count(), 6);
    recorder.finish();
  }

  const RecordingManifest manifest = read_recording_manifest(scratch / "session");
  EXPECT_EQ(manifest.version, kRecordingFormatVersion);
  EXPECT_TRUE(manifest.complete);
  EXPECT_EQ(manifest.frame_count, 6);
  EXPECT_EQ(manifest.image_size, cv::Size(160, 120));
  EXPECT_EQ(manifest.source, "virtual rig (test)");
  EXPECT_EQ(manifest.poses_file, "poses.csv");
  EXPECT_EQ(manifest.created.size(), 20u);  // 2026-12-13T18:00:00Z

  const std::vector<Frame> replayed = replay_all(scratch / "session");
  ASSERT_EQ(replayed.size(), recorded.size());
  for (std::size_t n = 0; n < recorded.size(); ++n) {
    EXPECT_TRUE(identical(replayed[n].image, recorded[n].image)) << n;
    EXPECT_EQ(replayed[n].timestamp, recorded[n].timestamp) << n;  // bit-identical doubles
    EXPECT_EQ(replayed[n].sequence, recorded[n].sequence) << n;
    ASSERT_TRUE(replayed[n].cam_from_world);
    EXPECT_EQ(cv::norm(replayed[n].cam_from_world->R, recorded[n].cam_from_world->R, cv::NORM_INF), 0.0) << n;
    EXPECT_EQ(replayed[n].cam_from_world->t, recorded[n].cam_from_world->t) << n;
  }

  ReplayOptions options;
  options.folder = scratch / "session";
  ReplaySource replay(options);
  replay.open();
  ASSERT_TRUE(replay.rig());
  EXPECT_NEAR(replay.rig()->camera.fx, rig->rig().camera.fx, 1e-9);
  EXPECT_EQ(replay.rig()->camera.image_size, cv::Size(160, 120));
  EXPECT_EQ(read_text(replay.pattern_descriptor_path()), read_text(scratch / "pattern.yml"));
  EXPECT_EQ(replay.info().frame_count, 6);
}

TEST(Recording, CameraLikeTimestampsAndSequenceGapsSurvive) {
  ScratchFolder scratch("record-camera");
  std::vector<Frame> frames(3);
  const double stamps[] = {12345.678901234567, 12345.712234567891, 12345.812345678912};
  const std::uint64_t sequences[] = {41, 42, 44};
  for (int n = 0; n < 3; ++n) {
    frames[n].image = cv::Mat(10, 12, CV_8UC3, cv::Scalar(n * 50, 3, 250 - n));
    frames[n].image.at<cv::Vec3b>(n, n) = cv::Vec3b(1, 2, 3);
    frames[n].timestamp = stamps[n];
    frames[n].sequence = sequences[n];
  }
  {
    SessionRecorder recorder(recording_at(scratch / "s"));
    RigidTransform tracked = RigidTransform::from_rodrigues(cv::Vec3d(0.1, -0.2, 0.3), cv::Vec3d(1.0 / 3, 2, 3));
    recorder.write(frames[0]);
    recorder.write(frames[1], tracked);  // a pose from the tracker, for one frame only
    recorder.write(frames[2]);
  }  // the destructor finishes
  EXPECT_TRUE(read_recording_manifest(scratch / "s").complete);
  const auto replayed = replay_all(scratch / "s");
  ASSERT_EQ(replayed.size(), 3u);
  for (int n = 0; n < 3; ++n) {
    EXPECT_TRUE(identical(replayed[n].image, frames[n].image));
    EXPECT_EQ(replayed[n].timestamp, stamps[n]);
    EXPECT_EQ(replayed[n].sequence, sequences[n]);
  }
  EXPECT_FALSE(replayed[0].cam_from_world);
  ASSERT_TRUE(replayed[1].cam_from_world);
  EXPECT_EQ(replayed[1].cam_from_world->t[0], 1.0 / 3);
  EXPECT_FALSE(replayed[2].cam_from_world);
}

TEST(Recording, ReplayAtTheRecordedPaceDeliversTheSameFrames) {
  ScratchFolder scratch("record-pace");
  {
    SessionRecorder recorder(recording_at(scratch / "s"));
    for (int n = 0; n < 4; ++n) {
      Frame frame;
      frame.image = cv::Mat(4, 4, CV_8UC3, cv::Scalar::all(n));
      frame.timestamp = 100.0 + n * 0.002;  // 500 fps: the replay takes a few ms
      frame.sequence = std::uint64_t(n);
      recorder.write(frame);
    }
  }
  const auto paced = replay_all(scratch / "s", Pacing::kRecorded);
  ASSERT_EQ(paced.size(), 4u);
  for (int n = 0; n < 4; ++n) EXPECT_EQ(paced[n].image.at<cv::Vec3b>(0, 0)[0], n);
}

TEST(Recording, SessionCutShortStillReplaysItsWholeFrames) {
  ScratchFolder scratch("record-cut");
  SessionRecorder recorder(recording_at(scratch / "s"));
  for (int n = 0; n < 3; ++n) {
    Frame frame;
    frame.image = cv::Mat(4, 4, CV_8UC3, cv::Scalar::all(10 * n));
    frame.timestamp = n;
    frame.sequence = std::uint64_t(n);
    recorder.write(frame);
  }
  // As if the process died while writing row 4: the manifest says "not complete".
  std::ofstream(scratch / "s/timestamps.csv", std::ios::app) << "3,3,3.0";
  const RecordingManifest manifest = read_recording_manifest(scratch / "s");
  EXPECT_FALSE(manifest.complete);
  EXPECT_EQ(manifest.image_size, cv::Size(4, 4));
  const auto replayed = replay_all(scratch / "s");
  ASSERT_EQ(replayed.size(), 3u);
  EXPECT_EQ(replayed[2].image.at<cv::Vec3b>(0, 0)[0], 20);
}

TEST(Recording, RecorderRefusesWhatItCannotStore) {
  ScratchFolder scratch("record-refuse");
  write_text(scratch / "busy/keep.txt", "");
  std::filesystem::create_directories(scratch / "busy");
  write_text(scratch / "busy/keep.txt", "someone's file");
  EXPECT_THROW(SessionRecorder{recording_at(scratch / "busy")}, FileError);

  auto options = recording_at(scratch / "busy");
  options.overwrite = true;
  SessionRecorder recorder(options);
  EXPECT_TRUE(std::filesystem::exists(scratch / "busy/keep.txt"));  // not a recording's file: kept
  Frame frame;
  EXPECT_THROW(recorder.write(frame), InvalidArgument);  // empty
  frame.image = cv::Mat(4, 4, CV_8UC1, cv::Scalar(1));
  EXPECT_THROW(recorder.write(frame), InvalidArgument);  // not BGR8
  frame.image = cv::Mat(4, 4, CV_8UC3, cv::Scalar::all(1));
  recorder.write(frame);
  frame.image = cv::Mat(4, 6, CV_8UC3, cv::Scalar::all(1));
  EXPECT_THROW(recorder.write(frame), InvalidArgument);  // another size
  EXPECT_THROW(recorder.copy_pattern_descriptor(scratch / "no-such.yml"), FileError);
  recorder.finish();
  EXPECT_THROW(recorder.write(frame), InvalidState);
  EXPECT_EQ(read_recording_manifest(scratch / "busy").frame_count, 1);

  options.png_compression = 12;
  EXPECT_THROW(SessionRecorder{options}, InvalidArgument);
}

}  // namespace
}  // namespace gridlight::testing

#pragma once
// Recording a capture session to a folder while it runs, and what such a folder holds.
//
// Layout (format version 1):
//   manifest.yml     format: gridlight-recording, version, created (UTC), source, image_size,
//                    frame_count, complete, and the names of the files below ("" when absent)
//   frames/000000.png ...   every frame, lossless
//   timestamps.csv   index,sequence,timestamp            (one row per frame, written as it comes)
//   poses.csv        index,timestamp,r00..r22,tx,ty,tz   (cam_from_world, only for frames with one)
//   rig.yml          the rig calibration (save_rig, Gridlight format), when given
//   pattern.yml      the pattern descriptor, copied as it is, when given
// Numbers are written with 17 significant digits, so a replay gives the very same doubles.
//
// The CSV rows are flushed frame by frame and the manifest is rewritten (atomically) at the start,
// when the rig, the pattern or the first frame arrive, and at finish(): a session cut short by a
// crash still replays up to its last whole frame, with `complete: 0` in its manifest.

#include <memory>
#include <string>

#include "gridlight/geometry/rig.hpp"
#include "gridlight/platform/frame.hpp"

namespace gridlight {

constexpr int kRecordingFormatVersion = 1;

struct RecordingOptions {
  std::string folder;
  std::string source_description;  // goes into the manifest, for people ("v4l2 /dev/video0 ...")
  bool overwrite = false;          // false: the folder must be missing or empty
  int png_compression = 1;         // 0..9; fast by default because recording runs at camera rate
  // Throws InvalidArgument naming the bad field.
  void check() const;
};

// Not thread-safe: one thread writes a session.
class SessionRecorder {
 public:
  // Creates the folder and writes the first manifest. Throws FileError when the folder exists and
  // is not empty (unless overwrite), or cannot be created.
  explicit SessionRecorder(RecordingOptions options);
  ~SessionRecorder();  // finish()es a session that was not, and never throws
  SessionRecorder(const SessionRecorder&) = delete;
  SessionRecorder& operator=(const SessionRecorder&) = delete;

  void save_rig(const RigCalibration& rig);
  // Copies the pattern descriptor file (e.g. pattern.yml beside pattern.png) byte for byte.
  void copy_pattern_descriptor(const std::string& path);

  // Appends a frame: its PNG, its timestamps row, and a poses row when the frame carries
  // cam_from_world. Throws InvalidArgument for an empty or non-BGR8 image or one whose size
  // differs from the first frame's; FileError when writing fails.
  void write(const Frame& frame);
  // The same, with a pose from elsewhere (e.g. the tracker's estimate) instead of the frame's.
  void write(const Frame& frame, const RigidTransform& cam_from_world);

  // Writes the final manifest. Further writes throw InvalidState.
  void finish();

  const std::string& folder() const { return options_.folder; }
  long long frame_count() const { return frame_count_; }

 private:
  void write_frame(const Frame& frame, const RigidTransform* pose);
  void write_manifest(bool complete);

  RecordingOptions options_;
  std::string created_;
  cv::Size image_size_;
  long long frame_count_ = 0;
  bool has_poses_ = false, has_rig_ = false, has_pattern_ = false, finished_ = false;
  struct Files;
  std::unique_ptr<Files> files_;
};

// What a recording's manifest says.
struct RecordingManifest {
  int version = 0;
  std::string created, source;
  cv::Size image_size;
  long long frame_count = 0;
  bool complete = false;
  std::string frames_pattern;  // "frames/%06d.png"
  std::string timestamps_file, poses_file, rig_file, pattern_file;  // relative; "" when absent
};

// Throws FileError (naming the manifest and the key) when the manifest is missing, not YAML, of
// another format or of a newer version.
RecordingManifest read_recording_manifest(const std::string& folder);

}  // namespace gridlight

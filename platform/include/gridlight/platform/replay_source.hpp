#pragma once
// A recording (see recording.hpp) played back as a frame source, at the recorded pace or as fast
// as possible: the same images, time stamps, sequence numbers and poses that were recorded.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "gridlight/platform/frame_pacer.hpp"
#include "gridlight/platform/frame_source.hpp"
#include "gridlight/platform/recording.hpp"

namespace gridlight {

struct ReplayOptions {
  std::string folder;
  Pacing pacing = Pacing::kAsFastAsPossible;
  // Throws InvalidArgument naming the bad field.
  void check() const;
};

// open() throws FileError for a missing or corrupt manifest, timestamps or poses file, a complete
// recording whose frame count does not match its rows, or a rig file that does not load. next()
// throws FileError for a frame image that is missing or does not decode.
class ReplaySource final : public FrameSource {
 public:
  explicit ReplaySource(ReplayOptions options);

  void open() override;
  void start() override;
  FrameStatus next(Frame& frame, std::chrono::milliseconds timeout) override;
  void stop() override;
  void close() noexcept override;
  bool is_open() const override { return open_; }
  bool is_started() const override { return started_; }
  SourceInfo info() const override;

  // Valid after open().
  const RecordingManifest& manifest() const;
  const std::optional<RigCalibration>& rig() const { return rig_; }
  // Absolute path of the copied pattern descriptor, or empty.
  std::string pattern_descriptor_path() const;

 private:
  struct Row {
    long long index = 0;
    std::uint64_t sequence = 0;
    double timestamp = 0.0;
  };
  ReplayOptions options_;
  RecordingManifest manifest_;
  std::vector<Row> rows_;
  std::map<long long, RigidTransform> poses_;
  std::optional<RigCalibration> rig_;
  std::size_t next_index_ = 0;
  bool open_ = false, started_ = false;
  FramePacer pacer_;
};

}  // namespace gridlight

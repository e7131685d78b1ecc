#pragma once
// A video file as a frame source, decoded with OpenCV's FFmpeg backend (cv::VideoCapture).
// Time stamps are index / fps, from the file's nominal rate: a variable-rate video gets the
// nominal times, not its presentation times.

#include <memory>
#include <string>

#include "gridlight/platform/frame_pacer.hpp"
#include "gridlight/platform/frame_source.hpp"

namespace cv {
class VideoCapture;
}

namespace gridlight {

struct VideoFileOptions {
  std::string path;
  Pacing pacing = Pacing::kAsFastAsPossible;
  double fps = 0.0;  // 0: the rate the file states; set it for files that state none
  // Throws InvalidArgument naming the bad field.
  void check() const;
};

// open() throws FileError when the file is missing, FFmpeg cannot open it, or it states no frame
// rate and none is given.
class VideoFileSource final : public FrameSource {
 public:
  explicit VideoFileSource(VideoFileOptions options);
  ~VideoFileSource() override;

  void open() override;
  void start() override;
  FrameStatus next(Frame& frame, std::chrono::milliseconds timeout) override;
  void stop() override;
  void close() noexcept override;
  bool is_open() const override { return capture_ != nullptr; }
  bool is_started() const override { return started_; }
  SourceInfo info() const override;

 private:
  VideoFileOptions options_;
  std::unique_ptr<cv::VideoCapture> capture_;
  SourceInfo info_;
  cv::Mat pending_;  // a decoded frame that waits for its time (kRecorded)
  std::uint64_t next_index_ = 0;
  bool started_ = false;
  FramePacer pacer_;
};

}  // namespace gridlight

#include "gridlight/platform/video_file_source.hpp"

#include <opencv2/videoio.hpp>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "gridlight/core/error.hpp"
#include "to_bgr8.hpp"

namespace gridlight {

void VideoFileOptions::check() const {
  if (path.empty()) throw InvalidArgument("VideoFileOptions.path: empty path");
  if (fps < 0.0 || !std::isfinite(fps)) throw InvalidArgument("VideoFileOptions.fps: must be 0 (from the file) or positive");
}

VideoFileSource::VideoFileSource(VideoFileOptions options) : options_(std::move(options)), pacer_(options_.pacing) {
  options_.check();
}

VideoFileSource::~VideoFileSource() = default;

void VideoFileSource::open() {
  if (capture_) throw InvalidState(options_.path + ": video already open");
  std::error_code error;
  if (!std::filesystem::is_regular_file(options_.path, error)) throw FileError(options_.path, "", "no such file");
  auto capture = std::make_unique<cv::VideoCapture>();
  // FFmpeg only: other backends (GStreamer, image sequences) would make the same path mean
  // different things on different machines.
  if (!capture->open(options_.path, cv::CAP_FFMPEG) || !capture->isOpened())
    throw FileError(options_.path, "", "FFmpeg cannot open it as a video");
  double fps = options_.fps > 0.0 ? options_.fps : capture->get(cv::CAP_PROP_FPS);
  if (!(fps > 0.0) || !std::isfinite(fps) || fps > 1000.0)
    throw FileError(options_.path, "", "states no usable frame rate; set VideoFileOptions.fps");
  info_ = {};
  info_.fps = fps;
  info_.image_size = cv::Size(int(capture->get(cv::CAP_PROP_FRAME_WIDTH)), int(capture->get(cv::CAP_PROP_FRAME_HEIGHT)));
  const double count = capture->get(cv::CAP_PROP_FRAME_COUNT);
  info_.frame_count = count > 0 ? static_cast<long long>(count) : -1;  // containers may only estimate it
  std::ostringstream text;
  text << "video " << options_.path << " (" << info_.image_size.width << "x" << info_.image_size.height << ", " << fps << " fps)";
  info_.description = text.str();
  capture_ = std::move(capture);
  next_index_ = 0;
  pending_.release();
}

void VideoFileSource::start() {
  if (!capture_) throw InvalidState(options_.path + ": start() before open()");
  if (started_) return;
  started_ = true;
  pacer_.restart();
}

FrameStatus VideoFileSource::next(Frame& frame, std::chrono::milliseconds timeout) {
  if (!started_) throw InvalidState(options_.path + ": next() outside start() and stop()");
  if (pending_.empty()) {
    cv::Mat image;
    if (!capture_->read(image) || image.empty()) return FrameStatus::kEndOfStream;
    pending_ = to_bgr8(image);
  }
  const double timestamp = double(next_index_) / info_.fps;
  if (!pacer_.wait_until_due(timestamp, timeout)) return FrameStatus::kTimeout;
  frame.image = pending_;
  pending_.release();
  frame.timestamp = timestamp;
  frame.sequence = next_index_++;
  frame.cam_from_world.reset();
  return FrameStatus::kFrame;
}

void VideoFileSource::stop() { started_ = false; }

void VideoFileSource::close() noexcept {
  started_ = false;
  capture_.reset();
  pending_.release();
}

SourceInfo VideoFileSource::info() const {
  if (!capture_) throw InvalidState(options_.path + ": video not open");
  return info_;
}

}  // namespace gridlight

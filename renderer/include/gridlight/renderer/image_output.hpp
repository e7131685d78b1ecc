#pragma once
// Getting rendered frames into files: single images (PNG) and frame sequences (video).

#include <opencv2/core.hpp>

#include <memory>
#include <string>

namespace gridlight {

// Writes a BGR(A) image as PNG (or whatever the extension says) with cv::imwrite; FileError on
// failure.
void write_image_file(const std::string& path, const cv::Mat& image);

// Frame sequences to a video file through cv::VideoWriter, for the samples.
class VideoSink {
 public:
  // fourcc "MJPG" (always available in OpenCV's own AVI writer) or any the OpenCV build supports.
  // Throws FileError when the file cannot be opened for writing with that codec.
  VideoSink(const std::string& path, cv::Size size, double fps = 30.0, const std::string& fourcc = "MJPG");
  ~VideoSink();
  VideoSink(const VideoSink&) = delete;
  VideoSink& operator=(const VideoSink&) = delete;
  // Appends a CV_8UC3 BGR frame of the sink's size (InvalidArgument otherwise).
  void write(const cv::Mat& bgr);
  int frames_written() const { return frames_; }
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
  cv::Size size_;
  int frames_ = 0;
};

}  // namespace gridlight

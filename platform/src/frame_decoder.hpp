#pragma once
// Turns one driver buffer (YUYV or MJPEG) into a BGR8 image, and says why when it cannot.

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

namespace gridlight::v4l2 {

enum class DecodeResult { kOk, kShort, kCorrupt };

class FrameDecoder {
 public:
  // Throws InvalidArgument for a format other than YUYV, MJPG or JPEG, or a bad size or stride.
  FrameDecoder(std::uint32_t fourcc, cv::Size size, std::uint32_t bytes_per_line);
  ~FrameDecoder();
  FrameDecoder(const FrameDecoder&) = delete;
  FrameDecoder& operator=(const FrameDecoder&) = delete;

  static bool supports(std::uint32_t fourcc);

  // `bgr` gets a new image of the negotiated size on kOk; `why` (optional) the reason otherwise.
  // A JPEG counts as corrupt when libjpeg-turbo warns (truncated data, bad entropy codes), not
  // only when it fails: a warning means part of the picture is made up.
  DecodeResult decode(const std::uint8_t* data, std::size_t bytes, cv::Mat& bgr, std::string* why = nullptr);

 private:
  std::uint32_t fourcc_;
  cv::Size size_;
  std::uint32_t bytes_per_line_;
  void* jpeg_ = nullptr;  // tjhandle, created on first use
};

}  // namespace gridlight::v4l2

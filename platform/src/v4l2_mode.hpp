#pragma once
// Choosing the pixel format, size and frame rate from what the device enumerates.

#include <cstdint>
#include <functional>

#include "gridlight/platform/v4l2_camera.hpp"

namespace gridlight::v4l2 {

struct ModeChoice {
  std::uint32_t fourcc = 0;
  cv::Size size;
  V4l2FrameRates rates;   // what the device offers at that size
  V4l2Interval interval;  // the one nearest the requested rate (0/0 when the device lists none)
};

// Asks the device for the rates at a size inside a stepwise size range.
using RatesAt = std::function<V4l2FrameRates(std::uint32_t fourcc, const cv::Size& size)>;

// YUYV or MJPEG at exactly options.size. With kAny, YUYV wins when it reaches the requested rate
// (no compression artefacts, no decoding); otherwise whichever is faster. Throws InvalidArgument
// listing the device's modes when nothing fits.
ModeChoice choose_mode(const V4l2DeviceInfo& device, const V4l2CameraOptions& options, const RatesAt& rates_at);

bool is_mjpeg(std::uint32_t fourcc);

}  // namespace gridlight::v4l2

#pragma once
// What a V4L2 device says about itself: capabilities, pixel formats, frame sizes, frame rates and
// the exposure and gain controls. Used by the camera to choose its mode, and by tools to list a
// device (the same facts `v4l2-ctl --all --list-formats-ext` prints).

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gridlight/platform/v4l2_system.hpp"

namespace gridlight {

// "YUYV", "MJPG": the four characters of a V4L2 pixel format code.
std::string fourcc_to_string(std::uint32_t fourcc);

// A frame interval as V4L2 gives it: seconds per frame = numerator / denominator.
struct V4l2Interval {
  std::uint32_t numerator = 0;
  std::uint32_t denominator = 0;
  double fps() const { return numerator == 0 ? 0.0 : double(denominator) / numerator; }
};

// ENUM_FRAMEINTERVALS for one format and size: a list, or a continuous/stepwise range.
struct V4l2FrameRates {
  std::vector<V4l2Interval> discrete;
  std::optional<V4l2Interval> fastest, slowest;  // set for stepwise and continuous ranges
  double max_fps() const;
  // The interval closest to `fps` that the device offers (exact for a range).
  V4l2Interval nearest(double fps) const;
  std::string to_text() const;  // "30, 15 fps" or "5..30 fps"
};

struct V4l2FrameSize {
  cv::Size size;
  V4l2FrameRates rates;
};

// ENUM_FRAMESIZES for one format.
struct V4l2FrameSizes {
  std::vector<V4l2FrameSize> discrete;
  // Stepwise or continuous sizes (min, max and step along each axis); rates are not listed for
  // ranges: they are asked for at the size the camera chooses.
  std::optional<cv::Size> min_size, max_size, step;
  bool contains(const cv::Size& size) const;
};

struct V4l2FormatInfo {
  std::uint32_t fourcc = 0;
  std::string description;  // the driver's words: "Motion-JPEG"
  bool compressed = false;
  V4l2FrameSizes sizes;
};

// One control as VIDIOC_QUERYCTRL and VIDIOC_G_CTRL report it.
struct V4l2ControlInfo {
  std::uint32_t id = 0;
  std::string name;
  bool present = false;  // false when the device does not have it (QUERYCTRL said EINVAL)
  bool writable = false;
  int minimum = 0, maximum = 0, step = 1, default_value = 0, value = 0;
  std::vector<int> menu_items;  // for menu controls, the indices QUERYMENU accepts
};

struct V4l2DeviceInfo {
  std::string path;
  std::string driver, card, bus_info;
  std::uint32_t capabilities = 0;  // the device's own (device_caps when the driver gives them)
  std::vector<V4l2FormatInfo> formats;
  V4l2ControlInfo exposure_auto, exposure_absolute, gain;

  const V4l2FormatInfo* find_format(std::uint32_t fourcc) const;
  // A readable listing of everything above, one mode per line.
  std::string to_text() const;
};

// Opens `path`, queries it and closes it again. Throws FileError when it cannot be opened or is not
// a V4L2 video capture device with streaming I/O.
V4l2DeviceInfo query_v4l2_device(const std::string& path,
                                 std::shared_ptr<V4l2System> system = kernel_v4l2_system());

}  // namespace gridlight

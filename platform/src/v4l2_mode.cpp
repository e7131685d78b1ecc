#include "v4l2_mode.hpp"

#include <linux/videodev2.h>

#include <sstream>

#include "gridlight/core/error.hpp"

namespace gridlight::v4l2 {

bool is_mjpeg(std::uint32_t fourcc) { return fourcc == V4L2_PIX_FMT_MJPEG || fourcc == V4L2_PIX_FMT_JPEG; }

ModeChoice choose_mode(const V4l2DeviceInfo& device, const V4l2CameraOptions& options, const RatesAt& rates_at) {
  std::vector<std::uint32_t> wanted;
  if (options.format != V4l2PixelFormat::kMjpeg) wanted.push_back(V4L2_PIX_FMT_YUYV);
  if (options.format != V4l2PixelFormat::kYuyv) {
    wanted.push_back(V4L2_PIX_FMT_MJPEG);
    wanted.push_back(V4L2_PIX_FMT_JPEG);
  }
  std::vector<ModeChoice> candidates;
  for (const std::uint32_t fourcc : wanted) {
    const V4l2FormatInfo* format = device.find_format(fourcc);
    if (!format || !format->sizes.contains(options.size)) continue;
    ModeChoice choice;
    choice.fourcc = fourcc;
    choice.size = options.size;
    bool listed = false;
    for (const auto& entry : format->sizes.discrete) {
      if (entry.size == options.size) {
        choice.rates = entry.rates;
        listed = true;
      }
    }
    if (!listed) choice.rates = rates_at(fourcc, options.size);
    choice.interval = choice.rates.nearest(options.fps);
    candidates.push_back(choice);
  }
  if (candidates.empty()) {
    std::ostringstream message;
    message << device.path << ": no " << to_string(options.format) << " mode at " << options.size.width << "x"
            << options.size.height << "; the device offers:\n"
            << device.to_text();
    throw InvalidArgument(message.str());
  }
  // Candidates are in preference order; take the first that is fast enough, else the fastest.
  const double needed = options.fps * 0.99;
  for (const auto& candidate : candidates)
    if (candidate.rates.max_fps() >= needed) return candidate;
  const ModeChoice* fastest = &candidates.front();
  for (const auto& candidate : candidates)
    if (candidate.rates.max_fps() > fastest->rates.max_fps()) fastest = &candidate;
  return *fastest;
}

}  // namespace gridlight::v4l2

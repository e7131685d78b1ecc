#pragma once
// The query half of the V4L2 protocol: QUERYCAP, ENUM_FMT, ENUM_FRAMESIZES, ENUM_FRAMEINTERVALS,
// QUERYCTRL, QUERYMENU and G_CTRL. Shared by query_v4l2_device() and the camera's open().

#include <string>

#include "gridlight/platform/v4l2_device_info.hpp"
#include "v4l2_io.hpp"

namespace gridlight::v4l2 {

// Fills everything in `info` except `path`. Throws FileError naming `path` when the node is not a
// V4L2 video capture device with streaming I/O, or went away while being asked.
void query_device(Io& io, const std::string& path, V4l2DeviceInfo& info);

V4l2FrameRates enumerate_rates(Io& io, const std::string& path, std::uint32_t fourcc, const cv::Size& size);

V4l2ControlInfo query_control(Io& io, const std::string& path, std::uint32_t id, const char* name);

}  // namespace gridlight::v4l2

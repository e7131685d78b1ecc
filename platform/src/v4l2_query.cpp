#include "v4l2_query.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>

#include "gridlight/core/error.hpp"

namespace gridlight {
namespace v4l2 {
namespace {

// Drivers end every enumeration with EINVAL; a bound protects against one that never does.
constexpr unsigned kMaxEntries = 256;

// Any other error while asking: the device vanished, or it broke the protocol.
[[noreturn]] void fail(const std::string& path, unsigned long request, int error) {
  if (is_device_loss(error)) throw FileError(path, "", "device went away while being queried (" + call_error(request, error) + ")");
  throw FileError(path, "", call_error(request, error));
}

std::string c_string(const unsigned char* text, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(text), strnlen(reinterpret_cast<const char*>(text), size));
}

V4l2FrameSizes enumerate_sizes(Io& io, const std::string& path, std::uint32_t fourcc) {
  V4l2FrameSizes sizes;
  for (unsigned index = 0; index < kMaxEntries; ++index) {
    v4l2_frmsizeenum entry{};
    entry.index = index;
    entry.pixel_format = fourcc;
    const int error = io.ioctl(VIDIOC_ENUM_FRAMESIZES, &entry);
    if (error == EINVAL || error == ENOTTY) break;  // end of list (or a driver that cannot say)
    if (error) fail(path, VIDIOC_ENUM_FRAMESIZES, error);
    if (entry.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
      const cv::Size size(int(entry.discrete.width), int(entry.discrete.height));
      sizes.discrete.push_back({size, enumerate_rates(io, path, fourcc, size)});
    } else {
      // Stepwise and continuous come as the only entry, at index 0.
      const auto& s = entry.stepwise;
      sizes.min_size = cv::Size(int(s.min_width), int(s.min_height));
      sizes.max_size = cv::Size(int(s.max_width), int(s.max_height));
      sizes.step = entry.type == V4L2_FRMSIZE_TYPE_CONTINUOUS
                       ? cv::Size(1, 1)
                       : cv::Size(int(std::max(1u, s.step_width)), int(std::max(1u, s.step_height)));
      break;
    }
  }
  return sizes;
}

}  // namespace

V4l2FrameRates enumerate_rates(Io& io, const std::string& path, std::uint32_t fourcc, const cv::Size& size) {
  V4l2FrameRates rates;
  for (unsigned index = 0; index < kMaxEntries; ++index) {
    v4l2_frmivalenum entry{};
    entry.index = index;
    entry.pixel_format = fourcc;
    entry.width = std::uint32_t(size.width);
    entry.height = std::uint32_t(size.height);
    const int error = io.ioctl(VIDIOC_ENUM_FRAMEINTERVALS, &entry);
    if (error == EINVAL || error == ENOTTY) break;
    if (error) fail(path, VIDIOC_ENUM_FRAMEINTERVALS, error);
    if (entry.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
      if (entry.discrete.numerator != 0 && entry.discrete.denominator != 0)
        rates.discrete.push_back({entry.discrete.numerator, entry.discrete.denominator});
    } else {
      rates.fastest = V4l2Interval{entry.stepwise.min.numerator, entry.stepwise.min.denominator};
      rates.slowest = V4l2Interval{entry.stepwise.max.numerator, entry.stepwise.max.denominator};
      break;
    }
  }
  return rates;
}

V4l2ControlInfo query_control(Io& io, const std::string& path, std::uint32_t id, const char* name) {
  V4l2ControlInfo control;
  control.id = id;
  control.name = name;
  v4l2_queryctrl query{};
  query.id = id;
  const int error = io.ioctl(VIDIOC_QUERYCTRL, &query);
  if (error == EINVAL) return control;  // the device has no such control
  if (error) fail(path, VIDIOC_QUERYCTRL, error);
  if (query.flags & V4L2_CTRL_FLAG_DISABLED) return control;
  control.present = true;
  control.writable = !(query.flags & (V4L2_CTRL_FLAG_READ_ONLY | V4L2_CTRL_FLAG_GRABBED));
  control.minimum = query.minimum;
  control.maximum = query.maximum;
  control.step = query.step > 0 ? query.step : 1;
  control.default_value = query.default_value;
  control.value = query.default_value;
  if (query.type == V4L2_CTRL_TYPE_MENU) {
    for (int index = query.minimum; index <= query.maximum && index - query.minimum < int(kMaxEntries); ++index) {
      v4l2_querymenu item{};
      item.id = id;
      item.index = std::uint32_t(index);
      const int menu_error = io.ioctl(VIDIOC_QUERYMENU, &item);
      if (menu_error == EINVAL) continue;  // a gap in the menu: that value is not offered
      if (menu_error) fail(path, VIDIOC_QUERYMENU, menu_error);
      control.menu_items.push_back(index);
    }
  }
  v4l2_control current{};
  current.id = id;
  const int get_error = io.ioctl(VIDIOC_G_CTRL, &current);
  if (get_error == 0) {
    control.value = current.value;
  } else if (get_error != EACCES && get_error != EINVAL) {  // write-only or inactive: keep the default
    fail(path, VIDIOC_G_CTRL, get_error);
  }
  return control;
}

void query_device(Io& io, const std::string& path, V4l2DeviceInfo& info) {
  v4l2_capability caps{};
  const int error = io.ioctl(VIDIOC_QUERYCAP, &caps);
  if (error == ENOTTY || error == EINVAL) throw FileError(path, "", "not a V4L2 device (VIDIOC_QUERYCAP: " + errno_text(error) + ")");
  if (error) fail(path, VIDIOC_QUERYCAP, error);
  info.driver = c_string(caps.driver, sizeof caps.driver);
  info.card = c_string(caps.card, sizeof caps.card);
  info.bus_info = c_string(caps.bus_info, sizeof caps.bus_info);
  info.capabilities = (caps.capabilities & V4L2_CAP_DEVICE_CAPS) ? caps.device_caps : caps.capabilities;
  std::ostringstream hex;
  hex << "0x" << std::hex << info.capabilities;
  if (!(info.capabilities & V4L2_CAP_VIDEO_CAPTURE)) {
    const bool mplane = info.capabilities & V4L2_CAP_VIDEO_CAPTURE_MPLANE;
    throw FileError(path, "", std::string("not a single-planar video capture device (capabilities ") + hex.str() +
                                  (mplane ? "; multi-planar capture is not supported yet" : "; a metadata or output node?") + ")");
  }
  if (!(info.capabilities & V4L2_CAP_STREAMING))
    throw FileError(path, "", "the driver has no streaming I/O (capabilities " + hex.str() + "), only read(), which is not supported");

  info.formats.clear();
  for (unsigned index = 0; index < kMaxEntries; ++index) {
    v4l2_fmtdesc desc{};
    desc.index = index;
    desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    const int fmt_error = io.ioctl(VIDIOC_ENUM_FMT, &desc);
    if (fmt_error == EINVAL) break;
    if (fmt_error) fail(path, VIDIOC_ENUM_FMT, fmt_error);
    V4l2FormatInfo format;
    format.fourcc = desc.pixelformat;
    format.description = c_string(desc.description, sizeof desc.description);
    format.compressed = desc.flags & V4L2_FMT_FLAG_COMPRESSED;
    format.sizes = enumerate_sizes(io, path, desc.pixelformat);
    info.formats.push_back(std::move(format));
  }
  info.exposure_auto = query_control(io, path, V4L2_CID_EXPOSURE_AUTO, "exposure_auto");
  info.exposure_absolute = query_control(io, path, V4L2_CID_EXPOSURE_ABSOLUTE, "exposure_absolute");
  info.gain = query_control(io, path, V4L2_CID_GAIN, "gain");
}

}  // namespace v4l2

std::string fourcc_to_string(std::uint32_t fourcc) {
  std::string text;
  for (int shift = 0; shift < 32; shift += 8) {
    const char c = char((fourcc >> shift) & 0xff);
    text += (c >= 32 && c < 127) ? c : '?';
  }
  return text;
}

double V4l2FrameRates::max_fps() const {
  double best = 0.0;
  for (const auto& interval : discrete) best = std::max(best, interval.fps());
  if (fastest) best = std::max(best, fastest->fps());
  return best;
}

V4l2Interval V4l2FrameRates::nearest(double fps) const {
  if (fastest && slowest) {
    const double clamped = std::min(std::max(fps, slowest->fps()), fastest->fps());
    // 1/fps as a fraction with a denominator that keeps 0.001 fps resolution.
    return V4l2Interval{1000u, std::uint32_t(std::lround(clamped * 1000.0))};
  }
  V4l2Interval best;
  double best_distance = INFINITY;
  for (const auto& interval : discrete) {
    const double distance = std::abs(interval.fps() - fps);
    if (distance < best_distance) {
      best = interval;
      best_distance = distance;
    }
  }
  return best;
}

std::string V4l2FrameRates::to_text() const {
  std::ostringstream text;
  if (fastest && slowest) {
    text << slowest->fps() << ".." << fastest->fps() << " fps";
  } else if (discrete.empty()) {
    text << "rate not listed";
  } else {
    for (std::size_t i = 0; i < discrete.size(); ++i) text << (i ? ", " : "") << discrete[i].fps();
    text << " fps";
  }
  return text.str();
}

bool V4l2FrameSizes::contains(const cv::Size& size) const {
  for (const auto& entry : discrete)
    if (entry.size == size) return true;
  if (min_size && max_size && step) {
    return size.width >= min_size->width && size.width <= max_size->width && size.height >= min_size->height &&
           size.height <= max_size->height && (size.width - min_size->width) % step->width == 0 &&
           (size.height - min_size->height) % step->height == 0;
  }
  return false;
}

const V4l2FormatInfo* V4l2DeviceInfo::find_format(std::uint32_t fourcc) const {
  for (const auto& format : formats)
    if (format.fourcc == fourcc) return &format;
  return nullptr;
}

std::string V4l2DeviceInfo::to_text() const {
  std::ostringstream text;
  text << path << ": " << card << " (driver " << driver << ", " << bus_info << ")\n";
  for (const auto& format : formats) {
    text << "  " << fourcc_to_string(format.fourcc) << " (" << format.description << ")\n";
    for (const auto& size : format.sizes.discrete)
      text << "    " << size.size.width << "x" << size.size.height << ": " << size.rates.to_text() << "\n";
    if (format.sizes.min_size)
      text << "    " << format.sizes.min_size->width << "x" << format.sizes.min_size->height << " .. "
           << format.sizes.max_size->width << "x" << format.sizes.max_size->height << " step "
           << format.sizes.step->width << "x" << format.sizes.step->height << "\n";
  }
  for (const V4l2ControlInfo* control : {&exposure_auto, &exposure_absolute, &gain}) {
    text << "  " << control->name << ": ";
    if (!control->present) {
      text << "not available\n";
      continue;
    }
    text << control->value << " (range " << control->minimum << ".." << control->maximum << ", step " << control->step
         << ", default " << control->default_value << (control->writable ? "" : ", read-only") << ")\n";
  }
  return text.str();
}

V4l2DeviceInfo query_v4l2_device(const std::string& path, std::shared_ptr<V4l2System> system) {
  if (!system) throw InvalidArgument("query_v4l2_device: system is null");
  int fd = -1;
  do {
    fd = system->open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) {
    const int error = errno;
    throw FileError(path, "", "cannot open: " + v4l2::errno_text(error) + v4l2::open_hint(error));
  }
  V4l2DeviceInfo info;
  info.path = path;
  try {
    v4l2::Io io(*system, fd);
    v4l2::query_device(io, path, info);
  } catch (...) {
    system->close(fd);
    throw;
  }
  system->close(fd);
  return info;
}

}  // namespace gridlight

#include "emulated_v4l2_device.hpp"

#include <fcntl.h>
#include <sys/mman.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

namespace gridlight::testing {
namespace {

constexpr std::uint32_t kBufferOffsetStride = 1u << 20;  // like vb2: distinct, page-aligned cookies

const char* request_name(unsigned long request) {
  switch (request) {
    case VIDIOC_QUERYCAP: return "VIDIOC_QUERYCAP";
    case VIDIOC_ENUM_FMT: return "VIDIOC_ENUM_FMT";
    case VIDIOC_ENUM_FRAMESIZES: return "VIDIOC_ENUM_FRAMESIZES";
    case VIDIOC_ENUM_FRAMEINTERVALS: return "VIDIOC_ENUM_FRAMEINTERVALS";
    case VIDIOC_G_FMT: return "VIDIOC_G_FMT";
    case VIDIOC_S_FMT: return "VIDIOC_S_FMT";
    case VIDIOC_TRY_FMT: return "VIDIOC_TRY_FMT";
    case VIDIOC_G_PARM: return "VIDIOC_G_PARM";
    case VIDIOC_S_PARM: return "VIDIOC_S_PARM";
    case VIDIOC_QUERYCTRL: return "VIDIOC_QUERYCTRL";
    case VIDIOC_QUERYMENU: return "VIDIOC_QUERYMENU";
    case VIDIOC_G_CTRL: return "VIDIOC_G_CTRL";
    case VIDIOC_S_CTRL: return "VIDIOC_S_CTRL";
    case VIDIOC_REQBUFS: return "VIDIOC_REQBUFS";
    case VIDIOC_QUERYBUF: return "VIDIOC_QUERYBUF";
    case VIDIOC_QBUF: return "VIDIOC_QBUF";
    case VIDIOC_DQBUF: return "VIDIOC_DQBUF";
    case VIDIOC_STREAMON: return "VIDIOC_STREAMON";
    case VIDIOC_STREAMOFF: return "VIDIOC_STREAMOFF";
    default: return nullptr;
  }
}

bool is_jpeg(std::uint32_t fourcc) { return fourcc == V4L2_PIX_FMT_MJPEG || fourcc == V4L2_PIX_FMT_JPEG; }

double fps_of(const v4l2_fract& f) { return f.numerator ? double(f.denominator) / f.numerator : 0.0; }

void copy_name(__u8* target, std::size_t size, const std::string& text) {
  std::memset(target, 0, size);
  std::memcpy(target, text.data(), std::min(size - 1, text.size()));
}

std::uint8_t clamp8(double v) { return std::uint8_t(std::clamp(std::lround(v), 0L, 255L)); }

int fail(int error) {
  errno = error;
  return -1;
}

}  // namespace

EmulatedDeviceConfig EmulatedDeviceConfig::webcam() {
  EmulatedDeviceConfig config;
  EmulatedFormat yuyv;
  yuyv.fourcc = V4L2_PIX_FMT_YUYV;
  yuyv.description = "YUYV 4:2:2";
  yuyv.sizes = {{{640, 480}, {{1, 30}, {1, 15}}}, {{320, 240}, {{1, 30}, {1, 15}}}, {{1280, 720}, {{1, 10}}}};
  EmulatedFormat mjpeg;
  mjpeg.fourcc = V4L2_PIX_FMT_MJPEG;
  mjpeg.description = "Motion-JPEG";
  mjpeg.sizes = {{{640, 480}, {{1, 30}, {1, 15}}}, {{1280, 720}, {{1, 30}, {1, 15}}}};
  config.formats = {yuyv, mjpeg};

  EmulatedControl exposure_auto;
  exposure_auto.id = V4L2_CID_EXPOSURE_AUTO;
  exposure_auto.type = V4L2_CTRL_TYPE_MENU;
  exposure_auto.name = "Auto Exposure";
  exposure_auto.minimum = 0;
  exposure_auto.maximum = 3;
  exposure_auto.default_value = V4L2_EXPOSURE_APERTURE_PRIORITY;
  exposure_auto.menu = {V4L2_EXPOSURE_MANUAL, V4L2_EXPOSURE_APERTURE_PRIORITY};  // what UVC cameras offer
  EmulatedControl exposure;
  exposure.id = V4L2_CID_EXPOSURE_ABSOLUTE;
  exposure.name = "Exposure Time, Absolute";
  exposure.minimum = 1;
  exposure.maximum = 5000;
  exposure.default_value = 156;
  EmulatedControl gain;
  gain.id = V4L2_CID_GAIN;
  gain.name = "Gain";
  gain.minimum = 0;
  gain.maximum = 255;
  gain.default_value = 64;
  config.controls = {exposure_auto, exposure, gain};
  return config;
}

EmulatedV4l2Device::EmulatedV4l2Device(EmulatedDeviceConfig config) : config_(std::move(config)) { reset_state(); }

EmulatedV4l2Device::~EmulatedV4l2Device() = default;

void EmulatedV4l2Device::reset_state() {
  streaming_ = false;
  free_buffers();
  sequence_ = 0;
  control_values_.clear();
  for (const auto& control : config_.controls) control_values_[control.id] = control.default_value;
  format_ = {};
  if (!config_.formats.empty()) {
    v4l2_format format{};
    format.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    const auto& first = config_.formats.front();
    format.fmt.pix.pixelformat = first.fourcc;
    const cv::Size size = first.stepwise ? first.min_size : first.sizes.front().size;
    format.fmt.pix.width = std::uint32_t(size.width);
    format.fmt.pix.height = std::uint32_t(size.height);
    set_format(-1, format);
  }
}

void EmulatedV4l2Device::free_buffers() {
  buffers_.clear();  // mapped memory lives on in mappings_, as orphaned vb2 buffers do
  queue_order_.clear();
  queue_owner_ = -1;
}

cv::Mat EmulatedV4l2Device::expected_image(cv::Size size, std::uint64_t sequence) {
  // Smooth ramps (chroma subsampling and JPEG keep them) with a per-frame red level, so frames
  // can be told apart.
  cv::Mat image(size, CV_8UC3);
  const int red = 40 + int((sequence * 23) % 160);
  for (int y = 0; y < size.height; ++y) {
    auto* row = image.ptr<cv::Vec3b>(y);
    for (int x = 0; x < size.width; ++x)
      row[x] = cv::Vec3b(std::uint8_t(40 + 160 * x / size.width), std::uint8_t(40 + 160 * y / size.height), std::uint8_t(red));
  }
  return image;
}

void EmulatedV4l2Device::script(std::vector<Event> events) { script_.assign(events.begin(), events.end()); }

void EmulatedV4l2Device::unplug() {
  plugged_ = false;
  for (auto& [fd, file] : open_fds_) file.stale = true;
  streaming_ = false;
  free_buffers();
}

void EmulatedV4l2Device::replug() {
  plugged_ = true;
  reset_state();
}

void EmulatedV4l2Device::fail_next(const std::string& call, int error, int skip) {
  injected_[call].push_back({skip, error});
}

int EmulatedV4l2Device::fail_injected(const std::string& call) {
  ++calls_[call];
  auto it = injected_.find(call);
  if (it == injected_.end() || it->second.empty()) return 0;
  auto& [skip, error] = it->second.front();
  if (skip > 0) {
    --skip;
    return 0;
  }
  const int result = error;
  it->second.pop_front();
  return result;
}

int EmulatedV4l2Device::calls(const std::string& name) const {
  auto it = calls_.find(name);
  return it == calls_.end() ? 0 : it->second;
}

int EmulatedV4l2Device::open_files() const { return int(open_fds_.size()); }
int EmulatedV4l2Device::live_mappings() const { return int(mappings_.size()); }
bool EmulatedV4l2Device::streaming() const { return streaming_; }
int EmulatedV4l2Device::control_value(std::uint32_t id) const { return control_values_.at(id); }

bool EmulatedV4l2Device::valid_fd(int fd) const { return open_fds_.count(fd) > 0; }

const EmulatedFormat* EmulatedV4l2Device::find_format(std::uint32_t fourcc) const {
  for (const auto& format : config_.formats)
    if (format.fourcc == fourcc) return &format;
  return nullptr;
}

const std::vector<v4l2_fract>* EmulatedV4l2Device::intervals_at(std::uint32_t fourcc, cv::Size size) const {
  const EmulatedFormat* format = find_format(fourcc);
  if (!format) return nullptr;
  if (format->stepwise) {
    const bool inside = size.width >= format->min_size.width && size.width <= format->max_size.width &&
                        size.height >= format->min_size.height && size.height <= format->max_size.height &&
                        (size.width - format->min_size.width) % format->step.width == 0 &&
                        (size.height - format->min_size.height) % format->step.height == 0;
    return inside ? &format->stepwise_intervals : nullptr;
  }
  for (const auto& entry : format->sizes)
    if (entry.size == size) return &entry.intervals;
  return nullptr;
}

EmulatedControl* EmulatedV4l2Device::find_control(std::uint32_t id) {
  for (auto& control : config_.controls)
    if (control.id == id) return &control;
  return nullptr;
}

int EmulatedV4l2Device::open(const char* path, int flags) {
  if (const int error = fail_injected("open")) return fail(error);
  if (config_.path != path || !plugged_) return fail(ENOENT);
  const int fd = next_fd_++;
  open_fds_[fd] = OpenFile{(flags & O_NONBLOCK) != 0, false};
  return fd;
}

int EmulatedV4l2Device::close(int fd) {
  if (const int error = fail_injected("close")) return fail(error);
  if (!valid_fd(fd)) return fail(EBADF);
  // The last reference to the queue going away stops the stream and frees the buffers.
  if (fd == queue_owner_) {
    streaming_ = false;
    free_buffers();
  }
  open_fds_.erase(fd);
  return 0;
}

void* EmulatedV4l2Device::mmap(void* /*address*/, std::size_t length, int protection, int flags, int fd, off_t offset) {
  if (const int error = fail_injected("mmap")) {
    errno = error;
    return MAP_FAILED;
  }
  if (!valid_fd(fd)) {
    errno = EBADF;
    return MAP_FAILED;
  }
  if (open_fds_[fd].stale) {
    errno = ENODEV;
    return MAP_FAILED;
  }
  // vb2_mmap: shared, readable for capture, and the offset must be one QUERYBUF handed out.
  if (!(flags & MAP_SHARED) || !(protection & PROT_READ)) {
    errno = EINVAL;
    return MAP_FAILED;
  }
  for (auto& buffer : buffers_) {
    if (off_t(buffer.offset) != offset) continue;
    if (length == 0 || length > buffer.memory->size()) {
      errno = EINVAL;
      return MAP_FAILED;
    }
    ++buffer.mappings;
    void* address = buffer.memory->data();
    // One mapping per buffer in this emulation (the camera maps each once).
    mappings_[address] = Mapping{buffer.memory, length};
    return address;
  }
  errno = EINVAL;
  return MAP_FAILED;
}

int EmulatedV4l2Device::munmap(void* address, std::size_t length) {
  if (const int error = fail_injected("munmap")) return fail(error);
  // Stricter than Linux (which accepts unmapped ranges): a wrong address or length is a bug here.
  auto it = mappings_.find(address);
  if (it == mappings_.end() || it->second.length != length) return fail(EINVAL);
  for (auto& buffer : buffers_)
    if (buffer.memory.get() == it->second.keep_alive.get()) --buffer.mappings;
  mappings_.erase(it);
  return 0;
}

int EmulatedV4l2Device::poll(struct pollfd* fds, nfds_t count, int /*timeout_ms*/) {
  if (const int error = fail_injected("poll")) return fail(error);
  if (count != 1) return fail(EINVAL);
  pollfd& p = fds[0];
  p.revents = 0;
  if (!valid_fd(p.fd)) {
    p.revents = POLLNVAL;
    return 1;
  }
  switch (front_event()) {
    case Event::kPollInterrupted: pop_event(); return fail(EINTR);
    case Event::kStall: pop_event(); return 0;  // the timeout ran out (instantly)
    case Event::kUnplug: pop_event(); unplug(); break;
    default: break;
  }
  if (open_fds_[p.fd].stale) {
    p.revents = short(POLLERR | POLLHUP | POLLPRI);  // v4l2_poll() of an unregistered device
    return 1;
  }
  if (!streaming_) {
    p.revents = POLLERR;  // vb2_poll(): nothing to wait for
    return 1;
  }
  if (front_event() == Event::kSpuriousWakeup || front_event() == Event::kDqbufInterrupted || frame_ready()) {
    p.revents = short(p.events & (POLLIN | POLLRDNORM));
    return 1;
  }
  return 0;  // all buffers are with the application: nothing can arrive before the timeout
}

bool EmulatedV4l2Device::frame_ready() {
  for (const auto& buffer : buffers_)
    if (buffer.done) return true;
  if (queue_order_.empty()) return false;
  Event event = front_event();
  if (event == Event::kSkipSequence) {
    pop_event();
    ++sequence_;
    event = front_event();
  }
  switch (event) {
    case Event::kFrame: case Event::kShortFrame: case Event::kEmptyFrame: case Event::kCorruptJpeg: case Event::kErrorFlag:
      break;
    default:
      return false;  // the next event is for poll() or DQBUF, not a frame
  }
  pop_event();
  Buffer& buffer = buffers_[queue_order_.front()];
  queue_order_.pop_front();
  fill(buffer, event);
  return true;
}

void EmulatedV4l2Device::fill(Buffer& buffer, Event event) {
  const cv::Size size(int(format_.width), int(format_.height));
  const std::uint32_t sequence = sequence_++;
  const cv::Mat image = expected_image(size, sequence);
  auto& memory = *buffer.memory;
  std::size_t bytes = 0;
  if (format_.pixelformat == V4L2_PIX_FMT_YUYV) {
    // BT.601 limited range, pixel pairs sharing U and V.
    for (int y = 0; y < size.height; ++y) {
      const auto* src = image.ptr<cv::Vec3b>(y);
      std::uint8_t* dst = memory.data() + std::size_t(y) * format_.bytesperline;
      for (int x = 0; x < size.width; x += 2) {
        double u = 0, v = 0;
        for (int k = 0; k < 2; ++k) {
          const double b = src[x + k][0], g = src[x + k][1], r = src[x + k][2];
          dst[2 * (x + k)] = clamp8(16 + 0.257 * r + 0.504 * g + 0.098 * b);
          u += 128 - 0.148 * r - 0.291 * g + 0.439 * b;
          v += 128 + 0.439 * r - 0.368 * g - 0.071 * b;
        }
        dst[2 * x + 1] = clamp8(u / 2);
        dst[2 * x + 3] = clamp8(v / 2);
      }
    }
    bytes = format_.sizeimage;
  } else if (event == Event::kCorruptJpeg) {
    for (std::size_t i = 0; i < 4096 && i < memory.size(); ++i) memory[i] = std::uint8_t((i * 7919) & 0xff);
    bytes = std::min<std::size_t>(4096, memory.size());
  } else {
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, config_.jpeg_quality});
    bytes = std::min(jpeg.size(), memory.size());  // a real driver truncates too
    std::memcpy(memory.data(), jpeg.data(), bytes);
  }
  if (event == Event::kShortFrame) bytes /= 2;
  if (event == Event::kEmptyFrame) bytes = 0;

  v4l2_buffer& info = buffer.info;
  info.bytesused = std::uint32_t(bytes);
  info.flags = V4L2_BUF_FLAG_DONE | V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
  if (event == Event::kErrorFlag) info.flags |= V4L2_BUF_FLAG_ERROR;
  info.field = V4L2_FIELD_NONE;
  info.sequence = sequence;
  const double stamp = 1000.0 + sequence * (double(interval_.numerator) / interval_.denominator);
  info.timestamp.tv_sec = long(std::floor(stamp));
  info.timestamp.tv_usec = long(std::lround((stamp - std::floor(stamp)) * 1e6));
  if (info.timestamp.tv_usec == 1000000) {
    ++info.timestamp.tv_sec;
    info.timestamp.tv_usec = 0;
  }
  buffer.queued = false;
  buffer.done = true;
}

int EmulatedV4l2Device::ioctl(int fd, unsigned long request, void* arg) {
  const char* name = request_name(request);
  if (!name) {
    ++calls_["unknown ioctl"];
    return fail(ENOTTY);  // what the kernel answers for an ioctl the driver lacks
  }
  if (const int error = fail_injected(name)) return fail(error);
  if (!valid_fd(fd)) return fail(EBADF);
  if (open_fds_[fd].stale) return fail(ENODEV);
  const int error = handle(fd, request, arg);
  return error ? fail(error) : 0;
}

int EmulatedV4l2Device::handle(int fd, unsigned long request, void* arg) {
  switch (request) {
    case VIDIOC_QUERYCAP: {
      auto& caps = *static_cast<v4l2_capability*>(arg);
      caps = {};
      copy_name(caps.driver, sizeof caps.driver, config_.driver);
      copy_name(caps.card, sizeof caps.card, config_.card);
      copy_name(caps.bus_info, sizeof caps.bus_info, config_.bus_info);
      caps.version = (6u << 16) | (1u << 8);
      caps.capabilities = config_.device_caps | V4L2_CAP_DEVICE_CAPS;
      caps.device_caps = config_.device_caps;
      return 0;
    }
    case VIDIOC_ENUM_FMT: {
      auto& desc = *static_cast<v4l2_fmtdesc*>(arg);
      if (desc.type != V4L2_BUF_TYPE_VIDEO_CAPTURE || desc.index >= config_.formats.size()) return EINVAL;
      const auto& format = config_.formats[desc.index];
      const std::uint32_t index = desc.index;
      desc = {};
      desc.index = index;
      desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      desc.pixelformat = format.fourcc;
      desc.flags = is_jpeg(format.fourcc) ? V4L2_FMT_FLAG_COMPRESSED : 0;
      copy_name(desc.description, sizeof desc.description, format.description);
      return 0;
    }
    case VIDIOC_ENUM_FRAMESIZES: {
      auto& entry = *static_cast<v4l2_frmsizeenum*>(arg);
      const EmulatedFormat* format = find_format(entry.pixel_format);
      if (!format) return EINVAL;
      if (format->stepwise) {
        if (entry.index != 0) return EINVAL;
        entry.type = V4L2_FRMSIZE_TYPE_STEPWISE;
        entry.stepwise = {std::uint32_t(format->min_size.width), std::uint32_t(format->max_size.width),
                          std::uint32_t(format->step.width),     std::uint32_t(format->min_size.height),
                          std::uint32_t(format->max_size.height), std::uint32_t(format->step.height)};
        return 0;
      }
      if (entry.index >= format->sizes.size()) return EINVAL;
      entry.type = V4L2_FRMSIZE_TYPE_DISCRETE;
      entry.discrete.width = std::uint32_t(format->sizes[entry.index].size.width);
      entry.discrete.height = std::uint32_t(format->sizes[entry.index].size.height);
      return 0;
    }
    case VIDIOC_ENUM_FRAMEINTERVALS: {
      auto& entry = *static_cast<v4l2_frmivalenum*>(arg);
      const auto* intervals = intervals_at(entry.pixel_format, cv::Size(int(entry.width), int(entry.height)));
      if (!intervals || entry.index >= intervals->size()) return EINVAL;
      entry.type = V4L2_FRMIVAL_TYPE_DISCRETE;
      entry.discrete = (*intervals)[entry.index];
      return 0;
    }
    case VIDIOC_G_FMT: {
      auto& format = *static_cast<v4l2_format*>(arg);
      if (format.type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
      format.fmt.pix = format_;
      return 0;
    }
    case VIDIOC_S_FMT: return set_format(fd, *static_cast<v4l2_format*>(arg));
    case VIDIOC_G_PARM: {
      auto& parm = *static_cast<v4l2_streamparm*>(arg);
      if (parm.type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
      parm.parm.capture = {};
      parm.parm.capture.capability = config_.has_timeperframe ? V4L2_CAP_TIMEPERFRAME : 0;
      parm.parm.capture.timeperframe = interval_;
      return 0;
    }
    case VIDIOC_S_PARM: return set_parm(*static_cast<v4l2_streamparm*>(arg));
    case VIDIOC_QUERYCTRL: {
      auto& query = *static_cast<v4l2_queryctrl*>(arg);
      const EmulatedControl* control = find_control(query.id);
      if (!control) return EINVAL;
      const std::uint32_t id = query.id;
      query = {};
      query.id = id;
      query.type = control->type;
      copy_name(query.name, sizeof query.name, control->name);
      query.minimum = control->minimum;
      query.maximum = control->maximum;
      query.step = control->step;
      query.default_value = control->default_value;
      query.flags = control->flags;
      if (id == V4L2_CID_EXPOSURE_ABSOLUTE && control_values_.count(V4L2_CID_EXPOSURE_AUTO) &&
          control_values_[V4L2_CID_EXPOSURE_AUTO] != V4L2_EXPOSURE_MANUAL)
        query.flags |= V4L2_CTRL_FLAG_INACTIVE;
      return 0;
    }
    case VIDIOC_QUERYMENU: {
      auto& item = *static_cast<v4l2_querymenu*>(arg);
      const EmulatedControl* control = find_control(item.id);
      if (!control || control->type != V4L2_CTRL_TYPE_MENU) return EINVAL;
      if (std::find(control->menu.begin(), control->menu.end(), int(item.index)) == control->menu.end()) return EINVAL;
      copy_name(item.name, sizeof item.name, control->name + " " + std::to_string(item.index));
      return 0;
    }
    case VIDIOC_G_CTRL: {
      auto& control = *static_cast<v4l2_control*>(arg);
      if (!find_control(control.id)) return EINVAL;
      control.value = control_values_[control.id];
      return 0;
    }
    case VIDIOC_S_CTRL: return set_control(*static_cast<v4l2_control*>(arg));
    case VIDIOC_REQBUFS: return request_buffers(fd, *static_cast<v4l2_requestbuffers*>(arg));
    case VIDIOC_QUERYBUF: {
      auto& query = *static_cast<v4l2_buffer*>(arg);
      if (query.type != V4L2_BUF_TYPE_VIDEO_CAPTURE || query.memory != V4L2_MEMORY_MMAP || query.index >= buffers_.size())
        return EINVAL;
      const Buffer& buffer = buffers_[query.index];
      const std::uint32_t index = query.index;
      query = {};
      query.index = index;
      query.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      query.memory = V4L2_MEMORY_MMAP;
      query.length = std::uint32_t(buffer.memory->size());
      query.m.offset = buffer.offset;
      query.flags = (buffer.mappings ? V4L2_BUF_FLAG_MAPPED : 0) | (buffer.queued ? V4L2_BUF_FLAG_QUEUED : 0) |
                    (buffer.done ? V4L2_BUF_FLAG_DONE : 0);
      return 0;
    }
    case VIDIOC_QBUF: {
      auto& query = *static_cast<v4l2_buffer*>(arg);
      if (fd != queue_owner_) return EBUSY;
      if (query.type != V4L2_BUF_TYPE_VIDEO_CAPTURE || query.memory != V4L2_MEMORY_MMAP || query.index >= buffers_.size())
        return EINVAL;
      Buffer& buffer = buffers_[query.index];
      if (buffer.queued || buffer.done) return EINVAL;  // vb2: "buffer is not in dequeued state"
      buffer.queued = true;
      queue_order_.push_back(query.index);
      query.flags = V4L2_BUF_FLAG_QUEUED | (buffer.mappings ? V4L2_BUF_FLAG_MAPPED : 0);
      return 0;
    }
    case VIDIOC_DQBUF: {
      if (fd != queue_owner_) return EBUSY;
      return dequeue(*static_cast<v4l2_buffer*>(arg));
    }
    case VIDIOC_STREAMON: {
      if (*static_cast<int*>(arg) != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
      if (buffers_.empty() || fd != queue_owner_) return EINVAL;  // vb2: no buffers allocated
      if (!streaming_) sequence_ = 0;  // uvcvideo restarts the frame counter with the stream
      streaming_ = true;
      return 0;
    }
    case VIDIOC_STREAMOFF: {
      if (*static_cast<int*>(arg) != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
      if (queue_owner_ != -1 && fd != queue_owner_) return EBUSY;
      // Stops, and hands every buffer back to the application, filled or not.
      streaming_ = false;
      for (auto& buffer : buffers_) buffer.queued = buffer.done = false;
      queue_order_.clear();
      return 0;
    }
    default: return ENOTTY;
  }
}

int EmulatedV4l2Device::set_format(int fd, v4l2_format& format) {
  if (format.type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
  if (fd != -1 && !buffers_.empty()) return EBUSY;  // vb2_is_busy(): buffers allocated
  auto& pix = format.fmt.pix;
  const EmulatedFormat* chosen = find_format(pix.pixelformat);
  if (!chosen) {
    if (config_.s_fmt_policy == SFmtPolicy::kRejectUnsupported) return EINVAL;
    chosen = &config_.formats.front();
  }
  cv::Size size(int(pix.width), int(pix.height));
  if (fd != -1 && config_.s_fmt_keeps_size) size = cv::Size(int(format_.width), int(format_.height));
  if (chosen->stepwise) {
    auto snap = [](int v, int lo, int hi, int step) { return lo + (std::clamp(v, lo, hi) - lo) / step * step; };
    size = {snap(size.width, chosen->min_size.width, chosen->max_size.width, chosen->step.width),
            snap(size.height, chosen->min_size.height, chosen->max_size.height, chosen->step.height)};
  } else {
    // The nearest listed size, as uvc_v4l2_try_format() picks it.
    cv::Size best = chosen->sizes.front().size;
    long best_distance = -1;
    for (const auto& entry : chosen->sizes) {
      const long distance = std::labs(long(entry.size.width) - size.width) + std::labs(long(entry.size.height) - size.height);
      if (best_distance < 0 || distance < best_distance) {
        best = entry.size;
        best_distance = distance;
      }
    }
    size = best;
  }
  pix.pixelformat = chosen->fourcc;
  pix.width = std::uint32_t(size.width);
  pix.height = std::uint32_t(size.height);
  pix.field = V4L2_FIELD_NONE;
  pix.colorspace = V4L2_COLORSPACE_SRGB;
  if (chosen->fourcc == V4L2_PIX_FMT_YUYV) {
    pix.bytesperline = pix.width * 2 + config_.yuyv_padding;
    pix.sizeimage = pix.bytesperline * pix.height;
  } else {
    pix.bytesperline = 0;
    pix.sizeimage = pix.width * pix.height * 2;
  }
  format_ = pix;
  // A new format keeps the frame rate only if the new mode has it; else the fastest.
  if (const auto* intervals = intervals_at(pix.pixelformat, size)) {
    const bool kept = std::any_of(intervals->begin(), intervals->end(), [&](const v4l2_fract& f) {
      return f.numerator == interval_.numerator && f.denominator == interval_.denominator;
    });
    if (!kept && !intervals->empty()) interval_ = intervals->front();
  }
  return 0;
}

int EmulatedV4l2Device::set_parm(v4l2_streamparm& parm) {
  if (!config_.has_timeperframe) return ENOTTY;
  if (parm.type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
  const auto* intervals = intervals_at(format_.pixelformat, cv::Size(int(format_.width), int(format_.height)));
  if (intervals && !intervals->empty()) {
    const v4l2_fract wanted = parm.parm.capture.timeperframe;
    v4l2_fract best = intervals->front();
    if (wanted.numerator && wanted.denominator) {
      const double fps = fps_of(wanted);
      for (const auto& f : *intervals)
        if (std::abs(fps_of(f) - fps) < std::abs(fps_of(best) - fps)) best = f;
    }
    interval_ = best;
  }
  parm.parm.capture = {};
  parm.parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
  parm.parm.capture.timeperframe = interval_;
  return 0;
}

int EmulatedV4l2Device::set_control(v4l2_control& request) {
  EmulatedControl* control = find_control(request.id);
  if (!control) return EINVAL;
  if (control->flags & V4L2_CTRL_FLAG_READ_ONLY) return EACCES;
  if (control->type == V4L2_CTRL_TYPE_MENU) {
    if (std::find(control->menu.begin(), control->menu.end(), request.value) == control->menu.end()) return EINVAL;
  } else {
    // The control framework clamps integers into range and onto the step.
    const int clamped = std::clamp(request.value, control->minimum, control->maximum);
    request.value = control->minimum + (clamped - control->minimum) / control->step * control->step;
  }
  // uvcvideo refuses a control whose auto master is not in manual mode.
  if (request.id == V4L2_CID_EXPOSURE_ABSOLUTE && control_values_.count(V4L2_CID_EXPOSURE_AUTO) &&
      control_values_[V4L2_CID_EXPOSURE_AUTO] != V4L2_EXPOSURE_MANUAL)
    return EACCES;
  control_values_[request.id] = request.value;
  return 0;
}

int EmulatedV4l2Device::request_buffers(int fd, v4l2_requestbuffers& request) {
  if (request.type != V4L2_BUF_TYPE_VIDEO_CAPTURE || request.memory != V4L2_MEMORY_MMAP) return EINVAL;
  if (queue_owner_ != -1 && fd != queue_owner_) return EBUSY;
  if (streaming_) return EBUSY;
  free_buffers();
  if (request.count == 0) return 0;
  const std::uint32_t count = std::clamp(request.count, config_.min_buffers, config_.max_buffers);
  for (std::uint32_t index = 0; index < count; ++index) {
    Buffer buffer;
    buffer.memory = std::make_shared<std::vector<std::uint8_t>>(format_.sizeimage);
    buffer.offset = index * kBufferOffsetStride;
    buffer.info.index = index;
    buffer.info.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buffer.info.memory = V4L2_MEMORY_MMAP;
    buffers_.push_back(std::move(buffer));
  }
  queue_owner_ = fd;
  request.count = count;
  return 0;
}

int EmulatedV4l2Device::dequeue(v4l2_buffer& request) {
  if (request.type != V4L2_BUF_TYPE_VIDEO_CAPTURE || request.memory != V4L2_MEMORY_MMAP) return EINVAL;
  if (!streaming_) return EINVAL;
  switch (front_event()) {
    case Event::kDqbufInterrupted: pop_event(); return EINTR;
    case Event::kSpuriousWakeup: pop_event(); return EAGAIN;
    default: break;
  }
  if (!frame_ready()) {
    // A frame already filled is still handed out; only then does an unplug bite.
    if (front_event() == Event::kUnplug) {
      pop_event();
      unplug();
      return ENODEV;
    }
    return EAGAIN;  // non-blocking, nothing filled (a blocking call would wait)
  }
  for (auto& buffer : buffers_) {
    if (!buffer.done) continue;
    buffer.done = false;
    request = buffer.info;
    request.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    request.memory = V4L2_MEMORY_MMAP;
    request.length = std::uint32_t(buffer.memory->size());
    request.m.offset = buffer.offset;
    request.flags &= ~V4L2_BUF_FLAG_DONE;
    if (buffer.mappings) request.flags |= V4L2_BUF_FLAG_MAPPED;
    return 0;
  }
  return EAGAIN;
}

}  // namespace gridlight::testing

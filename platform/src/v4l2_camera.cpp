#include "gridlight/platform/v4l2_camera.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <time.h>

#include <cerrno>
#include <cmath>
#include <sstream>

#include "frame_decoder.hpp"
#include "gridlight/core/error.hpp"
#include "v4l2_buffers.hpp"
#include "v4l2_controls.hpp"
#include "v4l2_io.hpp"
#include "v4l2_mode.hpp"
#include "v4l2_query.hpp"

namespace gridlight {

using namespace v4l2;

const char* to_string(V4l2PixelFormat format) {
  switch (format) {
    case V4l2PixelFormat::kAny: return "YUYV or MJPEG";
    case V4l2PixelFormat::kYuyv: return "YUYV";
    case V4l2PixelFormat::kMjpeg: return "MJPEG";
  }
  return "unknown";
}

void V4l2CameraOptions::check() const {
  if (device.empty()) throw InvalidArgument("V4l2CameraOptions.device: empty path");
  if (size.width <= 0 || size.height <= 0) throw InvalidArgument("V4l2CameraOptions.size: must be positive");
  if (size.width % 2) throw InvalidArgument("V4l2CameraOptions.size: width must be even (YUYV packs pixel pairs)");
  if (!(fps > 0.0) || !std::isfinite(fps)) throw InvalidArgument("V4l2CameraOptions.fps: must be positive");
  if (buffer_count < 2 || buffer_count > 32) throw InvalidArgument("V4l2CameraOptions.buffer_count: must be 2..32");
  if (exposure_ms && (!(*exposure_ms > 0.0) || !std::isfinite(*exposure_ms)))
    throw InvalidArgument("V4l2CameraOptions.exposure_ms: must be positive");
  if (gain && *gain < 0) throw InvalidArgument("V4l2CameraOptions.gain: must not be negative");
}

struct V4l2Camera::State {
  int fd = -1;
  V4l2DeviceInfo device;
  V4l2Negotiation negotiation;
  MappedBuffers buffers;
  std::unique_ptr<FrameDecoder> decoder;
  bool streaming = false;
  bool have_sequence = false;
  std::uint32_t last_sequence = 0;
};

namespace {

void set_format(Io& io, const std::string& path, const ModeChoice& mode, V4l2Negotiation& negotiation) {
  v4l2_format format{};
  format.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  format.fmt.pix.width = std::uint32_t(mode.size.width);
  format.fmt.pix.height = std::uint32_t(mode.size.height);
  format.fmt.pix.pixelformat = mode.fourcc;
  format.fmt.pix.field = V4L2_FIELD_NONE;
  const std::string wanted = fourcc_to_string(mode.fourcc) + " " + std::to_string(mode.size.width) + "x" + std::to_string(mode.size.height);
  int error = io.ioctl(VIDIOC_S_FMT, &format);
  if (error == EINVAL) throw InvalidArgument(path + ": the driver refused " + wanted + " although it lists it (" + call_error(VIDIOC_S_FMT, error) + ")");
  if (error == EBUSY) throw InvalidState(path + ": the device is busy (" + call_error(VIDIOC_S_FMT, error) + "); is another program capturing from it?");
  if (is_device_loss(error)) throw FileError(path, "", "device went away while setting the format (" + call_error(VIDIOC_S_FMT, error) + ")");
  if (error) throw Error(path + ": " + call_error(VIDIOC_S_FMT, error));
  // S_FMT may adjust instead of failing; G_FMT says what the driver really runs.
  v4l2_format current{};
  current.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  error = io.ioctl(VIDIOC_G_FMT, &current);
  if (is_device_loss(error)) throw FileError(path, "", "device went away while reading the format (" + call_error(VIDIOC_G_FMT, error) + ")");
  if (error) throw Error(path + ": " + call_error(VIDIOC_G_FMT, error));
  const auto& pix = current.fmt.pix;
  if (pix.pixelformat != mode.fourcc || int(pix.width) != mode.size.width || int(pix.height) != mode.size.height)
    throw InvalidArgument(path + ": asked for " + wanted + ", the driver set " + fourcc_to_string(pix.pixelformat) + " " +
                          std::to_string(pix.width) + "x" + std::to_string(pix.height));
  negotiation.fourcc = pix.pixelformat;
  negotiation.size = mode.size;
  negotiation.bytes_per_line = pix.bytesperline;
  if (mode.fourcc == V4L2_PIX_FMT_YUYV && negotiation.bytes_per_line == 0) negotiation.bytes_per_line = pix.width * 2;
  negotiation.image_bytes = pix.sizeimage;
  if (pix.field != V4L2_FIELD_NONE && pix.field != V4L2_FIELD_ANY)
    negotiation.notes.push_back("the driver delivers interlaced fields (field " + std::to_string(pix.field) + "); frames are used as they come");
}

void set_frame_rate(Io& io, const std::string& path, const ModeChoice& mode, V4l2Negotiation& negotiation) {
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  int error = io.ioctl(VIDIOC_G_PARM, &parm);
  if (is_device_loss(error)) throw FileError(path, "", "device went away while reading the frame rate (" + call_error(VIDIOC_G_PARM, error) + ")");
  if (error || !(parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
    negotiation.notes.push_back("the driver cannot set the frame rate; it runs at its own");
    if (!error) negotiation.interval = {parm.parm.capture.timeperframe.numerator, parm.parm.capture.timeperframe.denominator};
    return;
  }
  if (mode.interval.numerator == 0) {
    negotiation.interval = {parm.parm.capture.timeperframe.numerator, parm.parm.capture.timeperframe.denominator};
    return;
  }
  parm = {};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  parm.parm.capture.timeperframe.numerator = mode.interval.numerator;
  parm.parm.capture.timeperframe.denominator = mode.interval.denominator;
  error = io.ioctl(VIDIOC_S_PARM, &parm);
  if (is_device_loss(error)) throw FileError(path, "", "device went away while setting the frame rate (" + call_error(VIDIOC_S_PARM, error) + ")");
  if (error) {
    negotiation.notes.push_back("the driver refused the frame rate (" + call_error(VIDIOC_S_PARM, error) + ")");
    return;
  }
  // The driver writes back the interval it chose.
  negotiation.interval = {parm.parm.capture.timeperframe.numerator, parm.parm.capture.timeperframe.denominator};
}

double monotonic_now() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return double(now.tv_sec) + now.tv_nsec * 1e-9;
}

}  // namespace

V4l2Camera::V4l2Camera(V4l2CameraOptions options, std::shared_ptr<V4l2System> system)
    : options_(std::move(options)), system_(std::move(system)) {
  options_.check();
  if (!system_) throw InvalidArgument("V4l2Camera: system is null");
}

V4l2Camera::~V4l2Camera() { close(); }

bool V4l2Camera::is_open() const { return state_ != nullptr; }
bool V4l2Camera::is_started() const { return state_ && state_->streaming; }

const V4l2DeviceInfo& V4l2Camera::device_info() const {
  if (!state_) throw InvalidState(options_.device + ": camera not open");
  return state_->device;
}

const V4l2Negotiation& V4l2Camera::negotiation() const {
  if (!state_) throw InvalidState(options_.device + ": camera not open");
  return state_->negotiation;
}

SourceInfo V4l2Camera::info() const {
  if (!state_) throw InvalidState(options_.device + ": camera not open");
  const auto& n = state_->negotiation;
  SourceInfo info;
  info.image_size = n.size;
  info.fps = n.interval.fps();
  std::ostringstream text;
  text << "v4l2 " << options_.device << " (" << state_->device.card << ") " << n.size.width << "x" << n.size.height << " "
       << fourcc_to_string(n.fourcc) << " " << info.fps << " fps";
  info.description = text.str();
  return info;
}

void V4l2Camera::open() {
  if (state_) throw InvalidState(options_.device + ": camera already open");
  stats_ = {};
  last_error_.clear();
  const std::string& path = options_.device;
  int fd = -1;
  do {
    fd = system_->open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) {
    const int error = errno;
    throw FileError(path, "", "cannot open: " + errno_text(error) + open_hint(error));
  }
  auto state = std::make_unique<State>();
  state->fd = fd;
  Io io(*system_, fd, &stats_.interrupted_calls);
  try {
    state->device.path = path;
    query_device(io, path, state->device);
    const ModeChoice mode = choose_mode(state->device, options_, [&](std::uint32_t fourcc, const cv::Size& size) {
      return enumerate_rates(io, path, fourcc, size);
    });
    set_format(io, path, mode, state->negotiation);
    set_frame_rate(io, path, mode, state->negotiation);
    apply_controls(io, state->device, options_, state->negotiation);
    state->decoder = std::make_unique<FrameDecoder>(state->negotiation.fourcc, state->negotiation.size,
                                                    state->negotiation.bytes_per_line);
    state->buffers.allocate(io, path, options_.buffer_count);
    state->negotiation.buffer_count = int(state->buffers.size());
  } catch (...) {
    state->buffers.release(io, true);
    system_->close(fd);
    throw;
  }
  state_ = std::move(state);
}

void V4l2Camera::start() {
  if (!state_) throw InvalidState(options_.device + ": start() before open()");
  if (state_->streaming) return;
  Io io(*system_, state_->fd, &stats_.interrupted_calls);
  auto lost = [&](unsigned long request, int error) {
    last_error_ = call_error(request, error);
    close();
    throw FileError(options_.device, "", "device went away while starting the stream (" + last_error_ + ")");
  };
  // STREAMOFF (or a fresh REQBUFS) hands every buffer back to us, so all of them go in.
  for (std::size_t index = 0; index < state_->buffers.size(); ++index) {
    v4l2_buffer buffer{};
    buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buffer.memory = V4L2_MEMORY_MMAP;
    buffer.index = std::uint32_t(index);
    const int error = io.ioctl(VIDIOC_QBUF, &buffer);
    if (is_device_loss(error)) lost(VIDIOC_QBUF, error);
    if (error) {
      // STREAMOFF hands back the buffers queued so far, so start() can be tried again.
      int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      io.ioctl(VIDIOC_STREAMOFF, &type);
      throw Error(options_.device + ": " + call_error(VIDIOC_QBUF, error));
    }
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  const int error = io.ioctl(VIDIOC_STREAMON, &type);
  if (is_device_loss(error)) lost(VIDIOC_STREAMON, error);
  if (error) {
    // Leave the queue as stop() would, so start() can be tried again.
    io.ioctl(VIDIOC_STREAMOFF, &type);
    throw Error(options_.device + ": " + call_error(VIDIOC_STREAMON, error) +
                (error == ENOSPC ? "; not enough USB bandwidth: try MJPEG or a smaller size" : ""));
  }
  state_->streaming = true;
  state_->have_sequence = false;
}

FrameStatus V4l2Camera::next(Frame& frame, std::chrono::milliseconds timeout) {
  if (!state_ || !state_->streaming) throw InvalidState(options_.device + ": next() outside start() and stop()");
  using Clock = std::chrono::steady_clock;
  const bool forever = timeout.count() < 0;
  const auto deadline = Clock::now() + timeout;
  Io io(*system_, state_->fd, &stats_.interrupted_calls);
  auto device_lost = [&](const std::string& why) {
    last_error_ = why;
    state_->buffers.release(io, true);
    system_->close(state_->fd);
    state_.reset();
    return FrameStatus::kDeviceLost;
  };

  for (;;) {
    int wait_ms = -1;
    if (!forever) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      wait_ms = int(std::max<long long>(0, left));
    }
    pollfd request{state_->fd, POLLIN, 0};
    const int ready = system_->poll(&request, 1, wait_ms);
    if (ready < 0) {
      const int error = errno;
      if (error == EINTR) {
        io.count_interrupt();
        continue;
      }
      throw Error(options_.device + ": poll: " + errno_text(error));
    }
    if (ready == 0) {
      ++stats_.timeouts;
      return FrameStatus::kTimeout;
    }
    if (request.revents & (POLLHUP | POLLNVAL)) return device_lost("poll: the device hung up (unplugged?)");

    v4l2_buffer buffer{};
    buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buffer.memory = V4L2_MEMORY_MMAP;
    const int error = io.ioctl(VIDIOC_DQBUF, &buffer);
    if (error == EAGAIN) {
      // Readable without a buffer: another reader, or POLLERR from a queue in error. DQBUF tells
      // the error apart; a plain wake-up just waits again.
      if (request.revents & POLLERR) return device_lost("poll reported an error and no buffer is ready");
      ++stats_.spurious_wakeups;
      continue;
    }
    if (is_device_loss(error)) return device_lost(call_error(VIDIOC_DQBUF, error));
    if (error) throw Error(options_.device + ": " + call_error(VIDIOC_DQBUF, error));
    if (buffer.index >= state_->buffers.size())
      throw Error(options_.device + ": VIDIOC_DQBUF returned buffer " + std::to_string(buffer.index) + " of " +
                  std::to_string(state_->buffers.size()));

    if (state_->have_sequence && buffer.sequence > state_->last_sequence + 1)
      stats_.sequence_gaps += buffer.sequence - state_->last_sequence - 1;
    state_->have_sequence = true;
    state_->last_sequence = buffer.sequence;

    // Convert first, then give the buffer straight back: the frame owns its pixels.
    bool good = false;
    if (buffer.flags & V4L2_BUF_FLAG_ERROR) {
      ++stats_.dropped_error_flag;
    } else {
      const std::size_t bytes = std::min<std::size_t>(buffer.bytesused, state_->buffers.length(buffer.index));
      const DecodeResult result = state_->decoder->decode(state_->buffers.data(buffer.index), bytes, frame.image);
      if (result == DecodeResult::kShort) ++stats_.dropped_short;
      if (result == DecodeResult::kCorrupt) ++stats_.dropped_corrupt;
      good = result == DecodeResult::kOk;
    }
    if (good) {
      const double stamp = double(buffer.timestamp.tv_sec) + buffer.timestamp.tv_usec * 1e-6;
      // Drivers that cannot stamp frames leave 0; the dequeue time is the next best thing.
      frame.timestamp = stamp > 0.0 ? stamp : monotonic_now();
      frame.sequence = buffer.sequence;
      frame.cam_from_world.reset();
    }
    v4l2_buffer requeue{};
    requeue.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    requeue.memory = V4L2_MEMORY_MMAP;
    requeue.index = buffer.index;
    const int queue_error = io.ioctl(VIDIOC_QBUF, &requeue);
    if (is_device_loss(queue_error)) return device_lost(call_error(VIDIOC_QBUF, queue_error));
    if (queue_error) throw Error(options_.device + ": " + call_error(VIDIOC_QBUF, queue_error));
    if (good) {
      ++stats_.frames;
      return FrameStatus::kFrame;
    }
    if (!forever && Clock::now() >= deadline) {
      ++stats_.timeouts;
      return FrameStatus::kTimeout;
    }
  }
}

void V4l2Camera::stop() {
  if (!state_ || !state_->streaming) return;
  Io io(*system_, state_->fd, &stats_.interrupted_calls);
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  const int error = io.ioctl(VIDIOC_STREAMOFF, &type);
  state_->streaming = false;
  if (is_device_loss(error)) {
    last_error_ = call_error(VIDIOC_STREAMOFF, error);
    state_->buffers.release(io, true);
    system_->close(state_->fd);
    state_.reset();
    return;
  }
  if (error) throw Error(options_.device + ": " + call_error(VIDIOC_STREAMOFF, error));
}

void V4l2Camera::close() noexcept {
  if (!state_) return;
  Io io(*system_, state_->fd, &stats_.interrupted_calls);
  bool gone = false;
  if (state_->streaming) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    gone = is_device_loss(io.ioctl(VIDIOC_STREAMOFF, &type));
  }
  state_->buffers.release(io, gone);
  system_->close(state_->fd);
  state_.reset();
}

}  // namespace gridlight

#pragma once
// An emulated V4L2 capture device: a V4l2System that answers every call the camera makes the way
// the kernel (videodev2 + videobuf2, as uvcvideo uses them) does, without a kernel or a camera.
//
// Time passes instantly: poll() never sleeps. When the stream runs and a buffer is queued a frame
// is ready at once, unless the script says otherwise; a stall makes poll() return 0 as if its
// timeout had run out. Frames are test images (expected_image()) in the current format: YUYV
// converted with BT.601 limited range (what cv::COLOR_YUV2BGR_YUYV inverts), MJPEG encoded with
// OpenCV. Driver time stamps are 1000 s + sequence * frame interval.
//
// Faults come from a script of events, consumed in order by poll() and DQBUF, from one-shot
// errors injected into a named call (fail_next), and from unplug()/replug().

#include <linux/videodev2.h>

#include <opencv2/core.hpp>

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "gridlight/platform/v4l2_system.hpp"

namespace gridlight::testing {

struct EmulatedSize {
  cv::Size size;
  std::vector<v4l2_fract> intervals;  // time per frame, fastest first
};

struct EmulatedFormat {
  std::uint32_t fourcc = V4L2_PIX_FMT_YUYV;
  std::string description = "YUYV 4:2:2";
  std::vector<EmulatedSize> sizes;  // discrete sizes, listed in this order
  // Instead of `sizes`: a stepwise range (ENUM_FRAMESIZES answers index 0 only), with
  // `stepwise_intervals` at every size in it.
  bool stepwise = false;
  cv::Size min_size, max_size, step;
  std::vector<v4l2_fract> stepwise_intervals;
};

struct EmulatedControl {
  std::uint32_t id = 0;
  std::uint32_t type = V4L2_CTRL_TYPE_INTEGER;
  std::string name;
  int minimum = 0, maximum = 0, step = 1, default_value = 0;
  std::uint32_t flags = 0;
  std::vector<int> menu;  // menu controls: the indices QUERYMENU accepts
};

// How S_FMT treats a pixel format the device does not have.
enum class SFmtPolicy {
  kAdjust,            // the spec: replace it by the first format and answer 0 (modern drivers)
  kRejectUnsupported, // EINVAL (what older drivers did)
};

struct EmulatedDeviceConfig {
  std::string path = "/dev/video7";
  std::string driver = "uvcvideo", card = "Emulated Webcam", bus_info = "usb-emulated-1";
  std::uint32_t device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
  std::vector<EmulatedFormat> formats;
  std::vector<EmulatedControl> controls;
  SFmtPolicy s_fmt_policy = SFmtPolicy::kAdjust;
  std::uint32_t yuyv_padding = 0;     // bytes after each YUYV row (bytesperline = width*2 + padding)
  bool s_fmt_keeps_size = false;     // a quirky driver: S_FMT keeps its current size whatever is asked
  bool has_timeperframe = true;       // false: G_PARM reports no V4L2_CAP_TIMEPERFRAME, S_PARM is ENOTTY
  std::uint32_t min_buffers = 2, max_buffers = 8;
  int jpeg_quality = 95;

  // A typical USB 2 webcam: YUYV 640x480 @30/15, 320x240 @30/15, 1280x720 @10; MJPEG 640x480,
  // 1280x720 @30/15; exposure_auto (manual and aperture priority), exposure_absolute 1..5000,
  // gain 0..255.
  static EmulatedDeviceConfig webcam();
};

enum class Event {
  kFrame,             // a good frame
  kStall,             // poll() times out once
  kPollInterrupted,   // poll() fails once with EINTR
  kDqbufInterrupted,  // DQBUF fails once with EINTR
  kSpuriousWakeup,    // poll() says readable, then DQBUF says EAGAIN
  kShortFrame,        // a frame with bytesused half of what it needs
  kEmptyFrame,        // bytesused 0
  kCorruptJpeg,       // bytes that are no JPEG (and for YUYV: a good frame)
  kErrorFlag,         // a frame with V4L2_BUF_FLAG_ERROR
  kSkipSequence,      // the driver drops one frame: the next sequence number jumps by 2
  kUnplug,            // the device disappears at this point
};

class EmulatedV4l2Device final : public V4l2System {
 public:
  explicit EmulatedV4l2Device(EmulatedDeviceConfig config = EmulatedDeviceConfig::webcam());
  ~EmulatedV4l2Device() override;

  // V4l2System
  int open(const char* path, int flags) override;
  int close(int fd) override;
  int ioctl(int fd, unsigned long request, void* arg) override;
  void* mmap(void* address, std::size_t length, int protection, int flags, int fd, off_t offset) override;
  int munmap(void* address, std::size_t length) override;
  int poll(struct pollfd* fds, nfds_t count, int timeout_ms) override;

  // Test control.
  void script(std::vector<Event> events);
  void unplug();   // every open file now answers ENODEV; open() of the path answers ENOENT
  void replug();   // the device is back (as after a re-enumeration: a new open is needed)
  // The next call named `call` ("open", "mmap", "poll", "VIDIOC_STREAMON", ...) after `skip`
  // successful ones fails with `error`. Several failures for one call queue up in order.
  void fail_next(const std::string& call, int error, int skip = 0);

  // The picture frame `sequence` shows, before encoding.
  static cv::Mat expected_image(cv::Size size, std::uint64_t sequence);

  // Inspection.
  int calls(const std::string& name) const;  // how often a call was made ("VIDIOC_QBUF", "mmap")
  const std::map<std::string, int>& call_counts() const { return calls_; }
  int open_files() const;
  int live_mappings() const;
  bool streaming() const;
  int control_value(std::uint32_t id) const;
  v4l2_pix_format current_format() const { return format_; }
  v4l2_fract current_interval() const { return interval_; }
  std::uint32_t buffers_allocated() const { return std::uint32_t(buffers_.size()); }

 private:
  struct Buffer {
    std::shared_ptr<std::vector<std::uint8_t>> memory;  // shared with its mappings, as pages are
    std::uint32_t offset = 0;
    bool queued = false;   // with the driver, waiting to be filled
    bool done = false;     // filled, waiting for DQBUF
    int mappings = 0;
    v4l2_buffer info{};
  };
  struct Mapping {
    std::shared_ptr<std::vector<std::uint8_t>> keep_alive;
    std::size_t length = 0;
  };

  int fail_injected(const std::string& call);
  int handle(int fd, unsigned long request, void* arg);
  int set_format(int fd, v4l2_format& format);
  int set_parm(v4l2_streamparm& parm);
  int set_control(v4l2_control& control);
  int request_buffers(int fd, v4l2_requestbuffers& request);
  int dequeue(v4l2_buffer& buffer);
  bool frame_ready();          // fills the oldest queued buffer unless a stall is scripted
  void fill(Buffer& buffer, Event event);
  Event front_event() const { return script_.empty() ? Event::kFrame : script_.front(); }
  void pop_event() {
    if (!script_.empty()) script_.pop_front();
  }
  const EmulatedFormat* find_format(std::uint32_t fourcc) const;
  const std::vector<v4l2_fract>* intervals_at(std::uint32_t fourcc, cv::Size size) const;
  void reset_state();
  void free_buffers();
  EmulatedControl* find_control(std::uint32_t id);
  bool valid_fd(int fd) const;

  EmulatedDeviceConfig config_;
  std::map<std::string, int> calls_;
  std::map<std::string, std::deque<std::pair<int, int>>> injected_;  // call -> (skip, errno)
  std::deque<Event> script_;
  struct OpenFile {
    bool nonblocking = false;
    bool stale = false;  // opened before an unplug: ENODEV for ever
  };
  std::map<int, OpenFile> open_fds_;
  int queue_owner_ = -1;  // the file that allocated the buffers (others get EBUSY)
  std::deque<std::uint32_t> queue_order_;  // queued buffer indices, oldest first
  int next_fd_ = 100;
  bool plugged_ = true;
  v4l2_pix_format format_{};
  v4l2_fract interval_{1, 30};
  std::map<std::uint32_t, int> control_values_;
  std::vector<Buffer> buffers_;
  std::map<void*, Mapping> mappings_;
  bool streaming_ = false;
  std::uint32_t sequence_ = 0;
};

}  // namespace gridlight::testing

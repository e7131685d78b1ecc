#pragma once
// A V4L2 camera (UVC webcams and anything else with a video capture node and streaming I/O) as a
// frame source.
//
// open() queries the device, chooses YUYV or MJPEG at the requested size, sets the frame rate,
// applies manual exposure and gain where asked and the controls exist, and maps the driver's
// buffers. start() queues them and turns the stream on; next() polls with the timeout, dequeues
// one buffer, converts it to BGR8 (YUYV with cv::cvtColor, MJPEG with TurboJPEG), and queues it
// again at once, so a frame never aliases driver memory.
//
// Failures:
//  - A path that cannot be opened, or a node that is not a streaming video capture device:
//    FileError from open().
//  - No YUYV/MJPEG mode at the requested size, or (with require_controls) a missing control:
//    InvalidArgument from open(), naming what the device offers.
//  - A frame that the driver flags as broken (V4L2_BUF_FLAG_ERROR), that is shorter than the
//    format needs or whose JPEG does not decode cleanly is dropped and counted in stats();
//    next() keeps waiting for a good one within the same timeout.
//  - No frame within the timeout: FrameStatus::kTimeout; the stream keeps running, and stop() +
//    start() restarts it if a device stays stalled.
//  - The device going away (ENODEV, EIO, POLLHUP): FrameStatus::kDeviceLost; everything is
//    released and open() may be called again once the device is back.
//  - EINTR is retried; EAGAIN (a wake-up without a frame) goes back to poll.
//  - Anything else the kernel says that the protocol does not allow: gridlight::Error naming the
//    call and errno.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gridlight/platform/frame_source.hpp"
#include "gridlight/platform/v4l2_device_info.hpp"
#include "gridlight/platform/v4l2_system.hpp"

namespace gridlight {

enum class V4l2PixelFormat {
  kAny,    // YUYV when it reaches the requested frame rate at the requested size, else MJPEG
  kYuyv,   // uncompressed 4:2:2; no compression artefacts, but USB 2 limits it to small sizes
  kMjpeg,  // Motion-JPEG ("MJPG" or "JPEG"), decoded on the CPU
};

const char* to_string(V4l2PixelFormat format);

struct V4l2CameraOptions {
  std::string device = "/dev/video0";
  // The size must be one the device offers exactly: the rig calibration is only valid at the
  // size it was made at, so the camera never silently picks another.
  cv::Size size = {640, 480};
  double fps = 30.0;  // the nearest rate the device offers at that size is used
  V4l2PixelFormat format = V4l2PixelFormat::kAny;
  int buffer_count = 4;  // driver buffers to map; the driver may grant more or fewer (>= 2)
  // Manual exposure in milliseconds (the thesis fixed 15 ms so that frames under projector light
  // are comparable). Unset leaves the camera's own exposure alone. Devices take it in 100 us
  // steps (V4L2_CID_EXPOSURE_ABSOLUTE); the value is clamped to the device's range.
  std::optional<double> exposure_ms;
  std::optional<int> gain;  // V4L2_CID_GAIN in the device's own units; unset leaves it alone
  // When false, a device without the exposure or gain controls is used as it is and the
  // negotiation notes say so; when true that is an InvalidArgument from open().
  bool require_controls = false;

  // Throws InvalidArgument naming the bad field.
  void check() const;
};

// What open() settled on.
struct V4l2Negotiation {
  std::uint32_t fourcc = 0;
  cv::Size size;
  std::uint32_t bytes_per_line = 0;  // row stride of uncompressed formats (may exceed width * 2)
  std::uint32_t image_bytes = 0;     // the driver's buffer size per frame
  V4l2Interval interval;             // time per frame after S_PARM (0/0 when the driver has no S_PARM)
  int buffer_count = 0;              // buffers the driver granted
  std::optional<double> exposure_ms;  // read back after setting; unset when not set
  std::optional<int> gain;
  std::vector<std::string> notes;     // what could not be done and why ("no gain control")
};

// Counters since open(); reset by open().
struct V4l2Stats {
  std::uint64_t frames = 0;            // delivered by next()
  std::uint64_t dropped_error_flag = 0;  // driver said V4L2_BUF_FLAG_ERROR
  std::uint64_t dropped_short = 0;       // fewer bytes than the format needs (or none)
  std::uint64_t dropped_corrupt = 0;     // JPEG that did not decode cleanly
  std::uint64_t sequence_gaps = 0;       // frames the driver skipped, from its sequence numbers
  std::uint64_t timeouts = 0;
  std::uint64_t interrupted_calls = 0;   // EINTR, retried
  std::uint64_t spurious_wakeups = 0;    // EAGAIN from DQBUF after poll said readable
};

class V4l2Camera final : public FrameSource {
 public:
  explicit V4l2Camera(V4l2CameraOptions options,
                      std::shared_ptr<V4l2System> system = kernel_v4l2_system());
  ~V4l2Camera() override;

  void open() override;
  void start() override;
  FrameStatus next(Frame& frame, std::chrono::milliseconds timeout) override;
  void stop() override;
  void close() noexcept override;

  bool is_open() const override;
  bool is_started() const override;
  SourceInfo info() const override;

  const V4l2CameraOptions& options() const { return options_; }
  // Valid after open() (throw InvalidState before).
  const V4l2DeviceInfo& device_info() const;
  const V4l2Negotiation& negotiation() const;
  const V4l2Stats& stats() const { return stats_; }
  // Why the last kDeviceLost happened ("VIDIOC_DQBUF: No such device"); empty otherwise.
  const std::string& last_error() const { return last_error_; }

 private:
  struct State;
  V4l2CameraOptions options_;
  std::shared_ptr<V4l2System> system_;
  std::unique_ptr<State> state_;  // present while open
  V4l2Stats stats_;
  std::string last_error_;
};

}  // namespace gridlight

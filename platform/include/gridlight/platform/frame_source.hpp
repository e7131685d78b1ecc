#pragma once
// The interface every frame source implements: cameras, image folders, videos, the virtual rig and
// recordings.
//
// Push model: the application owns the loop. It pulls a frame with next() and pushes it into the
// SDK itself; nothing here spawns a thread or calls back. Capture is optional: an application that
// gets frames elsewhere never needs this module.
//
// Life cycle:   open() -> start() -> next()... -> stop() -> (start() again) -> close()
//  - open() acquires the device or files and settles the format, so info() is valid after it.
//  - start() begins delivery; stop() pauses it (a camera stops streaming; a file source stays
//    where it was, and start() resumes there).
//  - next() outside start()/stop() throws InvalidState.
//  - After kDeviceLost the source is closed; open() may be called again to reconnect.
//  - close() (and the destructor) release everything and never throw.
// A source is used from one thread at a time.

#include <chrono>
#include <string>

#include <opencv2/core.hpp>

#include "gridlight/platform/frame.hpp"

namespace gridlight {

struct SourceInfo {
  std::string description;  // for logs: "v4l2 /dev/video0 (HD Webcam) 640x480 MJPG 30 fps"
  cv::Size image_size;
  double fps = 0.0;          // nominal frame rate; 0 when unknown
  long long frame_count = -1;  // frames in a finite source, -1 for live sources or when unknown
};

// How a finite source spaces its frames in time.
enum class Pacing {
  kAsFastAsPossible,  // next() returns the next frame at once (tests, offline processing)
  kRecorded,          // next() waits until the frame is due by its time stamp, as if live
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  FrameSource() = default;
  FrameSource(const FrameSource&) = delete;
  FrameSource& operator=(const FrameSource&) = delete;

  virtual void open() = 0;
  virtual void start() = 0;
  // Waits at most `timeout` for a frame. A negative timeout waits without limit.
  virtual FrameStatus next(Frame& frame, std::chrono::milliseconds timeout) = 0;
  virtual void stop() = 0;
  virtual void close() noexcept = 0;

  virtual bool is_open() const = 0;
  virtual bool is_started() const = 0;
  // Valid after open(); throws InvalidState before.
  virtual SourceInfo info() const = 0;
};

}  // namespace gridlight

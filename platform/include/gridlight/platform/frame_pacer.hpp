#pragma once
// Spaces the frames of a finite source (folder, video, replay, virtual rig) by their time stamps,
// so that a recording can be replayed as if it were live.

#include <chrono>

#include "gridlight/platform/frame_source.hpp"

namespace gridlight {

class FramePacer {
 public:
  explicit FramePacer(Pacing pacing = Pacing::kAsFastAsPossible) : pacing_(pacing) {}

  Pacing pacing() const { return pacing_; }
  // The next frame is due at once, whatever its time stamp: called by start(), so a paused
  // stream resumes without a burst of overdue frames.
  void restart() { anchored_ = false; }

  // With kRecorded, sleeps until the frame stamped `timestamp` is due, measured from the first
  // frame after restart(). Returns false, having slept `timeout`, when the frame is due later
  // than that (the frame stays due at the same time). A negative timeout waits without limit.
  // With kAsFastAsPossible, returns true at once.
  bool wait_until_due(double timestamp, std::chrono::milliseconds timeout);

 private:
  using Clock = std::chrono::steady_clock;
  Pacing pacing_;
  bool anchored_ = false;
  Clock::time_point wall_origin_;
  double stream_origin_ = 0.0;
};

}  // namespace gridlight

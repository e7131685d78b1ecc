#include "gridlight/platform/frame_pacer.hpp"

#include <thread>

namespace gridlight {

bool FramePacer::wait_until_due(double timestamp, std::chrono::milliseconds timeout) {
  if (pacing_ == Pacing::kAsFastAsPossible) return true;
  const auto now = Clock::now();
  if (!anchored_) {
    anchored_ = true;
    wall_origin_ = now;
    stream_origin_ = timestamp;
    return true;
  }
  const auto due = wall_origin_ + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(timestamp - stream_origin_));
  if (due <= now) return true;
  if (timeout.count() >= 0 && now + timeout < due) {
    std::this_thread::sleep_for(timeout);
    return false;
  }
  std::this_thread::sleep_until(due);
  return true;
}

}  // namespace gridlight

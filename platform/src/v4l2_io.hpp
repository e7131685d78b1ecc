#pragma once
// ioctl with V4L2's conventions: EINTR retried, the error returned as a value, and names for
// messages.

#include <cstdint>
#include <string>

#include "gridlight/platform/v4l2_system.hpp"

namespace gridlight::v4l2 {

class Io {
 public:
  Io(V4l2System& system, int fd, std::uint64_t* interrupted = nullptr)
      : system_(system), fd_(fd), interrupted_(interrupted) {}

  // 0 on success, else errno. EINTR (a signal during the call) is retried: the call had no effect.
  int ioctl(unsigned long request, void* arg);
  V4l2System& system() { return system_; }
  int fd() const { return fd_; }
  void count_interrupt() {
    if (interrupted_) ++*interrupted_;
  }

 private:
  V4l2System& system_;
  int fd_;
  std::uint64_t* interrupted_;
};

// "VIDIOC_DQBUF"
const char* ioctl_name(unsigned long request);
// "No such device (ENODEV)"
std::string errno_text(int error);
// "VIDIOC_DQBUF: No such device (ENODEV)"
std::string call_error(unsigned long request, int error);

// What to try when open() of a video node fails with `error` ("; list the cameras with ...").
std::string open_hint(int error);

// errno values that mean the device is gone or unusable until it is opened again.
bool is_device_loss(int error);

}  // namespace gridlight::v4l2

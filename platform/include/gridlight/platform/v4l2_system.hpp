#pragma once
// The system calls the V4L2 camera makes, behind an interface, so tests can run the real protocol
// against an emulated device (platform/tests/emulated_v4l2_device.hpp) instead of the kernel.
//
// Every function has the C library's contract: it returns what the call returns (-1 or MAP_FAILED
// on failure) and reports the reason in errno. Implementations must be usable from one thread at
// a time; the camera never calls one from two threads.

#include <poll.h>
#include <sys/types.h>

#include <cstddef>
#include <memory>

namespace gridlight {

class V4l2System {
 public:
  virtual ~V4l2System() = default;
  virtual int open(const char* path, int flags) = 0;
  virtual int close(int fd) = 0;
  virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
  virtual void* mmap(void* address, std::size_t length, int protection, int flags, int fd, off_t offset) = 0;
  virtual int munmap(void* address, std::size_t length) = 0;
  virtual int poll(struct pollfd* fds, nfds_t count, int timeout_ms) = 0;
};

// The real thing: forwards each call to the kernel.
std::shared_ptr<V4l2System> kernel_v4l2_system();

}  // namespace gridlight

// The production V4l2System: straight calls into the C library.

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include "gridlight/platform/v4l2_system.hpp"

namespace gridlight {
namespace {

class KernelV4l2System final : public V4l2System {
 public:
  int open(const char* path, int flags) override { return ::open(path, flags); }
  int close(int fd) override { return ::close(fd); }
  int ioctl(int fd, unsigned long request, void* arg) override { return ::ioctl(fd, request, arg); }
  void* mmap(void* address, std::size_t length, int protection, int flags, int fd, off_t offset) override {
    return ::mmap(address, length, protection, flags, fd, offset);
  }
  int munmap(void* address, std::size_t length) override { return ::munmap(address, length); }
  int poll(struct pollfd* fds, nfds_t count, int timeout_ms) override { return ::poll(fds, count, timeout_ms); }
};

}  // namespace

std::shared_ptr<V4l2System> kernel_v4l2_system() {
  static const std::shared_ptr<V4l2System> system = std::make_shared<KernelV4l2System>();
  return system;
}

}  // namespace gridlight

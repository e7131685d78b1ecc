#include "v4l2_buffers.hpp"

#include <linux/videodev2.h>
#include <sys/mman.h>

#include <cerrno>

#include "gridlight/core/error.hpp"

namespace gridlight::v4l2 {
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& call, int error) {
  if (is_device_loss(error)) throw FileError(path, "", "device went away while mapping buffers (" + call + ": " + errno_text(error) + ")");
  throw Error(path + ": " + call + ": " + errno_text(error));
}

}  // namespace

MappedBuffers::~MappedBuffers() = default;

void MappedBuffers::allocate(Io& io, const std::string& path, int count) {
  v4l2_requestbuffers request{};
  request.count = std::uint32_t(count);
  request.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  request.memory = V4L2_MEMORY_MMAP;
  int error = io.ioctl(VIDIOC_REQBUFS, &request);
  if (error == EINVAL) throw Error(path + ": the driver does not offer memory-mapped streaming (" + call_error(VIDIOC_REQBUFS, error) + ")");
  if (error == EBUSY) throw InvalidState(path + ": the device is busy (" + call_error(VIDIOC_REQBUFS, error) + "); is another program capturing from it?");
  if (error) fail(path, ioctl_name(VIDIOC_REQBUFS), error);
  requested_ = true;
  try {
    // One buffer cannot stream (it would always be with the application); drivers grant >= 2.
    if (request.count < 2)
      throw Error(path + ": the driver granted " + std::to_string(request.count) + " buffers, streaming needs at least 2");
    for (std::uint32_t index = 0; index < request.count; ++index) {
      v4l2_buffer query{};
      query.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      query.memory = V4L2_MEMORY_MMAP;
      query.index = index;
      error = io.ioctl(VIDIOC_QUERYBUF, &query);
      if (error) fail(path, ioctl_name(VIDIOC_QUERYBUF), error);
      void* address = io.system().mmap(nullptr, query.length, PROT_READ | PROT_WRITE, MAP_SHARED, io.fd(), off_t(query.m.offset));
      if (address == MAP_FAILED) fail(path, "mmap", errno);
      buffers_.push_back({address, query.length});
    }
  } catch (...) {
    release(io, false);
    throw;
  }
}

void MappedBuffers::release(Io& io, bool device_gone) noexcept {
  for (const Buffer& buffer : buffers_) io.system().munmap(buffer.address, buffer.length);
  buffers_.clear();
  if (requested_ && !device_gone) {
    v4l2_requestbuffers request{};
    request.count = 0;
    request.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    request.memory = V4L2_MEMORY_MMAP;
    io.ioctl(VIDIOC_REQBUFS, &request);  // closing the fd frees them as well; this is only tidiness
  }
  requested_ = false;
}

}  // namespace gridlight::v4l2

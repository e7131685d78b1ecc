#pragma once
// The driver's capture buffers, mapped into this process (REQBUFS, QUERYBUF, mmap, munmap).

#include <cstddef>
#include <string>
#include <vector>

#include "v4l2_io.hpp"

namespace gridlight::v4l2 {

class MappedBuffers {
 public:
  MappedBuffers() = default;
  MappedBuffers(const MappedBuffers&) = delete;
  MappedBuffers& operator=(const MappedBuffers&) = delete;
  ~MappedBuffers();  // must be released before (release() needs the Io); asserts nothing, leaks nothing twice

  // Asks for `count` buffers and maps every one the driver grants. Throws FileError (device gone)
  // or Error (driver refused, naming the call); what was mapped is released again first.
  void allocate(Io& io, const std::string& path, int count);

  // Unmaps every buffer and, unless the device is gone, frees them in the driver (REQBUFS 0).
  void release(Io& io, bool device_gone) noexcept;

  std::size_t size() const { return buffers_.size(); }
  const std::uint8_t* data(std::size_t index) const { return static_cast<const std::uint8_t*>(buffers_[index].address); }
  std::size_t length(std::size_t index) const { return buffers_[index].length; }

 private:
  struct Buffer {
    void* address = nullptr;
    std::size_t length = 0;
  };
  std::vector<Buffer> buffers_;
  bool requested_ = false;
};

}  // namespace gridlight::v4l2

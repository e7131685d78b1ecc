#include "v4l2_io.hpp"

#include <linux/videodev2.h>

#include <cerrno>
#include <cstring>

namespace gridlight::v4l2 {

int Io::ioctl(unsigned long request, void* arg) {
  for (;;) {
    if (system_.ioctl(fd_, request, arg) == 0) return 0;
    const int error = errno;
    if (error != EINTR) return error;
    count_interrupt();
  }
}

const char* ioctl_name(unsigned long request) {
  switch (request) {
    case VIDIOC_QUERYCAP: return "VIDIOC_QUERYCAP";
    case VIDIOC_ENUM_FMT: return "VIDIOC_ENUM_FMT";
    case VIDIOC_ENUM_FRAMESIZES: return "VIDIOC_ENUM_FRAMESIZES";
    case VIDIOC_ENUM_FRAMEINTERVALS: return "VIDIOC_ENUM_FRAMEINTERVALS";
    case VIDIOC_G_FMT: return "VIDIOC_G_FMT";
    case VIDIOC_S_FMT: return "VIDIOC_S_FMT";
    case VIDIOC_G_PARM: return "VIDIOC_G_PARM";
    case VIDIOC_S_PARM: return "VIDIOC_S_PARM";
    case VIDIOC_QUERYCTRL: return "VIDIOC_QUERYCTRL";
    case VIDIOC_QUERYMENU: return "VIDIOC_QUERYMENU";
    case VIDIOC_G_CTRL: return "VIDIOC_G_CTRL";
    case VIDIOC_S_CTRL: return "VIDIOC_S_CTRL";
    case VIDIOC_REQBUFS: return "VIDIOC_REQBUFS";
    case VIDIOC_QUERYBUF: return "VIDIOC_QUERYBUF";
    case VIDIOC_QBUF: return "VIDIOC_QBUF";
    case VIDIOC_DQBUF: return "VIDIOC_DQBUF";
    case VIDIOC_STREAMON: return "VIDIOC_STREAMON";
    case VIDIOC_STREAMOFF: return "VIDIOC_STREAMOFF";
    default: return "ioctl";
  }
}

std::string errno_text(int error) {
  const char* name = nullptr;
  switch (error) {
    case EINVAL: name = "EINVAL"; break;
    case EAGAIN: name = "EAGAIN"; break;
    case EINTR: name = "EINTR"; break;
    case ENODEV: name = "ENODEV"; break;
    case ENOENT: name = "ENOENT"; break;
    case EIO: name = "EIO"; break;
    case EBUSY: name = "EBUSY"; break;
    case ENOMEM: name = "ENOMEM"; break;
    case EACCES: name = "EACCES"; break;
    case ERANGE: name = "ERANGE"; break;
    case ENOTTY: name = "ENOTTY"; break;
    case EPIPE: name = "EPIPE"; break;
    case EBADF: name = "EBADF"; break;
    default: break;
  }
  std::string text = std::strerror(error);
  if (name) text += std::string(" (") + name + ")";
  return text;
}

std::string call_error(unsigned long request, int error) {
  return std::string(ioctl_name(request)) + ": " + errno_text(error);
}

std::string open_hint(int error) {
  switch (error) {
    case ENOENT: return "; list the cameras with `v4l2-ctl --list-devices`";
    case EACCES: return "; add yourself to the `video` group";
    case EBUSY: return "; another program holds the device";
    default: return "";
  }
}

bool is_device_loss(int error) { return error == ENODEV || error == EIO || error == EPIPE || error == ENXIO; }

}  // namespace gridlight::v4l2

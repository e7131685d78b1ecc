#include "gridlight/platform/frame.hpp"

namespace gridlight {

const char* to_string(FrameStatus status) {
  switch (status) {
    case FrameStatus::kFrame: return "frame";
    case FrameStatus::kTimeout: return "timeout";
    case FrameStatus::kEndOfStream: return "end of stream";
    case FrameStatus::kDeviceLost: return "device lost";
  }
  return "unknown";
}

}  // namespace gridlight

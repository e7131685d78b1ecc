#include "recording_format.hpp"

#include <cstdio>

namespace gridlight::recording {

std::string frame_file(long long index) {
  char name[64];
  std::snprintf(name, sizeof name, kFramesPattern, int(index));
  return name;
}

std::string exact(double value) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

}  // namespace gridlight::recording

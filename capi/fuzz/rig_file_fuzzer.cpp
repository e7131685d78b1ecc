// libFuzzer: arbitrary bytes as a rig file through gridlight_rig_load. Any input must give either
// a rig or an error status with a message; never a crash, a leak or undefined behaviour.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "gridlight/gridlight.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = "/tmp/gridlight-rig-fuzz-" + std::to_string(getpid()) + ".yml";
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  gridlight_rig* rig = nullptr;
  const int32_t status = gridlight_rig_load(path.c_str(), 800, 600, &rig);
  if (status == GRIDLIGHT_OK) {
    gridlight_intrinsics cam, prj;
    gridlight_pose pose;
    if (rig == nullptr || gridlight_rig_get(rig, &cam, &prj, &pose) != GRIDLIGHT_OK) std::abort();
  } else if (rig != nullptr || gridlight_last_error_message()[0] == '\0') {
    std::abort();  // a failure must clear the handle and say why
  }
  gridlight_rig_destroy(rig);
  return 0;
}

// libFuzzer: arbitrary image views (size, stride, format, pixels) pushed through the C ABI's frame
// entry points: track against a map built once from the virtual rig, scan, and image writing.
// Every input must end in a status; never a crash or undefined behaviour.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "gridlight/gridlight.h"

namespace {

struct Fixture {
  gridlight_rig* rig = nullptr;
  gridlight_session* session = nullptr;
  Fixture() {
    gridlight_virtual_rig* vr = nullptr;
    gridlight_virtual_rig_options o = GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT;
    o.supersampling = 1;
    if (gridlight_rig_create_default(&rig) != GRIDLIGHT_OK || gridlight_virtual_rig_create(rig, &o, &vr) != GRIDLIGHT_OK ||
        gridlight_session_create(rig, nullptr, &session) != GRIDLIGHT_OK) {
      std::abort();
    }
    std::vector<uint8_t> pattern(640 * 480 * 3), white(640 * 480 * 3);
    gridlight_virtual_rig_render(vr, GRIDLIGHT_PROJECT_PATTERN, nullptr, 0, pattern.data(), pattern.size(), 640 * 3);
    gridlight_virtual_rig_render(vr, GRIDLIGHT_PROJECT_WHITE, nullptr, 1, white.data(), white.size(), 640 * 3);
    const gridlight_image_view p = {pattern.data(), 640, 480, 640 * 3, GRIDLIGHT_PIXEL_BGR8, 0.0};
    const gridlight_image_view w = {white.data(), 640, 480, 640 * 3, GRIDLIGHT_PIXEL_BGR8, 0.0};
    // Without a map, track() is exercised on its INVALID_STATE path only; keep going either way.
    gridlight_session_scan(session, &p, &w, nullptr, nullptr);
    gridlight_virtual_rig_destroy(vr);
  }
};

Fixture& fixture_instance() {
  static Fixture f;
  return f;
}

}  // namespace

// The fixture (a virtual-rig render and a scan) takes seconds under the sanitizers: made here,
// before libFuzzer's per-input timeout starts counting, not inside the first input.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  fixture_instance();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Fixture& fixture = fixture_instance();
  if (size <= 12) return 0;  // a header and at least one pixel byte to repeat
  // Header: width, height (mostly near the camera's 640x480 so the pixels get used), stride
  // slack, pixel format; the rest is pixel data, repeated to fill the view.
  int32_t width = (data[0] | (data[1] << 8)) % 700, height = (data[2] | (data[3] << 8)) % 520;
  if (data[4] & 1) {
    width = 640;
    height = 480;
  }
  const int32_t format = data[5] % 7;  // includes invalid values 0 and 6
  const int32_t slack = static_cast<int8_t>(data[6]);
  const int32_t bpp = format == GRIDLIGHT_PIXEL_GRAY8 ? 1 : format == GRIDLIGHT_PIXEL_RGBA8 ? 4 : format == GRIDLIGHT_PIXEL_YUYV ? 2 : 3;
  const int32_t stride = width * bpp + slack;
  const size_t bytes = stride > 0 && height > 0 ? static_cast<size_t>(stride) * height : 16;
  std::vector<uint8_t> pixels(bytes);
  for (size_t i = 0; i < bytes; ++i) pixels[i] = data[12 + i % (size - 12)];
  const gridlight_image_view view = {data[7] == 0 ? nullptr : pixels.data(), width, height, stride, format,
                                     static_cast<double>(data[8])};
  gridlight_frame_result result = GRIDLIGHT_FRAME_RESULT_INIT;
  if (data[9] & 1) result.struct_size = data[10];
  gridlight_session_track(fixture.session, &view, &result);
  if (data[9] & 2) {
    gridlight_session* s = nullptr;
    if (gridlight_session_create(fixture.rig, nullptr, &s) == GRIDLIGHT_OK) {
      gridlight_session_scan(s, &view, &view, nullptr, nullptr);
      gridlight_session_destroy(s);
    }
  }
  return 0;
}

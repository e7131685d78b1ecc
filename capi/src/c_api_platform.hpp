#pragma once
// The camera entry point with its system calls injectable, so that tests can run the C ABI's
// camera path against platform's emulated V4L2 device. Private to libgridlight.

#include <memory>

#include "gridlight/gridlight.h"
#include "gridlight/platform/v4l2_system.hpp"

namespace gridlight::capi {

// gridlight_source_open_camera() with `system` in place of the kernel; throws like an entry point
// body (call it inside guarded()).
int32_t open_camera_source(const gridlight_camera_options* options, std::shared_ptr<V4l2System> system,
                           gridlight_source** out_source);

}  // namespace gridlight::capi

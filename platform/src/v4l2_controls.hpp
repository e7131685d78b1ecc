#pragma once
// Manual exposure and gain through VIDIOC_S_CTRL, as far as the device has the controls.

#include <string>

#include "gridlight/platform/v4l2_camera.hpp"
#include "v4l2_io.hpp"

namespace gridlight::v4l2 {

// Applies options.exposure_ms and options.gain. Records what was set (read back with G_CTRL) in
// `negotiation`, and what could not be done in negotiation.notes, or throws InvalidArgument for
// it when options.require_controls. Throws FileError when the device goes away meanwhile.
void apply_controls(Io& io, V4l2DeviceInfo& device, const V4l2CameraOptions& options, V4l2Negotiation& negotiation);

}  // namespace gridlight::v4l2

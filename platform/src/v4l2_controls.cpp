#include "v4l2_controls.hpp"

#include <linux/videodev2.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "gridlight/core/error.hpp"

namespace gridlight::v4l2 {
namespace {

class ControlSetter {
 public:
  ControlSetter(Io& io, const V4l2DeviceInfo& device, const V4l2CameraOptions& options, V4l2Negotiation& negotiation)
      : io_(io), device_(device), options_(options), negotiation_(negotiation) {}

  // A control that cannot be set is either fatal or a note, as the options say.
  void problem(const std::string& what) {
    if (options_.require_controls) throw InvalidArgument(device_.path + ": " + what + " (require_controls is set)");
    negotiation_.notes.push_back(what);
  }

  // S_CTRL then G_CTRL; returns false (after problem()) when the device refuses.
  bool set(V4l2ControlInfo& control, int value, int* read_back) {
    v4l2_control request{};
    request.id = control.id;
    request.value = value;
    int error = io_.ioctl(VIDIOC_S_CTRL, &request);
    if (is_device_loss(error)) throw FileError(device_.path, "", "device went away while setting " + control.name + " (" + call_error(VIDIOC_S_CTRL, error) + ")");
    if (error) {
      problem("cannot set " + control.name + " to " + std::to_string(value) + " (" + call_error(VIDIOC_S_CTRL, error) + ")");
      return false;
    }
    v4l2_control current{};
    current.id = control.id;
    error = io_.ioctl(VIDIOC_G_CTRL, &current);
    if (is_device_loss(error)) throw FileError(device_.path, "", "device went away while reading " + control.name + " (" + call_error(VIDIOC_G_CTRL, error) + ")");
    control.value = error ? value : current.value;  // write-only controls cannot be read back
    if (read_back) *read_back = control.value;
    return true;
  }

  // Clamps to the control's range and snaps to its step, noting when that changed the value.
  int fit(const V4l2ControlInfo& control, double wanted, const char* unit, double unit_scale) {
    long value = std::lround(wanted);
    value = std::clamp<long>(value, control.minimum, control.maximum);
    value = control.minimum + (value - control.minimum) / control.step * control.step;
    if (std::abs(double(value) - wanted) > 0.5) {
      std::ostringstream note;
      note << control.name << ": " << wanted / unit_scale << " " << unit << " is outside the device's range or step, using "
           << value / unit_scale << " " << unit << " (range " << control.minimum / unit_scale << ".."
           << control.maximum / unit_scale << ")";
      negotiation_.notes.push_back(note.str());
    }
    return int(value);
  }

 private:
  Io& io_;
  const V4l2DeviceInfo& device_;
  const V4l2CameraOptions& options_;
  V4l2Negotiation& negotiation_;
};

}  // namespace

void apply_controls(Io& io, V4l2DeviceInfo& device, const V4l2CameraOptions& options, V4l2Negotiation& negotiation) {
  ControlSetter setter(io, device, options, negotiation);
  if (options.exposure_ms) {
    bool manual = true;
    // Without an auto-exposure control the exposure is manual already, if it is adjustable at all.
    if (device.exposure_auto.present) {
      const auto& items = device.exposure_auto.menu_items;
      if (std::find(items.begin(), items.end(), int(V4L2_EXPOSURE_MANUAL)) == items.end()) {
        setter.problem("exposure_auto offers no manual mode");
        manual = false;
      } else {
        manual = setter.set(device.exposure_auto, V4L2_EXPOSURE_MANUAL, nullptr);
      }
    }
    if (manual) {
      if (!device.exposure_absolute.present || !device.exposure_absolute.writable) {
        setter.problem("no writable exposure_absolute control: exposure stays as the camera sets it");
      } else {
        // V4L2_CID_EXPOSURE_ABSOLUTE counts 100 us units.
        const int units = setter.fit(device.exposure_absolute, *options.exposure_ms * 10.0, "ms", 10.0);
        int applied = 0;
        if (setter.set(device.exposure_absolute, units, &applied)) negotiation.exposure_ms = applied / 10.0;
      }
    }
  }
  if (options.gain) {
    if (!device.gain.present || !device.gain.writable) {
      setter.problem("no writable gain control: gain stays as the camera sets it");
    } else {
      const int value = setter.fit(device.gain, *options.gain, "", 1.0);
      int applied = 0;
      if (setter.set(device.gain, value, &applied)) negotiation.gain = applied;
    }
  }
}

}  // namespace gridlight::v4l2

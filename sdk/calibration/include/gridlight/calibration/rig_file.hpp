#pragma once
// Reading and writing rig calibrations with cv::FileStorage (YAML, XML or JSON by extension).
//
// Three formats are understood and detected from their keys:
//  - Gridlight's own: `format: gridlight-rig`, `version`, `units`, `camera`, `projector`,
//    `prj_from_cam` (R, T). Written by default.
//  - ProCamCalib: camK, camKc, prjK, prjKc, R, T (the projector-camera calibration tool whose
//    captures are in shared/data/procam/rig-a). Its pixel indices are 1-based; they are converted
//    to 0-based on load and back on save. Image sizes are not in the file: they come from the
//    options, or from a `calib-info.yml` beside it (camW, camH, prjW, prjH).
//  - OpenCV stereo: K1 (or M1), D1, K2 (or M2), D2, R, T and optional imageSize1/imageSize2, as
//    cv::stereoCalibrate names them; device 1 is the camera, device 2 the projector.
// Any problem throws FileError naming the file, the key and what is wrong; nothing half-loaded is
// ever returned.

#include <string>

#include "gridlight/geometry/rig.hpp"

namespace gridlight {

enum class RigFileFormat { kGridlight, kProCamCalib, kOpenCvStereo };

const char* to_string(RigFileFormat format);

struct RigLoadOptions {
  // Image sizes to use when the file does not carry them (0x0: take them from the file or from
  // calib-info.yml beside it). When set, they override what the file says.
  cv::Size camera_size;
  cv::Size projector_size;
};

struct LoadedRig {
  RigCalibration rig;
  RigFileFormat format = RigFileFormat::kGridlight;
  std::string description;  // what was read, for logs: "rig-a/calibration.yml (ProCamCalib, 1-based pixels converted)"
};

constexpr int kGridlightRigFormatVersion = 1;

LoadedRig load_rig(const std::string& path, const RigLoadOptions& options = {});

// Writes `rig` in `format`. The rig is checked first; the file is written to a temporary name and
// renamed, so a failed save never leaves a half-written file behind.
void save_rig(const std::string& path, const RigCalibration& rig,
              RigFileFormat format = RigFileFormat::kGridlight);

// Parses the text of a Gridlight rig file (used for presets embedded in the binary). `name` is
// what error messages call it.
LoadedRig parse_rig(const std::string& text, const std::string& name, const RigLoadOptions& options = {});

}  // namespace gridlight

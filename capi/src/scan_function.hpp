#pragma once
// The structured-light scan as a plain function, made in its own translation unit so that the
// C ABI's session code needs only the scan's result type.

#include <functional>

#include <opencv2/core.hpp>

#include "gridlight/geometry/rig.hpp"
#include "gridlight/structured_light/scan_result.hpp"

namespace gridlight::capi {

using ScanFunction = std::function<ScanResult(const cv::Mat& pattern_frame)>;

// Scans with the rig's projector pattern (dense, or cropped on `canvas` when it is non-empty).
ScanFunction make_scan_function(const RigCalibration& rig, cv::Size canvas);

}  // namespace gridlight::capi

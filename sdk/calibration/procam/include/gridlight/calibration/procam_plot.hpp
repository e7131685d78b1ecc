#pragma once
// A picture of a calibration's per-view errors: for every used view, bars of the camera,
// projector and stereo RMS (pixels) and of the checkerboard RMS, with the overall stereo RMS as a
// line, so a bad view stands out at a glance. Skipped views are listed under the chart.
#include <opencv2/core.hpp>

#include "gridlight/calibration/procam_calibration.hpp"

namespace gridlight {

// CV_8UC3 BGR image, about 120 px per view wide (at least 640), 420 px high plus 18 px per
// skipped view.
cv::Mat plot_view_errors(const ProcamCalibration& calibration);

}  // namespace gridlight

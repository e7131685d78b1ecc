#pragma once
// A picture of a scan for people: the frame, darkened, with every decoded node drawn in the
// colours of its two stripes (centre: horizontal stripe, ring: vertical stripe) and its col,row
// written next to every fourth node in each direction; a banner with the counts.

#include <opencv2/core.hpp>

#include "gridlight/structured_light/pattern.hpp"
#include "gridlight/structured_light/scan_result.hpp"

namespace gridlight {

// `frame` BGR8 (or gray); the image is drawn at `scale` times the frame size for legibility.
cv::Mat draw_scan_debug(const cv::Mat& frame, const ScanResult& result, const PatternDescriptor& pattern, int scale = 2);

}  // namespace gridlight

#pragma once
// Cheap checks that a frame is worth running the detector on: brightness and sharpness, on a
// half-resolution grey copy (~0.3 ms at 640x480). A lens cap or a dark room and a frame smeared
// by fast motion give no usable keypoints; saying so is more useful than "too few matches".

#include <opencv2/core.hpp>

#include "gridlight/tracking/tracking_state.hpp"

namespace gridlight {

struct FrameCheckOptions {
  double min_mean_brightness = 12.0;  // 8-bit grey levels
  // Variance of the Laplacian of the half-resolution grey frame. Real frames of textured scenes
  // are in the hundreds; a fully defocused or motion-smeared frame falls below 2-3.
  double min_sharpness = 2.0;

  // Throws InvalidArgument naming the field.
  void check() const;
};

struct FrameQuality {
  double mean_brightness = 0.0;
  double sharpness = 0.0;
  TrackingReason reason = TrackingReason::kNone;  // kTooDark, kTooBlurred or kNone
};

// `grey` is CV_8UC1.
FrameQuality check_frame(const cv::Mat& grey, const FrameCheckOptions& options);

}  // namespace gridlight

#include "gridlight/tracking/frame_check.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "gridlight/core/error.hpp"

namespace gridlight {

void FrameCheckOptions::check() const {
  if (!(min_mean_brightness >= 0 && min_mean_brightness < 255)) {
    throw InvalidArgument("frame check: min_mean_brightness must be in [0, 255)");
  }
  if (!(min_sharpness >= 0 && std::isfinite(min_sharpness))) {
    throw InvalidArgument("frame check: min_sharpness must be finite and >= 0");
  }
}

FrameQuality check_frame(const cv::Mat& grey, const FrameCheckOptions& options) {
  FrameQuality q;
  cv::Mat half, lap;
  // Half resolution: sharpness then measures detail at the scale SURF's smallest filters see,
  // not sensor noise, and it costs a quarter.
  cv::pyrDown(grey, half);
  q.mean_brightness = cv::mean(half)[0];
  cv::Laplacian(half, lap, CV_16S, 1);
  cv::Scalar mean, stddev;
  cv::meanStdDev(lap, mean, stddev);
  q.sharpness = stddev[0] * stddev[0];
  if (q.mean_brightness < options.min_mean_brightness) {
    q.reason = TrackingReason::kTooDark;
  } else if (q.sharpness < options.min_sharpness) {
    q.reason = TrackingReason::kTooBlurred;
  }
  return q;
}

}  // namespace gridlight

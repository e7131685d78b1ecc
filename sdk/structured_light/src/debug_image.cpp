#include "gridlight/structured_light/debug_image.hpp"

#include <opencv2/imgproc.hpp>

#include <cstdio>

#include "gridlight/core/error.hpp"

namespace gridlight {

cv::Mat draw_scan_debug(const cv::Mat& frame, const ScanResult& result, const PatternDescriptor& pattern, int scale) {
  if (frame.empty()) throw InvalidArgument("draw_scan_debug: empty frame");
  if (scale < 1 || scale > 8) throw InvalidArgument("draw_scan_debug: scale must be 1..8");
  cv::Mat bgr;
  if (frame.channels() == 1) cv::cvtColor(frame, bgr, cv::COLOR_GRAY2BGR);
  else if (frame.channels() == 4) cv::cvtColor(frame, bgr, cv::COLOR_BGRA2BGR);
  else bgr = frame;
  cv::Mat out;
  bgr.convertTo(out, CV_8UC3, 0.45);  // darkened so the marks stand out
  cv::resize(out, out, frame.size() * scale, 0, 0, cv::INTER_LINEAR);
  const double s = scale;
  for (const GridNode& n : result.nodes) {
    const cv::Point2d p = (n.cam_px + cv::Point2d(0.5, 0.5)) * s - cv::Point2d(0.5, 0.5);
    const cv::Vec3b ring = pattern.label_bgr(pattern.vertical_label(n.col));
    const cv::Vec3b centre = pattern.label_bgr(pattern.horizontal_label(n.row));
    const int shift = 2, mul = 1 << shift;
    const cv::Point q(cvRound(p.x * mul), cvRound(p.y * mul));
    cv::circle(out, q, (scale + 2) * mul, cv::Scalar(ring), 1, cv::LINE_AA, shift);
    cv::circle(out, q, std::max(1, scale) * mul, cv::Scalar(centre), -1, cv::LINE_AA, shift);
    if (n.col % 4 == 0 && n.row % 4 == 0) {
      char text[16];
      std::snprintf(text, sizeof(text), "%d,%d", n.col, n.row);
      cv::putText(out, text, cv::Point(cvRound(p.x) + 4, cvRound(p.y) - 4), cv::FONT_HERSHEY_PLAIN, 0.4 * scale,
                  cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    }
  }
  const std::string banner = result.summary();
  cv::rectangle(out, cv::Rect(0, 0, out.cols, 14 * scale), cv::Scalar(0, 0, 0), cv::FILLED);
  cv::putText(out, banner, cv::Point(4, 10 * scale), cv::FONT_HERSHEY_PLAIN, 0.5 * scale, cv::Scalar(255, 255, 255), 1,
              cv::LINE_AA);
  return out;
}

}  // namespace gridlight

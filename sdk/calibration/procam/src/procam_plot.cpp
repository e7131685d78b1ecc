#include "gridlight/calibration/procam_plot.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>

namespace gridlight {

cv::Mat plot_view_errors(const ProcamCalibration& cal) {
  const int n = std::max<int>(1, static_cast<int>(cal.views.size()));
  const int left = 60, right = 20, top = 40, chart_h = 320;
  const int skipped_lines = static_cast<int>(cal.skipped.size());
  const int width = std::max(640, left + right + 120 * n);
  const int height = top + chart_h + 60 + 18 * skipped_lines;
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  double top_value = cal.stereo_rms_px;
  for (const ProcamViewErrors& v : cal.views) {
    top_value = std::max({top_value, v.camera_rms_px, v.projector_rms_px, v.stereo_rms_px, v.board_rms_px});
  }
  top_value = std::max(0.1, std::ceil(top_value * 1.15 * 10.0) / 10.0);
  const int base = top + chart_h;
  auto y_of = [&](double value) { return base - static_cast<int>(chart_h * value / top_value); };
  const cv::Scalar black(0, 0, 0), grey(200, 200, 200);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  char text[160];
  // Horizontal grid every 0.1 px (or coarser) with labels.
  const double tick = top_value > 1.0 ? 0.5 : 0.1;
  for (double t = 0.0; t <= top_value + 1e-9; t += tick) {
    cv::line(img, {left, y_of(t)}, {width - right, y_of(t)}, grey, 1);
    std::snprintf(text, sizeof(text), "%.1f", t);
    cv::putText(img, text, {8, y_of(t) + 4}, font, 0.4, black, 1, cv::LINE_AA);
  }
  const cv::Scalar colours[4] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {150, 150, 150}};
  const char* names[4] = {"camera", "projector", "stereo", "checkerboard"};
  const int slot = (width - left - right) / n, bar = std::max(6, slot / 6);
  for (int k = 0; k < static_cast<int>(cal.views.size()); ++k) {
    const ProcamViewErrors& v = cal.views[static_cast<size_t>(k)];
    const double values[4] = {v.camera_rms_px, v.projector_rms_px, v.stereo_rms_px, v.board_rms_px};
    const int x0 = left + k * slot + (slot - 4 * bar) / 2;
    for (int b = 0; b < 4; ++b) {
      cv::rectangle(img, cv::Point(x0 + b * bar, y_of(values[b])), cv::Point(x0 + (b + 1) * bar - 2, base),
                    colours[b], cv::FILLED);
    }
    std::snprintf(text, sizeof(text), "view %02d", v.id);
    cv::putText(img, text, {left + k * slot + slot / 2 - 28, base + 18}, font, 0.45, black, 1, cv::LINE_AA);
    std::snprintf(text, sizeof(text), "%d nodes", v.nodes_used);
    cv::putText(img, text, {left + k * slot + slot / 2 - 30, base + 34}, font, 0.35, black, 1, cv::LINE_AA);
  }
  // The overall stereo RMS as a dashed line.
  for (int x = left; x < width - right; x += 12) {
    cv::line(img, {x, y_of(cal.stereo_rms_px)}, {std::min(x + 6, width - right), y_of(cal.stereo_rms_px)}, colours[2], 2);
  }
  cv::line(img, {left, top}, {left, base}, black, 1);
  cv::line(img, {left, base}, {width - right, base}, black, 1);
  std::snprintf(text, sizeof(text), "RMS reprojection error per view (px); all views: stereo %.3f px", cal.stereo_rms_px);
  cv::putText(img, text, {left, 18}, font, 0.5, black, 1, cv::LINE_AA);
  for (int b = 0; b < 4; ++b) {
    const int x = left + b * 130;
    cv::rectangle(img, cv::Point(x, 26), cv::Point(x + 10, 36), colours[b], cv::FILLED);
    cv::putText(img, names[b], {x + 14, 36}, font, 0.4, black, 1, cv::LINE_AA);
  }
  for (int s = 0; s < skipped_lines; ++s) {
    const SkippedView& sv = cal.skipped[static_cast<size_t>(s)];
    std::snprintf(text, sizeof(text), "skipped view %02d: %.110s", sv.id, sv.reason.c_str());
    cv::putText(img, text, {8, base + 54 + 18 * s}, font, 0.4, cv::Scalar(0, 0, 200), 1, cv::LINE_AA);
  }
  return img;
}

}  // namespace gridlight

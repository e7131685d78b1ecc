// Checks of the calibration's inputs and options: every message names the field.
#include <cmath>
#include <string>

#include "gridlight/calibration/procam_calibration.hpp"
#include "gridlight/core/error.hpp"

namespace gridlight {

std::vector<cv::Point3f> BoardSpec::corner_points() const {
  const cv::Size inner = inner_corners();
  std::vector<cv::Point3f> points;
  points.reserve(static_cast<size_t>(inner.area()));
  for (int y = 0; y < inner.height; ++y) {
    for (int x = 0; x < inner.width; ++x) {
      points.emplace_back(static_cast<float>(x * square_size), static_cast<float>(y * square_size), 0.0f);
    }
  }
  return points;
}

void BoardSpec::check() const {
  // 3 x 3 squares give 2 x 2 inner corners, the least OpenCV's detectors accept.
  if (squares.width < 3 || squares.height < 3) {
    throw InvalidArgument("board.squares: need at least 3 x 3 squares, got " + std::to_string(squares.width) +
                          " x " + std::to_string(squares.height));
  }
  if (!std::isfinite(square_size) || square_size <= 0.0) {
    throw InvalidArgument("board.square_size: must be positive, got " + std::to_string(square_size));
  }
}

void ProcamCalibrationOptions::check() const {
  board.check();
  if (projector_size.width <= 0 || projector_size.height <= 0) {
    throw InvalidArgument("projector_size: must be set (e.g. 800x600)");
  }
  if (!canvas_size.empty() && (canvas_size.width < projector_size.width || canvas_size.height < projector_size.height)) {
    throw InvalidArgument("canvas_size: smaller than the projector");
  }
  decoder.check();
  auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0) throw InvalidArgument(std::string(name) + ": must be positive");
  };
  positive(max_board_rms_px, "max_board_rms_px");
  positive(camera_outlier_factor, "camera_outlier_factor");
  positive(homography_threshold_px, "homography_threshold_px");
  positive(outlier_mad_factor, "outlier_mad_factor");
  positive(min_outlier_px, "min_outlier_px");
  positive(board_point_sigma, "board_point_sigma");
  if (white_window_px < 0 || white_window_px > 20) throw InvalidArgument("white_window_px: must be 0..20");
  if (!(min_white_fraction >= 0.0 && min_white_fraction < 1.0)) {
    throw InvalidArgument("min_white_fraction: must be in [0, 1)");
  }
  if (outlier_rounds < 0 || outlier_rounds > 20) throw InvalidArgument("outlier_rounds: must be 0..20");
  // Fewer than 8 points cannot fix a homography robustly, let alone a pose.
  if (min_nodes_per_view < 8) throw InvalidArgument("min_nodes_per_view: must be at least 8");
  if (min_views < 3) throw InvalidArgument("min_views: must be at least 3 (a pinhole needs 3 planes)");
  if (!std::isfinite(projector_weight) || projector_weight <= 0.0) throw InvalidArgument("projector_weight: must be positive");
  if (!std::isfinite(huber_px) || huber_px < 0.0) throw InvalidArgument("huber_px: must be 0 (off) or positive");
  if (corner_subpix_window < 2 || corner_subpix_window > 30) throw InvalidArgument("corner_subpix_window: must be 2..30");
  if (board_points_slide && !refine_with_corners) {
    // Points sliding on the board and no checkerboard in the adjustment: nothing fixes the scale.
    throw InvalidArgument("board_points_slide: needs refine_with_corners (the corners fix the metric scale)");
  }
  if (estimate_noise_levels && !board_points_slide) {
    throw InvalidArgument("estimate_noise_levels: needs board_points_slide (with a prior on all three axes the levels are not identifiable)");
  }
  if (estimate_noise_levels && projector_weight != 1.0) {
    throw InvalidArgument("projector_weight: must be 1 when estimate_noise_levels is on (the estimated levels weigh the projector)");
  }
  if (board_shape_degree != 0 && (board_shape_degree < 2 || board_shape_degree > 6)) {
    throw InvalidArgument("board_shape_degree: must be 0 (a planar board shape) or 2..6");
  }
  if (distortion_coefficients != 4 && distortion_coefficients != 5) {
    throw InvalidArgument("distortion_coefficients: must be 4 (k1 k2 p1 p2) or 5 (+ k3)");
  }
}

}  // namespace gridlight

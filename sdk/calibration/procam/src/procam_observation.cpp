// Stages 1 and 3 of the calibration: what one view's two images say (board corners, grid nodes).
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <string>

#include "gridlight/calibration/procam_calibration.hpp"

namespace gridlight {
namespace {

cv::Mat to_grey(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return grey;
}

// Mean grey level of the outer square beyond the corner at `a`, diagonally away from `b` (the
// inner corner diagonal to it). Half the diagonal step lands in that square's centre.
double outer_square_level(const cv::Mat& grey, const cv::Point2f& a, const cv::Point2f& b) {
  const cv::Point2f centre = a + 0.5f * (a - b);
  const int r = std::max(1, static_cast<int>(0.15 * cv::norm(a - b)));
  cv::Rect box(cvRound(centre.x) - r, cvRound(centre.y) - r, 2 * r + 1, 2 * r + 1);
  box &= cv::Rect(0, 0, grey.cols, grey.rows);
  if (box.empty()) return 128.0;
  return cv::mean(grey(box))[0];
}

// The detectors may return the corners starting from either end (a 180-degree turn of the board
// frame). A board with an odd and an even square count is not symmetric under that turn: the two
// outer squares at the ends of the corner list have different colours. We start where that square
// is dark, so the board frame is the same physical frame in every view.
void orient_corners(const cv::Mat& grey, cv::Size inner, std::vector<cv::Point2f>& corners) {
  const int w = inner.width, n = static_cast<int>(corners.size());
  const double first = outer_square_level(grey, corners[0], corners[static_cast<size_t>(w + 1)]);
  const double last = outer_square_level(grey, corners[static_cast<size_t>(n - 1)], corners[static_cast<size_t>(n - w - 2)]);
  if (first > last) std::reverse(corners.begin(), corners.end());
}

// Finds the inner corners; empty when the board is not there (or has another size). Each
// detector is the other's fallback, for boards it misses (strong blur, low contrast).
std::vector<cv::Point2f> find_board(const cv::Mat& grey, cv::Size inner, bool sector_first, int window) {
  const auto sector = [&](std::vector<cv::Point2f>& corners) {
    return cv::findChessboardCornersSB(grey, inner, corners, cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY);
  };
  const auto classic = [&](std::vector<cv::Point2f>& corners) {
    if (!cv::findChessboardCorners(grey, inner, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
      return false;
    }
    cv::cornerSubPix(grey, corners, cv::Size(window, window), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.01));
    return true;
  };
  std::vector<cv::Point2f> corners;
  if (sector_first ? sector(corners) : classic(corners)) return corners;
  corners.clear();
  if (sector_first ? classic(corners) : sector(corners)) return corners;
  return {};
}

// Darkest white-light level within `radius` of each node, over the view's bright level.
void measure_white_levels(const cv::Mat& grey, int radius, std::vector<ProcamNode>& nodes) {
  cv::Mat darkest = grey;
  if (radius > 0) {
    cv::erode(grey, darkest, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius + 1, 2 * radius + 1)));
  }
  std::vector<double> levels;
  levels.reserve(nodes.size());
  for (ProcamNode& node : nodes) {
    const int x = std::clamp(cvRound(node.cam_px.x), 0, grey.cols - 1);
    const int y = std::clamp(cvRound(node.cam_px.y), 0, grey.rows - 1);
    node.white_fraction = darkest.at<uchar>(y, x);
    levels.push_back(node.white_fraction);
  }
  if (levels.empty()) return;
  // The bright level is a high percentile over the nodes themselves: most of them lie on the
  // white board, and the percentile ignores specular spots and the few nodes off the board.
  const size_t k = static_cast<size_t>(0.9 * static_cast<double>(levels.size() - 1));
  std::nth_element(levels.begin(), levels.begin() + static_cast<std::ptrdiff_t>(k), levels.end());
  const double bright = std::max(1.0, levels[k]);
  for (ProcamNode& node : nodes) node.white_fraction /= bright;
}

}  // namespace

std::vector<cv::Point2f> find_board_corners(const cv::Mat& white, const ProcamCalibrationOptions& options) {
  options.board.check();
  if (white.empty()) return {};
  const cv::Mat grey = to_grey(white);
  const cv::Size inner = options.board.inner_corners();
  std::vector<cv::Point2f> corners =
      find_board(grey, inner, options.sector_corner_detector, options.corner_subpix_window);
  if (!corners.empty()) orient_corners(grey, inner, corners);
  return corners;
}

std::vector<cv::Point2f> find_board_corners(const cv::Mat& white, const BoardSpec& board) {
  ProcamCalibrationOptions options;
  options.board = board;
  return find_board_corners(white, options);
}

std::string observe_procam_view(const ProcamViewImages& images, const GridDecoder& decoder,
                                const ProcamCalibrationOptions& options, ProcamViewObservations& observations) {
  observations = {};
  observations.id = images.id;
  if (images.white.empty()) return images.missing.empty() ? "no white-light image" : images.missing;
  if (images.grid.empty()) return images.missing.empty() ? "no colour-grid image" : images.missing;
  if (images.white.size() != images.grid.size()) {
    return "white-light and colour-grid images differ in size";
  }
  observations.corners = find_board_corners(images.white, options);
  if (observations.corners.empty()) {
    return "checkerboard of " + std::to_string(options.board.squares.width) + "x" +
           std::to_string(options.board.squares.height) + " squares not found in the white-light image";
  }
  const cv::Mat grey = to_grey(images.white);

  const ScanResult scan = decoder.decode(images.grid);
  observations.decoded_nodes = static_cast<int>(scan.nodes.size());
  if (scan.nodes.empty()) return "no grid nodes decoded" + (scan.reason.empty() ? "" : ": " + scan.reason);
  observations.nodes.reserve(scan.nodes.size());
  for (const GridNode& n : scan.nodes) observations.nodes.push_back({n.cam_px, n.prj_px, 1.0});
  measure_white_levels(grey, options.white_window_px, observations.nodes);
  return {};
}

}  // namespace gridlight

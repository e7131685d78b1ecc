#pragma once
// Is a board's departure from its plane the board's own shape or the scan's error? A bend of the
// board travels with the board: the same place on it stands as high above its plane in every pose,
// wherever it appears in the images. Errors of a lens model stay at their camera or projector
// pixel as the board moves, and decoder noise repeats nowhere. Used by gridlight_sl_evaluate and
// the rig-a tests.

#include <opencv2/core.hpp>

#include "gridlight/geometry/rigid_transform.hpp"
#include "gridlight/structured_light/scan_result.hpp"
#include "shape_fit.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <map>
#include <vector>

namespace gridlight::board_shape {

// A board node's height above its view's fitted plane (towards the camera), where it lies on the
// board (the checkerboard's frame, from the view's board pose), in the camera image and in the
// projector image.
struct BoardHeight {
  double height = 0.0;
  cv::Point2d on_board, in_image, in_projector;
};

// Board nodes of each view, by view number.
using Views = std::map<int, std::vector<BoardHeight>>;

enum class Place { kBoard, kImage, kProjector };

// The triangulated nodes within `max_off_board` of the checkerboard plane (`cam_from_board`, the
// view's board pose), as heights above the plane fitted to them.
inline std::vector<BoardHeight> board_heights(const std::vector<GridNode>& nodes, const RigidTransform& cam_from_board,
                                              double max_off_board) {
  const cv::Vec3d normal = cam_from_board.R * cv::Vec3d(0, 0, 1);
  std::vector<const GridNode*> on_board;
  std::vector<cv::Point3d> points;
  for (const GridNode& n : nodes) {
    if (!n.has_point() || std::abs((cv::Vec3d(n.point) - cam_from_board.t).dot(normal)) > max_off_board) continue;
    on_board.push_back(&n);
    points.push_back(n.point);
  }
  const shape_fit::PlaneFit plane = shape_fit::fit_plane(points);
  const double toward_camera = plane.normal.dot(plane.centroid) < 0 ? 1.0 : -1.0;
  const RigidTransform board_from_cam = cam_from_board.inverse();
  std::vector<BoardHeight> out;
  for (const GridNode* n : on_board) {
    const cv::Vec3d in_board = board_from_cam.apply(cv::Vec3d(n->point));
    out.push_back({toward_camera * (cv::Vec3d(n->point) - plane.centroid).dot(plane.normal), {in_board[0], in_board[1]},
                   n->cam_px, n->prj_px});
  }
  return out;
}

namespace detail {

inline double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  double ma = 0, mb = 0;
  for (size_t k = 0; k < a.size(); ++k) ma += a[k] / n, mb += b[k] / n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    sab += (a[k] - ma) * (b[k] - mb), saa += (a[k] - ma) * (a[k] - ma), sbb += (b[k] - mb) * (b[k] - mb);
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

inline cv::Point2d where(const BoardHeight& p, Place place) {
  return place == Place::kBoard ? p.on_board : place == Place::kImage ? p.in_image : p.in_projector;
}

// RMS about the least-squares plane height = a u + b v + c over the board coordinates.
inline double plane_rms(const std::vector<std::pair<cv::Point2d, double>>& h) {
  if (h.size() < 3) return 0.0;
  cv::Mat A(static_cast<int>(h.size()), 3, CV_64F), z(static_cast<int>(h.size()), 1, CV_64F), c;
  for (size_t k = 0; k < h.size(); ++k) {
    A.at<double>(static_cast<int>(k), 0) = h[k].first.x / 100.0;
    A.at<double>(static_cast<int>(k), 1) = h[k].first.y / 100.0;
    A.at<double>(static_cast<int>(k), 2) = 1.0;
    z.at<double>(static_cast<int>(k)) = h[k].second;
  }
  cv::solve(A, z, c, cv::DECOMP_SVD);
  const cv::Mat r = A * c - z;
  return std::sqrt(r.dot(r) / static_cast<double>(h.size()));
}

}  // namespace detail

// Heights of view `a` against those of view `b` at the nearest node within `radius` (by place on
// the board, in the camera image or in the projector image): their correlation, over at least 30
// pairs (else NaN).
inline double paired_correlation(const std::vector<BoardHeight>& a, const std::vector<BoardHeight>& b, Place place,
                                 double radius) {
  std::vector<double> x, y;
  for (const BoardHeight& p : a) {
    const BoardHeight* best = nullptr;
    double best_d = radius;
    for (const BoardHeight& q : b) {
      const double d = cv::norm(detail::where(p, place) - detail::where(q, place));
      if (d < best_d) best_d = d, best = &q;
    }
    if (best) x.push_back(p.height), y.push_back(best->height);
  }
  return x.size() >= 30 ? detail::correlation(x, y) : std::nan("");
}

// Median of paired_correlation over every pair of views (NaN pairs left out); `pairs` gets how
// many pairs there are.
inline double median_correlation(const Views& views, Place place, double radius, int* pairs = nullptr) {
  std::vector<double> c;
  for (auto a = views.begin(); a != views.end(); ++a)
    for (auto b = std::next(a); b != views.end(); ++b) {
      const double r = paired_correlation(a->second, b->second, place, radius);
      if (!std::isnan(r)) c.push_back(r);
    }
  if (pairs) *pairs = static_cast<int>(c.size());
  if (c.empty()) return std::nan("");
  std::nth_element(c.begin(), c.begin() + c.size() / 2, c.end());
  return c[c.size() / 2];
}

// One view's plane RMS over its nodes where the other views show the board, before and after
// subtracting the shape they show there (the mean height of their nodes within `radius` on the
// board, at least 3 of them).
struct ShapeSubtracted {
  int nodes = 0;
  double before_rms = 0.0, after_rms = 0.0;
};

inline ShapeSubtracted shape_subtracted(const Views& views, int view, double radius) {
  std::vector<std::pair<cv::Point2d, double>> before, after;
  for (const BoardHeight& p : views.at(view)) {
    double sum = 0;
    int n = 0;
    for (const auto& [other, others] : views) {
      if (other == view) continue;
      for (const BoardHeight& q : others)
        if (cv::norm(p.on_board - q.on_board) < radius) sum += q.height, ++n;
    }
    if (n < 3) continue;
    before.push_back({p.on_board, p.height});
    after.push_back({p.on_board, p.height - sum / n});
  }
  return {static_cast<int>(before.size()), detail::plane_rms(before), detail::plane_rms(after)};
}

}  // namespace gridlight::board_shape

#pragma once
// Ground-truth scoring of a scan of a virtual-rig frame: which grid nodes the camera sees, which
// label each decoded node should carry, and the 3D error of its point.

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "gridlight/sim/virtual_rig.hpp"
#include "gridlight/structured_light/pattern.hpp"
#include "gridlight/structured_light/scan_result.hpp"

namespace gridlight::synthetic {

struct TruthScore {
  int visible = 0;        // nodes whose projector pixel lands on a camera pixel (ground truth)
  int decoded = 0;
  int correct = 0;        // decoded with the label of the projector pixel under it
  int visible_decoded = 0;  // visible nodes with a correct decoded node
  double median_error_mm = 0.0;  // 3D error of correct nodes with points
  double median_depth_mm = 0.0;
  std::vector<std::string> wrong;  // "col,row at (x,y): truth col,row" of wrongly labelled nodes
  // "col,row at (x,y)" of nodes on an unlit camera pixel (in a shadow, past an occluding edge):
  // neither correct nor wrong, but decoded, so they lower the correct share unlisted otherwise.
  std::vector<std::string> unlit;
};

// Projector pixel under a camera position (bilinear over the ground-truth map), NaN when unlit.
inline cv::Point2d projector_px_at(const sim::GroundTruth& t, const cv::Point2d& p) {
  const int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
  if (x < 0 || y < 0 || x >= t.projector_px.cols || y >= t.projector_px.rows) return {std::nan(""), std::nan("")};
  const cv::Vec2f v = t.projector_px.at<cv::Vec2f>(y, x);
  return {v[0], v[1]};
}

// Which grid nodes the camera sees, the one definition the tools and tests share: node (i, j), at
// index j * 66 + i, is visible when some camera pixel sees the projector within half a projector
// pixel of the node on both axes; its entry is the pixel seeing nearest the node, (-1, -1) if none.
inline std::vector<cv::Point> visible_node_pixels(const sim::GroundTruth& t, const PatternDescriptor& pattern) {
  std::vector<double> best(66 * 66, 1e9);
  std::vector<cv::Point> where(66 * 66, cv::Point(-1, -1));
  for (int y = 0; y < t.projector_px.rows; ++y)
    for (int x = 0; x < t.projector_px.cols; ++x) {
      const cv::Vec2f v = t.projector_px.at<cv::Vec2f>(y, x);
      if (!std::isfinite(v[0])) continue;
      const int i = pattern.col_of_x(v[0]), j = pattern.row_of_y(v[1]);
      if (i < 0 || j < 0 || i >= pattern.visible_cols || j >= pattern.visible_rows) continue;
      const double dx = v[0] - pattern.col_centres[i], dy = v[1] - pattern.row_centres[j];
      if (std::abs(dx) >= 0.5 || std::abs(dy) >= 0.5) continue;
      if (dx * dx + dy * dy < best[j * 66 + i]) best[j * 66 + i] = dx * dx + dy * dy, where[j * 66 + i] = {x, y};
    }
  return where;
}

inline TruthScore score(const ScanResult& result, const sim::RenderedFrame& frame, const PatternDescriptor& pattern) {
  TruthScore s;
  const sim::GroundTruth& t = frame.truth;
  std::vector<char> visible(66 * 66, 0);
  const std::vector<cv::Point> pixels = visible_node_pixels(t, pattern);
  for (size_t k = 0; k < pixels.size(); ++k) visible[k] = pixels[k].x >= 0;
  for (char v : visible) s.visible += v;
  std::vector<double> errors, depths;
  std::vector<char> found(66 * 66, 0);
  for (const GridNode& n : result.nodes) {
    ++s.decoded;
    const cv::Point2d prj = projector_px_at(t, n.cam_px);
    if (!std::isfinite(prj.x)) {
      char text[64];
      std::snprintf(text, sizeof(text), "%d,%d at (%.1f,%.1f)", n.col, n.row, n.cam_px.x, n.cam_px.y);
      s.unlit.push_back(text);
      continue;
    }
    if (pattern.col_of_x(prj.x) != n.col || pattern.row_of_y(prj.y) != n.row) {
      char text[128];
      std::snprintf(text, sizeof(text), "%d,%d at (%.1f,%.1f): truth %d,%d (prj %.1f,%.1f) epi %.2f", n.col, n.row, n.cam_px.x,
                    n.cam_px.y, pattern.col_of_x(prj.x), pattern.row_of_y(prj.y), prj.x, prj.y, n.epipolar_px);
      s.wrong.push_back(text);
      continue;
    }
    ++s.correct;
    if (visible[n.row * 66 + n.col]) found[n.row * 66 + n.col] = 1;
    if (!n.has_point()) continue;
    // Ground truth 3D of the node: the surface point lit by the node's projector pixel, taken
    // from the camera pixel nearest to the node (sub-pixel: bilinear of point_in_cam).
    const cv::Point2d c = n.cam_px;
    const int x0 = static_cast<int>(std::floor(c.x)), y0 = static_cast<int>(std::floor(c.y));
    if (x0 < 0 || y0 < 0 || x0 + 1 >= t.point_in_cam.cols || y0 + 1 >= t.point_in_cam.rows) continue;
    const double fx = c.x - x0, fy = c.y - y0;
    cv::Vec3d p(0, 0, 0);
    bool ok = true;
    for (int dy = 0; dy <= 1; ++dy)
      for (int dx = 0; dx <= 1; ++dx) {
        const cv::Vec3f q = t.point_in_cam.at<cv::Vec3f>(y0 + dy, x0 + dx);
        ok &= std::isfinite(q[2]);
        p += cv::Vec3d(q) * ((dx ? fx : 1 - fx) * (dy ? fy : 1 - fy));
      }
    if (!ok) continue;
    errors.push_back(cv::norm(cv::Vec3d(n.point) - p));
    depths.push_back(p[2]);
  }
  for (char f : found) s.visible_decoded += f;
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  s.median_error_mm = median(errors);
  s.median_depth_mm = median(depths);
  return s;
}

}  // namespace gridlight::synthetic

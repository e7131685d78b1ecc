#pragma once
// Reference data of shared/data/procam/rig-a for the evaluation program and the tests: the
// calibration's reference correspondences converted to 0-based pixels and stripe indices.

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "gridlight/structured_light/pattern.hpp"
#include "gridlight/structured_light/scan_result.hpp"

namespace gridlight::rig_a {

inline std::string dir(const std::string& data_dir) { return data_dir + "/procam/rig-a"; }

inline std::string frame_path(const std::string& data_dir, int view, const char* kind = "colorGrid") {
  char name[64];
  std::snprintf(name, sizeof(name), "/%s%02d.png", kind, view);
  return dir(data_dir) + name;
}

struct ReferenceNode {
  cv::Point2d cam_px;  // 0-based
  cv::Point2d prj_px;  // 0-based
  int col = -1, row = -1;
};

struct ReferenceView {
  int view = 0;  // image number 1..8
  std::vector<ReferenceNode> nodes;
  cv::Vec3d board_rvec, board_tvec;  // board-to-camera pose (mm)
};

// The views of calibration.yml with their reference nodes; labels via the cropped 800x600 pattern.
inline std::vector<ReferenceView> load_reference(const std::string& data_dir, const PatternDescriptor& pattern) {
  cv::FileStorage fs(dir(data_dir) + "/calibration.yml", cv::FileStorage::READ);
  std::vector<ReferenceView> views;
  if (!fs.isOpened()) return views;
  cv::Mat sets;
  fs["sets"] >> sets;
  sets.convertTo(sets, CV_64F);
  cv::FileNode cam = fs["camImgPts"], prj = fs["prjImgPts"], rv = fs["camRvecs"], tv = fs["camTvecs"];
  for (int k = 0; k < static_cast<int>(sets.total()); ++k) {
    ReferenceView view;
    view.view = static_cast<int>(sets.at<double>(k));
    cv::Mat c, p, r, t;
    cam[k] >> c;
    prj[k] >> p;
    rv[k] >> r;
    tv[k] >> t;
    c.convertTo(c, CV_64F);
    p.convertTo(p, CV_64F);
    r.convertTo(r, CV_64F);
    t.convertTo(t, CV_64F);
    for (int i = 0; i < 3; ++i) view.board_rvec[i] = r.at<double>(i), view.board_tvec[i] = t.at<double>(i);
    for (int n = 0; n < c.rows; ++n) {
      ReferenceNode node;
      node.cam_px = {c.at<double>(n, 0) - 1.0, c.at<double>(n, 1) - 1.0};
      node.prj_px = {p.at<double>(n, 0) - 1.0, p.at<double>(n, 1) - 1.0};
      node.col = pattern.col_of_x(node.prj_px.x);
      node.row = pattern.row_of_y(node.prj_px.y);
      view.nodes.push_back(node);
    }
    views.push_back(view);
  }
  return views;
}

struct ReferenceScore {
  int reference = 0;
  int found = 0;          // a decoded node within 1.5 px
  int correct = 0;        // ... carrying the reference's col/row
  double mean_offset_px = 0.0;
};

inline ReferenceScore score_against_reference(const ScanResult& result, const ReferenceView& view, double radius = 1.5) {
  ReferenceScore s;
  s.reference = static_cast<int>(view.nodes.size());
  double offset_sum = 0.0;
  for (const ReferenceNode& ref : view.nodes) {
    const GridNode* best = nullptr;
    double best_d = radius;
    for (const GridNode& n : result.nodes) {
      const double d = cv::norm(n.cam_px - ref.cam_px);
      if (d <= best_d) best_d = d, best = &n;
    }
    if (!best) continue;
    ++s.found;
    offset_sum += best_d;
    if (best->col == ref.col && best->row == ref.row) ++s.correct;
  }
  if (s.found) s.mean_offset_px = offset_sum / s.found;
  return s;
}

inline cv::Mat load_mask(const std::string& data_dir, int view) {
  char name[64];
  std::snprintf(name, sizeof(name), "/objectROI%02d.png", view);
  cv::Mat m = cv::imread(dir(data_dir) + name, cv::IMREAD_GRAYSCALE);
  if (!m.empty()) cv::threshold(m, m, 0, 255, cv::THRESH_BINARY);
  return m;
}

}  // namespace gridlight::rig_a

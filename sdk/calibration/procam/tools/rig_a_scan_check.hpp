#pragma once
// Issue 9's scan check on rig-a: the grid nodes of view 09 (a flat sheet) and 10 (a cylinder),
// decoded once without a rig so both calibrations see the same nodes, triangulated with a rig
// and fitted by a plane / a cylinder inside the object's ROI. Shared by the evaluation tool and
// the tests.
#include <opencv2/imgcodecs.hpp>

#include <string>
#include <vector>

#include "gridlight/calibration/procam_folder.hpp"
#include "gridlight/calibration/surface_fit.hpp"
#include "gridlight/structured_light/grid_decoder.hpp"

namespace gridlight::rig_a_check {

inline std::vector<GridNode> object_nodes(const std::string& dir, int view, const PatternDescriptor& pattern) {
  const cv::Mat frame = cv::imread(procam_image_path(dir, "colorGrid", view), cv::IMREAD_COLOR);
  char name[32];
  std::snprintf(name, sizeof(name), "/objectROI%02d.png", view);
  const cv::Mat roi = cv::imread(dir + name, cv::IMREAD_GRAYSCALE);
  if (frame.empty() || roi.empty()) return {};
  const ScanResult scan = GridDecoder(pattern).decode(frame);
  std::vector<GridNode> inside;
  for (const GridNode& n : scan.nodes) {
    const cv::Point p(cvRound(n.cam_px.x), cvRound(n.cam_px.y));
    if (p.inside(cv::Rect(0, 0, roi.cols, roi.rows)) && roi.at<uchar>(p) > 0) inside.push_back(n);
  }
  return inside;
}

inline std::vector<cv::Point3d> triangulate_nodes(const RigCalibration& rig, const std::vector<GridNode>& nodes) {
  std::vector<cv::Point3d> points;
  for (const GridNode& n : nodes) points.push_back(triangulate(rig, n.cam_px, n.prj_px));
  return points;
}

}  // namespace gridlight::rig_a_check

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

// How much larger `rig` reconstructs than the reference calibration: the reference's own nodes
// (camImgPts, prjImgPts of views 1-8) triangulated with `rig`, against the same nodes in the
// reference's camera frame (worldPts), compared by their spread (distances to each view's first
// node). 1 when both rigs share a scale.
inline double scale_to_reference(const std::string& dir, const RigCalibration& rig) {
  cv::FileStorage fs(dir + "/calibration.yml", cv::FileStorage::READ);
  cv::FileNode cam = fs["camImgPts"], prj = fs["prjImgPts"], world = fs["worldPts"];
  double ours_sum = 0.0, theirs_sum = 0.0;
  for (int k = 0; k < static_cast<int>(cam.size()); ++k) {
    cv::Mat c, p, w;
    cam[k] >> c, prj[k] >> p, world[k] >> w;
    c.convertTo(c, CV_64F), p.convertTo(p, CV_64F), w.convertTo(w, CV_64F);
    std::vector<cv::Point3d> a, b;
    for (int i = 0; i < c.rows; ++i) {
      // 1-based pixels in the file.
      a.push_back(triangulate(rig, {c.at<double>(i, 0) - 1, c.at<double>(i, 1) - 1},
                              {p.at<double>(i, 0) - 1, p.at<double>(i, 1) - 1}));
      b.emplace_back(w.at<double>(i, 0), w.at<double>(i, 1), w.at<double>(i, 2));
    }
    for (size_t i = 1; i < a.size(); ++i) ours_sum += cv::norm(a[i] - a[0]), theirs_sum += cv::norm(b[i] - b[0]);
  }
  return theirs_sum > 0.0 ? ours_sum / theirs_sum : 0.0;
}

}  // namespace gridlight::rig_a_check

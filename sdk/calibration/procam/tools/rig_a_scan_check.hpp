#pragma once
// Issue 9's scan check on rig-a: the grid nodes of view 09 (a flat sheet) and 10 (a cylinder),
// decoded once without a rig so both calibrations see the same nodes, triangulated with a rig
// and fitted by a plane / a cylinder inside the object's ROI; and the reference's own
// correspondences and board scale, to tell where the two calibrations differ. Shared by the
// evaluation tool and the tests.
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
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

// How flat a scanned sheet comes out, over all its nodes rather than the fit's inliers (a fit
// that trims at 3 MAD-sigma trims more of a tighter set): the RMS distance from the fitted plane
// of every point within `max_mm` of it, and the part of those distances a quadratic of the
// in-plane coordinates explains (a bowl: what a calibration error makes of a flat sheet; the
// rest is the nodes' noise and the sheet's own small-scale shape).
struct SheetFlatness {
  double rms_mm = 0.0;
  double bowl_mm = 0.0;
  int points = 0;
};

inline SheetFlatness sheet_flatness(const std::vector<cv::Point3d>& points, double max_mm = 2.0) {
  SheetFlatness out;
  if (points.size() < 6) return out;
  const PlaneFit plane = fit_plane(points);
  cv::Vec3d a = plane.normal.cross(cv::Vec3d(1, 0, 0));
  if (cv::norm(a) < 1e-6) a = plane.normal.cross(cv::Vec3d(0, 1, 0));
  a /= cv::norm(a);
  const cv::Vec3d b = plane.normal.cross(a);
  cv::Point3d centre(0, 0, 0);
  for (const cv::Point3d& p : points) centre += p;
  centre *= 1.0 / static_cast<double>(points.size());
  cv::Mat A(0, 6, CV_64F), h(0, 1, CV_64F);
  for (const cv::Point3d& p : points) {
    const cv::Vec3d q(p.x - centre.x, p.y - centre.y, p.z - centre.z);
    const double d = plane.normal.dot(cv::Vec3d(p.x, p.y, p.z)) - plane.offset;
    if (std::abs(d) > max_mm) continue;
    const double u = a.dot(q) / 100.0, v = b.dot(q) / 100.0;
    A.push_back(cv::Mat((cv::Mat_<double>(1, 6) << 1, u, v, u * u, u * v, v * v)));
    h.push_back(d);
  }
  out.points = A.rows;
  if (A.rows < 6) return out;
  cv::Mat x;
  cv::solve(A, h, x, cv::DECOMP_SVD);
  out.rms_mm = cv::norm(h) / std::sqrt(static_cast<double>(A.rows));
  out.bowl_mm = cv::norm(A * x) / std::sqrt(static_cast<double>(A.rows));
  return out;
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

// The reference's own correspondences (camImgPts, prjImgPts), one list per entry of its `sets`,
// converted to 0-based pixels: feeding them to our solver separates what the solver does from
// what the node detection does.
inline std::vector<std::vector<ProcamNode>> reference_nodes(const std::string& dir) {
  cv::FileStorage fs(dir + "/calibration.yml", cv::FileStorage::READ);
  cv::FileNode cam = fs["camImgPts"], prj = fs["prjImgPts"];
  std::vector<std::vector<ProcamNode>> views;
  for (int k = 0; k < static_cast<int>(cam.size()); ++k) {
    cv::Mat c, p;
    cam[k] >> c, prj[k] >> p;
    c.convertTo(c, CV_64F), p.convertTo(p, CV_64F);
    std::vector<ProcamNode> nodes;
    for (int i = 0; i < c.rows && i < p.rows; ++i) {
      nodes.push_back({{c.at<double>(i, 0) - 1, c.at<double>(i, 1) - 1}, {p.at<double>(i, 0) - 1, p.at<double>(i, 1) - 1}, 1.0});
    }
    views.push_back(std::move(nodes));
  }
  return views;
}

// The reference's camera and its board pose (camRvecs, camTvecs) of one view of its `sets`.
struct ReferencePose {
  cv::Mat K, D, rvec, tvec;
};

inline ReferencePose reference_pose(const std::string& dir, int set_index) {
  cv::FileStorage fs(dir + "/calibration.yml", cv::FileStorage::READ);
  ReferencePose p;
  fs["camK"] >> p.K, fs["camKc"] >> p.D;
  fs["camRvecs"][set_index] >> p.rvec, fs["camTvecs"][set_index] >> p.tvec;
  p.rvec.convertTo(p.rvec, CV_64F), p.tvec.convertTo(p.tvec, CV_64F);
  p.rvec = p.rvec.reshape(1, 3), p.tvec = p.tvec.reshape(1, 3);
  return p;
}

// RMS (pixels) of the board's inner-corner grid with squares of `square`, projected with the
// reference's camera and board pose, against the corners we detect (0-based). Matched by nearest
// neighbour, so neither corner order nor the board frame's orientation matters; the grid is
// scaled about the board origin, where the reference's model frame has it.
inline double reference_corner_rms(const ReferencePose& pose, const BoardSpec& board,
                                   const std::vector<cv::Point2f>& corners, double square) {
  std::vector<cv::Point3f> grid;
  const cv::Size inner = board.inner_corners();
  for (int y = 0; y < inner.height; ++y) {
    for (int x = 0; x < inner.width; ++x) grid.emplace_back(static_cast<float>(x * square), static_cast<float>(y * square), 0.0f);
  }
  std::vector<cv::Point2f> projected;
  cv::projectPoints(grid, pose.rvec, pose.tvec, pose.K, pose.D, projected);
  double sum = 0.0;
  for (const cv::Point2f& q : projected) {
    double nearest = 1e18;
    // The file's pixels are 1-based.
    for (const cv::Point2f& c : corners) nearest = std::min(nearest, static_cast<double>(cv::norm(q - (c + cv::Point2f(1.0f, 1.0f)))));
    sum += nearest * nearest;
  }
  return std::sqrt(sum / static_cast<double>(projected.size()));
}

// The square size that minimises reference_corner_rms: the checkerboard the reference's own final
// model implies. Its tool takes the square size from its GUI, not from calib-info.yml, so this is
// the size its metric scale actually rests on. `rms_px` gets the corner RMS at that size.
inline double reference_square_size(const ReferencePose& pose, const BoardSpec& board,
                                    const std::vector<cv::Point2f>& corners, double* rms_px = nullptr) {
  // A fine scan from 70% to 130% of the stated size: nearest-neighbour matching makes the error
  // ragged far from the answer, so no local search from the stated size.
  double best = board.square_size, best_rms = reference_corner_rms(pose, board, corners, best);
  for (double f = 0.7; f <= 1.3; f += 0.0005) {
    const double e = reference_corner_rms(pose, board, corners, f * board.square_size);
    if (e < best_rms) best_rms = e, best = f * board.square_size;
  }
  if (rms_px) *rms_px = best_rms;
  return best;
}

}  // namespace gridlight::rig_a_check

#pragma once
// Robust plane and cylinder fits of 3D points: how flat a scanned sheet is, how round a scanned
// cylinder is. Used to judge a calibration by what it scans (issue 9's view 09 and 10 check).
//
// Both fits trim outliers (mislabelled nodes triangulate far off the surface): fit, drop points
// whose distance exceeds trim_factor * 1.4826 * MAD of the distances, refit, a few rounds.

#include <opencv2/core.hpp>

#include <vector>

namespace gridlight {

struct SurfaceFitOptions {
  double trim_factor = 3.0;
  int trim_rounds = 3;
};

struct PlaneFit {
  cv::Vec3d normal;  // unit length
  double offset = 0.0;  // normal . x = offset on the plane
  double rms = 0.0;     // of the inliers' distances
  int inliers = 0;
};

struct CylinderFit {
  cv::Vec3d axis_point;
  cv::Vec3d axis;  // unit length
  double radius = 0.0;
  double rms = 0.0;  // of the inliers' distances from the surface
  int inliers = 0;
};

// Throw InvalidArgument with fewer than 3 (plane) or 6 (cylinder) points.
PlaneFit fit_plane(const std::vector<cv::Point3d>& points, const SurfaceFitOptions& options = {});
CylinderFit fit_cylinder(const std::vector<cv::Point3d>& points, const SurfaceFitOptions& options = {});

}  // namespace gridlight

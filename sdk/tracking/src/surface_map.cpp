#include "gridlight/tracking/surface_map.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "gridlight/core/error.hpp"
#include "gridlight/tracking/tracker.hpp"

namespace gridlight {

void SurfaceMapOptions::check() const {
  if (!(max_relative_depth_step > 0 && max_relative_depth_step < 1)) {
    throw InvalidArgument("surface map: max_relative_depth_step must be in (0, 1)");
  }
  if (discontinuity_radius_px < 0 || discontinuity_radius_px > 64) {
    throw InvalidArgument("surface map: discontinuity_radius_px must be in [0, 64]");
  }
  if (min_points < 4) throw InvalidArgument("surface map: min_points must be >= 4 (PnP needs 4)");
}

void SurfaceMap::check() const {
  camera.check("surface map camera");
  if (points.size() != keypoints.size() || static_cast<std::size_t>(descriptors.rows) != keypoints.size()) {
    throw InvalidArgument("surface map: keypoints, descriptors and points differ in length");
  }
  if (!reference.empty() && (reference.type() != CV_8UC1 || reference.size() != camera.image_size)) {
    throw InvalidArgument("surface map: reference must be CV_8UC1 and camera-sized");
  }
}

bool interpolate_depth(const cv::Mat& depth, const cv::Point2f& pixel, double* z) {
  if (!(pixel.x >= 0 && pixel.y >= 0)) return false;
  const int x0 = static_cast<int>(pixel.x), y0 = static_cast<int>(pixel.y);
  if (x0 + 1 >= depth.cols || y0 + 1 >= depth.rows) {
    // On the last row/column a position exactly on a pixel centre is still fine.
    if (x0 < depth.cols && y0 < depth.rows && pixel.x == x0 && pixel.y == y0) {
      const float d = depth.at<float>(y0, x0);
      if (!(d > 0) || !std::isfinite(d)) return false;
      *z = d;
      return true;
    }
    return false;
  }
  const float d00 = depth.at<float>(y0, x0), d01 = depth.at<float>(y0, x0 + 1);
  const float d10 = depth.at<float>(y0 + 1, x0), d11 = depth.at<float>(y0 + 1, x0 + 1);
  for (float d : {d00, d01, d10, d11}) {
    if (!(d > 0) || !std::isfinite(d)) return false;
  }
  const double fx = pixel.x - x0, fy = pixel.y - y0;
  *z = (1 - fy) * ((1 - fx) * d00 + fx * d01) + fy * ((1 - fx) * d10 + fx * d11);
  return true;
}

namespace {

// True when the depth inside a square around the keypoint is on the surface everywhere and varies
// by less than the allowed step: the blob lies on one smooth piece of surface.
bool depth_is_continuous(const cv::Mat& depth, const cv::KeyPoint& kp, double z, const SurfaceMapOptions& o) {
  // Large blobs span more surface; widen the window with the scale, but not without bound (a
  // 100-px blob on a curved bust would never pass a flatness test, and need not).
  const int r = std::min(2 * o.discontinuity_radius_px,
                         std::max(o.discontinuity_radius_px, static_cast<int>(kp.size / 6.0f)));
  const int cx = cvRound(kp.pt.x), cy = cvRound(kp.pt.y);
  const cv::Rect window = cv::Rect(cx - r, cy - r, 2 * r + 1, 2 * r + 1) & cv::Rect(0, 0, depth.cols, depth.rows);
  if (window.area() < (2 * r + 1) * (2 * r + 1)) return false;  // at the image border: no full support
  double lo, hi;
  cv::minMaxLoc(depth(window), &lo, &hi);
  if (!(lo > 0)) return false;
  return hi - lo <= o.max_relative_depth_step * z;
}

}  // namespace

SurfaceMap build_surface_map(const cv::Mat& reference, const cv::Mat& depth, const CameraIntrinsics& camera,
                             cv::Feature2D& detector, const SurfaceMapOptions& options, SurfaceMapStats* stats,
                             const std::string& units) {
  options.check();
  camera.check("surface map camera");
  const cv::Mat grey = grey_frame(reference, camera.image_size, "surface map reference frame");
  if (depth.empty() || depth.type() != CV_32FC1 || depth.size() != camera.image_size) {
    throw InvalidArgument("surface map: depth must be a camera-sized CV_32F map (got " +
                          std::to_string(depth.cols) + "x" + std::to_string(depth.rows) + ")");
  }
  std::vector<cv::KeyPoint> detected;
  cv::Mat descriptors;
  detector.detectAndCompute(grey, cv::noArray(), detected, descriptors);

  SurfaceMapStats s;
  s.detected = static_cast<int>(detected.size());
  SurfaceMap map;
  map.camera = camera;
  map.units = units;
  map.detector = detector.getDefaultName();
  map.reference = grey.clone();
  std::vector<int> kept_rows;
  for (std::size_t i = 0; i < detected.size(); ++i) {
    const cv::KeyPoint& kp = detected[i];
    double z = 0;
    if (!interpolate_depth(depth, kp.pt, &z)) {
      ++s.off_surface;
      continue;
    }
    if (!depth_is_continuous(depth, kp, z, options)) {
      ++s.discontinuity;
      continue;
    }
    const cv::Point3d p = unproject(camera, cv::Point2d(kp.pt.x, kp.pt.y), z);
    map.keypoints.push_back(kp);
    map.points.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z));
    kept_rows.push_back(static_cast<int>(i));
  }
  s.kept = static_cast<int>(kept_rows.size());
  if (stats) *stats = s;
  if (s.kept < options.min_points) {
    throw InvalidArgument("surface map: only " + std::to_string(s.kept) + " of " + std::to_string(s.detected) +
                          " reference keypoints lie on the scanned surface (" + std::to_string(s.off_surface) +
                          " off it, " + std::to_string(s.discontinuity) + " on depth edges); need " +
                          std::to_string(options.min_points));
  }
  map.descriptors.create(static_cast<int>(kept_rows.size()), descriptors.cols, descriptors.type());
  for (std::size_t k = 0; k < kept_rows.size(); ++k) {
    descriptors.row(kept_rows[k]).copyTo(map.descriptors.row(static_cast<int>(k)));
  }
  return map;
}

SurfaceMap build_surface_map(const cv::Mat& reference, const ScanResult& scan, const CameraIntrinsics& camera,
                             cv::Feature2D& detector, const SurfaceMapOptions& options, SurfaceMapStats* stats,
                             const std::string& units) {
  if (scan.depth.empty()) {
    throw InvalidArgument("surface map: the scan has no depth map" +
                          (scan.reason.empty() ? std::string() : " (" + scan.reason + ")"));
  }
  return build_surface_map(reference, scan.depth, camera, detector, options, stats, units);
}

}  // namespace gridlight

#include "gridlight/tracking/surface_map.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "gridlight/core/error.hpp"
#include "gridlight/tracking/tracker.hpp"
#include "row_selection.hpp"

namespace gridlight {

void SurfaceMapOptions::check() const {
  if (!(max_relative_depth_step > 0 && max_relative_depth_step < 1)) {
    throw InvalidArgument("surface map: max_relative_depth_step must be in (0, 1)");
  }
  if (discontinuity_radius_px < 0 || discontinuity_radius_px > 64) {
    throw InvalidArgument("surface map: discontinuity_radius_px must be in [0, 64]");
  }
  if (min_points < 4) throw InvalidArgument("surface map: min_points must be >= 4 (PnP needs 4)");
  if (!(extension_gap_spacings >= 0 && extension_gap_spacings <= 5)) {
    throw InvalidArgument("surface map: extension_gap_spacings must be in [0, 5]");
  }
  if (!(extension_radius_spacings >= extension_gap_spacings && extension_radius_spacings <= 10)) {
    throw InvalidArgument("surface map: extension_radius_spacings must be in [extension_gap_spacings, 10]");
  }
  if (extension_min_nodes < 3) throw InvalidArgument("surface map: extension_min_nodes must be >= 3 (a plane)");
  if (!(extension_max_rms > 0 && extension_max_rms < 0.1)) {
    throw InvalidArgument("surface map: extension_max_rms must be in (0, 0.1)");
  }
  appearance.check();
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

// The square of depth pixels a keypoint's blob covers; false at the image border, where the
// square is cut and gives no full support.
bool keypoint_depth_window(const cv::Mat& depth, const cv::KeyPoint& kp, const SurfaceMapOptions& o, cv::Rect* window) {
  // Large blobs span more surface; widen the window with the scale, but not without bound (a
  // 100-px blob on a curved bust would never pass a flatness test, and need not).
  const int r = std::min(2 * o.discontinuity_radius_px,
                         std::max(o.discontinuity_radius_px, static_cast<int>(kp.size / 6.0f)));
  const int cx = cvRound(kp.pt.x), cy = cvRound(kp.pt.y);
  *window = cv::Rect(cx - r, cy - r, 2 * r + 1, 2 * r + 1) & cv::Rect(0, 0, depth.cols, depth.rows);
  return window->area() == (2 * r + 1) * (2 * r + 1);
}

// True when the depth inside a square around the keypoint is on the surface everywhere and varies
// by less than the allowed step: the blob lies on one smooth piece of surface.
bool depth_is_continuous(const cv::Mat& depth, const cv::KeyPoint& kp, double z, const SurfaceMapOptions& o) {
  cv::Rect window;
  if (!keypoint_depth_window(depth, kp, o, &window)) return false;
  double lo, hi;
  cv::minMaxLoc(depth(window), &lo, &hi);
  if (!(lo > 0)) return false;
  return hi - lo <= o.max_relative_depth_step * z;
}

// The scan's triangulated nodes, for the plane extension.
struct NodeCloud {
  std::vector<cv::Point2d> px;
  std::vector<cv::Point3d> xyz;
  double spacing = 0.0;  // median pixel distance from a node to its nearest neighbour
};

NodeCloud node_cloud(const std::vector<GridNode>& nodes) {
  NodeCloud c;
  for (const GridNode& n : nodes) {
    if (!n.has_point() || !std::isfinite(n.cam_px.x) || !std::isfinite(n.cam_px.y) || !(n.point.z > 0)) continue;
    c.px.push_back(n.cam_px);
    c.xyz.push_back(n.point);
  }
  if (c.px.size() < 2) return c;
  std::vector<double> nearest(c.px.size(), std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < c.px.size(); ++i) {
    for (std::size_t j = i + 1; j < c.px.size(); ++j) {
      const double d = cv::norm(c.px[i] - c.px[j]);
      nearest[i] = std::min(nearest[i], d);
      nearest[j] = std::min(nearest[j], d);
    }
  }
  std::nth_element(nearest.begin(), nearest.begin() + nearest.size() / 2, nearest.end());
  c.spacing = nearest[nearest.size() / 2];
  return c;
}

// Depth of the keypoint's ray on a plane fitted to the nodes around it, when they are many, spread
// in both image directions and flat (see SurfaceMapOptions); false otherwise.
bool plane_extension_depth(const NodeCloud& cloud, const CameraIntrinsics& camera, const cv::Point2f& pt,
                           const SurfaceMapOptions& o, double* z) {
  if (!(cloud.spacing > 0) || o.extension_gap_spacings <= 0) return false;
  const double radius = o.extension_radius_spacings * cloud.spacing, gap = o.extension_gap_spacings * cloud.spacing;
  const cv::Point2d p(pt.x, pt.y);
  std::vector<std::size_t> near;
  double nearest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < cloud.px.size(); ++i) {
    const double d = cv::norm(cloud.px[i] - p);
    nearest = std::min(nearest, d);
    if (d <= radius) near.push_back(i);
  }
  if (nearest > gap || static_cast<int>(near.size()) < o.extension_min_nodes) return false;
  // Spread in the image: nodes along one stripe fit any plane through that line.
  cv::Point2d mp(0, 0);
  cv::Vec3d m3(0, 0, 0);
  for (std::size_t i : near) {
    mp += cloud.px[i];
    m3 += cv::Vec3d(cloud.xyz[i].x, cloud.xyz[i].y, cloud.xyz[i].z);
  }
  mp *= 1.0 / near.size();
  m3 *= 1.0 / near.size();
  cv::Matx22d c2 = cv::Matx22d::zeros();
  cv::Matx33d c3 = cv::Matx33d::zeros();
  std::vector<double> depths;
  for (std::size_t i : near) {
    const cv::Vec2d d2(cloud.px[i].x - mp.x, cloud.px[i].y - mp.y);
    const cv::Vec3d d3 = cv::Vec3d(cloud.xyz[i].x, cloud.xyz[i].y, cloud.xyz[i].z) - m3;
    c2 += d2 * d2.t();
    c3 += d3 * d3.t();
    depths.push_back(cloud.xyz[i].z);
  }
  c2 *= 1.0 / near.size();
  c3 *= 1.0 / near.size();
  cv::Mat e2, e3, v3;
  cv::eigen(cv::Mat(c2), e2);
  if (std::sqrt(std::max(0.0, e2.at<double>(1))) < 0.5 * cloud.spacing) return false;
  cv::eigen(cv::Mat(c3), e3, v3);  // descending: the last eigenvector is the plane's normal
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  const double rms = std::sqrt(std::max(0.0, e3.at<double>(2)));
  if (rms > o.extension_max_rms * depths[depths.size() / 2]) return false;
  const cv::Vec3d n(v3.at<double>(2, 0), v3.at<double>(2, 1), v3.at<double>(2, 2));
  const cv::Vec3d ray = unproject(camera, p);  // unit length
  const double along = n.dot(ray);
  // A plane seen nearly edge-on turns a small tilt error into a large depth error.
  if (std::abs(along) < 0.25) return false;
  const double zz = n.dot(m3) / along * ray[2];
  if (!(zz > 0) || !std::isfinite(zz)) return false;
  *z = zz;
  return true;
}

// For an extended keypoint: the mesh depth inside its window, where there is some, must agree with
// the plane's (a keypoint beside an occluding edge of the mesh belongs to the other side).
bool extension_agrees_with_mesh(const cv::Mat& depth, const cv::KeyPoint& kp, double z, const SurfaceMapOptions& o) {
  cv::Rect window;
  if (!keypoint_depth_window(depth, kp, o, &window)) return false;
  for (int y = window.y; y < window.y + window.height; ++y) {
    for (int x = window.x; x < window.x + window.width; ++x) {
      const float d = depth.at<float>(y, x);
      if (d > 0 && std::abs(d - z) > o.max_relative_depth_step * z) return false;
    }
  }
  return true;
}

SurfaceMap build_map(const cv::Mat& reference, const cv::Mat& depth, const std::vector<GridNode>* nodes,
                     const CameraIntrinsics& camera, cv::Feature2D& detector, const SurfaceMapOptions& options,
                     SurfaceMapStats* stats, const std::string& units) {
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
  const NodeCloud cloud = nodes && options.extension_gap_spacings > 0 ? node_cloud(*nodes) : NodeCloud{};
  std::vector<int> kept_rows;
  for (std::size_t i = 0; i < detected.size(); ++i) {
    const cv::KeyPoint& kp = detected[i];
    double z = 0;
    if (!interpolate_depth(depth, kp.pt, &z)) {
      if (plane_extension_depth(cloud, camera, kp.pt, options, &z) && extension_agrees_with_mesh(depth, kp, z, options)) {
        ++s.extended;
      } else {
        ++s.off_surface;
        continue;
      }
    } else if (!depth_is_continuous(depth, kp, z, options)) {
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
  map.descriptors = detail::select_rows(descriptors, kept_rows);
  map.patches = appearance_patches(map.reference, depth, camera, options.appearance);
  return map;
}

}  // namespace

SurfaceMap build_surface_map(const cv::Mat& reference, const ScanResult& scan, const CameraIntrinsics& camera,
                             cv::Feature2D& detector, const SurfaceMapOptions& options, SurfaceMapStats* stats,
                             const std::string& units) {
  if (scan.depth.empty()) {
    throw InvalidArgument("surface map: the scan has no depth map" +
                          (scan.reason.empty() ? std::string() : " (" + scan.reason + ")"));
  }
  return build_map(reference, scan.depth, &scan.nodes, camera, detector, options, stats, units);
}

SurfaceMap build_surface_map(const cv::Mat& reference, const cv::Mat& depth, const CameraIntrinsics& camera,
                             cv::Feature2D& detector, const SurfaceMapOptions& options, SurfaceMapStats* stats,
                             const std::string& units) {
  return build_map(reference, depth, nullptr, camera, detector, options, stats, units);
}

}  // namespace gridlight

#pragma once
// Shared helpers for the renderer tests: cameras, marker centroids, image comparison.

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "gridlight/renderer/renderer.hpp"

namespace gridlight::test {

// AddressSanitizer replaces malloc: freed memory sits in its quarantine (RSS grows by design) and
// every allocation is several times slower. Memory bounds and loop counts take that into account.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kUnderAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kUnderAddressSanitizer = true;
#else
constexpr bool kUnderAddressSanitizer = false;
#endif
#else
constexpr bool kUnderAddressSanitizer = false;
#endif

CameraIntrinsics pinhole(cv::Size size, double fx, double fy, double cx, double cy,
                         std::vector<double> distortion = {});

// cam_from_world for a camera at `eye` looking at `target`, image y along world `down`.
RigidTransform look_at(const cv::Vec3d& eye, const cv::Vec3d& target, const cv::Vec3d& down = {0, 1, 0});

// world_from_model that puts a camera-facing marker (make_square) centred on `point_in_world`,
// parallel to the image plane, so its projected centroid is the projection of its centre.
cv::Matx44d facing_camera(const RigidTransform& cam_from_world, const cv::Point3d& point_in_world);

cv::Matx44d scale_and_translate(double scale, const cv::Vec3d& t);

// Intensity-weighted centroids of the bright blobs (grey > threshold) of a BGR or grey image,
// one per 8-connected component of at least `min_area` pixels.
std::vector<cv::Point2d> blob_centroids(const cv::Mat& image, int threshold = 8, int min_area = 4);

// Distance from `p` to the nearest of `candidates`.
double nearest_distance(const cv::Point2d& p, const std::vector<cv::Point2d>& candidates);

// Mean absolute difference over all channels, in grey levels.
double mean_abs_diff(const cv::Mat& a, const cv::Mat& b);
// Fraction of pixels where any channel differs by more than `level`.
double fraction_differing(const cv::Mat& a, const cv::Mat& b, int level);

// Resident set size of this process in bytes (/proc/self/statm).
long resident_bytes();

std::string data_path(const std::string& relative);  // under GRIDLIGHT_DATA_DIR

}  // namespace gridlight::test

#pragma once
// A pinhole camera (or projector, which is a camera run backwards) with OpenCV's distortion model.
//
// Pixel coordinates follow OpenCV everywhere: 0-based, pixel (0,0) is the centre of the top-left
// pixel. "Normalized" coordinates are (X/Z, Y/Z) of a point in the device frame, undistorted.

#include <opencv2/core.hpp>

#include <vector>

namespace gridlight {

struct CameraIntrinsics {
  cv::Size image_size;  // width x height in pixels; must be positive for a usable device
  double fx = 0.0, fy = 0.0;
  double cx = 0.0, cy = 0.0;
  // OpenCV order (k1, k2, p1, p2[, k3[, k4, k5, k6[, s1, s2, s3, s4]]]): 0, 4, 5, 8 or 12 values.
  std::vector<double> distortion;

  cv::Matx33d K() const;
  // 1xN CV_64F row, empty when there is no distortion; what OpenCV functions take.
  cv::Mat distortion_mat() const;
  bool has_distortion() const;

  // Throws InvalidArgument naming the field that is wrong (size, focal, centre, coefficient count,
  // non-finite values). `what` prefixes the message ("camera", "projector").
  void check(const char* what = "intrinsics") const;
};

// Applies the distortion model to a normalized point (OpenCV's cv::projectPoints maths).
cv::Point2d distort_normalized(const CameraIntrinsics& intrinsics, const cv::Point2d& normalized);

// Inverts distort_normalized by Newton iteration to 1e-12 (OpenCV's fixed-point undistortPoints
// stops at ~1e-3 px for strong distortion, too loose for sub-0.05 mm ground truth).
cv::Point2d undistort_normalized(const CameraIntrinsics& intrinsics, const cv::Point2d& distorted);

// Pixel of a point given in the device frame (with distortion). Points with Z <= 0 give NaN.
cv::Point2d project(const CameraIntrinsics& intrinsics, const cv::Point3d& point_in_device);
std::vector<cv::Point2d> project(const CameraIntrinsics& intrinsics,
                                 const std::vector<cv::Point3d>& points_in_device);

// Normalized, undistorted coordinates of a pixel.
cv::Point2d pixel_to_normalized(const CameraIntrinsics& intrinsics, const cv::Point2d& pixel);
// Pixel of normalized coordinates, distortion applied.
cv::Point2d normalized_to_pixel(const CameraIntrinsics& intrinsics, const cv::Point2d& normalized);

// Unit-length viewing ray through a pixel, in the device frame.
cv::Vec3d unproject(const CameraIntrinsics& intrinsics, const cv::Point2d& pixel);
// The point at depth Z along the ray through a pixel.
cv::Point3d unproject(const CameraIntrinsics& intrinsics, const cv::Point2d& pixel, double depth);

// Pixel positions with the distortion removed (same K), as cv::undistortPoints with P = K would.
std::vector<cv::Point2d> undistort_pixels(const CameraIntrinsics& intrinsics,
                                          const std::vector<cv::Point2d>& pixels);

}  // namespace gridlight

#include "gridlight/geometry/camera_model.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "gridlight/core/error.hpp"

namespace gridlight {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double coeff(const std::vector<double>& d, size_t i) { return i < d.size() ? d[i] : 0.0; }

// Jacobian of distort_normalized by central differences; the model is smooth and cheap.
cv::Matx22d distortion_jacobian(const CameraIntrinsics& in, const cv::Point2d& p) {
  const double h = 1e-7;
  const cv::Point2d dx = distort_normalized(in, {p.x + h, p.y}) - distort_normalized(in, {p.x - h, p.y});
  const cv::Point2d dy = distort_normalized(in, {p.x, p.y + h}) - distort_normalized(in, {p.x, p.y - h});
  return cv::Matx22d(dx.x, dy.x, dx.y, dy.y) * (1.0 / (2 * h));
}

}  // namespace

cv::Matx33d CameraIntrinsics::K() const { return {fx, 0, cx, 0, fy, cy, 0, 0, 1}; }

cv::Mat CameraIntrinsics::distortion_mat() const {
  if (distortion.empty()) return cv::Mat();
  return cv::Mat(distortion, true).reshape(1, 1);
}

bool CameraIntrinsics::has_distortion() const {
  for (double d : distortion) {
    if (d != 0.0) return true;
  }
  return false;
}

void CameraIntrinsics::check(const char* what) const {
  const std::string w(what);
  if (image_size.width <= 0 || image_size.height <= 0) {
    throw InvalidArgument(w + ": image size must be positive, got " + std::to_string(image_size.width) +
                          "x" + std::to_string(image_size.height));
  }
  // Beyond any sensor or projector made; larger sizes are corrupt files, and buffers sized from
  // them would overflow or exhaust memory.
  constexpr int kMaxSide = 32768;
  if (image_size.width > kMaxSide || image_size.height > kMaxSide) {
    throw InvalidArgument(w + ": image size " + std::to_string(image_size.width) + "x" +
                          std::to_string(image_size.height) + " is larger than " + std::to_string(kMaxSide) +
                          " px a side");
  }
  if (!std::isfinite(fx) || !std::isfinite(fy) || fx <= 0 || fy <= 0) {
    throw InvalidArgument(w + ": focal lengths must be positive and finite, got fx=" + std::to_string(fx) +
                          " fy=" + std::to_string(fy));
  }
  if (!std::isfinite(cx) || !std::isfinite(cy)) {
    throw InvalidArgument(w + ": principal point must be finite");
  }
  const size_t n = distortion.size();
  if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12) {
    throw InvalidArgument(w + ": distortion must have 0, 4, 5, 8 or 12 coefficients, got " +
                          std::to_string(n));
  }
  for (double d : distortion) {
    if (!std::isfinite(d)) throw InvalidArgument(w + ": distortion coefficients must be finite");
  }
}

cv::Point2d distort_normalized(const CameraIntrinsics& in, const cv::Point2d& p) {
  const auto& d = in.distortion;
  if (d.empty()) return p;
  const double k1 = coeff(d, 0), k2 = coeff(d, 1), p1 = coeff(d, 2), p2 = coeff(d, 3);
  const double k3 = coeff(d, 4), k4 = coeff(d, 5), k5 = coeff(d, 6), k6 = coeff(d, 7);
  const double s1 = coeff(d, 8), s2 = coeff(d, 9), s3 = coeff(d, 10), s4 = coeff(d, 11);
  const double x = p.x, y = p.y;
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial = (1 + k1 * r2 + k2 * r4 + k3 * r6) / (1 + k4 * r2 + k5 * r4 + k6 * r6);
  const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x) + s1 * r2 + s2 * r4;
  const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y + s3 * r2 + s4 * r4;
  return {xd, yd};
}

cv::Point2d undistort_normalized(const CameraIntrinsics& in, const cv::Point2d& distorted) {
  if (!in.has_distortion()) return distorted;
  cv::Point2d p = distorted;
  for (int iter = 0; iter < 30; ++iter) {
    const cv::Point2d r = distort_normalized(in, p) - distorted;
    if (r.x * r.x + r.y * r.y < 1e-26) break;
    const cv::Matx22d J = distortion_jacobian(in, p);
    const double det = J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0);
    if (std::abs(det) < 1e-15) break;
    p.x -= (J(1, 1) * r.x - J(0, 1) * r.y) / det;
    p.y -= (-J(1, 0) * r.x + J(0, 0) * r.y) / det;
  }
  return p;
}

cv::Point2d normalized_to_pixel(const CameraIntrinsics& in, const cv::Point2d& normalized) {
  const cv::Point2d d = distort_normalized(in, normalized);
  return {in.fx * d.x + in.cx, in.fy * d.y + in.cy};
}

cv::Point2d pixel_to_normalized(const CameraIntrinsics& in, const cv::Point2d& pixel) {
  const cv::Point2d d((pixel.x - in.cx) / in.fx, (pixel.y - in.cy) / in.fy);
  return undistort_normalized(in, d);
}

cv::Point2d project(const CameraIntrinsics& in, const cv::Point3d& p) {
  if (!(p.z > 0)) return {kNaN, kNaN};
  return normalized_to_pixel(in, {p.x / p.z, p.y / p.z});
}

std::vector<cv::Point2d> project(const CameraIntrinsics& in, const std::vector<cv::Point3d>& points) {
  std::vector<cv::Point2d> out;
  out.reserve(points.size());
  for (const auto& p : points) out.push_back(project(in, p));
  return out;
}

cv::Vec3d unproject(const CameraIntrinsics& in, const cv::Point2d& pixel) {
  const cv::Point2d n = pixel_to_normalized(in, pixel);
  return cv::normalize(cv::Vec3d(n.x, n.y, 1.0));
}

cv::Point3d unproject(const CameraIntrinsics& in, const cv::Point2d& pixel, double depth) {
  const cv::Point2d n = pixel_to_normalized(in, pixel);
  return {n.x * depth, n.y * depth, depth};
}

std::vector<cv::Point2d> undistort_pixels(const CameraIntrinsics& in, const std::vector<cv::Point2d>& pixels) {
  std::vector<cv::Point2d> out;
  out.reserve(pixels.size());
  for (const auto& px : pixels) {
    const cv::Point2d n = pixel_to_normalized(in, px);
    out.push_back({in.fx * n.x + in.cx, in.fy * n.y + in.cy});
  }
  return out;
}

}  // namespace gridlight

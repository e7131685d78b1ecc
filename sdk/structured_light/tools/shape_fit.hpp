#pragma once
// Least-squares plane and cylinder fits used to measure scan quality (evaluation and tests).

#include <opencv2/core.hpp>

#include <cmath>
#include <vector>

namespace gridlight::shape_fit {

struct PlaneFit {
  cv::Vec3d normal, centroid;
  double rms = 0.0;
};

inline PlaneFit fit_plane(const std::vector<cv::Point3d>& points) {
  PlaneFit fit;
  if (points.size() < 3) return fit;
  cv::Mat data(static_cast<int>(points.size()), 3, CV_64F);
  for (size_t k = 0; k < points.size(); ++k) {
    data.at<double>(static_cast<int>(k), 0) = points[k].x;
    data.at<double>(static_cast<int>(k), 1) = points[k].y;
    data.at<double>(static_cast<int>(k), 2) = points[k].z;
  }
  cv::PCA pca(data, cv::Mat(), cv::PCA::DATA_AS_ROW);
  fit.centroid = cv::Vec3d(pca.mean.at<double>(0), pca.mean.at<double>(1), pca.mean.at<double>(2));
  fit.normal = cv::Vec3d(pca.eigenvectors.at<double>(2, 0), pca.eigenvectors.at<double>(2, 1), pca.eigenvectors.at<double>(2, 2));
  double sum = 0.0;
  for (const cv::Point3d& p : points) {
    const double d = (cv::Vec3d(p) - fit.centroid).dot(fit.normal);
    sum += d * d;
  }
  fit.rms = std::sqrt(sum / points.size());
  return fit;
}

struct CylinderFit {
  cv::Vec3d axis;      // unit direction
  cv::Vec3d centre;    // a point on the axis
  double radius = 0.0;
  double rms = 0.0;    // RMS of |distance to axis| - radius
};

namespace detail {
// Circle fit (algebraic, Kasa) of the points projected on the plane perpendicular to `axis`.
inline CylinderFit fit_with_axis(const std::vector<cv::Point3d>& points, const cv::Vec3d& axis) {
  CylinderFit fit;
  fit.axis = axis;
  cv::Vec3d u = std::abs(axis[0]) < 0.9 ? cv::Vec3d(1, 0, 0) : cv::Vec3d(0, 1, 0);
  u = u - axis * u.dot(axis);
  u /= cv::norm(u);
  const cv::Vec3d v = axis.cross(u);
  cv::Mat A(static_cast<int>(points.size()), 3, CV_64F), b(static_cast<int>(points.size()), 1, CV_64F);
  std::vector<cv::Point2d> q(points.size());
  for (size_t k = 0; k < points.size(); ++k) {
    q[k] = {cv::Vec3d(points[k]).dot(u), cv::Vec3d(points[k]).dot(v)};
    A.at<double>(static_cast<int>(k), 0) = 2 * q[k].x;
    A.at<double>(static_cast<int>(k), 1) = 2 * q[k].y;
    A.at<double>(static_cast<int>(k), 2) = 1;
    b.at<double>(static_cast<int>(k)) = q[k].x * q[k].x + q[k].y * q[k].y;
  }
  cv::Mat x;
  cv::solve(A, b, x, cv::DECOMP_SVD);
  const double cx = x.at<double>(0), cy = x.at<double>(1);
  fit.radius = std::sqrt(std::max(0.0, x.at<double>(2) + cx * cx + cy * cy));
  fit.centre = cx * u + cy * v;
  double sum = 0.0;
  for (const cv::Point2d& p : q) {
    const double d = std::hypot(p.x - cx, p.y - cy) - fit.radius;
    sum += d * d;
  }
  fit.rms = std::sqrt(sum / points.size());
  return fit;
}
}  // namespace detail

// Searches the axis direction around `axis_guess` (coarse 1 degree grid over +-30 degrees, then
// 0.1 degree refinement) and fits the circle for each.
inline CylinderFit fit_cylinder(const std::vector<cv::Point3d>& points, cv::Vec3d axis_guess = {0, 1, 0}) {
  CylinderFit best;
  best.rms = 1e18;
  if (points.size() < 6) return best;
  axis_guess /= cv::norm(axis_guess);
  cv::Vec3d a = std::abs(axis_guess[0]) < 0.9 ? cv::Vec3d(1, 0, 0) : cv::Vec3d(0, 0, 1);
  a = a - axis_guess * a.dot(axis_guess);
  a /= cv::norm(a);
  const cv::Vec3d b = axis_guess.cross(a);
  double best_t = 0, best_p = 0;
  for (int pass = 0; pass < 2; ++pass) {
    const double range = pass == 0 ? 30.0 : 1.0, step = pass == 0 ? 1.0 : 0.1;
    const double ct = best_t, cp = best_p;
    for (double t = ct - range; t <= ct + range + 1e-9; t += step)
      for (double p = cp - range; p <= cp + range + 1e-9; p += step) {
        const double tr = t * CV_PI / 180.0, pr = p * CV_PI / 180.0;
        cv::Vec3d axis = axis_guess + std::tan(tr) * a + std::tan(pr) * b;
        axis /= cv::norm(axis);
        const CylinderFit fit = detail::fit_with_axis(points, axis);
        if (fit.rms < best.rms) best = fit, best_t = t, best_p = p;
      }
  }
  return best;
}

}  // namespace gridlight::shape_fit

#pragma once
// The best-fit plane of a point set (PCA), shared by the pose estimator (planar inliers, the twin
// test, the rivals' plane) and the appearance patches (each patch's surface normal).

#include <opencv2/core.hpp>

#include <vector>

#include "gridlight/geometry/rigid_transform.hpp"

namespace gridlight::detail {

struct PlaneFit {
  cv::Vec3d centroid;
  cv::Matx33d axes;
  cv::Vec3d variance;
  cv::Vec3d axis(int k) const { return {axes(k, 0), axes(k, 1), axes(k, 2)}; }
  // Nearly planar: the spread off the plane at most `fraction` of the largest one in it.
  bool thin(double fraction) const { return variance[2] <= fraction * fraction * variance[0]; }
  // The plane's own frame: x and y along the in-plane axes, z along the normal, right-handed.
  RigidTransform plane_from_world() const {
    cv::Matx33d R = axes;
    if (cv::determinant(R) < 0) {
      for (int c = 0; c < 3; ++c) R(2, c) = -R(2, c);
    }
    return {R, -(R * centroid)};
  }
};

inline PlaneFit fit_plane(const std::vector<cv::Point3f>& points) {
  cv::Mat data(static_cast<int>(points.size()), 3, CV_64F);
  for (int k = 0; k < data.rows; ++k) {
    data.at<double>(k, 0) = points[k].x, data.at<double>(k, 1) = points[k].y, data.at<double>(k, 2) = points[k].z;
  }
  const cv::PCA pca(data, cv::noArray(), cv::PCA::DATA_AS_ROW);
  PlaneFit fit;
  fit.centroid = cv::Vec3d(pca.mean.at<double>(0), pca.mean.at<double>(1), pca.mean.at<double>(2));
  for (int r = 0; r < 3; ++r) {
    fit.variance[r] = pca.eigenvalues.at<double>(r);
    for (int c = 0; c < 3; ++c) fit.axes(r, c) = pca.eigenvectors.at<double>(r, c);
  }
  return fit;
}

}  // namespace gridlight::detail

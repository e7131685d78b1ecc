// Plane and cylinder fits on synthetic points with noise and gross outliers.
#include <gtest/gtest.h>

#include <random>

#include "gridlight/calibration/surface_fit.hpp"
#include "gridlight/core/error.hpp"

namespace gridlight {
namespace {

TEST(SurfaceFit, PlaneWithNoiseAndOutliers) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<cv::Point3d> pts;
  const cv::Vec3d n = cv::normalize(cv::Vec3d(0.2, -0.3, 1.0));
  const cv::Vec3d u = cv::normalize(n.cross(cv::Vec3d(1, 0, 0))), v = n.cross(u);
  for (int i = 0; i < 400; ++i) {
    const cv::Vec3d p = cv::Vec3d(0, 0, 1000) + u * (i % 20 * 10.0) + v * (i / 20 * 10.0) + n * noise(rng);
    pts.emplace_back(p);
  }
  for (int i = 0; i < 20; ++i) pts[static_cast<size_t>(i * 17)] += cv::Point3d(n * 30.0);
  const PlaneFit f = fit_plane(pts);
  EXPECT_NEAR(std::abs(f.normal.dot(n)), 1.0, 1e-4);
  EXPECT_NEAR(f.rms, 0.3, 0.05);
  EXPECT_LE(f.inliers, 380);
  EXPECT_GE(f.inliers, 360);
  EXPECT_THROW(fit_plane({{0, 0, 0}, {1, 0, 0}}), InvalidArgument);
}

TEST(SurfaceFit, CylinderPatchSeenFromTheFront) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.5);
  const cv::Vec3d axis = cv::normalize(cv::Vec3d(0.1, 1.0, 0.05)), centre(20, 0, 1200);
  const cv::Vec3d u = cv::normalize(axis.cross(cv::Vec3d(0, 0, 1))), w = axis.cross(u);
  const double radius = 190.0;
  std::vector<cv::Point3d> pts;
  // The visible third of the cylinder (towards the camera at the origin), 300 mm tall.
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 15; ++j) {
      const double a = -0.9 + 1.8 * i / 29.0, h = -150.0 + 300.0 * j / 14.0;
      const cv::Vec3d radial = u * std::sin(a) + w * std::cos(a);
      const cv::Vec3d p = centre + axis * h + radial * (radius + noise(rng));
      pts.emplace_back(p);
    }
  }
  for (int i = 0; i < 15; ++i) pts[static_cast<size_t>(i * 29)] += cv::Point3d(0, 0, -25);
  const CylinderFit f = fit_cylinder(pts);
  EXPECT_NEAR(std::abs(f.axis.dot(axis)), 1.0, 1e-3);
  EXPECT_NEAR(f.radius, radius, 2.0);
  EXPECT_NEAR(f.rms, 0.5, 0.08);
  EXPECT_LE(f.inliers, 440);
}

}  // namespace
}  // namespace gridlight

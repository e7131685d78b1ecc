#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include "gridlight/core/error.hpp"
#include "gridlight/geometry/camera_model.hpp"

namespace gridlight {
namespace {

CameraIntrinsics thesis_projector() {
  CameraIntrinsics p;
  p.image_size = {1280, 800};
  p.fx = 1404.45;
  p.fy = 1348.78;
  p.cx = 477.97;
  p.cy = 276.15;
  p.distortion = {-0.48, 2.57, -0.03, -0.01};
  return p;
}

TEST(CameraModel, ProjectMatchesOpenCvForEveryCoefficientCount) {
  const std::vector<std::vector<double>> models = {
      {},
      {-0.23, -5.46, 0.001, -0.002},
      {-0.23, 0.46, 0.001, -0.002, 0.3},
      {-0.2, 0.1, 0.001, -0.002, 0.01, 0.05, -0.02, 0.01},
      {-0.2, 0.1, 0.001, -0.002, 0.01, 0.05, -0.02, 0.01, 0.001, -0.002, 0.003, 0.0005}};
  const std::vector<cv::Point3d> pts = {{0, 0, 1000}, {120, -80, 950}, {-200, 150, 1100}, {10, 300, 900}};
  for (const auto& d : models) {
    CameraIntrinsics c = thesis_projector();
    c.distortion = d;
    std::vector<cv::Point2d> expected;
    cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), c.K(), c.distortion_mat(), expected);
    const auto got = project(c, pts);
    for (size_t i = 0; i < pts.size(); ++i) {
      EXPECT_NEAR(got[i].x, expected[i].x, 1e-9) << d.size() << " coefficients";
      EXPECT_NEAR(got[i].y, expected[i].y, 1e-9) << d.size() << " coefficients";
    }
  }
}

TEST(CameraModel, UnprojectInvertsProjectToMicrometres) {
  const CameraIntrinsics c = thesis_projector();
  for (double x = 0; x < 1280; x += 97.3) {
    for (double y = 0; y < 800; y += 61.7) {
      const cv::Point3d p = unproject(c, {x, y}, 1000.0);
      const cv::Point2d back = project(c, p);
      EXPECT_NEAR(back.x, x, 1e-8);
      EXPECT_NEAR(back.y, y, 1e-8);
    }
  }
}

TEST(CameraModel, UndistortPixelsAgreesWithOpenCv) {
  CameraIntrinsics c = thesis_projector();
  c.distortion = {-0.23, 0.2, 0.001, -0.002};
  const std::vector<cv::Point2d> px = {{100, 100}, {640, 400}, {1200, 700}};
  std::vector<cv::Point2d> cvout;
  cv::undistortPoints(px, cvout, c.K(), c.distortion_mat(), cv::noArray(), c.K(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-14));
  const auto ours = undistort_pixels(c, px);
  for (size_t i = 0; i < px.size(); ++i) {
    EXPECT_NEAR(ours[i].x, cvout[i].x, 1e-3);
    EXPECT_NEAR(ours[i].y, cvout[i].y, 1e-3);
  }
}

TEST(CameraModel, PointsBehindTheCameraProjectToNaN) {
  const cv::Point2d p = project(thesis_projector(), cv::Point3d(0, 0, -5));
  EXPECT_TRUE(std::isnan(p.x));
}

TEST(CameraModel, CheckNamesTheBadField) {
  CameraIntrinsics c = thesis_projector();
  c.fx = -1;
  try {
    c.check("camera");
    FAIL() << "negative focal length accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("camera: focal"), std::string::npos) << e.what();
  }
  c = thesis_projector();
  c.distortion = {1, 2, 3};
  EXPECT_THROW(c.check(), InvalidArgument);
  c = thesis_projector();
  c.image_size = {0, 480};
  EXPECT_THROW(c.check(), InvalidArgument);
  c.image_size = {1 << 30, 1 << 30};
  EXPECT_THROW(c.check(), InvalidArgument);
  c.image_size = {32768, 32768};
  EXPECT_NO_THROW(c.check());
  c = thesis_projector();
  c.cx = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(c.check(), InvalidArgument);
  EXPECT_NO_THROW(thesis_projector().check());
}

}  // namespace
}  // namespace gridlight

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include "gridlight/geometry/gl_camera.hpp"

namespace gridlight {
namespace {

// The single pin of the OpenCV-to-OpenGL conversion: a world point taken through the GL view and
// projection matrices and the viewport transform lands on cv::projectPoints' pixel.
TEST(GlCamera, ViewAndProjectionReproduceOpenCvPixels) {
  CameraIntrinsics in;
  in.image_size = {640, 480};
  in.fx = 1796.10;
  in.fy = 1500.0;  // non-square pixels
  in.cx = 259.97;  // off-centre principal point
  in.cy = 288.02;
  const RigidTransform cam_from_world = RigidTransform::from_rodrigues({0.1, -0.2, 0.05}, {30, -20, 1000});
  const cv::Matx44d PV = gl_projection_matrix(in, 10.0, 5000.0) * gl_view_matrix(cam_from_world);
  const std::vector<cv::Point3d> world = {{0, 0, 0}, {50, 40, 30}, {-60, 20, -10}};
  std::vector<cv::Point2d> expected;
  cv::projectPoints(world, cam_from_world.rodrigues(), cam_from_world.t, in.K(), cv::noArray(), expected);
  for (size_t i = 0; i < world.size(); ++i) {
    const cv::Vec4d clip = PV * cv::Vec4d(world[i].x, world[i].y, world[i].z, 1.0);
    const double x_ndc = clip[0] / clip[3], y_ndc = clip[1] / clip[3], z_ndc = clip[2] / clip[3];
    const double x_window = (x_ndc + 1) * 0.5 * in.image_size.width;
    const double y_window = (y_ndc + 1) * 0.5 * in.image_size.height;
    // Window coordinates are continuous with pixel centres at +0.5 and rows counted from the
    // bottom; the image row is counted from the top.
    EXPECT_NEAR(x_window - 0.5, expected[i].x, 1e-9);
    EXPECT_NEAR(in.image_size.height - y_window - 0.5, expected[i].y, 1e-9);
    EXPECT_GT(z_ndc, -1);
    EXPECT_LT(z_ndc, 1);
  }
}

TEST(GlCamera, FlipsYAndZOnly) {
  const cv::Matx44d M = gl_from_cv_camera();
  EXPECT_EQ(M * cv::Vec4d(1, 2, 3, 1), cv::Vec4d(1, -2, -3, 1));
}

TEST(GlCamera, GlMatrixIsColumnMajor) {
  cv::Matx44d m = cv::Matx44d::eye();
  m(0, 3) = 7;  // translation x sits in element 12 of a column-major array
  const GlMatrix g = to_gl_matrix(m);
  EXPECT_EQ(g[12], 7.0f);
  EXPECT_EQ(g[3], 0.0f);
}

}  // namespace
}  // namespace gridlight

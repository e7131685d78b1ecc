#include <gtest/gtest.h>

#include "gridlight/core/error.hpp"
#include "gridlight/geometry/rig.hpp"

namespace gridlight {
namespace {

RigCalibration test_rig() {
  RigCalibration rig;
  rig.camera.image_size = {640, 480};
  rig.camera.fx = 1796.1;
  rig.camera.fy = 1792.37;
  rig.camera.cx = 259.97;
  rig.camera.cy = 288.02;
  rig.camera.distortion = {-0.23, -5.46, 0, 0};
  rig.projector.image_size = {1280, 800};
  rig.projector.fx = 1404.45;
  rig.projector.fy = 1348.78;
  rig.projector.cx = 477.97;
  rig.projector.cy = 276.15;
  rig.projector.distortion = {-0.48, 2.57, -0.03, -0.01};
  rig.prj_from_cam = RigidTransform::from_rodrigues({0.1, -0.33, 0.05}, {377.29, -291.63, 243.83});
  return rig;
}

TEST(Rig, TriangulationRecoversThePointSeenByBothDevices) {
  const RigCalibration rig = test_rig();
  const cv::Point3d p_in_cam(-20, 35, 1000);
  const cv::Point2d cam_px = project(rig.camera, p_in_cam);
  const cv::Point2d prj_px = project(rig.projector, rig.prj_from_cam.apply(p_in_cam));
  double gap = -1;
  const cv::Point3d got = triangulate(rig, cam_px, prj_px, &gap);
  EXPECT_LT(cv::norm(got - p_in_cam), 1e-6);
  EXPECT_LT(gap, 1e-6);
}

TEST(Rig, CorrespondingUndistortedPixelsLieOnTheirEpipolarLine) {
  const RigCalibration rig = test_rig();
  const cv::Matx33d F = rig.fundamental();
  const cv::Point3d p_in_cam(50, -40, 900);
  const auto cam = undistort_pixels(rig.camera, {project(rig.camera, p_in_cam)});
  const auto prj = undistort_pixels(rig.projector, {project(rig.projector, rig.prj_from_cam.apply(p_in_cam))});
  EXPECT_LT(epipolar_distance(F, cam[0], prj[0]), 1e-6);
  EXPECT_GT(epipolar_distance(F, cam[0], prj[0] + cv::Point2d(0, 5)), 1.0);
}

TEST(Rig, CheckRejectsNonRotationAndZeroBaseline) {
  RigCalibration rig = test_rig();
  EXPECT_NO_THROW(rig.check());
  rig.prj_from_cam.R(0, 0) = 2;
  EXPECT_THROW(rig.check(), InvalidArgument);
  rig = test_rig();
  rig.prj_from_cam.t = {0, 0, 0};
  EXPECT_THROW(rig.check(), InvalidArgument);
}

}  // namespace
}  // namespace gridlight

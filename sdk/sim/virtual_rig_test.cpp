#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "gridlight/core/error.hpp"
#include "gridlight/sim/scene_file.hpp"
#include "gridlight/sim/trajectory.hpp"
#include "gridlight/sim/virtual_rig.hpp"

namespace gridlight::sim {
namespace {

const std::string kData = GRIDLIGHT_DATA_DIR;

SceneObject plane_at(float depth, float size = 800.0f) {
  SceneObject o;
  o.name = "plane";
  o.mesh = make_plane(size, size, 4, 4);
  o.world_from_object.t = {0, 0, depth};
  return o;
}

// Vertical white stripes, 3 px wide, centred every 40 projector columns from x = 20.
cv::Mat stripe_pattern(const cv::Size& size) {
  cv::Mat img(size, CV_8UC3, cv::Scalar::all(0));
  for (int x = 20; x < size.width; x += 40) img.colRange(x - 1, x + 2).setTo(cv::Scalar::all(255));
  return img;
}

TEST(DefaultPresets, ThesisRigLoadsWithTheThesisNumbers) {
  const LoadedRig r = default_rig();
  EXPECT_EQ(r.rig.camera.image_size, cv::Size(640, 480));
  EXPECT_DOUBLE_EQ(r.rig.camera.fx, 1796.10);
  EXPECT_DOUBLE_EQ(r.rig.camera.cx, 259.97);
  EXPECT_EQ(r.rig.projector.image_size, cv::Size(1280, 800));
  EXPECT_DOUBLE_EQ(r.rig.projector.distortion[1], 2.57);
  EXPECT_TRUE(is_rotation(r.rig.prj_from_cam.R, 1e-9));
  EXPECT_LT(cv::norm(r.rig.prj_from_cam.R - cv::Matx33d(0.95, 0.06, -0.32, -0.03, 0.99, 0.11, 0.33, -0.09, 0.94)), 0.05);
  EXPECT_DOUBLE_EQ(r.rig.prj_from_cam.t[0], 377.29);
}

TEST(DefaultPresets, DefaultSceneLoadsFromTheDataFolderOrFallsBack) {
  const LoadedScene with_data = parse_scene(default_scene_text(), "default", kData);
  EXPECT_FALSE(with_data.used_fallback) << with_data.description;
  ASSERT_EQ(with_data.scene.objects.size(), 2u);
  EXPECT_EQ(with_data.scene.objects[1].mesh.triangles.size(), 69451u);
  const LoadedScene without = parse_scene(default_scene_text(), "default", "/nonexistent");
  EXPECT_TRUE(without.used_fallback);
  EXPECT_FALSE(without.scene.objects.empty());
}

// The acceptance check: ground-truth projector coordinates triangulate back to the ground-truth
// 3D points through the rig model.
TEST(VirtualRig, GroundTruthProjectorPixelTriangulatesToTheGroundTruthPoint) {
  const RigCalibration rig = default_rig().rig;
  const LoadedScene scene = parse_scene(default_scene_text(), "default", kData);
  VirtualRigOptions options;
  options.camera.supersampling = 1;
  const VirtualRig vr(rig, scene.scene, options);
  const RenderedFrame f = vr.render(cv::Mat());
  int checked = 0;
  double worst = 0;
  for (int v = 0; v < f.truth.depth.rows; v += 3) {
    for (int u = 0; u < f.truth.depth.cols; u += 3) {
      const cv::Vec2f p = f.truth.projector_px.at<cv::Vec2f>(v, u);
      if (std::isnan(p[0])) continue;
      const cv::Vec3f x = f.truth.point_in_cam.at<cv::Vec3f>(v, u);
      const cv::Point3d back = triangulate(rig, {double(u), double(v)}, {p[0], p[1]});
      worst = std::max(worst, cv::norm(back - cv::Point3d(x[0], x[1], x[2])));
      ++checked;
    }
  }
  EXPECT_GT(checked, 5000);
  EXPECT_LT(worst, 0.05) << "mm over " << checked << " pixels";
}

TEST(VirtualRig, GroundTruthPointsLieOnTheSceneAndProjectToTheirPixel) {
  const RigCalibration rig = default_rig().rig;
  Scene scene;
  scene.objects.push_back(plane_at(1000.0f));
  const VirtualRig vr(rig, scene);
  const RenderedFrame f = vr.render(cv::Mat());
  for (int v = 0; v < 480; v += 37) {
    for (int u = 0; u < 640; u += 41) {
      ASSERT_EQ(f.truth.surface_id.at<int>(v, u), 0);
      const cv::Vec3f x = f.truth.point_in_cam.at<cv::Vec3f>(v, u);
      EXPECT_NEAR(x[2], 1000.0f, 1e-3);
      EXPECT_FLOAT_EQ(f.truth.depth.at<float>(v, u), x[2]);
      const cv::Point2d px = project(rig.camera, cv::Point3d(x[0], x[1], x[2]));
      EXPECT_NEAR(px.x, u, 1e-3);
      EXPECT_NEAR(px.y, v, 1e-3);
    }
  }
}

// Independent geometry: intersect each pixel's ray with the known plane, project that point into
// the projector with the rig, and the image must be bright on stripe centres, dark between.
TEST(VirtualRig, PlaneUnderStripesShowsThemWhereTheRigGeometrySays) {
  const RigCalibration rig = default_rig().rig;
  Scene scene;
  scene.objects.push_back(plane_at(1000.0f));
  VirtualRigOptions options;
  options.ambient = 0.0f;
  const VirtualRig vr(rig, scene, options);
  const cv::Mat pattern = stripe_pattern(rig.projector.image_size);
  const RenderedFrame f = vr.render(pattern);
  cv::Mat grey;
  cv::cvtColor(f.image, grey, cv::COLOR_BGR2GRAY);
  int bright_checked = 0, dark_checked = 0, bright_ok = 0, dark_ok = 0;
  for (int v = 2; v < 478; ++v) {
    for (int u = 2; u < 638; ++u) {
      const cv::Point3d x = unproject(rig.camera, {double(u), double(v)}, 1000.0);
      const cv::Point2d p = project(rig.projector, rig.prj_from_cam.apply(x));
      if (p.x < 0 || p.y < 0 || p.x > rig.projector.image_size.width - 1 || p.y > rig.projector.image_size.height - 1) continue;
      const double phase = std::fmod(p.x - 20.0 + 4000.0, 40.0);  // 0 at a stripe centre
      const double to_stripe = std::min(phase, 40.0 - phase);
      if (to_stripe < 0.3) {
        ++bright_checked;
        bright_ok += grey.at<uchar>(v, u) > 100;
      } else if (to_stripe > 8 && to_stripe < 12) {
        ++dark_checked;
        dark_ok += grey.at<uchar>(v, u) < 10;
      }
    }
  }
  ASSERT_GT(bright_checked, 1000);
  ASSERT_GT(dark_checked, 10000);
  EXPECT_GT(bright_ok, 0.98 * bright_checked);
  EXPECT_EQ(dark_ok, dark_checked);
}

TEST(VirtualRig, ProjectorShadowsAreDarkAndHaveNoProjectorCoordinate) {
  const RigCalibration rig = default_rig().rig;
  Scene scene;
  scene.objects.push_back(plane_at(1100.0f));
  SceneObject box;
  box.name = "box";
  box.mesh = make_box(80, 80, 80);
  box.world_from_object.t = {0, 0, 900};
  scene.objects.push_back(box);
  VirtualRigOptions options;
  options.ambient = 0.0f;
  const VirtualRig vr(rig, scene, options);
  const RenderedFrame f = vr.render(cv::Mat(rig.projector.image_size, CV_8UC3, cv::Scalar::all(255)));
  int shadow = 0, lit_plane = 0;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      if (f.truth.surface_id.at<int>(v, u) != 0) continue;
      const bool unlit = std::isnan(f.truth.projector_px.at<cv::Vec2f>(v, u)[0]);
      const cv::Vec3b c = f.image.at<cv::Vec3b>(v, u);
      if (unlit) {
        // Supersamples of a pixel on the shadow's edge see some light: check the inside only.
        bool inside = u > 0 && v > 0 && u < 639 && v < 479;
        for (int dv = -1; inside && dv <= 1; ++dv) {
          for (int du = -1; du <= 1; ++du) inside = inside && std::isnan(f.truth.projector_px.at<cv::Vec2f>(v + dv, u + du)[0]);
        }
        if (!inside) continue;
        ++shadow;
        EXPECT_EQ(c[0] + c[1] + c[2], 0) << u << "," << v;
      } else {
        ++lit_plane;
      }
    }
  }
  EXPECT_GT(shadow, 1000);  // the box casts a shadow on the plane the camera sees
  EXPECT_GT(lit_plane, 50000);
}

TEST(VirtualRig, NoiseIsDeterministicForASeedAndFrameIndex) {
  const RigCalibration rig = default_rig().rig;
  Scene scene;
  scene.objects.push_back(plane_at(1000.0f));
  VirtualRigOptions options;
  options.camera.read_noise = 2.0f;
  options.camera.shot_noise = 3.0f;
  options.camera.supersampling = 1;
  const VirtualRig vr(rig, scene, options);
  const cv::Mat white(rig.projector.image_size, CV_8UC3, cv::Scalar::all(128));
  const RenderedFrame a = vr.render(white, {}, 3), b = vr.render(white, {}, 3), c = vr.render(white, {}, 4);
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(a.image, c.image, cv::NORM_L1), 0);
}

TEST(VirtualRig, BadOptionsAndScenesAreRefusedWithAReason) {
  const RigCalibration rig = default_rig().rig;
  Scene scene;
  scene.objects.push_back(plane_at(1000.0f));
  VirtualRigOptions bad;
  bad.camera.supersampling = 0;
  EXPECT_THROW(VirtualRig(rig, scene, bad), InvalidArgument);
  bad = {};
  bad.camera.gamma = -1;
  EXPECT_THROW(VirtualRig(rig, scene, bad), InvalidArgument);
  EXPECT_THROW(VirtualRig(rig, Scene{}), InvalidArgument);
  const VirtualRig vr(rig, scene);
  EXPECT_THROW(vr.render(cv::Mat(10, 10, CV_16UC1)), InvalidArgument);
  EXPECT_THROW(make_sphere(-1), InvalidArgument);
  EXPECT_THROW(parse_scene("%YAML:1.0\n---\nobjects:\n  - name: x\n    shape: cone\n", "s.yml", kData), FileError);
}

TEST(VirtualRig, MovingTheCameraKeepsTheProjectorLightOnTheScene) {
  const RigCalibration rig = default_rig().rig;
  Scene scene;
  scene.objects.push_back(plane_at(1000.0f));
  VirtualRigOptions options;
  options.camera.supersampling = 1;
  const VirtualRig vr(rig, scene, options);
  const cv::Mat pattern = stripe_pattern(rig.projector.image_size);
  // Camera moved 50 mm right: a world point keeps the projector pixel that lit it.
  const RigidTransform cam_from_world{cv::Matx33d::eye(), {-50, 0, 0}};
  const RenderedFrame a = vr.render(pattern), b = vr.render(pattern, cam_from_world, 0);
  const cv::Vec3f x = a.truth.point_in_cam.at<cv::Vec3f>(240, 320);
  const cv::Point2d pb = project(rig.camera, cam_from_world.apply(cv::Point3d(x[0], x[1], x[2])));
  const cv::Vec2f pa = a.truth.projector_px.at<cv::Vec2f>(240, 320);
  const cv::Vec2f pbv = b.truth.projector_px.at<cv::Vec2f>(static_cast<int>(std::lround(pb.y)), static_cast<int>(std::lround(pb.x)));
  EXPECT_NEAR(pa[0], pbv[0], 1.5);
  EXPECT_NEAR(pa[1], pbv[1], 1.5);
}

}  // namespace
}  // namespace gridlight::sim

namespace gridlight::sim {
namespace {

TEST(Trajectory, OrbitStartsAtTheScanPoseAndKeepsTheTargetCentred) {
  const cv::Vec3d target(0, 0, 1000);
  EXPECT_LT(cv::norm(orbit_pose(target, 0, 0).matrix() - cv::Matx44d::eye()), 1e-12);
  const RigidTransform p = orbit_pose(target, 0.3, -0.2, 1.2);
  const cv::Vec3d target_in_cam = p.apply(target);
  EXPECT_NEAR(target_in_cam[0], 0, 1e-9);
  EXPECT_NEAR(target_in_cam[1], 0, 1e-9);
  EXPECT_NEAR(target_in_cam[2], 1200, 1e-9);
  OrbitOptions o;
  o.frames = 10;
  const auto traj = orbit_trajectory(target, o);
  ASSERT_EQ(traj.size(), 10u);
  EXPECT_DOUBLE_EQ(traj[9].timestamp, 9 / 30.0);
  o.frames = 0;
  EXPECT_THROW(orbit_trajectory(target, o), InvalidArgument);
}

}  // namespace
}  // namespace gridlight::sim

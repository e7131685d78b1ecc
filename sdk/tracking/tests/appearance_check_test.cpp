#include "gridlight/tracking/appearance_check.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "gridlight/core/error.hpp"
#include "gridlight/sim/scene_file.hpp"
#include "test_camera.hpp"

namespace gridlight {
namespace {

cv::Mat textured_frame(cv::Size size) {
  cv::Mat tex = sim::procedural_texture(512, 3), grey, out;
  cv::resize(tex, out, size, 0, 0, cv::INTER_AREA);
  if (out.channels() == 3) {
    cv::cvtColor(out, grey, cv::COLOR_BGR2GRAY);
    return grey;
  }
  return out;
}

// A textured wall facing the camera at 1,000 mm.
struct Wall {
  CameraIntrinsics camera = test_support::vga_camera();
  cv::Mat reference = textured_frame(camera.image_size);
  cv::Mat depth = cv::Mat(camera.image_size, CV_32F, cv::Scalar(1000));
};

TEST(AppearanceCheck, PatchesLieOnTheScannedSurface) {
  const Wall wall;
  const std::vector<AppearancePatch> patches = appearance_patches(wall.reference, wall.depth, wall.camera);
  ASSERT_GT(patches.size(), 200u);
  EXPECT_LE(patches.size(), static_cast<std::size_t>(AppearancePatchOptions{}.max_patches));
  for (const AppearancePatch& p : patches) {
    EXPECT_NEAR(p.point.z, 1000.0f, 1e-2f);
    EXPECT_NEAR(p.normal[2], -1.0f, 1e-4f);  // facing the reference camera
    const cv::Point2d px = project(wall.camera, cv::Point3d(p.point.x, p.point.y, p.point.z));
    EXPECT_NEAR(px.x, p.reference_px.x, 1e-2);
    EXPECT_NEAR(px.y, p.reference_px.y, 1e-2);
  }
  // No depth, no patch; a depth step across a patch, no patch there either.
  EXPECT_TRUE(appearance_patches(wall.reference, cv::Mat::zeros(wall.camera.image_size, CV_32F), wall.camera).empty());
  cv::Mat stepped = wall.depth.clone();
  stepped(cv::Rect(0, 0, 320, 480)).setTo(600);
  for (const AppearancePatch& p : appearance_patches(wall.reference, stepped, wall.camera)) {
    EXPECT_GT(std::abs(p.reference_px.x - 320.0f), 2.0f * kAppearancePatchRadius) << p.reference_px;
  }
}

TEST(AppearanceCheck, TheTruePoseAgreesWhereAPoseAFewDegreesOffDoesNot) {
  const Wall wall;
  const AppearanceModel model(appearance_patches(wall.reference, wall.depth, wall.camera), wall.reference, wall.camera);
  ASSERT_FALSE(model.empty());
  // The frame: the wall seen from a camera turned by 2 deg (a pure rotation: K R K^-1).
  const cv::Matx33d R = rotation_from_rodrigues({0.0, 2.0 * CV_PI / 180.0, 0.0});
  const cv::Matx33d H = wall.camera.K() * R * wall.camera.K().inv();
  cv::Mat frame;
  cv::warpPerspective(wall.reference, frame, cv::Mat(H), wall.camera.image_size, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  const cv::Mat half = AppearanceModel::half_resolution(frame);
  const AppearanceScore truth = model.score(half, RigidTransform{R, {0, 0, 0}}, 0.6, 75.0);
  const AppearanceScore still = model.score(half, RigidTransform::identity(), 0.6, 75.0);
  EXPECT_GT(truth.visible, 200);
  EXPECT_GT(truth.fraction(), 0.95);
  EXPECT_LT(still.fraction(), 0.3);  // 21 px off
  // A pose that puts the wall behind the camera or outside the frame sees no patch.
  EXPECT_EQ(model.score(half, RigidTransform{cv::Matx33d::eye(), {0, 0, -2000}}, 0.6, 75.0).visible, 0);
  EXPECT_EQ(model.score(half, RigidTransform{cv::Matx33d::eye(), {5000, 0, 0}}, 0.6, 75.0).visible, 0);
  // Seen edge-on (from a camera 18 mm in front of the wall's plane), no patch counts.
  const cv::Matx33d edge_on = rotation_from_rodrigues({0.0, 89.0 * CV_PI / 180.0, 0.0});
  const RigidTransform grazing{edge_on, -(edge_on * cv::Vec3d(0, 0, 1000)) + cv::Vec3d(0, 0, 1000)};
  EXPECT_EQ(model.score(half, grazing, 0.6, 75.0).visible, 0);
}

// Step 3c' slides each patch around where a pose puts it: from a pose a fraction of a degree off,
// the patches are found where the frame shows them, to a fraction of a pixel; from one degrees
// off (beyond the search radius), they are not found there. (The peak of a quadratic fitted to
// whole-sample correlations is biased towards the samples: 0.28 px median here.)
TEST(AppearanceCheck, LocatedPatchesAreWhereTheFrameShowsThem) {
  const Wall wall;
  const AppearanceModel model(appearance_patches(wall.reference, wall.depth, wall.camera), wall.reference, wall.camera);
  const cv::Matx33d R = rotation_from_rodrigues({0.0, 2.0 * CV_PI / 180.0, 0.0});
  const cv::Matx33d H = wall.camera.K() * R * wall.camera.K().inv();
  cv::Mat frame;
  cv::warpPerspective(wall.reference, frame, cv::Mat(H), wall.camera.image_size, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  const cv::Mat half = AppearanceModel::half_resolution(frame);
  const RigidTransform truth{R, {0, 0, 0}};
  const auto error_px = [&](const AppearanceMatch& m) {
    const cv::Vec3d q = truth.apply(cv::Vec3d(m.point.x, m.point.y, m.point.z));
    return cv::norm(project(wall.camera, cv::Point3d(q[0], q[1], q[2])) - cv::Point2d(m.pixel));
  };
  // 0.25 deg of yaw and 0.2 of pitch: the patches land 2-3 px (1-1.5 samples) from where they are.
  const RigidTransform near_pose{rotation_from_rodrigues({0.2 * CV_PI / 180.0, 2.25 * CV_PI / 180.0, 0.0}), {0, 0, 0}};
  const AppearanceLocation near = model.locate(half, near_pose);
  EXPECT_GT(near.visible, 200);
  ASSERT_GT(near.matches.size(), near.visible / 4u);
  std::vector<double> errors;
  for (const AppearanceMatch& m : near.matches) errors.push_back(error_px(m));
  std::sort(errors.begin(), errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.4);
  EXPECT_LT(errors[errors.size() * 9 / 10], 1.0);
  // The reference's own pose is 2 deg (21 px) off: nothing is found at the true positions.
  const AppearanceLocation far = model.locate(half, RigidTransform::identity());
  int right = 0;
  for (const AppearanceMatch& m : far.matches) right += error_px(m) < 1.0 ? 1 : 0;
  EXPECT_LT(right, far.visible / 20);
  EXPECT_EQ(model.locate(cv::Mat(), truth).visible, 0);
}

TEST(AppearanceCheck, BadInputIsRefused) {
  const Wall wall;
  cv::Mat small;
  cv::resize(wall.reference, small, {320, 240});
  EXPECT_THROW(appearance_patches(small, wall.depth, wall.camera), InvalidArgument);
  EXPECT_THROW(appearance_patches(wall.reference, cv::Mat(wall.camera.image_size, CV_64F, cv::Scalar(1000)), wall.camera),
               InvalidArgument);
  AppearancePatchOptions o;
  o.stride = 0;
  EXPECT_THROW(o.check(), InvalidArgument);
  o = {};
  o.min_contrast = 0;
  EXPECT_THROW(o.check(), InvalidArgument);
  o = {};
  o.max_patches = -1;
  EXPECT_THROW(o.check(), InvalidArgument);
  EXPECT_THROW(AppearanceModel({AppearancePatch{}}, small, wall.camera), InvalidArgument);
  AppearanceLocateOptions l;
  l.search_radius = 0;
  EXPECT_THROW(l.check(), InvalidArgument);
  l = {};
  l.min_correlation = 1.0;
  EXPECT_THROW(l.check(), InvalidArgument);
  l = {};
  l.min_curvature = 0;
  EXPECT_THROW(l.check(), InvalidArgument);
  const AppearanceModel model(appearance_patches(wall.reference, wall.depth, wall.camera), wall.reference, wall.camera);
  l = {};
  l.max_view_angle_deg = 90;
  EXPECT_THROW(model.locate(AppearanceModel::half_resolution(wall.reference), RigidTransform::identity(), l),
               InvalidArgument);
  EXPECT_TRUE(AppearanceModel({}, wall.reference, wall.camera).empty());
}

}  // namespace
}  // namespace gridlight

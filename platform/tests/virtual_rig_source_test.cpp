#include <gtest/gtest.h>

#include "gridlight/core/error.hpp"
#include "gridlight/platform/virtual_rig_source.hpp"
#include "gridlight/sim/trajectory.hpp"
#include "platform_test_support.hpp"

namespace gridlight::testing {
namespace {

using std::chrono::milliseconds;

std::vector<sim::TimedPose> short_orbit(int frames) {
  sim::OrbitOptions options;
  options.frames = frames;
  options.fps = 30.0;
  return sim::orbit_trajectory(cv::Vec3d(0, 0, 1150), options);
}

TEST(VirtualRigSource, RendersTheTrajectoryWithGroundTruthPoses) {
  const auto rig = small_virtual_rig();
  const auto trajectory = short_orbit(4);
  VirtualRigSource source(rig, trajectory);
  source.open();
  EXPECT_EQ(source.info().image_size, cv::Size(160, 120));
  EXPECT_EQ(source.info().frame_count, 4);
  EXPECT_NEAR(source.info().fps, 30.0, 1e-9);
  source.start();
  for (int n = 0; n < 4; ++n) {
    Frame frame;
    ASSERT_EQ(source.next(frame, milliseconds(-1)), FrameStatus::kFrame);
    EXPECT_EQ(frame.sequence, std::uint64_t(n));
    EXPECT_DOUBLE_EQ(frame.timestamp, trajectory[n].timestamp);
    ASSERT_TRUE(frame.cam_from_world);
    EXPECT_EQ(frame.cam_from_world->t, trajectory[n].cam_from_world.t);
    // The source renders what the rig renders for that pose and index.
    const cv::Mat expected = rig->render(cv::Mat(), trajectory[n].cam_from_world, std::uint64_t(n)).image;
    EXPECT_TRUE(identical(frame.image, expected)) << n;
  }
  Frame frame;
  EXPECT_EQ(source.next(frame, milliseconds(0)), FrameStatus::kEndOfStream);
}

TEST(VirtualRigSource, ProjectorImageLightsTheScene) {
  const auto rig = small_virtual_rig();
  VirtualRigSource source(rig, short_orbit(2));
  source.open();
  source.start();
  Frame dark, lit;
  ASSERT_EQ(source.next(dark, milliseconds(-1)), FrameStatus::kFrame);
  source.set_projector_image(cv::Mat(80, 128, CV_8UC3, cv::Scalar::all(255)));
  ASSERT_EQ(source.next(lit, milliseconds(-1)), FrameStatus::kFrame);
  EXPECT_GT(cv::mean(lit.image)[1], cv::mean(dark.image)[1] + 10.0);
}

TEST(VirtualRigSource, BadTrajectoriesAreRefused) {
  const auto rig = small_virtual_rig();
  EXPECT_THROW(VirtualRigSource(rig, {}), InvalidArgument);
  EXPECT_THROW(VirtualRigSource(nullptr, short_orbit(2)), InvalidArgument);
  auto backwards = short_orbit(3);
  backwards[2].timestamp = -1.0;
  EXPECT_THROW(VirtualRigSource(rig, backwards), InvalidArgument);
}

}  // namespace
}  // namespace gridlight::testing

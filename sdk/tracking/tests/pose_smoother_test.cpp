// PoseSmoother: jitter is averaged, motion is followed with at most one frame of lag, a lost frame
// forgets the history.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "gridlight/core/error.hpp"
#include "gridlight/tracking/pose_smoother.hpp"

namespace gridlight {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kDistance = 1000.0;  // camera to scene, mm

// Camera at `centre` (world) looking along +z, turned by `yaw` about the world's y axis.
RigidTransform camera_at(const cv::Vec3d& centre, double yaw) {
  return RigidTransform{rotation_from_rodrigues({0, yaw, 0}), centre}.inverse();
}

double rotation_error_deg(const RigidTransform& a, const RigidTransform& b) {
  return rotation_angle_between(a.R, b.R) / kDeg;
}
double centre_error(const RigidTransform& a, const RigidTransform& b) {
  return cv::norm(a.target_origin_in_source() - b.target_origin_in_source());
}

// A measurement of `truth` with Gaussian noise of the given sigmas (deg, mm).
RigidTransform noisy(const RigidTransform& truth, double rot_deg, double pos_mm, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  cv::Vec3d dr, dc;
  for (int k = 0; k < 3; ++k) dr[k] = n(rng) * rot_deg * kDeg;
  for (int k = 0; k < 3; ++k) dc[k] = n(rng) * pos_mm;
  const RigidTransform world_from_cam = truth.inverse();
  return RigidTransform{rotation_from_rodrigues(dr) * world_from_cam.R, world_from_cam.t + dc}.inverse();
}

PoseSmoothingOptions enabled() {
  PoseSmoothingOptions o;
  o.enabled = true;
  return o;
}

TEST(PoseSmoother, AveragesJitterOfAStillCamera) {
  const RigidTransform truth = camera_at({10, -20, 0}, 0.1);
  PoseSmoother smoother(enabled());
  const PoseSigma sigma{0.05, 0.05};  // 0.05 deg, 0.5 mm at 1 m
  std::mt19937 rng(7);
  double raw_rot = 0, raw_pos = 0, out_rot = 0, out_pos = 0;
  const int n = 400;
  for (int i = 0; i < n; ++i) {
    const RigidTransform m = noisy(truth, 0.05 / std::sqrt(3.0), 0.5 / std::sqrt(3.0), rng);
    const RigidTransform s = smoother.update(m, sigma, kDistance);
    if (i < 20) continue;  // settling
    raw_rot += std::pow(rotation_error_deg(m, truth), 2);
    raw_pos += std::pow(centre_error(m, truth), 2);
    out_rot += std::pow(rotation_error_deg(s, truth), 2);
    out_pos += std::pow(centre_error(s, truth), 2);
  }
  std::printf("smoothed / raw RMS error: rotation %.3f, centre %.3f\n", std::sqrt(out_rot / raw_rot),
              std::sqrt(out_pos / raw_pos));
  // Measured with the defaults: 0.79x (rotation) and 0.75x (centre) of the raw RMS error. The
  // velocity gain (0.7) is chosen for moving cameras, where it keeps the acceleration lag small;
  // a still camera would be smoothed more by a slower one (0.25: 0.69x / 0.65x).
  EXPECT_LT(std::sqrt(out_rot / raw_rot), 0.85);
  EXPECT_LT(std::sqrt(out_pos / raw_pos), 0.82);
}

TEST(PoseSmoother, FollowsSteadyMotionWithoutLag) {
  PoseSmoother smoother(enabled());
  const PoseSigma sigma{0.05, 0.05};
  RigidTransform previous;
  for (int i = 0; i < 120; ++i) {
    // 0.5 deg and 4 mm per frame: ten sigmas of motion per frame.
    const RigidTransform m = camera_at({4.0 * i, 0, 0}, 0.5 * kDeg * i);
    const RigidTransform s = smoother.update(m, sigma, kDistance);
    if (i > 0) {
      // Never further from this frame's measurement than the previous measurement is.
      EXPECT_LE(rotation_error_deg(s, m), rotation_error_deg(previous, m) + 1e-9) << i;
      EXPECT_LE(centre_error(s, m), centre_error(previous, m) + 1e-9) << i;
    }
    // Once the velocity has settled there is no lag at all.
    if (i >= 60) {
      EXPECT_LT(rotation_error_deg(s, m), 1e-3) << i;
      EXPECT_LT(centre_error(s, m), 1e-2) << i;
    }
    previous = m;
  }
}

TEST(PoseSmoother, TakesAJumpAtOnceAndStaysWithinOneFrameOfSlowMotion) {
  PoseSmoother smoother(enabled());
  const PoseSigma sigma{0.05, 0.05};
  std::mt19937 rng(3);
  RigidTransform previous = camera_at({0, 0, 0}, 0);
  for (int i = 0; i < 40; ++i) {
    // Still for 20 frames, then a 5 deg / 50 mm jump (a hundred sigmas), then still again.
    const RigidTransform truth = i < 20 ? camera_at({0, 0, 0}, 0) : camera_at({50, 0, 0}, 5 * kDeg);
    const RigidTransform m = noisy(truth, 0.02, 0.2, rng);
    const RigidTransform s = smoother.update(m, sigma, kDistance);
    if (i == 20) {
      EXPECT_LT(rotation_error_deg(s, m), 1e-9);
      EXPECT_LT(centre_error(s, m), 1e-6);
    }
    if (i > 0) {
      EXPECT_LE(rotation_error_deg(s, m), rotation_error_deg(previous, m) + 1e-9) << i;
      EXPECT_LE(centre_error(s, m), centre_error(previous, m) + 1e-9) << i;
    }
    previous = m;
  }
}

TEST(PoseSmoother, PassedThroughPosesCarryTheVelocity) {
  // KLT poses are passed through; a detection after them continues their motion without lag.
  PoseSmoother smoother(enabled());
  const PoseSigma sigma{0.05, 0.05};
  for (int i = 0; i < 30; ++i) {
    const RigidTransform m = camera_at({3.0 * i, 0, 0}, 0.2 * kDeg * i);
    const RigidTransform s = smoother.pass_through(m);
    EXPECT_LT(rotation_error_deg(s, m), 1e-12);
    EXPECT_LT(centre_error(s, m), 1e-12);
  }
  const RigidTransform m = camera_at({3.0 * 30, 0, 0}, 0.2 * kDeg * 30);
  const RigidTransform s = smoother.update(m, sigma, kDistance);
  EXPECT_LT(rotation_error_deg(s, m), 1e-3);
  EXPECT_LT(centre_error(s, m), 1e-2);
}

TEST(PoseSmoother, ResetPassesTheNextPoseThrough) {
  PoseSmoother smoother(enabled());
  const PoseSigma sigma{0.05, 0.05};
  for (int i = 0; i < 10; ++i) smoother.update(camera_at({2.0 * i, 0, 0}, 0), sigma, kDistance);
  smoother.reset();
  const RigidTransform m = camera_at({500, 0, 0}, 0.3);
  const RigidTransform s = smoother.update(m, sigma, kDistance);
  EXPECT_LT(rotation_error_deg(s, m), 1e-9);
  EXPECT_LT(centre_error(s, m), 1e-9);
}

TEST(PoseSmoother, OptionsAndDistanceAreChecked) {
  auto bad = [](auto change) {
    PoseSmoothingOptions o;
    change(o);
    return o;
  };
  EXPECT_NO_THROW(PoseSmoothingOptions{}.check());
  EXPECT_THROW(PoseSmoother(bad([](auto& o) { o.min_gain = 0; })), InvalidArgument);
  EXPECT_THROW(PoseSmoother(bad([](auto& o) { o.min_gain = 1.5; })), InvalidArgument);
  EXPECT_THROW(PoseSmoother(bad([](auto& o) { o.follow_sigmas = 1.0; })), InvalidArgument);
  EXPECT_THROW(PoseSmoother(bad([](auto& o) { o.velocity_gain = 1.0; })), InvalidArgument);
  EXPECT_THROW(PoseSmoother(bad([](auto& o) { o.min_sigma_rotation_deg = NAN; })), InvalidArgument);
  EXPECT_THROW(PoseSmoother(bad([](auto& o) { o.min_sigma_position_percent = -1; })), InvalidArgument);
  PoseSmoother smoother(enabled());
  EXPECT_THROW(smoother.update(RigidTransform{}, PoseSigma{}, 0.0), InvalidArgument);
  EXPECT_THROW(smoother.update(RigidTransform{}, PoseSigma{}, INFINITY), InvalidArgument);
}

}  // namespace
}  // namespace gridlight

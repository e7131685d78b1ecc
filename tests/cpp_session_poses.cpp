// The flow of samples/c_minimal through the C++ API (gridlight::Session, sim::VirtualRig) instead
// of the C ABI: same rig, scene, sensor options, frames and session options, and the same pose
// table. tests/samples_test.cmake requires the three tables (C++, C, Python) to be identical, so
// that the C ABI is shown to add nothing to, and lose nothing of, the C++ session's numbers.
//
//   cpp_session_poses [FRAMES]

#include <opencv2/core.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "gridlight/sim/scene_file.hpp"
#include "gridlight/sim/virtual_rig.hpp"
#include "gridlight/structured_light/pattern.hpp"
#include "gridlight/tracking/session.hpp"

namespace {

using namespace gridlight;

// The names of gridlight_tracking_state_string(), so that the tables compare as text.
const char* c_state_name(TrackingState s) {
  switch (s) {
    case TrackingState::kInitializing: return "initializing";
    case TrackingState::kTracking: return "tracking";
    case TrackingState::kLimited: return "limited";
    case TrackingState::kLost: return "lost";
  }
  return "unknown state";
}

// c_minimal.c's orbit(), operation for operation: the same doubles give the same rendered frames.
RigidTransform orbit(double yaw, double depth) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double cx = -s * depth, cz = depth - c * depth;
  const double R[9] = {c, 0, -s, 0, 1, 0, s, 0, c};
  RigidTransform T;
  for (int i = 0; i < 9; ++i) T.R.val[i] = R[i];
  T.t[0] = -(R[0] * cx + R[2] * cz);
  T.t[1] = 0.0;
  T.t[2] = -(R[6] * cx + R[8] * cz);
  return T;
}

int run(int frames) {
  const RigCalibration rig = sim::default_rig().rig;
  // What gridlight_virtual_rig_create does with GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT.
  const sim::LoadedScene scene = sim::parse_scene(sim::default_scene_text(), "embedded default scene", GRIDLIGHT_DATA_DIR);
  const sim::VirtualRig vr(rig, scene.scene, sim::default_virtual_rig_options());
  const cv::Mat pattern_image = render_pattern(make_pattern(rig.projector.image_size));
  const cv::Mat white(rig.projector.image_size, CV_8UC3, cv::Scalar::all(255));
  const cv::Mat pattern = vr.render(pattern_image, RigidTransform{}, rig.prj_from_cam, 0).image;
  const cv::Mat reference = vr.render(white, RigidTransform{}, rig.prj_from_cam, 1).image;

  // gridlight_session_create with NULL options: dense pattern, SDK defaults.
  Session session(rig, make_pattern(rig.projector.image_size), SessionOptions{});
  const ScanResult scan = session.scan(pattern, reference);
  std::printf("libgridlight C++ API\nscan: %d nodes decoded, %d triangulated, %d map points\n", scan.counts.decoded,
              scan.counts.triangulated, session.map_stats().kept);

  std::printf("frame,state,inliers,rx_deg_yaw_truth,r0,r1,r2,r3,r4,r5,r6,r7,r8,tx,ty,tz\n");
  for (int i = 0; i < frames; ++i) {
    const double yaw = 0.05 * std::sin(6.2831853 * i / (frames > 1 ? frames - 1 : 1));
    const RigidTransform truth = orbit(yaw, 1050.0);
    const cv::Mat frame = vr.render(white, truth, rig.prj_from_cam, static_cast<std::uint64_t>(10 + i)).image;
    const FrameResult r = session.track(frame);
    std::printf("%d,%s,%d,%.3f", i, c_state_name(r.state), r.inliers, yaw * 57.29578);
    // The C ABI reports a zero pose when there is none.
    const RigidTransform pose = r.cam_from_world ? *r.cam_from_world : RigidTransform{cv::Matx33d::zeros(), cv::Vec3d()};
    for (int k = 0; k < 9; ++k) std::printf(",%.17g", pose.R.val[k]);
    for (int k = 0; k < 3; ++k) std::printf(",%.17g", pose.t[k]);
    std::printf("\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 5;
  if (frames < 1 || frames > 10000) {
    std::fprintf(stderr, "usage: cpp_session_poses [FRAMES 1..10000]\n");
    return 2;
  }
  try {
    return run(frames);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cpp_session_poses: %s\n", e.what());
    return 1;
  }
}

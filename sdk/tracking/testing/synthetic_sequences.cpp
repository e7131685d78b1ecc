#include "synthetic_sequences.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "gridlight/core/error.hpp"
#include "gridlight/sim/scene_file.hpp"
#include "gridlight/sim/trajectory.hpp"

namespace gridlight::tracking_testing {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

const char* kOccluderText = R"(%YAML:1.0
---
objects:
  - name: hand
    shape: plane
    size: [ 2000., 2000. ]
    rvec: [ 0., 0., 0. ]
    t: [ 0., 0., 180. ]
    albedo: [ 0.55, 0.6, 0.75 ]
)";

sim::VirtualRigOptions render_options(int supersampling) {
  sim::VirtualRigOptions o;
  o.ambient = 0.25f;
  o.camera.read_noise = 1.0f;
  o.camera.shot_noise = 2.0f;
  o.camera.supersampling = supersampling;
  return o;
}

RigidTransform roll_about_view(const RigidTransform& cam_from_world, double roll) {
  const cv::Matx33d Rz(std::cos(roll), -std::sin(roll), 0, std::sin(roll), std::cos(roll), 0, 0, 0, 1);
  return RigidTransform{Rz, {0, 0, 0}} * cam_from_world;
}

}  // namespace

const char* to_string(MapSource source) {
  switch (source) {
    case MapSource::kScanner: return "scanner";
    case MapSource::kGroundTruthDepth: return "ground-truth depth (diagnostic)";
  }
  return "?";
}

const char* to_string(SequenceKind kind) {
  switch (kind) {
    case SequenceKind::kOrbit: return "orbit";
    case SequenceKind::kPushPull: return "push-pull";
    case SequenceKind::kShake: return "shake";
    case SequenceKind::kOcclusion: return "occlusion";
    case SequenceKind::kNoise: return "noise";
  }
  return "?";
}

SyntheticWorld::SyntheticWorld(const std::string& data_dir, int supersampling, const std::string& scene_path) {
  rig_ = sim::default_rig().rig;
  const sim::LoadedScene scene =
      scene_path.empty() ? sim::parse_scene(sim::textured_head_scene_text(), "tracking head scene", data_dir)
                         : sim::load_scene(scene_path, data_dir);
  // The sequences orbit the head wherever the preset places it.
  const auto head = std::find_if(scene.scene.objects.begin(), scene.scene.objects.end(),
                                 [](const sim::SceneObject& o) { return o.name == "head"; });
  if (head == scene.scene.objects.end()) throw InvalidArgument("tracking head scene: no object named head");
  target_ = head->world_from_object.t;
  const sim::LoadedScene occluder = sim::parse_scene(kOccluderText, "tracking occluder", data_dir);
  scene_ = std::make_unique<sim::VirtualRig>(rig_, scene.scene, render_options(supersampling));
  occluded_ = std::make_unique<sim::VirtualRig>(rig_, occluder.scene, render_options(supersampling));
  // The pattern is shot with the room light off, as a scan would be.
  sim::VirtualRigOptions dark = render_options(supersampling);
  dark.ambient = 0.02f;
  pattern_ = std::make_unique<sim::VirtualRig>(rig_, scene.scene, dark);
  white_ = cv::Mat(rig_.projector.image_size, CV_8UC3, cv::Scalar::all(255));
  reference_ = scene_->render(white_, RigidTransform{}, 1000000);
  pattern_descriptor_ = make_pattern(rig_.projector.image_size);
  pattern_frame_ = render_pattern_frame(render_pattern(pattern_descriptor_));
}

sim::RenderedFrame SyntheticWorld::reference() const { return reference_; }

cv::Mat SyntheticWorld::render_pattern_frame(const cv::Mat& projector_image) const {
  return pattern_->render(projector_image, RigidTransform{}, 2000000).image;
}

ScanResult SyntheticWorld::ground_truth_scan() const {
  ScanResult scan;
  scan.depth = reference_.truth.depth.clone();
  scan.reason.clear();
  return scan;
}

std::unique_ptr<Session> make_scanned_session(const SyntheticWorld& world, SessionOptions options, MapSource source,
                                              ScanResult* scan_out) {
  std::unique_ptr<Session> session;
  if (source == MapSource::kScanner) {
    session = std::make_unique<Session>(world.rig(), world.scan_pattern(), std::move(options));
  } else {
    session = std::make_unique<Session>(world.rig(), std::move(options),
                                        [&world](const cv::Mat&) { return world.ground_truth_scan(); });
  }
  ScanResult scan = session->scan(world.pattern_frame(), world.reference().image);
  if (scan_out) *scan_out = std::move(scan);
  return session;
}

namespace {

// Continuous pose of a sequence at (fractional) frame t of n, so motion blur can look half a frame
// either side.
RigidTransform pose_at(SequenceKind kind, double t, int n, const cv::Vec3d& target) {
  const double s = n > 1 ? t / (n - 1) : 0.0;
  switch (kind) {
    case SequenceKind::kOrbit:
      return sim::orbit_pose(target, 30 * kDeg * std::sin(2 * kPi * s), 20 * kDeg * std::sin(4 * kPi * s), 1.0);
    case SequenceKind::kPushPull: {
      // 0.95 m at scan time; in to 0.6 m, out to 1.4 m, back.
      const double d = s < 0.5 ? 1.0 - (1.0 - 0.6 / 0.95) * std::sin(2 * kPi * s)
                               : 1.0 + (1.4 / 0.95 - 1.0) * std::sin(2 * kPi * (s - 0.5));
      return sim::orbit_pose(target, 10 * kDeg * std::sin(2 * kPi * s), 5 * kDeg * std::sin(2 * kPi * s), d);
    }
    case SequenceKind::kShake: {
      // A hand-held shake: several degrees at a few frames per period on top of a slow drift.
      // Periods are in frames (not fractions of the sequence) so short test sequences shake as hard.
      // Peak image speeds ~40 px/frame: the motion blur below is that long.
      const double yaw = 8 * kDeg * std::sin(2 * kPi * s) + 1.5 * kDeg * std::sin(2 * kPi * t / 7.0);
      const double pitch = 1.2 * kDeg * std::sin(2 * kPi * t / 5.3 + 1.0);
      const double roll = 3 * kDeg * std::sin(2 * kPi * t / 9.1);
      return roll_about_view(sim::orbit_pose(target, yaw, pitch, 1.0), roll);
    }
    case SequenceKind::kOcclusion:
      return sim::orbit_pose(target, 15 * kDeg * std::sin(2 * kPi * s), 10 * kDeg * std::sin(2 * kPi * s), 1.0);
    case SequenceKind::kNoise:
      break;
  }
  return {};
}

}  // namespace

SyntheticWorld::Plan SyntheticWorld::plan(SequenceKind kind, int n) const {
  if (n < 2) throw InvalidArgument("synthetic sequence: need at least 2 frames");
  Plan p;
  const int occlusion = std::min(40, n / 3);
  const int occlusion_start = n / 3;
  for (int i = 0; i < n; ++i) {
    if (kind == SequenceKind::kNoise) {
      p.poses.emplace_back();
      p.occluded.push_back(false);
      p.blur_px.push_back(0);
      p.blur_dir.emplace_back(1, 0);
      continue;
    }
    p.poses.push_back(pose_at(kind, i, n, target_));
    p.occluded.push_back(kind == SequenceKind::kOcclusion && i >= occlusion_start && i < occlusion_start + occlusion);
    double blur = 0;
    cv::Vec2d dir(1, 0);
    if (kind == SequenceKind::kShake) {
      // Exposure over the whole frame time: the mean image motion of points spread over the view
      // (at the head's depth) during it. The blur is then one kernel for the whole frame.
      const RigidTransform before = pose_at(kind, i - 0.5, n, target_), after = pose_at(kind, i + 0.5, n, target_);
      const RigidTransform world_from_cam = pose_at(kind, i, n, target_).inverse();
      cv::Point2d d(0, 0);
      int count = 0;
      for (int gy = 1; gy <= 3; ++gy) {
        for (int gx = 1; gx <= 3; ++gx) {
          const cv::Point2d px(rig_.camera.image_size.width * gx / 4.0, rig_.camera.image_size.height * gy / 4.0);
          const cv::Point3d w = world_from_cam.apply(unproject(rig_.camera, px, target_[2]));
          d += project(rig_.camera, after.apply(w)) - project(rig_.camera, before.apply(w));
          ++count;
        }
      }
      d *= 1.0 / count;
      blur = std::hypot(d.x, d.y);
      if (blur > 1e-9) dir = cv::Vec2d(d.x / blur, d.y / blur);
    }
    p.blur_px.push_back(blur);
    p.blur_dir.push_back(dir);
  }
  return p;
}

SyntheticFrame SyntheticWorld::render(const Plan& plan, SequenceKind kind, int i) const {
  SyntheticFrame f;
  const std::uint64_t seed = static_cast<std::uint64_t>(kind) * 100000 + static_cast<std::uint64_t>(i);
  const cv::Size size = rig_.camera.image_size;
  if (kind == SequenceKind::kNoise) {
    cv::RNG rng(seed);
    cv::Mat grey(size, CV_8UC1);
    const int variant = i % 4;
    if (variant == 0) {
      rng.fill(grey, cv::RNG::UNIFORM, 0, 256);
    } else {
      // Smoothed noise has blobs at the detector's scales: the harder case for false matches.
      cv::Mat noise(size, CV_32F);
      rng.fill(noise, cv::RNG::NORMAL, 0, 1);
      const double sigma = variant == 1 ? 1.5 : variant == 2 ? 3.0 : 6.0;
      cv::GaussianBlur(noise, noise, cv::Size(), sigma);
      cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
      noise.convertTo(grey, CV_8U);
    }
    cv::cvtColor(grey, f.image, cv::COLOR_GRAY2BGR);
    return f;
  }
  const RigidTransform& pose = *plan.poses[i];
  if (plan.occluded[i]) {
    f.image = occluded_->render(white_, RigidTransform{}, seed).image;
    f.occluded = true;
  } else {
    f.image = scene_->render(white_, pose, seed).image;
  }
  f.truth = pose;
  f.distance = cv::norm(pose.inverse().t - target_);
  if (plan.blur_px[i] > 1.0) {
    // Linear motion blur along the image motion (the head's; rotation dominates a shake).
    const int len = static_cast<int>(std::ceil(plan.blur_px[i])) | 1;
    cv::Mat kernel = cv::Mat::zeros(len, len, CV_32F);
    const cv::Point2d c(len / 2, len / 2);
    const cv::Vec2d d = plan.blur_dir[i];
    for (int k = 0; k < 4 * len; ++k) {
      const double u = (k / (4.0 * len - 1) - 0.5) * plan.blur_px[i];
      kernel.at<float>(cvRound(c.y + u * d[1]), cvRound(c.x + u * d[0])) += 1.0f;
    }
    kernel /= cv::sum(kernel)[0];
    cv::filter2D(f.image, f.image, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
  }
  return f;
}

}  // namespace gridlight::tracking_testing

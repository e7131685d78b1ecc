#pragma once
// Synthetic tracking sequences from the virtual rig, with ground truth, shared by the tests (short
// sequences) and the evaluation program (300 frames each).
//
// Scene: the Lee Perry-Smith textured head scan about 0.95 m in front of the thesis camera, on a
// textured plane (Oxford graf) at 1.15 m; lit by the projector showing white (a tripod projector:
// its light and shadows stay put while the camera moves). World = camera frame at scan time.
//
// The map is anchored, by default, on what the product does: the structured-light Scanner's scan of
// the virtual rig's pattern frame (the SDK's colour grid, shot with the room light nearly off) via
// Session::scan. The renderer's ground-truth depth (ground_truth_scan, MapSource::kGroundTruthDepth)
// is kept only as a diagnostic: it separates tracking losses from scan losses.

#include <opencv2/core.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gridlight/geometry/rig.hpp"
#include "gridlight/sim/virtual_rig.hpp"
#include "gridlight/structured_light/pattern.hpp"
#include "gridlight/structured_light/scan_result.hpp"
#include "gridlight/tracking/session.hpp"

namespace gridlight::tracking_testing {

enum class SequenceKind { kOrbit, kPushPull, kShake, kOcclusion, kNoise };
const char* to_string(SequenceKind kind);

// What a synthetic session's map is anchored on.
enum class MapSource {
  kScanner,           // the product path: Scanner on the rendered pattern frame (Session::scan)
  kGroundTruthDepth,  // diagnostic only: the renderer's depth at the scan pose
};
const char* to_string(MapSource source);

struct SyntheticFrame {
  cv::Mat image;                        // CV_8UC3, camera-sized
  std::optional<RigidTransform> truth;  // cam_from_world; empty for noise frames
  bool occluded = false;                // the whole view is covered (no pose expected)
  double distance = 0.0;                // camera centre to the head, rig units
};

class SyntheticWorld {
 public:
  // supersampling: samples per pixel along each axis (2 for the evaluation, 1 for quick tests).
  // scene_path: a scene file (sim::load_scene) with an object named "head" (the orbit target);
  // empty for the preset (sim::textured_head_scene_text()).
  explicit SyntheticWorld(const std::string& data_dir, int supersampling = 2, const std::string& scene_path = {});

  const RigCalibration& rig() const { return rig_; }
  const cv::Vec3d& target() const { return target_; }
  // The frame at the scan pose under white light (the reference frame).
  sim::RenderedFrame reference() const;
  // The scan-pose frame with the projector showing `projector_image` (e.g. the colour grid).
  cv::Mat render_pattern_frame(const cv::Mat& projector_image) const;
  // The pattern the virtual projector shows for a scan (the SDK's colour grid for its size) and
  // the scan-pose frame of it (rendered once).
  const PatternDescriptor& scan_pattern() const { return pattern_descriptor_; }
  const cv::Mat& pattern_frame() const { return pattern_frame_; }
  // The ground-truth depth of the reference pose packaged as a ScanResult (depth only).
  ScanResult ground_truth_scan() const;

  // Ground-truth camera poses of a sequence (empty optionals for noise frames) and which are occluded.
  struct Plan {
    std::vector<std::optional<RigidTransform>> poses;
    std::vector<bool> occluded;
    std::vector<double> blur_px;  // motion-blur length per frame (shake)
    std::vector<cv::Vec2d> blur_dir;
  };
  Plan plan(SequenceKind kind, int frames) const;
  // Renders frame i of a plan (deterministic: noise seeded by i and the kind).
  SyntheticFrame render(const Plan& plan, SequenceKind kind, int i) const;

 private:
  RigCalibration rig_;
  cv::Vec3d target_;
  std::unique_ptr<sim::VirtualRig> scene_;
  std::unique_ptr<sim::VirtualRig> occluded_;
  std::unique_ptr<sim::VirtualRig> pattern_;
  cv::Mat white_;
  sim::RenderedFrame reference_;  // rendered once: scans and references reuse it
  PatternDescriptor pattern_descriptor_;
  cv::Mat pattern_frame_;
};

// A session whose map is built from `source` (for kScanner: Session::scan of the pattern frame and
// the reference frame, the Scanner made for scan_pattern()). Throws what Session::scan throws (e.g.
// InvalidArgument when the scan anchors too few keypoints). `scan_out`, when given, receives the scan.
std::unique_ptr<Session> make_scanned_session(const SyntheticWorld& world, SessionOptions options, MapSource source,
                                              ScanResult* scan_out = nullptr);

}  // namespace gridlight::tracking_testing

#pragma once
// Synthetic tracking sequences from the virtual rig, with ground truth, shared by the tests (short
// sequences) and the evaluation program (300 frames each).
//
// Scene: the Lee Perry-Smith textured head scan about 0.95 m in front of the thesis camera, on a
// textured plane (Oxford graf) at 1.15 m; lit by the projector showing white (a tripod projector:
// its light and shadows stay put while the camera moves). World = camera frame at scan time.
//
// The "scan" here is the virtual rig's ground-truth depth at the scan pose (ground_truth_scan): it
// stands in for the structured-light scanner, which is measured on its own in sdk/structured_light.

#include <opencv2/core.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gridlight/geometry/rig.hpp"
#include "gridlight/sim/virtual_rig.hpp"
#include "gridlight/structured_light/scan_result.hpp"

namespace gridlight::tracking_testing {

enum class SequenceKind { kOrbit, kPushPull, kShake, kOcclusion, kNoise };
const char* to_string(SequenceKind kind);

struct SyntheticFrame {
  cv::Mat image;                        // CV_8UC3, camera-sized
  std::optional<RigidTransform> truth;  // cam_from_world; empty for noise frames
  bool occluded = false;                // the whole view is covered (no pose expected)
  double distance = 0.0;                // camera centre to the head, rig units
};

class SyntheticWorld {
 public:
  // supersampling: samples per pixel along each axis (2 for the evaluation, 1 for quick tests).
  explicit SyntheticWorld(const std::string& data_dir, int supersampling = 2);

  const RigCalibration& rig() const { return rig_; }
  const cv::Vec3d& target() const { return target_; }
  // The frame at the scan pose under white light (the reference frame).
  sim::RenderedFrame reference() const;
  // The scan-pose frame with the projector showing `projector_image` (e.g. the colour grid).
  cv::Mat render_pattern_frame(const cv::Mat& projector_image) const;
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
};

}  // namespace gridlight::tracking_testing

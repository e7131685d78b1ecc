#pragma once
// Runs a synthetic sequence through a Session and scores it against the ground truth with the
// issue's measures: rotation error (deg), camera-position error as a percentage of the
// camera-to-head distance, frames posed outside the occlusion, frames to re-acquire after it,
// and false poses (> 5 deg or > 5 %).

#include <string>
#include <vector>

#include "gridlight/tracking/session.hpp"
#include "synthetic_sequences.hpp"

namespace gridlight::tracking_testing {

struct FrameLog {
  int index = 0;
  FrameResult result;
  bool occluded = false;
  bool has_truth = false;
  double rotation_deg = 0.0;      // when posed and there is a truth
  double position_percent = 0.0;  // ditto
};

struct SequenceReport {
  SequenceKind kind = SequenceKind::kOrbit;
  int frames = 0;
  int expected = 0;       // frames with a truth and not occluded
  int posed = 0;          // of those, frames with a pose
  int posed_occluded = 0; // poses during the occlusion (none expected)
  int reacquire_frames = -1;  // frames after the occlusion ends until the first pose (-1: no occlusion)
  int false_poses = 0;    // > 5 deg or > 5 %
  int noise_poses = 0;    // poses on noise frames
  double median_rotation_deg = 0, max_rotation_deg = 0;
  double median_position_percent = 0, max_position_percent = 0;
  double median_total_ms = 0;
  int klt_frames = 0;
  std::vector<FrameLog> log;

  double tracked_fraction() const { return expected ? static_cast<double>(posed) / expected : 0.0; }
  // One line for a table.
  std::string summary() const;
};

// Tracks every frame of the plan (the session must already hold a map; it is reset first).
SequenceReport run_sequence(const SyntheticWorld& world, Session& session, SequenceKind kind, int frames);
// The same for several sessions on the same frames (each frame rendered once).
std::vector<SequenceReport> run_sequence(const SyntheticWorld& world, const std::vector<Session*>& sessions,
                                         SequenceKind kind, int frames);

}  // namespace gridlight::tracking_testing

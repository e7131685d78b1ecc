#pragma once
// Tracker: per-frame camera pose against a SurfaceMap, with loss, recovery and (optionally)
// frame-to-frame KLT between full detections.
//
// Per frame:
//  - frame check (too dark / too blurred -> no detection, no pose);
//  - if KLT is on and the previous frame was posed: the previous frame's inliers are followed into
//    this frame by pyramidal Lucas-Kanade (forward-backward checked), each still tied to its map
//    point; LM fits the pose to all of them, starting from the previous pose, then refines it on
//    those within `threshold_px`. The result is kept when it passes the same checks as a
//    detection, keeps at least `min_inlier_fraction` of the inliers of the last detection and is
//    predicted within `max_position_sigma_percent`; otherwise, and at least every
//    `detection_interval` frames, a full detection runs. When that scheduled detection fails,
//    KLT may still pose the frame, up to `max_frames_without_detection` frames after the last
//    successful detection;
//  - full detection: detector + PoseEstimator (match, RANSAC, LM, checks). From LOST or
//    INITIALIZING this runs on every frame (relocalisation).
// A frame never inherits a pose it did not earn: when the checks fail the result has no pose.
//
// Thread safety: one Tracker per thread (it owns the detector's buffers and the temporal state).

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include <optional>
#include <string>
#include <vector>

#include "gridlight/core/stage_timer.hpp"
#include "gridlight/geometry/rigid_transform.hpp"
#include "gridlight/tracking/frame_check.hpp"
#include "gridlight/tracking/pose_estimator.hpp"
#include "gridlight/tracking/surface_map.hpp"
#include "gridlight/tracking/tracking_state.hpp"

namespace gridlight {

struct KltOptions {
  bool enabled = false;
  int detection_interval = 8;     // a full detection at least every this many frames
  // When that detection fails, KLT may still pose the frame, up to this many frames after the
  // last successful detection (then the track is given up).
  int max_frames_without_detection = 24;
  double min_inlier_fraction = 0.6;  // of the last detection's inliers, else detect again
  int window_px = 15;
  int pyramid_levels = 2;
  // At most this many inliers are followed (evenly subsampled): the pose needs tens, not hundreds.
  int max_points = 120;
  // Inlier threshold and RMS limit of the KLT pose. Looser than a detection's: KLT starts from a
  // verified pose and refines locally, so the aliased wrong-match poses the detection limits are
  // there for cannot arise; the flow's own ~0.5 px error would otherwise force needless detections.
  double threshold_px = 3.0;
  double max_rms_px = 1.5;
  double max_forward_backward_px = 0.7;
  // Predicted position uncertainty (PoseSigma, % of the distance) a KLT pose may have; above it the
  // frame is detected. Tighter than a detection's PoseEstimatorOptions::max_position_sigma_percent
  // (2 %): the errors of a run of KLT frames add up, each refined from the
  // last (shake frames 209-214: 1.0-1.4 % sigma, drifting to 4.7 % off in six frames; orbit frames
  // 174-180, 27-30 points, to 5.5 %; right KLT poses have ~0.1 %).
  double max_position_sigma_percent = 0.75;
  // Throws InvalidArgument naming the field.
  void check() const;
};

struct TrackerOptions {
  FrameCheckOptions frame_check;
  PoseEstimatorOptions pose;
  KltOptions klt;
  // Treat every frame on its own (still images): no KLT, no temporal state beyond the state name.
  bool independent = false;
  // Throws InvalidArgument naming the field.
  void check() const;
};

enum class PoseSource { kNone, kDetection, kKlt };
const char* to_string(PoseSource source);

// What track() returns for one frame. A value type.
struct FrameResult {
  std::int64_t frame_index = 0;          // counts track() calls since the map was set or reset()
  TrackingState state = TrackingState::kInitializing;
  TrackingReason reason = TrackingReason::kNone;
  // cam_from_world: world = camera frame at scan time, OpenCV axes, rig units. Empty when no pose.
  std::optional<RigidTransform> cam_from_world;
  PoseSource source = PoseSource::kNone;
  int keypoints = 0;   // detected in this frame (0 for a KLT frame)
  int matches = 0;     // ratio-test matches (KLT: points followed)
  int inliers = 0;
  double rms_px = 0.0;
  PoseSigma sigma;     // predicted uncertainty of the pose (PoseEstimatorOptions)
  // Negative evidence of a detection (PoseEstimate): map points in view, those with a frame
  // keypoint at their projection, and the most any symmetric rival explains (-1: not searched).
  int evidence_in_view = 0;
  int evidence_explained = 0;
  int rival_explained = -1;
  // Guided matching (PoseEstimate): matches of its last round after a pose (step 3b), and from a
  // weak seed (step 2c: tried, the seed's inliers, its guided matches, whether the pose stands on it).
  int guided_matches = 0;
  bool weak_seed_tried = false, weak_seed_kept = false;
  int weak_seed_inliers = 0, weak_guided_matches = 0;
  StageTimings timings;  // "check", "detect", "match", "pnp", "support", "weak", "guided", "planar", "rivals", "klt" (those that ran), "total"

  bool has_pose() const { return cam_from_world.has_value(); }
};

class Tracker {
 public:
  // `detector` must produce descriptors comparable with the map's (same detector and settings
  // apart from the keypoint cap). Throws InvalidArgument for a bad map, detector or options.
  Tracker(SurfaceMap map, cv::Ptr<cv::Feature2D> detector, TrackerOptions options = {});
  // The estimator points into the map it owns: not copyable, not movable.
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  // Frame: camera-sized CV_8UC1, CV_8UC3 (BGR) or CV_8UC4 (BGRA). Anything else: InvalidArgument.
  FrameResult track(const cv::Mat& frame);
  // Forgets the temporal state (state back to INITIALIZING, frame counter to 0); keeps the map.
  void reset();

  const SurfaceMap& map() const { return map_; }
  const TrackerOptions& options() const { return options_; }
  TrackingState state() const { return state_; }

 private:
  std::optional<FrameResult> track_klt(const cv::Mat& grey);
  FrameResult track_detection(const cv::Mat& grey);
  void finish(FrameResult& result, const cv::Mat& grey, const std::vector<cv::Point2f>& pixels,
              const std::vector<cv::Point3f>& points);

  SurfaceMap map_;
  cv::Ptr<cv::Feature2D> detector_;
  TrackerOptions options_;
  PoseEstimator estimator_;

  TrackingState state_ = TrackingState::kInitializing;
  std::int64_t frame_index_ = 0;
  // KLT state: the last posed frame, its inliers and pose.
  std::vector<cv::Mat> previous_pyramid_;
  std::vector<cv::Point2f> previous_pixels_;
  std::vector<cv::Point3f> previous_points_;
  std::optional<RigidTransform> previous_pose_;
  int detection_inliers_ = 0;
  int frames_since_detection_ = 0;
};

// Grey CV_8UC1 view/copy of a tracker frame; throws InvalidArgument naming `what` when the frame is
// empty, not 8-bit 1/3/4 channels or not `size`.
cv::Mat grey_frame(const cv::Mat& frame, const cv::Size& size, const char* what);

}  // namespace gridlight

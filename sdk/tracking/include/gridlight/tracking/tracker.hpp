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
//    INITIALIZING this runs on every frame (relocalisation);
//  - optionally (MapGrowthOptions) a detection posed on enough of the scan's own points becomes a
//    keyframe, and its unmatched keypoints that meet an earlier keyframe's are triangulated into
//    the working map, so the track goes on where the scan did not reach.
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

// Map growth: the scan anchors only what the projector lit, and a camera that moves away from it
// (an orbit that puts the head in front of the lit backdrop) soon sees too few map points. A
// detection posed on `min_inliers` of the scan's own points, with a small predicted sigma, that
// has moved far enough from the last keyframe becomes one: its keypoints that matched no map
// point are matched (2-NN ratio test) with those of the last `keyframes` keyframes, oldest first,
// and the pairs whose two rays meet (reprojection within `max_reprojection_px` in both frames, in
// front of both, at `min_parallax_deg` at least) are triangulated from the two poses and added to
// the tracker's working map. Only poses on the scan's points make keyframes, so errors do not
// compound from grown point to grown point. The scan's map (`Tracker::map()`, what is saved) is
// not changed, and reset() drops the grown points: they are only as good as the poses they came
// from. Off by default, like KLT (video only; ignored when `independent`).
struct MapGrowthOptions {
  bool enabled = false;
  int min_inliers = 40;               // a keyframe's detection must have this many scan-map inliers ...
  double max_position_sigma_percent = 0.5;  // ... and a predicted position sigma this small
  double min_baseline_percent = 4.0;  // camera centre moved this far from the last keyframe (% of depth)
  double ratio = 0.7;                 // Lowe ratio of the keyframe-to-keyframe matches
  double max_reprojection_px = 1.0;
  double min_parallax_deg = 2.0;
  int max_points = 3000;              // grown points at most (the map's matching cost grows with them)
  // A detection whose inliers are mostly grown points is refused above this predicted position
  // sigma (%), as a KLT pose is: the sigma models pixel noise only, not the grown points'
  // triangulation error.
  double max_grown_position_sigma_percent = 0.75;
  int keyframes = 4;                  // kept to triangulate against (the oldest gives the widest baseline)
  // Throws InvalidArgument naming the field.
  void check() const;
};

struct TrackerOptions {
  FrameCheckOptions frame_check;
  PoseEstimatorOptions pose;
  KltOptions klt;
  MapGrowthOptions growth;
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
  // The appearance check of a detection (PoseEstimate, step 3e): the pose's, its best-looking
  // rival's and its planar twin's.
  AppearanceScore appearance, rival_appearance, twin_appearance;
  // Alignment by appearance (PoseEstimate, step 3c'): the pose is the aligned one, on this many
  // located patches of those visible.
  bool appearance_aligned = false;
  int aligned_patches = 0, alignment_visible = 0;
  // Refinement on the patches (PoseEstimate, step 3c'', faint texture): the pose is the one placed
  // on this many located patches of those visible.
  bool patch_refined = false;
  int refined_patches = 0, refinement_visible = 0;
  // Guided matching (PoseEstimate): matches of its last round after a pose (step 3b), and from a
  // weak seed (step 2c: tried, the seed's inliers, its guided matches, whether the pose stands on it).
  int guided_matches = 0;
  bool weak_seed_tried = false, weak_seed_kept = false;
  int weak_seed_inliers = 0, weak_guided_matches = 0;
  // Clustered candidates (step 2d): clusters tried, whether the pose stands on one.
  int clusters_tried = 0;
  bool cluster_seed_kept = false;
  bool rival_swapped = false;  // the pose is the best rival of a first pose it refuted (step 3d)
  int grown_points = 0;  // map points this frame added (MapGrowthOptions; 0 unless it became a keyframe)
  StageTimings timings;  // "check", "detect", "match", "pnp", "support", "weak", "cluster", "guided", "planar", "rivals", "appearance", "klt", "grow" (those that ran), "total"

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
  // Forgets the temporal state (state back to INITIALIZING, frame counter to 0) and the grown map
  // points; keeps the scan's map.
  void reset();

  // The scan's map, without grown points.
  const SurfaceMap& map() const { return scan_map_; }
  // What frames are matched against: the scan's map, then the points grown from keyframes so far
  // (MapGrowthOptions), `grown_points()` of them.
  const SurfaceMap& working_map() const { return map_; }
  int grown_points() const { return static_cast<int>(map_.size() - scan_map_.size()); }
  const TrackerOptions& options() const { return options_; }
  TrackingState state() const { return state_; }

 private:
  std::optional<FrameResult> track_klt(const cv::Mat& grey);
  FrameResult track_detection(const cv::Mat& grey);
  void finish(FrameResult& result, const cv::Mat& grey, const std::vector<cv::Point2f>& pixels,
              const std::vector<cv::Point3f>& points);
  // MapGrowthOptions: makes this detection frame a keyframe when it qualifies; returns the points added.
  int scan_inliers(const PoseEstimate& estimate) const;  // inliers on the scan's own map points
  int grow_map(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors, const PoseEstimate& estimate);

  SurfaceMap scan_map_;  // as given
  SurfaceMap map_;       // what the estimator matches against: the scan's map and the grown points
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
  // Map growth: the last keyframes' poses and their keypoints that neither matched a map point nor
  // were triangulated yet.
  struct Keyframe {
    RigidTransform cam_from_world;
    double depth = 0;  // median inlier depth
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors;
  };
  std::vector<Keyframe> keyframes_;  // oldest first, at most MapGrowthOptions::keyframes
  // Drops the keypoints (and their descriptor rows) flagged in `taken`.
  static void keep_untaken(Keyframe& keyframe, const std::vector<char>& taken);
};

// Grey CV_8UC1 view/copy of a tracker frame; throws InvalidArgument naming `what` when the frame is
// empty, not 8-bit 1/3/4 channels or not `size`.
cv::Mat grey_frame(const cv::Mat& frame, const cv::Size& size, const char* what);

}  // namespace gridlight

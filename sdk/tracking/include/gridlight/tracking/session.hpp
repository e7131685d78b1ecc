#pragma once
// Session: the tracking pipeline an app drives. Scan once, then push frames.
//
//   gridlight::Session session(rig, make_pattern({800, 600}, {1920, 1440}));
//   ScanResult scan = session.scan(pattern_frame, white_light_frame);  // builds the map
//   for (;;) { FrameResult r = session.track(frame); if (r.has_pose()) draw(r.cam_from_world); }
//
// The scan turns the pattern frame into a ScanResult with the structured-light Scanner of
// sdk/structured_light (decode + reconstruct, for the pattern the session was given), or with a
// ScanFunction passed instead (a test may return the virtual rig's ground-truth depth). The map is
// then built from the scan's depth map and the reference frame, so the world frame is the camera
// frame at scan time.
//
// Errors: frames of a size or type other than the rig camera's -> InvalidArgument; track() before
// a map exists -> InvalidState; a scan whose surface anchors too few keypoints, also at the
// faint-texture threshold (FaintTextureOptions) -> InvalidArgument
// (the session keeps its previous map, if any); a corrupt map file -> FileError.
// Sessions share nothing: run one per thread.

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "gridlight/features/surf.hpp"
#include "gridlight/geometry/rig.hpp"
#include "gridlight/structured_light/pattern.hpp"
#include "gridlight/structured_light/scan_result.hpp"
#include "gridlight/structured_light/scanner.hpp"
#include "gridlight/tracking/pose_smoother.hpp"
#include "gridlight/tracking/surface_map.hpp"
#include "gridlight/tracking/tracker.hpp"

namespace gridlight {

// A surface of faint texture (a printed sheet of thin lines: rig-a view 09 anchors 10 keypoints
// at the default threshold, a checkerboard board 300-550): when the map at map_features'
// threshold has fewer than map.min_points points, it is built again at hessian_threshold. A map
// whose weakest keypoint lies below map_features' threshold (that one, or one loaded from a file)
// is tracked as faint: frames are detected at hessian_threshold with up to max_keypoints
// keypoints (a few times a normal frame's cost), and the estimator refines every pose on the
// map's appearance patches (PoseEstimatorOptions::patch_refinement), since such keypoints sit
// about twice as far from their true place as a board's, allowing their RMS up to max_rms_px.
struct FaintTextureOptions {
  bool enabled = true;
  double hessian_threshold = 15.0;
  int max_keypoints = 3000;
  double max_rms_px = 1.5;
  // Throws InvalidArgument naming the field.
  void check() const;
};

struct SessionOptions {
  ScanOptions scan;  // the structured-light scanner's (decoder and reconstruction)
  SurfaceMapOptions map;
  TrackerOptions tracker;
  // Optional smoothing of the reported pose (off by default): at most one frame of lag.
  PoseSmoothingOptions smoothing;
  // Detector settings for the reference frame (the map) and for every tracked frame. They must
  // describe alike; only the thresholds and the caps may differ.
  SurfOptions map_features = default_map_features();
  SurfOptions frame_features = default_frame_features();
  FaintTextureOptions faint;

  static SurfOptions default_map_features();
  static SurfOptions default_frame_features();
  // Throws InvalidArgument naming the field.
  void check() const;
};

// Pattern frame -> scan (nodes, mesh, depth). Throwing is allowed; an empty depth is refused.
using ScanFunction = std::function<ScanResult(const cv::Mat& pattern_frame)>;

class Session {
 public:
  // Scans with gridlight::Scanner for `pattern` (the pattern the projector shows).
  // Throws InvalidArgument for a bad rig, pattern or options.
  Session(RigCalibration rig, PatternDescriptor pattern, SessionOptions options = {});
  // Scans with `scan_function`; an empty one leaves scan() unavailable (InvalidState): such a
  // session tracks against set_map() / build_map().
  Session(RigCalibration rig, SessionOptions options, ScanFunction scan_function);
  explicit Session(RigCalibration rig, SessionOptions options = {});

  // Scans `pattern_frame`, builds the map from the scan and `reference_frame` (same pose, pattern
  // off) and resets tracking. Returns the scan.
  ScanResult scan(const cv::Mat& pattern_frame, const cv::Mat& reference_frame);
  // The map-building half of scan(), for a scan obtained another way.
  void build_map(const ScanResult& scan, const cv::Mat& reference_frame);
  // Tracks against an earlier map (e.g. load_surface_map()); its camera must be the rig's.
  void set_map(SurfaceMap map);

  FrameResult track(const cv::Mat& frame);
  // Back to INITIALIZING against the same map (points grown from keyframes are dropped).
  void reset();

  bool has_map() const { return tracker_ != nullptr; }
  // The scan's map, without grown points (what gridlight_session_save_map writes). Throws
  // InvalidState when there is no map.
  const SurfaceMap& map() const;
  // What frames are matched against: the scan's map and the points grown from keyframes so far,
  // in the same form (save_surface_map() writes it like any map, so a later session can
  // relocalise where this one grew the map). Throws InvalidState when there is no map.
  const SurfaceMap& working_map() const;
  int working_map_points() const;  // its size (0 when there is no map)
  const SurfaceMapStats& map_stats() const { return map_stats_; }
  // Whether the map is tracked as one of faint texture (FaintTextureOptions); false without a map.
  bool faint_texture() const { return tracker_ != nullptr && faint_; }
  const RigCalibration& rig() const { return rig_; }
  const SessionOptions& options() const { return options_; }

 private:
  RigCalibration rig_;
  SessionOptions options_;
  ScanFunction scan_function_;
  SurfaceMapStats map_stats_;
  std::unique_ptr<Tracker> tracker_;
  PoseSmoother smoother_;
  cv::Vec3d map_centroid_ = {0, 0, 0};  // the smoother's scene distance is measured to it
  bool faint_ = false;
};

}  // namespace gridlight

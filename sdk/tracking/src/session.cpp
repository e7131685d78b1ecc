#include "gridlight/tracking/session.hpp"

#include "gridlight/core/error.hpp"

#include <algorithm>
#include <limits>
#include <memory>
#include <optional>

namespace gridlight {

SurfOptions SessionOptions::default_map_features() {
  SurfOptions o;
  o.hessian_threshold = 300;
  o.max_keypoints = 2000;  // the map is built once: take all the anchors the surface offers
  return o;
}

SurfOptions SessionOptions::default_frame_features() {
  SurfOptions o;
  o.hessian_threshold = 300;
  o.max_keypoints = 500;  // the per-frame cap bounds detection and matching time
  return o;
}

void FaintTextureOptions::check() const {
  if (!(hessian_threshold > 0)) throw InvalidArgument("session: faint.hessian_threshold must be > 0");
  if (max_keypoints < 0) throw InvalidArgument("session: faint.max_keypoints must be >= 0 (0: no cap)");
  if (!(max_rms_px > 0)) throw InvalidArgument("session: faint.max_rms_px must be > 0");
}

void SessionOptions::check() const {
  scan.check();
  map.check();
  tracker.check();
  smoothing.check();
  map_features.check();
  frame_features.check();
  faint.check();
  if (map_features.extended != frame_features.extended || map_features.upright != frame_features.upright) {
    throw InvalidArgument("session: map and frame features must agree on extended and upright");
  }
}

Session::Session(RigCalibration rig, PatternDescriptor pattern, SessionOptions options)
    : Session(std::move(rig), std::move(options), ScanFunction{}) {
  pattern.check();
  if (pattern.projector_size != rig_.projector.image_size) {
    throw InvalidArgument("session: the pattern is for a " + std::to_string(pattern.projector_size.width) + "x" +
                          std::to_string(pattern.projector_size.height) + " projector, the rig's is " +
                          std::to_string(rig_.projector.image_size.width) + "x" +
                          std::to_string(rig_.projector.image_size.height));
  }
  // The scanner is shared so that copies of the function stay cheap; it is immutable once made.
  auto scanner = std::make_shared<const Scanner>(std::move(pattern), rig_, options_.scan);
  scan_function_ = [scanner](const cv::Mat& frame) { return scanner->scan(frame); };
}

Session::Session(RigCalibration rig, SessionOptions options, ScanFunction scan_function)
    : rig_(std::move(rig)), options_(std::move(options)), scan_function_(std::move(scan_function)) {
  rig_.check();
  options_.check();
  smoother_ = PoseSmoother(options_.smoothing);
}

Session::Session(RigCalibration rig, SessionOptions options)
    : Session(std::move(rig), std::move(options), ScanFunction{}) {}

ScanResult Session::scan(const cv::Mat& pattern_frame, const cv::Mat& reference_frame) {
  if (!scan_function_) {
    throw InvalidState("Session::scan: this session was made without a pattern or scan function; "
                       "use build_map() or set_map()");
  }
  grey_frame(pattern_frame, rig_.camera.image_size, "scan pattern frame");
  grey_frame(reference_frame, rig_.camera.image_size, "scan reference frame");
  ScanResult result = scan_function_(pattern_frame);
  build_map(result, reference_frame);
  return result;
}

void Session::build_map(const ScanResult& scan, const cv::Mat& reference_frame) {
  SurfaceMapStats stats;
  std::optional<SurfaceMap> map;
  try {
    cv::Ptr<Surf> map_detector = Surf::create(options_.map_features);
    map = build_surface_map(reference_frame, scan, rig_.camera, *map_detector, options_.map, &stats, rig_.units);
  } catch (const InvalidArgument& e) {
    // Only a surface that anchors too few keypoints is tried again; bad input stays refused.
    const bool too_few = stats.detected > 0 && stats.kept < options_.map.min_points;
    if (!too_few || !options_.faint.enabled ||
        !(options_.faint.hessian_threshold < options_.map_features.hessian_threshold)) {
      throw;
    }
    SurfOptions faint = options_.map_features;
    faint.hessian_threshold = options_.faint.hessian_threshold;
    cv::Ptr<Surf> faint_detector = Surf::create(faint);
    stats = {};
    try {
      map = build_surface_map(reference_frame, scan, rig_.camera, *faint_detector, options_.map, &stats, rig_.units);
    } catch (const InvalidArgument& again) {
      throw InvalidArgument(std::string(e.what()) + "; at the faint-texture threshold " +
                            std::to_string(options_.faint.hessian_threshold) + ": " + again.what());
    }
  }
  set_map(std::move(*map));
  map_stats_ = stats;
}

void Session::set_map(SurfaceMap map) {
  map.check();
  if (map.camera.image_size != rig_.camera.image_size || map.camera.fx != rig_.camera.fx ||
      map.camera.fy != rig_.camera.fy || map.camera.cx != rig_.camera.cx || map.camera.cy != rig_.camera.cy ||
      map.camera.distortion != rig_.camera.distortion) {
    throw InvalidArgument("session: the map was made with another camera than this rig's");
  }
  if (map.size() < static_cast<std::size_t>(options_.map.min_points)) {
    throw InvalidArgument("session: the map has " + std::to_string(map.size()) + " points, need " +
                          std::to_string(options_.map.min_points));
  }
  // Build the new tracker first: a map the tracker refuses leaves the old one in place.
  cv::Vec3d centroid(0, 0, 0);
  for (const cv::Point3f& p : map.points) centroid += cv::Vec3d(p.x, p.y, p.z);
  centroid *= 1.0 / static_cast<double>(map.points.size());
  // A map with keypoints the session's own map detector would not have kept was built at a lower
  // threshold, for a faint surface: frames are detected down to it, and poses placed on the patches.
  float weakest = std::numeric_limits<float>::infinity();
  for (const cv::KeyPoint& k : map.keypoints) weakest = std::min(weakest, k.response);
  const bool faint = options_.faint.enabled && weakest < options_.map_features.hessian_threshold;
  SurfOptions frame_features = options_.frame_features;
  TrackerOptions tracker_options = options_.tracker;
  if (faint) {
    frame_features.hessian_threshold = std::min(frame_features.hessian_threshold, options_.faint.hessian_threshold);
    if (frame_features.max_keypoints > 0) {
      frame_features.max_keypoints = options_.faint.max_keypoints > 0
                                         ? std::max(frame_features.max_keypoints, options_.faint.max_keypoints)
                                         : 0;
    }
    tracker_options.pose.max_rms_px = std::max(tracker_options.pose.max_rms_px, options_.faint.max_rms_px);
    tracker_options.pose.patch_refinement = true;
  }
  auto tracker = std::make_unique<Tracker>(std::move(map), Surf::create(frame_features), tracker_options);
  tracker_ = std::move(tracker);
  faint_ = faint;
  map_centroid_ = centroid;
  smoother_.reset();
  map_stats_ = {};
}

FrameResult Session::track(const cv::Mat& frame) {
  if (!tracker_) throw InvalidState("Session::track: no map yet: call scan() (or set_map()) first");
  FrameResult r = tracker_->track(frame);
  if (!options_.smoothing.enabled) return r;
  if (!r.cam_from_world) {
    smoother_.reset();
    return r;
  }
  const double distance = cv::norm(r.cam_from_world->target_origin_in_source() - map_centroid_);
  // A camera at the map's centroid has no scale to put the position sigma on: pass it through.
  if (r.source == PoseSource::kKlt || !(distance > 0.0)) {
    smoother_.pass_through(*r.cam_from_world);
  } else {
    r.cam_from_world = smoother_.update(*r.cam_from_world, r.sigma, distance);
  }
  return r;
}

void Session::reset() {
  if (tracker_) tracker_->reset();
  smoother_.reset();
}

const SurfaceMap& Session::map() const {
  if (!tracker_) throw InvalidState("Session::map: no map yet");
  return tracker_->map();
}

const SurfaceMap& Session::working_map() const {
  if (!tracker_) throw InvalidState("Session::working_map: no map yet");
  return tracker_->working_map();
}

int Session::working_map_points() const {
  return tracker_ ? static_cast<int>(tracker_->working_map().size()) : 0;
}

}  // namespace gridlight

#include "gridlight/tracking/tracker.hpp"

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "gridlight/core/error.hpp"
#include "gridlight/geometry/camera_model.hpp"
#include "gridlight/geometry/rig.hpp"
#include "row_selection.hpp"

namespace gridlight {

void KltOptions::check() const {
  if (detection_interval < 1) throw InvalidArgument("klt: detection_interval must be >= 1");
  if (max_frames_without_detection < detection_interval) {
    throw InvalidArgument("klt: max_frames_without_detection must be >= detection_interval");
  }
  if (!(min_inlier_fraction >= 0 && min_inlier_fraction <= 1)) {
    throw InvalidArgument("klt: min_inlier_fraction must be in [0, 1]");
  }
  if (window_px < 5 || window_px % 2 == 0) throw InvalidArgument("klt: window_px must be odd and >= 5");
  if (pyramid_levels < 0 || pyramid_levels > 6) throw InvalidArgument("klt: pyramid_levels must be in [0, 6]");
  if (!(max_forward_backward_px > 0)) throw InvalidArgument("klt: max_forward_backward_px must be > 0");
  if (max_points < 8) throw InvalidArgument("klt: max_points must be >= 8");
  if (!(threshold_px > 0)) throw InvalidArgument("klt: threshold_px must be > 0");
  if (!(max_rms_px > 0)) throw InvalidArgument("klt: max_rms_px must be > 0");
  if (!(max_position_sigma_percent > 0)) throw InvalidArgument("klt: max_position_sigma_percent must be > 0");
}

void MapGrowthOptions::check() const {
  if (min_inliers < 8) throw InvalidArgument("growth: min_inliers must be >= 8");
  if (!(max_position_sigma_percent > 0)) throw InvalidArgument("growth: max_position_sigma_percent must be > 0");
  if (!(min_baseline_percent > 0)) throw InvalidArgument("growth: min_baseline_percent must be > 0");
  if (!(ratio > 0 && ratio <= 1)) throw InvalidArgument("growth: ratio must be in (0, 1]");
  if (!(max_reprojection_px > 0)) throw InvalidArgument("growth: max_reprojection_px must be > 0");
  if (!(min_parallax_deg > 0 && min_parallax_deg < 90)) throw InvalidArgument("growth: min_parallax_deg must be in (0, 90)");
  if (max_points < 0) throw InvalidArgument("growth: max_points must be >= 0");
  if (!(max_grown_position_sigma_percent > 0)) {
    throw InvalidArgument("growth: max_grown_position_sigma_percent must be > 0");
  }
  if (keyframes < 1) throw InvalidArgument("growth: keyframes must be >= 1");
}

void TrackerOptions::check() const {
  frame_check.check();
  pose.check();
  klt.check();
  growth.check();
}

const char* to_string(PoseSource source) {
  switch (source) {
    case PoseSource::kNone: return "none";
    case PoseSource::kDetection: return "detection";
    case PoseSource::kKlt: return "klt";
  }
  return "?";
}

cv::Mat grey_frame(const cv::Mat& frame, const cv::Size& size, const char* what) {
  if (frame.empty()) throw InvalidArgument(std::string(what) + ": empty image");
  if (frame.depth() != CV_8U || (frame.channels() != 1 && frame.channels() != 3 && frame.channels() != 4)) {
    throw InvalidArgument(std::string(what) + ": must be 8-bit grey, BGR or BGRA (got type " +
                          std::to_string(frame.type()) + ")");
  }
  if (frame.size() != size) {
    throw InvalidArgument(std::string(what) + ": is " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) +
                          ", the rig camera is " + std::to_string(size.width) + "x" + std::to_string(size.height));
  }
  if (frame.channels() == 1) return frame;
  cv::Mat grey;
  cv::cvtColor(frame, grey, frame.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  return grey;
}

namespace {

int detector_norm(const cv::Ptr<cv::Feature2D>& detector) {
  if (!detector) throw InvalidArgument("tracker: no detector");
  return detector->defaultNorm();
}

}  // namespace

Tracker::Tracker(SurfaceMap map, cv::Ptr<cv::Feature2D> detector, TrackerOptions options)
    : scan_map_(std::move(map)),
      map_(scan_map_),
      detector_(std::move(detector)),
      options_(options),
      estimator_(map_, detector_norm(detector_), options.pose) {
  options_.check();
  if (!map_.detector.empty() && map_.detector != detector_->getDefaultName()) {
    throw InvalidArgument("tracker: the map was built by " + map_.detector + ", frames would be described by " +
                          detector_->getDefaultName());
  }
}

void Tracker::reset() {
  state_ = TrackingState::kInitializing;
  frame_index_ = 0;
  previous_pyramid_.clear();
  previous_pixels_.clear();
  previous_points_.clear();
  previous_pose_.reset();
  detection_inliers_ = 0;
  frames_since_detection_ = 0;
  keyframes_.clear();
  if (map_.size() != scan_map_.size()) {
    map_ = scan_map_;
    estimator_ = PoseEstimator(map_, detector_norm(detector_), options_.pose);
  }
}

FrameResult Tracker::track(const cv::Mat& frame) {
  StageTimer total;
  const cv::Mat grey = grey_frame(frame, map_.camera.image_size, "tracker frame");
  FrameResult result;
  StageTimer timer;
  const FrameQuality quality = check_frame(grey, options_.frame_check);
  const double check_ms = timer.lap();
  if (quality.reason != TrackingReason::kNone) {
    result.reason = quality.reason;
    result.timings.add("check", check_ms);
  } else {
    const bool can_follow = options_.klt.enabled && !options_.independent && previous_pose_.has_value();
    const bool detection_due = frames_since_detection_ + 1 >= options_.klt.detection_interval;
    std::optional<FrameResult> klt = can_follow && !detection_due ? track_klt(grey) : std::nullopt;
    if (klt) {
      result = *klt;
    } else {
      result = track_detection(grey);
      // A scheduled detection that fails does not end a KLT track that still holds: on the
      // push-pull's far side, where the map covers a small part of the view, such detections
      // failed and the tracker stayed LOST for up to 18 frames. KLT carries on (with all its
      // checks) up to max_frames_without_detection frames after the last detection.
      if (!result.has_pose() && can_follow && detection_due &&
          frames_since_detection_ + 1 < options_.klt.max_frames_without_detection) {
        if (std::optional<FrameResult> carried = track_klt(grey)) {
          for (const auto& stage : result.timings.stages) carried->timings.add(stage.stage, stage.milliseconds);
          carried->keypoints = result.keypoints;
          result = std::move(*carried);
        }
      }
    }
    result.timings.stages.insert(result.timings.stages.begin(), {"check", check_ms});
  }
  result.frame_index = frame_index_++;
  if (result.has_pose()) {
    result.state = result.inliers >= options_.pose.good_inliers ? TrackingState::kTracking : TrackingState::kLimited;
    if (result.state == TrackingState::kLimited) result.reason = TrackingReason::kFewInliers;
  } else {
    // INITIALIZING until the first pose: "lost" would claim we had it.
    result.state = state_ == TrackingState::kInitializing ? TrackingState::kInitializing : TrackingState::kLost;
    previous_pose_.reset();
    previous_pyramid_.clear();
  }
  state_ = result.state;
  result.timings.add("total", total.lap());
  return result;
}

FrameResult Tracker::track_detection(const cv::Mat& grey) {
  FrameResult r;
  StageTimer timer;
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  detector_->detectAndCompute(grey, cv::noArray(), keypoints, descriptors);
  timer.lap(r.timings, "detect");
  r.keypoints = static_cast<int>(keypoints.size());
  if (r.keypoints < options_.pose.min_matches) {
    r.reason = TrackingReason::kTooFewFeatures;
    return r;
  }
  PoseEstimate est = estimator_.estimate(grey, keypoints, descriptors);
  for (const auto& s : est.timings.stages) r.timings.add(s.stage, s.milliseconds);
  r.matches = est.matches;
  r.inliers = est.inliers;
  r.rms_px = est.rms_px;
  r.sigma = est.sigma;
  r.reason = est.reason;
  r.evidence_in_view = est.evidence_in_view;
  r.evidence_explained = est.evidence_explained;
  r.rival_explained = est.rival_explained;
  r.appearance = est.appearance;
  r.rival_appearance = est.rival_appearance;
  r.twin_appearance = est.twin_appearance;
  r.appearance_aligned = est.appearance_aligned;
  r.aligned_patches = est.aligned_patches;
  r.alignment_visible = est.alignment_visible;
  r.patch_refined = est.patch_refined;
  r.refined_patches = est.refined_patches;
  r.refinement_visible = est.refinement_visible;
  r.guided_matches = est.guided_matches;
  r.weak_seed_tried = est.weak_seed_tried;
  r.weak_seed_kept = est.weak_seed_kept;
  r.weak_seed_inliers = est.weak_seed_inliers;
  r.weak_guided_matches = est.weak_guided_matches;
  r.clusters_tried = est.clusters_tried;
  r.cluster_seed_kept = est.cluster_seed_kept;
  r.rival_swapped = est.rival_swapped;
  if (est.cam_from_world && grown_points() > 0 && 2 * scan_inliers(est) < est.inliers &&
      est.sigma.position_percent > options_.growth.max_grown_position_sigma_percent) {
    // Grown points carry their triangulation errors, which the sigma (pixel noise only) does not
    // see: a pose that stands mostly on them needs the tighter limit. A camera sliding off the
    // scan onto a far, flat backdrop got 100 grown inliers at 0.5 px RMS, a 1.6 % sigma and was
    // 5-10 % off.
    r.reason = TrackingReason::kAmbiguousPose;
    return r;
  }
  if (est.cam_from_world) {
    r.cam_from_world = est.cam_from_world;
    r.source = PoseSource::kDetection;
    detection_inliers_ = est.inliers;  // compared with the followed share of them (max_points)
    frames_since_detection_ = 0;
    if (options_.klt.enabled && !options_.independent) finish(r, grey, est.inlier_pixels, est.inlier_points);
    if (options_.growth.enabled && !options_.independent) {
      timer.lap();  // the estimate and KLT's pyramid have their own timings
      r.grown_points = grow_map(keypoints, descriptors, est);
      timer.lap(r.timings, "grow");
    }
  }
  return r;
}

void Tracker::keep_untaken(Keyframe& keyframe, const std::vector<char>& taken) {
  std::vector<int> rest;
  for (std::size_t i = 0; i < taken.size(); ++i)
    if (!taken[i]) rest.push_back(static_cast<int>(i));
  if (rest.size() == taken.size()) return;
  keyframe.keypoints = detail::select_items(keyframe.keypoints, rest);
  keyframe.descriptors = detail::select_rows(keyframe.descriptors, rest);
}

int Tracker::scan_inliers(const PoseEstimate& est) const {
  const int scan_points = static_cast<int>(scan_map_.size());
  return static_cast<int>(std::count_if(est.inlier_map_indices.begin(), est.inlier_map_indices.end(),
                                        [&](int i) { return i < scan_points; }));
}

int Tracker::grow_map(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                      const PoseEstimate& est) {
  const MapGrowthOptions& g = options_.growth;
  // The pose must stand on the scan's own points: poses from grown points would let errors
  // compound (with any pose allowed, the push-pull's detections drifted to 1.5 deg / 3 % off on
  // 115-150 inliers, its KLT frames to 2.3 deg / 4.6 %).
  if (scan_inliers(est) < g.min_inliers || est.sigma.position_percent > g.max_position_sigma_percent) return 0;
  const RigidTransform& pose = *est.cam_from_world;
  const double depth = median_depth(pose, est.inlier_points);
  const cv::Vec3d centre = pose.target_origin_in_source();
  if (!keyframes_.empty()) {
    const Keyframe& last = keyframes_.back();
    const double moved = cv::norm(centre - last.cam_from_world.target_origin_in_source());
    if (moved < 0.01 * g.min_baseline_percent * std::min(depth, last.depth)) return 0;
  }
  // The keypoints the map already explains are not new points.
  std::set<std::pair<float, float>> used;
  for (const cv::Point2f& p : est.inlier_pixels) used.insert({p.x, p.y});
  std::vector<int> unused;
  for (std::size_t i = 0; i < keypoints.size(); ++i)
    if (!used.count({keypoints[i].pt.x, keypoints[i].pt.y})) unused.push_back(static_cast<int>(i));
  Keyframe next{pose, depth, detail::select_items(keypoints, unused), detail::select_rows(descriptors, unused)};

  // Each new keypoint is tried against the keyframes oldest first (the widest baseline); one it
  // was triangulated with is taken out of both lists.
  std::vector<cv::KeyPoint> new_keypoints;
  std::vector<int> new_rows;  // into next.descriptors
  std::vector<cv::Point3f> new_points;
  std::vector<char> taken(next.keypoints.size(), 0);
  const int room = g.max_points - grown_points();
  const double min_cos_parallax = std::cos(g.min_parallax_deg * CV_PI / 180.0);
  cv::BFMatcher matcher(detector_norm(detector_));
  for (Keyframe& kf : keyframes_) {
    if (static_cast<int>(new_points.size()) >= room || kf.keypoints.empty()) break;
    std::vector<int> query;
    for (std::size_t i = 0; i < taken.size(); ++i)
      if (!taken[i]) query.push_back(static_cast<int>(i));
    if (query.empty()) break;
    std::vector<std::vector<cv::DMatch>> knn;
    matcher.knnMatch(detail::select_rows(next.descriptors, query), kf.descriptors, knn, 2);
    // One new keypoint per keyframe keypoint: the closest claim wins.
    std::map<int, cv::DMatch> best_for;
    for (const auto& m : knn) {
      if (m.size() < 2 || m[0].distance >= g.ratio * m[1].distance) continue;
      auto it = best_for.find(m[0].trainIdx);
      if (it == best_for.end() || m[0].distance < it->second.distance) best_for[m[0].trainIdx] = m[0];
    }
    const RigidTransform& kf_pose = kf.cam_from_world;
    const cv::Vec3d kf_centre = kf_pose.target_origin_in_source();
    std::vector<char> kf_taken(kf.keypoints.size(), 0);
    for (const auto& [kf_index, m] : best_for) {
      if (static_cast<int>(new_points.size()) >= room) break;
      const int mine = query[m.queryIdx];
      const cv::KeyPoint& a = kf.keypoints[kf_index];
      const cv::KeyPoint& b = next.keypoints[mine];
      if (options_.pose.laplacian_sign_culling && (a.class_id > 0) != (b.class_id > 0)) continue;
      // World rays of the two keypoints; the point is the middle of their closest approach.
      const cv::Vec3d da = kf_pose.R.t() * unproject(map_.camera, a.pt), db = pose.R.t() * unproject(map_.camera, b.pt);
      if (da.dot(db) > min_cos_parallax) continue;
      const std::optional<RayApproach> meet = closest_approach(kf_centre, da, centre, db);
      if (!meet || !(meet->s > 0 && meet->u > 0)) continue;
      const cv::Point3d world(meet->midpoint[0], meet->midpoint[1], meet->midpoint[2]);
      const cv::Point3d in_kf = kf_pose.apply(world), in_cur = pose.apply(world);
      if (!(in_kf.z > 0 && in_cur.z > 0)) continue;
      if (cv::norm(project(map_.camera, in_kf) - cv::Point2d(a.pt)) > g.max_reprojection_px ||
          cv::norm(project(map_.camera, in_cur) - cv::Point2d(b.pt)) > g.max_reprojection_px)
        continue;
      // Map keypoints are positions in the reference view (the estimator's co-located test
      // compares them): a point grown twice then counts as one.
      cv::KeyPoint kp = b;
      if (world.z > 0) kp.pt = project(map_.camera, world);
      new_keypoints.push_back(kp);
      new_rows.push_back(mine);
      new_points.emplace_back(static_cast<float>(world.x), static_cast<float>(world.y), static_cast<float>(world.z));
      taken[mine] = 1;
      kf_taken[kf_index] = 1;
    }
    // What this keyframe gave is in the map now: not offered again.
    keep_untaken(kf, kf_taken);
  }
  if (!new_points.empty()) {
    // A new matrix: the scan's map shares the old one's data.
    cv::Mat grown;
    cv::vconcat(map_.descriptors, detail::select_rows(next.descriptors, new_rows), grown);
    map_.descriptors = grown;
    map_.keypoints.insert(map_.keypoints.end(), new_keypoints.begin(), new_keypoints.end());
    map_.points.insert(map_.points.end(), new_points.begin(), new_points.end());
    estimator_ = PoseEstimator(map_, detector_norm(detector_), options_.pose);
  }
  // The new keyframe keeps only what it did not triangulate.
  keep_untaken(next, taken);
  keyframes_.push_back(std::move(next));
  if (static_cast<int>(keyframes_.size()) > g.keyframes) keyframes_.erase(keyframes_.begin());
  return static_cast<int>(new_points.size());
}

std::optional<FrameResult> Tracker::track_klt(const cv::Mat& grey) {
  FrameResult r;
  StageTimer timer;
  std::vector<cv::Mat> pyramid;
  const cv::Size window(options_.klt.window_px, options_.klt.window_px);
  cv::buildOpticalFlowPyramid(grey, pyramid, window, options_.klt.pyramid_levels);
  std::vector<cv::Point2f> next, back;
  std::vector<uchar> status, status_back;
  std::vector<float> error;
  // Predict with the last pose: no motion model, so the prior is simply where the points were.
  cv::calcOpticalFlowPyrLK(previous_pyramid_, pyramid, previous_pixels_, next, status, error, window,
                           options_.klt.pyramid_levels);
  back = previous_pixels_;
  cv::calcOpticalFlowPyrLK(pyramid, previous_pyramid_, next, back, status_back, error, window,
                           options_.klt.pyramid_levels, {}, cv::OPTFLOW_USE_INITIAL_FLOW);
  std::vector<cv::Point2f> pixels;
  std::vector<cv::Point3f> points;
  const cv::Rect image(0, 0, grey.cols, grey.rows);
  for (std::size_t i = 0; i < next.size(); ++i) {
    if (!status[i] || !status_back[i] || !image.contains(next[i])) continue;
    if (cv::norm(back[i] - previous_pixels_[i]) > options_.klt.max_forward_backward_px) continue;
    pixels.push_back(next[i]);
    points.push_back(previous_points_[i]);
  }
  timer.lap(r.timings, "klt");
  r.matches = static_cast<int>(pixels.size());
  const double needed =
      options_.klt.min_inlier_fraction * std::min(detection_inliers_, options_.klt.max_points);
  if (r.matches < options_.pose.min_inliers || r.matches < needed) return std::nullopt;
  PoseEstimatorOptions limits = options_.pose;
  limits.ransac_threshold_px = options_.klt.threshold_px;
  limits.max_rms_px = options_.klt.max_rms_px;
  limits.max_position_sigma_percent = options_.klt.max_position_sigma_percent;
  // Start from a pose fitted to all the followed points, not from the last pose: under a fast
  // motion only a few bunched points lie within the threshold of the last pose, and refining on
  // those alone settled in a wrong pose that 90 % of the points then fitted at ~1 px (shake frames
  // 40 and 164: 9-11 of ~100 points near the last pose, 1.6-3.0 deg off). The points have passed
  // the forward-backward check, so the few wrong ones only pull this start a little; the
  // thresholded rounds below drop them.
  const RigidTransform start = fit_pose_lm(points, pixels, map_.camera, *previous_pose_, limits.lm_iterations);
  const RefinedPose refined = refine_pose(points, pixels, map_.camera, start, limits.ransac_threshold_px,
                                          limits.lm_iterations);
  timer.lap(r.timings, "pnp");
  if (verdict(refined, points, pixels, r.matches, map_.camera, limits) != TrackingReason::kNone ||
      refined.inliers.size() < needed) {
    return std::nullopt;  // not a failure of the frame: detect instead
  }
  r.inliers = static_cast<int>(refined.inliers.size());
  r.rms_px = refined.rms_px;
  r.sigma = pose_sigma(refined, points, map_.camera);
  r.cam_from_world = refined.cam_from_world;
  r.source = PoseSource::kKlt;
  ++frames_since_detection_;
  std::vector<cv::Point2f> in_pixels;
  std::vector<cv::Point3f> in_points;
  for (int i : refined.inliers) {
    in_pixels.push_back(pixels[i]);
    in_points.push_back(points[i]);
  }
  previous_pose_ = r.cam_from_world;
  previous_pixels_ = std::move(in_pixels);
  previous_points_ = std::move(in_points);
  previous_pyramid_ = std::move(pyramid);
  return r;
}

void Tracker::finish(FrameResult& result, const cv::Mat& grey, const std::vector<cv::Point2f>& pixels,
                     const std::vector<cv::Point3f>& points) {
  StageTimer timer;
  previous_pose_ = result.cam_from_world;
  previous_pixels_.clear();
  previous_points_.clear();
  const std::size_t n = pixels.size(), keep = std::min<std::size_t>(n, options_.klt.max_points);
  for (std::size_t k = 0; k < keep; ++k) {
    const std::size_t i = k * n / keep;  // inliers come in no spatial order: an even stride is a fair sample
    previous_pixels_.push_back(pixels[i]);
    previous_points_.push_back(points[i]);
  }
  const cv::Size window(options_.klt.window_px, options_.klt.window_px);
  cv::buildOpticalFlowPyramid(grey, previous_pyramid_, window, options_.klt.pyramid_levels);
  timer.lap(result.timings, "klt");
}

}  // namespace gridlight

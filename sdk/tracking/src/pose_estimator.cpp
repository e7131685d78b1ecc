#include "gridlight/tracking/pose_estimator.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/flann.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "gridlight/core/error.hpp"
#include "gridlight/features/surf.hpp"
#include "pose_solving.hpp"
#include "row_selection.hpp"

namespace gridlight {

void PoseEstimatorOptions::check() const {
  if (!(ratio > 0 && ratio <= 1)) throw InvalidArgument("pose: ratio must be in (0, 1]");
  if (ransac_iterations < 1) throw InvalidArgument("pose: ransac_iterations must be >= 1");
  if (!(ransac_threshold_px > 0)) throw InvalidArgument("pose: ransac_threshold_px must be > 0");
  if (!(ransac_confidence > 0 && ransac_confidence < 1)) throw InvalidArgument("pose: ransac_confidence must be in (0, 1)");
  if (min_matches < 4) throw InvalidArgument("pose: min_matches must be >= 4");
  if (min_inliers < 4) throw InvalidArgument("pose: min_inliers must be >= 4");
  if (good_inliers < min_inliers) throw InvalidArgument("pose: good_inliers must be >= min_inliers");
  if (!(min_inlier_ratio >= 0 && min_inlier_ratio <= 1)) throw InvalidArgument("pose: min_inlier_ratio must be in [0, 1]");
  if (!(max_rms_px > 0)) throw InvalidArgument("pose: max_rms_px must be > 0");
  if (!(min_spread_fraction >= 0 && min_spread_fraction < 1)) {
    throw InvalidArgument("pose: min_spread_fraction must be in [0, 1)");
  }
  if (!(colocated_px >= 0)) throw InvalidArgument("pose: colocated_px must be >= 0");
  if (candidate_k < 0 || candidate_k > 16) throw InvalidArgument("pose: candidate_k must be in [0, 16]");
  if (seed_inliers < 4 || seed_inliers > min_inliers) {
    throw InvalidArgument("pose: seed_inliers must be in [4, min_inliers]");
  }
  if (!(max_rotation_sigma_deg >= 0)) throw InvalidArgument("pose: max_rotation_sigma_deg must be >= 0");
  if (!(min_refined_fraction >= 0 && min_refined_fraction <= 1)) {
    throw InvalidArgument("pose: min_refined_fraction must be in [0, 1]");
  }
  if (min_support_inliers < min_inliers) throw InvalidArgument("pose: min_support_inliers must be >= min_inliers");
  if (!(max_position_sigma_percent >= 0)) throw InvalidArgument("pose: max_position_sigma_percent must be >= 0");
  if (!(guided_radius_px > 0)) throw InvalidArgument("pose: guided_radius_px must be > 0");
  if (!(guided_ratio > 0 && guided_ratio <= 1)) throw InvalidArgument("pose: guided_ratio must be in (0, 1]");
  if (!(guided_distance_factor > 0)) throw InvalidArgument("pose: guided_distance_factor must be > 0");
  if (guided_rounds < 1 || guided_rounds > 8) throw InvalidArgument("pose: guided_rounds must be in [1, 8]");
  if (weak_seed_inliers < 4 || weak_seed_inliers > min_inliers) {
    throw InvalidArgument("pose: weak_seed_inliers must be in [4, min_inliers]");
  }
  if (!(weak_seed_spread_fraction >= 0 && weak_seed_spread_fraction < 1)) {
    throw InvalidArgument("pose: weak_seed_spread_fraction must be in [0, 1)");
  }
  if (!(weak_radius_base_px > 0)) throw InvalidArgument("pose: weak_radius_base_px must be > 0");
  if (!(weak_radius_sigmas >= 0)) throw InvalidArgument("pose: weak_radius_sigmas must be >= 0");
  if (!(weak_radius_max_px >= weak_radius_base_px && weak_radius_max_px <= 64)) {
    throw InvalidArgument("pose: weak_radius_max_px must be in [weak_radius_base_px, 64]");
  }
  if (weak_rounds < 1 || weak_rounds > 8) throw InvalidArgument("pose: weak_rounds must be in [1, 8]");
  if (weak_min_inliers < min_inliers) throw InvalidArgument("pose: weak_min_inliers must be >= min_inliers");
  if (!(weak_seed_kept_fraction >= 0 && weak_seed_kept_fraction <= 1)) {
    throw InvalidArgument("pose: weak_seed_kept_fraction must be in [0, 1]");
  }
  if (lm_iterations < 1 || lm_iterations > 1000) throw InvalidArgument("pose: lm_iterations must be in [1, 1000]");
  if (!(rival_sigmas >= 0)) throw InvalidArgument("pose: rival_sigmas must be >= 0");
  if (!(evidence_radius_px > 0)) throw InvalidArgument("pose: evidence_radius_px must be > 0");
  if (rival_k < 1 || rival_k > 64) throw InvalidArgument("pose: rival_k must be in [1, 64]");
  if (cluster_seed && candidate_k < 1) throw InvalidArgument("pose: cluster_seed needs candidate_k >= 1");
  if (!(cluster_turn_bin_deg >= 1 && cluster_turn_bin_deg <= 360)) {
    throw InvalidArgument("pose: cluster_turn_bin_deg must be in [1, 360]");
  }
  if (!(cluster_scale_bin > 1)) throw InvalidArgument("pose: cluster_scale_bin must be > 1");
  if (!(cluster_position_bin_fraction > 0 && cluster_position_bin_fraction <= 1)) {
    throw InvalidArgument("pose: cluster_position_bin_fraction must be in (0, 1]");
  }
  if (cluster_peaks < 1 || cluster_peaks > 16) throw InvalidArgument("pose: cluster_peaks must be in [1, 16]");
  if (cluster_ransac_iterations < 1) throw InvalidArgument("pose: cluster_ransac_iterations must be >= 1");
  if (cluster_seed_inliers < 4 || cluster_seed_inliers > min_inliers) {
    throw InvalidArgument("pose: cluster_seed_inliers must be in [4, min_inliers]");
  }
  if (!(cluster_distinct_px > 0)) throw InvalidArgument("pose: cluster_distinct_px must be > 0");
  if (!(cluster_rival_sigmas >= 0)) throw InvalidArgument("pose: cluster_rival_sigmas must be >= 0");
  if (!(appearance_min_correlation > -1 && appearance_min_correlation < 1)) {
    throw InvalidArgument("pose: appearance_min_correlation must be in (-1, 1)");
  }
  if (!(appearance_max_view_angle_deg > 0 && appearance_max_view_angle_deg < 90)) {
    throw InvalidArgument("pose: appearance_max_view_angle_deg must be in (0, 90)");
  }
  if (appearance_min_visible < 1) throw InvalidArgument("pose: appearance_min_visible must be >= 1");
  if (!(appearance_rival_margin > 0 && appearance_rival_margin <= 1)) {
    throw InvalidArgument("pose: appearance_rival_margin must be in (0, 1]");
  }
  if (alignment_rounds < 1) throw InvalidArgument("pose: alignment_rounds must be >= 1");
  if (!(patch_refinement_min_fraction >= 0 && patch_refinement_min_fraction <= 1)) {
    throw InvalidArgument("pose: patch_refinement_min_fraction must be in [0, 1]");
  }
  if (!(alignment_threshold_px > 0)) throw InvalidArgument("pose: alignment_threshold_px must be > 0");
  if (alignment_min_patches < 4) throw InvalidArgument("pose: alignment_min_patches must be >= 4");
  if (!(alignment_min_fraction >= 0 && alignment_min_fraction <= 1)) {
    throw InvalidArgument("pose: alignment_min_fraction must be in [0, 1]");
  }
  alignment.check();
  if (!(strict_max_position_sigma_percent >= 0))
    throw InvalidArgument("pose: strict_max_position_sigma_percent must be >= 0");
  if (!(cluster_min_explained_fraction >= 0 && cluster_min_explained_fraction <= 1)) {
    throw InvalidArgument("pose: cluster_min_explained_fraction must be in [0, 1]");
  }
  if (!(cluster_support_ratio > 0 && cluster_support_ratio <= 1)) {
    throw InvalidArgument("pose: cluster_support_ratio must be in (0, 1]");
  }
}

using namespace detail;  // the estimator's private pieces (pose_solving.hpp)

namespace {

// Whether a pose looks clearly better (appearance_rival_margin) than its best-looking rival and
// its twin, each of them counted only where enough of its patches are visible to say anything.
bool leads_in_appearance(const PoseEstimate& est, const PoseEstimatorOptions& o) {
  const auto counted = [&](const AppearanceScore& a) { return a.visible >= o.appearance_min_visible ? a.fraction() : 0.0; };
  return est.appearance.visible >= o.appearance_min_visible &&
         est.appearance.fraction() - std::max(counted(est.rival_appearance), counted(est.twin_appearance)) >=
             o.appearance_rival_margin;
}

}  // namespace

PoseEstimator::PoseEstimator(const SurfaceMap& map, int norm, PoseEstimatorOptions options)
    : map_(&map), norm_(norm), options_(options) {
  options_.check();
  map.check();
  if (options_.appearance_check) appearance_ = AppearanceModel(map.patches, map.reference, map.camera);
  if (map.empty()) throw InvalidArgument("pose estimator: the map is empty");
  turned_.push_back(map.descriptors);
  const bool surf_layout =
      map.descriptors.type() == CV_32F && (map.descriptors.cols == 64 || map.descriptors.cols == 128);
  if (options_.quarter_turns && surf_layout) {
    for (int q = 1; q < 4; ++q) turned_.push_back(turn_surf_descriptors(map.descriptors, q));
  }
  partitions_.resize(options_.laplacian_sign_culling ? 2 : 1);
  std::vector<std::vector<int>> rows(partitions_.size());
  for (std::size_t i = 0; i < map.keypoints.size(); ++i) {
    rows[options_.laplacian_sign_culling ? sign_bucket(map.keypoints[i]) : 0].push_back(static_cast<int>(i));
  }
  for (std::size_t p = 0; p < partitions_.size(); ++p) {
    partitions_[p].map_index = rows[p];
    partitions_[p].descriptors = detail::select_rows(map.descriptors, rows[p]);
  }
}

float PoseEstimator::descriptor_distance(const cv::Mat& frame_row, int j) const {
  float best = std::numeric_limits<float>::max();
  for (const cv::Mat& turned : turned_) best = std::min(best, static_cast<float>(cv::norm(frame_row, turned.row(j), norm_)));
  return best;
}

std::vector<PoseEstimator::Match> PoseEstimator::match(const std::vector<cv::KeyPoint>& keypoints,
                                                       const cv::Mat& descriptors,
                                                       std::vector<Match>* candidates,
                                                       std::vector<Match>* rival_candidates) const {
  std::vector<Match> out;
  const std::size_t buckets = partitions_.size();
  std::vector<std::vector<int>> query_rows(buckets);
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    query_rows[buckets == 2 ? sign_bucket(keypoints[i]) : 0].push_back(static_cast<int>(i));
  }
  // Enough neighbours to skip a co-located second one and to give the candidates.
  const int ratio_k = std::max({2, options_.colocated_px > 0 ? 3 : 2, candidates ? options_.candidate_k : 0});
  const int k = std::max(ratio_k, rival_candidates ? options_.rival_k : 0);
  const double colocated2 = options_.colocated_px * options_.colocated_px;
  for (std::size_t p = 0; p < buckets; ++p) {
    const Partition& part = partitions_[p];
    if (query_rows[p].empty() || part.descriptors.rows < 2) continue;
    const cv::Mat query = detail::select_rows(descriptors, query_rows[p]);
    std::vector<std::vector<cv::DMatch>> knn;
    if (options_.matcher == MatcherKind::kFlann) {
      cv::Ptr<cv::flann::IndexParams> index =
          norm_ == cv::NORM_HAMMING ? cv::Ptr<cv::flann::IndexParams>(cv::makePtr<cv::flann::LshIndexParams>(6, 12, 1))
                                    : cv::Ptr<cv::flann::IndexParams>(cv::makePtr<cv::flann::KDTreeIndexParams>(4));
      cv::FlannBasedMatcher matcher(index, cv::makePtr<cv::flann::SearchParams>(64));
      matcher.knnMatch(query, part.descriptors, knn, k);
    } else {
      cv::BFMatcher matcher(norm_);
      matcher.knnMatch(query, part.descriptors, knn, k);
    }
    for (const auto& m : knn) {
      if (m.empty()) continue;
      const int frame = query_rows[p][m[0].queryIdx];
      if (candidates) {
        for (std::size_t c = 0; c < m.size() && static_cast<int>(c) < options_.candidate_k; ++c) {
          candidates->push_back({frame, part.map_index[m[c].trainIdx], m[c].distance});
        }
      }
      if (rival_candidates) {
        for (std::size_t c = 0; c < m.size() && static_cast<int>(c) < options_.rival_k; ++c) {
          rival_candidates->push_back({frame, part.map_index[m[c].trainIdx], m[c].distance});
        }
      }
      const cv::Point2f& first = map_->keypoints[part.map_index[m[0].trainIdx]].pt;
      // The ratio test looks no further than without the rivals' neighbours (same matches).
      const std::size_t looked = std::min(m.size(), static_cast<std::size_t>(ratio_k));
      std::size_t rival = 1;
      while (rival < looked && colocated2 > 0) {
        const cv::Point2f d = map_->keypoints[part.map_index[m[rival].trainIdx]].pt - first;
        if (d.x * d.x + d.y * d.y > colocated2) break;
        ++rival;
      }
      if (rival >= looked || !(m[0].distance < options_.ratio * m[rival].distance)) continue;
      out.push_back({frame, part.map_index[m[0].trainIdx], m[0].distance});
    }
  }
  // A map point is seen at most once: keep the closest of the frame keypoints that chose it.
  return closest_per_key(out, [](const Match& m) { return m.map; });
}

void PoseEstimator::correspondences(const std::vector<Match>& matches, const std::vector<cv::KeyPoint>& keypoints,
                                    std::vector<cv::Point3f>& points, std::vector<cv::Point2f>& pixels) const {
  points.clear();
  pixels.clear();
  points.reserve(matches.size());
  pixels.reserve(matches.size());
  for (const Match& m : matches) {
    points.push_back(map_->points[m.map]);
    pixels.push_back(keypoints[m.frame].pt);
  }
}

PoseEstimate PoseEstimator::estimate(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                                     PoseTrace* trace) const {
  AppearanceFrame unseen;
  return estimate_on(keypoints, descriptors, unseen, trace);
}

PoseEstimate PoseEstimator::estimate(const cv::Mat& frame, const std::vector<cv::KeyPoint>& keypoints,
                                     const cv::Mat& descriptors, PoseTrace* trace) const {
  if (frame.type() != CV_8UC1 || frame.size() != map_->camera.image_size) {
    throw InvalidArgument("pose estimator: the frame must be a camera-sized CV_8UC1 image");
  }
  AppearanceFrame seen;
  if (options_.appearance_check && !appearance_.empty()) seen.grey = frame;
  return estimate_on(keypoints, descriptors, seen, trace);
}

PoseEstimate PoseEstimator::estimate_on(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                                        AppearanceFrame& frame, PoseTrace* trace) const {
  PoseEstimate est;
  if (trace) *trace = PoseTrace{};
  est.keypoints = static_cast<int>(keypoints.size());
  if (!keypoints.empty() && (descriptors.rows != est.keypoints || descriptors.cols != map_->descriptors.cols ||
                             descriptors.type() != map_->descriptors.type())) {
    throw InvalidArgument("pose estimator: frame descriptors do not match the map's (size or type): "
                          "was the map built by another detector?");
  }
  StageTimer timer;
  std::vector<Match> candidates, rival_candidates;
  const std::vector<Match> matches =
      keypoints.empty() ? std::vector<Match>{}
                        : match(keypoints, descriptors, options_.candidate_k > 0 ? &candidates : nullptr,
                                options_.rival_sigmas > 0 ? &rival_candidates : nullptr);
  timer.lap(est.timings, "match");
  est.matches = static_cast<int>(matches.size());
  if (trace) {
    for (const Match& m : matches) trace->matches.emplace_back(m.frame, m.map);
  }
  // With candidate support or a weak seed, a seed needs fewer matches than a pose; the count is
  // checked below.
  const int needed_for_seed = options_.candidate_k > 0 ? options_.seed_inliers : options_.min_matches;
  const int needed = options_.weak_seed_guided ? std::min(needed_for_seed, options_.weak_seed_inliers) : needed_for_seed;
  // A frame with fewer matches than a candidate-support seed needs, that only the weak seed tried
  // and did not pose, still lacks matches (the reason it had without the weak seed).
  const TrackingReason too_few =
      est.matches < needed_for_seed ? TrackingReason::kTooFewMatches : TrackingReason::kTooFewInliers;
  // Step 2d at any exit before a pose: none of steps 1-2c found one.
  const auto cluster_or = [&](TrackingReason reason) {
    if (options_.cluster_seed && !candidates.empty()) {
      TrackingReason refusal = TrackingReason::kNone;
      WeakSeedPose c = cluster_seed_pose(keypoints, descriptors, candidates, &est.clusters_tried, &refusal);
      timer.lap(est.timings, "cluster");
      if (refusal != TrackingReason::kNone) reason = refusal;
      if (c.kept) {
        est.cluster_seed_kept = true;
        if (trace) trace->cluster_seed_kept = true;
        est.matches = std::max(est.matches, static_cast<int>(c.matches.size()));
        return finish_pose(keypoints, descriptors, frame, rival_candidates, std::move(c.pose),
                           std::move(c.matches), std::move(c.points), std::move(c.pixels), std::move(est), trace,
                           timer, true, true);
      }
    }
    est.reason = reason;
    return est;
  };
  if (est.matches < needed) return cluster_or(TrackingReason::kTooFewMatches);
  std::vector<cv::Point3f> points;
  std::vector<cv::Point2f> pixels;
  correspondences(matches, keypoints, points, pixels);
  cv::Mat rvec, tvec, inliers;
  bool found = false;
  try {
    found = cv::solvePnPRansac(points, pixels, K_of(map_->camera), map_->camera.distortion_mat(), rvec, tvec, false,
                               options_.ransac_iterations, static_cast<float>(options_.ransac_threshold_px),
                               options_.ransac_confidence, inliers, solver_flag(options_.solver));
  } catch (const cv::Exception&) {
    found = false;  // degenerate minimal sets can make the solvers throw; that is "no pose"
  }
  if (trace) {
    for (int k = 0; k < inliers.rows; ++k) trace->ransac_inliers.push_back(inliers.at<int>(k));
  }
  if (!found || inliers.rows < 4 || !cv::checkRange(rvec) || !cv::checkRange(tvec)) {
    timer.lap(est.timings, "pnp");
    est.inliers = inliers.rows;
    return cluster_or(too_few);
  }
  const RigidTransform initial = RigidTransform::from_rodrigues(cv::Vec3d(rvec), cv::Vec3d(tvec));
  RefinedPose refined = refine_pose(points, pixels, map_->camera, initial,
                                  options_.ransac_threshold_px, options_.lm_iterations);
  timer.lap(est.timings, "pnp");
  if (trace) trace->refined_inliers = refined.inliers;
  std::vector<Match> final_matches = matches;
  bool from_candidates = false;
  // A seed must hold together: one that loses RANSAC inliers under LM was fitted to an
  // inconsistent set (every gross support pose on the rig-a warps came from such a seed or from
  // one of 6-7 inliers).
  const bool seed_holds = static_cast<int>(refined.inliers.size()) >= options_.seed_inliers &&
                          refined.inliers.size() >= static_cast<std::size_t>(inliers.rows);
  if (options_.candidate_k > 0 && static_cast<int>(refined.inliers.size()) < options_.min_inliers && seed_holds) {
    std::vector<cv::Point3f> seed_points;
    std::vector<cv::Point2f> seed_pixels;
    for (int i : refined.inliers) {
      seed_points.push_back(points[i]);
      seed_pixels.push_back(pixels[i]);
    }
    // Two rounds: the refined seed brings in candidates the first one missed by a pixel.
    RigidTransform pose = refined.cam_from_world;
    for (int round = 0; round < 2; ++round) {
      std::vector<Match> support = candidate_support(keypoints, candidates, pose);
      if (static_cast<int>(support.size()) < options_.min_inliers) break;
      std::vector<cv::Point3f> s_points;
      std::vector<cv::Point2f> s_pixels;
      correspondences(support, keypoints, s_points, s_pixels);
      RefinedPose s = refine_pose(s_points, s_pixels, map_->camera, pose,
                                  options_.ransac_threshold_px, options_.lm_iterations);
      pose = s.cam_from_world;
      // The support must agree with the seed it grew from: every seed inlier stays one.
      const std::vector<double> seed_r = residuals(seed_points, seed_pixels, map_->camera, pose);
      const bool keeps_seed = std::all_of(seed_r.begin(), seed_r.end(),
                                          [&](double r) { return r < options_.ransac_threshold_px; });
      if (!keeps_seed) break;
      if (round == 1 && static_cast<int>(s.inliers.size()) >= options_.min_support_inliers) {
        refined = std::move(s);
        points = std::move(s_points);
        pixels = std::move(s_pixels);
        final_matches = std::move(support);
        from_candidates = true;
        if (trace) trace->candidate_kept = true;
      }
    }
    timer.lap(est.timings, "support");
  }
  // Step 2c. Unlike step 3b this creates support, so its seed must hold together (LM kept every
  // RANSAC inlier) and be spread out, and the guided pose must keep the seed and gather many
  // inliers; then everything after (twin, verdict, rivals) judges it like any other pose.
  bool from_weak_seed = false;
  const bool regular_fails =
      static_cast<int>(refined.inliers.size()) < options_.min_inliers ||
      static_cast<double>(refined.inliers.size()) < options_.min_refined_fraction * inliers.rows;
  if (options_.weak_seed_guided && !from_candidates && regular_fails && inliers.rows >= options_.weak_seed_inliers) {
    // The seed: the refined RANSAC pose when LM kept every RANSAC inlier. Otherwise the RANSAC
    // inliers are solved again by SQPnP: cv::solvePnPRansac finishes the P3P/AP3P winner with
    // EPnP on its inliers, which on a planar handful can land far off (30 RANSAC inliers, 2 left
    // after LM, on the rig-a warps). A seed that still loses inliers is no seed.
    RefinedPose seed = refined;
    if (options_.weak_seed_resolve && seed.inliers.size() < static_cast<std::size_t>(inliers.rows)) {
      std::optional<RefinedPose> again = resolve_by_sqpnp(points, pixels, inliers, map_->camera,
                                                          options_.ransac_threshold_px, options_.lm_iterations);
      if (again) seed = std::move(*again);
    }
    const bool seed_holds_together = seed.inliers.size() >= static_cast<std::size_t>(inliers.rows);
    const double side =
        options_.weak_seed_spread_fraction * std::min(map_->camera.image_size.width, map_->camera.image_size.height);
    const SeedPairs pairs_of_seed = seed_pairs(seed, points, pixels, matches, side, options_.guided_distance_factor);
    if (seed_holds_together && pairs_of_seed.spread) {
      est.weak_seed_tried = true;
      est.weak_seed_inliers = static_cast<int>(seed.inliers.size());
      if (trace) trace->weak_seed = seed.cam_from_world;
      WeakSeedPose weak = weak_seed_pose(keypoints, descriptors, seed, pairs_of_seed.points, pairs_of_seed.pixels,
                                         pairs_of_seed.max_distance);
      est.weak_guided_matches = weak.guided;
      if (weak.kept) {
        refined = std::move(weak.pose);
        points = std::move(weak.points);
        pixels = std::move(weak.pixels);
        final_matches = std::move(weak.matches);
        // The pose's matches are the guided ones now, as after step 3b.
        est.matches = std::max(est.matches, static_cast<int>(final_matches.size()));
        from_weak_seed = true;
        est.weak_seed_kept = true;
        if (trace) trace->weak_seed_kept = true;
      }
    }
    timer.lap(est.timings, "weak");
  }
  // Guided matching may add support, never create it: on repetitive texture (a checkerboard) a
  // wrong pose from a handful of ratio-test inliers collects plenty of aliased guided matches.
  const bool refinement_holds = from_candidates || from_weak_seed ||
                                static_cast<double>(refined.inliers.size()) >= options_.min_refined_fraction * inliers.rows;
  if (static_cast<int>(refined.inliers.size()) < options_.min_inliers || !refinement_holds) {
    est.inliers = static_cast<int>(refined.inliers.size());
    est.rms_px = refined.rms_px;
    return cluster_or(too_few);
  }
  if (!from_candidates && !from_weak_seed && est.matches < options_.min_matches) {
    return cluster_or(TrackingReason::kTooFewMatches);
  }
  return finish_pose(keypoints, descriptors, frame, rival_candidates, std::move(refined),
                     std::move(final_matches), std::move(points), std::move(pixels), std::move(est), trace, timer,
                     options_.weak_seed_strict_rivals && from_weak_seed, true);
}

PoseEstimate PoseEstimator::finish_pose(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                                        AppearanceFrame& frame, const std::vector<Match>& rival_candidates, RefinedPose refined,
                                        std::vector<Match> final_matches, std::vector<cv::Point3f> points,
                                        std::vector<cv::Point2f> pixels, PoseEstimate est, PoseTrace* trace,
                                        StageTimer& timer, bool strict, bool may_swap) const {
  // The descriptor cap of guided matching, the winner's and its rivals' (step 3d).
  float max_distance = 0;
  {
    std::vector<float> d;
    for (int i : refined.inliers) d.push_back(final_matches[i].distance);
    max_distance = descriptor_cap(std::move(d), options_.guided_distance_factor);
  }
  if (options_.guided_matching) {
    for (int round = 0; round < options_.guided_rounds; ++round) {
      GuidedPose g = guided_pose(keypoints, descriptors, refined.cam_from_world, max_distance, 4);
      est.guided_matches = static_cast<int>(g.matches.size());
      // Keep the guided result only when it has more support than the pose it started from.
      if (g.pose.inliers.size() <= refined.inliers.size()) break;
      refined = std::move(g.pose);
      points = std::move(g.points);
      pixels = std::move(g.pixels);
      final_matches = std::move(g.matches);
      est.matches = std::max(est.matches, static_cast<int>(final_matches.size()));
      if (trace) trace->guided_kept = true;
    }
    timer.lap(est.timings, "guided");
  }
  est.inliers = static_cast<int>(refined.inliers.size());
  est.reason = TrackingReason::kNone;
  // A swapped pose starts from the refuted one's estimate: its scores are its own or none.
  est.appearance = est.rival_appearance = est.twin_appearance = AppearanceScore{};
  std::optional<RigidTransform> twin;  // step 3c's nearest distinct solution, however worse it fits
  if (options_.planar_thickness_fraction > 0 || options_.second_opinion) {
    est.reason = resolve_planar_twin(points, pixels, map_->camera, options_, refined, &twin);
    timer.lap(est.timings, "planar");
    // Faint keypoints fit a plane's two poses about equally; its patches, placed by each, need not.
    if (est.reason == TrackingReason::kAmbiguousPose && twin && options_.patch_refinement && !frame.grey.empty() &&
        !appearance_.empty()) {
      const cv::Mat& frame_half = frame.half_resolution();
      const PatchAlignment own = align_on_patches(frame_half, refined.cam_from_world, {}, {});
      const PatchAlignment other = align_on_patches(frame_half, *twin, {}, {});
      const auto share = [&](const PatchAlignment& a) {
        return a.aligned && a.patches >= options_.alignment_min_patches && a.visible > 0
                   ? static_cast<double>(a.patches) / a.visible
                   : 0.0;
      };
      const double own_share = share(own), other_share = share(other);
      // Both placed onto one pose (within a degree) say there was one pose all along.
      const bool converged = own_share > 0 && other_share > 0 &&
                             rotation_angle_between(own.pose.cam_from_world.R, other.pose.cam_from_world.R) <
                                 1.0 * CV_PI / 180.0;
      if (std::max(own_share, other_share) >= options_.alignment_min_fraction &&
          (converged || std::abs(own_share - other_share) >= options_.appearance_rival_margin)) {
        const PatchAlignment& kept = own_share > other_share ? own : other;
        if (own_share < other_share) twin = refined.cam_from_world;
        refined = refine_pose(points, pixels, map_->camera, kept.pose.cam_from_world, options_.ransac_threshold_px,
                              options_.lm_iterations);
        est.reason = TrackingReason::kNone;
      }
      timer.lap(est.timings, "refinement");
    }
  }
  bool ill_conditioned = false;  // refused for the conditioning alone
  if (est.reason == TrackingReason::kNone) {
    est.reason = verdict(refined, points, pixels, static_cast<int>(final_matches.size()), map_->camera, options_);
    ill_conditioned = est.reason == TrackingReason::kAmbiguousPose;  // the verdict's last test
  }
  est.sigma = pose_sigma(refined, points, map_->camera);
  double sigma_limit = options_.max_position_sigma_percent;
  if (strict && options_.strict_max_position_sigma_percent > 0) {
    sigma_limit = sigma_limit > 0 ? std::min(sigma_limit, options_.strict_max_position_sigma_percent)
                                  : options_.strict_max_position_sigma_percent;
    if (est.reason == TrackingReason::kNone &&
        !(est.sigma.position_percent <= options_.strict_max_position_sigma_percent)) {
      est.reason = TrackingReason::kAmbiguousPose;
      ill_conditioned = true;
    }
  }
  est.appearance_aligned = false;
  est.aligned_patches = est.alignment_visible = 0;
  if (ill_conditioned && options_.appearance_alignment && !frame.grey.empty() && !appearance_.empty()) {
    if (std::optional<AlignedPose> a = align_by_appearance(frame, refined, points, pixels, sigma_limit, est)) {
      // The keypoints alone still fail the conditioning; the joint pairs have passed it.
      PoseEstimatorOptions unconditioned = options_;
      unconditioned.max_rotation_sigma_deg = unconditioned.max_position_sigma_percent = 0;
      est.reason = verdict(a->pose, points, pixels, static_cast<int>(final_matches.size()), map_->camera, unconditioned);
      if (est.reason == TrackingReason::kNone) {
        refined = std::move(a->pose);
        est.sigma = a->sigma;
        est.appearance_aligned = true;
      }
    }
    timer.lap(est.timings, "alignment");
  }
  // Step 3c'' (patch_refinement): the keypoints chose the pose; the patches place it, before the
  // rivals and the appearance judge it (a pose degrees off locates few patches, as do its rivals).
  if (est.reason == TrackingReason::kNone && options_.patch_refinement && !frame.grey.empty() && !appearance_.empty()) {
    const PatchAlignment on_patches = align_on_patches(frame.half_resolution(), refined.cam_from_world, {}, {});
    est.refined_patches = on_patches.patches;
    est.refinement_visible = on_patches.visible;
    timer.lap(est.timings, "refinement");
    // Fit by the patches, then shown by the frame where the placed pose puts them (the floor).
    if (!holds_on_patches(on_patches) ||
        !(located_score(frame.half_resolution(), on_patches.pose.cam_from_world).fraction() >=
          options_.patch_refinement_min_fraction)) {
      est.reason = TrackingReason::kImplausiblePose;
      return est;
    }
    // The keypoint inliers and their RMS, recounted on the placed pose.
    refined = recount_inliers(points, pixels, map_->camera, on_patches.pose.cam_from_world,
                              [&](std::size_t) { return options_.ransac_threshold_px; });
    est.sigma = on_patches.sigma;
    est.patch_refined = true;
    est.inliers = static_cast<int>(refined.inliers.size());
    est.rms_px = refined.rms_px;
  }
  // The pose is final from here on (the rivals only judge it, a swap returns its own estimate).
  if (est.reason == TrackingReason::kNone && options_.rival_sigmas > 0) {
    std::vector<uchar> own_flags;
    const Evidence own = evidence(keypoints, refined.cam_from_world, &own_flags);
    est.evidence_in_view = own.in_view;
    est.evidence_explained = own.explained;
    std::vector<cv::Point3f> in_points;
    for (int i : refined.inliers) in_points.push_back(points[i]);
    std::vector<Rival> tried;
    const std::optional<Rival> rival =
        best_rival(keypoints, descriptors, rival_candidates, refined.cam_from_world, in_points, max_distance,
                   own_flags, trace, &tried);
    est.rival_explained = rival ? rival->evidence.explained : 0;
    est.rival_in_view = rival ? rival->evidence.in_view : 0;
    // Set whether or not a rival was found: a swapped pose starts from the refuted one's estimate.
    est.winner_only = rival ? rival->winner_only : 0;
    est.rival_only = rival ? rival->rival_only : 0;
    if (trace) trace->passed = refined.cam_from_world;
    if (trace && rival) {
      trace->rival = rival->cam_from_world;
      trace->rival_turn_deg = rival->turn_deg;
    }
    // A sign test on the map points where the two disagree: were both equally right, each such
    // point would favour either with even odds. A rival leading by rival_sigmas standard
    // deviations of that count is evidence against the winner. A rival that merely ties is not:
    // on the rig-a board the half-turn rival of a right pose ties on most warps (the pattern is
    // nearly symmetric), and there the descriptors that chose the winner decide.
    if (rival && rival->margin() <= -options_.rival_sigmas) est.reason = TrackingReason::kAmbiguousPose;
    // A pose from clustered candidates stood on no ratio test, so a rival ahead of it by fewer
    // sigmas refuses it (rig-a pair 3 -> 1: a quarter-turn alias 2.5 sigmas behind the true pose).
    if (rival && strict && rival->margin() <= -options_.cluster_rival_sigmas) {
      est.reason = TrackingReason::kAmbiguousPose;
    }
    timer.lap(est.timings, "rivals");
    bool rival_looks_better = false;
    std::optional<Rival> best_looking;  // the rival whose patches agree most
    bool sole_best_looking = false;     // ... by the margin over every other rival
    // Step 3e: the frame's own intensities where each pose puts the reference's textured patches.
    // On a pattern symmetric under a half turn the keypoints cannot tell a pose from its alias
    // (rig-a seed 14 view 01 warp 116: the alias led its rival, the true pose, by 0.4 sigmas),
    // but the faint marks around the pattern can.
    // Only where there is something to compare the pose with.
    if (!frame.grey.empty() && (!tried.empty() || twin || est.appearance_aligned)) {
      const cv::Mat& frame_half = frame.half_resolution();
      // On faint texture (patch_refinement) nearly every patch agrees wherever a pose puts it (blank
      // paper correlates with blank paper), so poses are compared by the patches the frame shows
      // exactly where each puts them instead.
      const auto score = [&](const RigidTransform& pose) {
        return options_.patch_refinement
                   ? located_score(frame_half, pose)
                   : appearance_.score(frame_half, pose, options_.appearance_min_correlation,
                                       options_.appearance_max_view_angle_deg);
      };
      est.appearance = score(refined.cam_from_world);
      // Every rival tried, not only the one the keypoints favour. The one that looks best may take
      // the pose's place only when it also looks clearly better than every other rival: on rig-a
      // seed 14 view 01 warp 80 (120 per view) three rivals agreed equally (77 %, the true pose
      // 100 %), and the swap took whichever came out a hair ahead, a quarter-turn alias.
      // An aligned pose is compared with its rivals and twin aligned as well (the better-looking of
      // each one's two poses): they stood on the same few keypoints, and unaligned they look worse
      // than they are (rig-a seed 13 view 07 warp 78, 120 per view: a clustered seed 5 % off,
      // aligned, 77 % agreeing; its rivals unaligned 72 %, the true pose 100 %).
      const auto looks = [&](const RigidTransform& pose) {
        AppearanceScore a = score(pose);
        if (est.appearance_aligned && !options_.patch_refinement) {
          const PatchAlignment aligned = align_on_patches(frame_half, pose, {}, {});
          if (aligned.aligned) {
            const AppearanceScore b = score(aligned.pose.cam_from_world);
            if (b.visible >= options_.appearance_min_visible && b.fraction() > a.fraction()) a = b;
          }
        }
        return a;
      };
      double runner_up = 0;
      for (const Rival& r : tried) {
        const AppearanceScore a = looks(r.cam_from_world);
        if (a.visible < options_.appearance_min_visible) continue;
        if (!best_looking || a.fraction() > est.rival_appearance.fraction()) {
          if (best_looking) runner_up = est.rival_appearance.fraction();
          best_looking = r;
          est.rival_appearance = a;
        } else {
          runner_up = std::max(runner_up, a.fraction());
        }
      }
      sole_best_looking = best_looking && est.rival_appearance.fraction() - runner_up >= options_.appearance_rival_margin;
      // The twin of step 3c fits the inliers worse, but a small planar patch of right
      // correspondences fits a pose far off nearly as well (rig-a seed 44 view 05 warp 31: a
      // ratio-test pose 80 deg off on 34 right inliers, 67 % agreeing, its twin, the true pose, 94 %).
      if (twin && est.appearance.visible >= options_.appearance_min_visible) {
        est.twin_appearance = looks(*twin);
        if (est.twin_appearance.visible >= options_.appearance_min_visible &&
            est.twin_appearance.fraction() - est.appearance.fraction() >= options_.appearance_rival_margin) {
          est.reason = TrackingReason::kAmbiguousPose;
        }
      }
      if (best_looking && est.appearance.visible >= options_.appearance_min_visible &&
          est.rival_appearance.fraction() - est.appearance.fraction() >= options_.appearance_rival_margin) {
        est.reason = TrackingReason::kAmbiguousPose;
        rival_looks_better = true;
      }
      // An aligned pose (step 3c') stood on keypoints too few or too bunched to pin it, and the
      // patches align an alias of a repetitive pattern as readily as the true pose (rig-a seed 22
      // view 04 warp 107: a quarter-turn alias, aligned, agreed on 95 %, its rival on 100 %): it
      // must look clearly better than its rivals and twin, not merely no worse.
      if (est.appearance_aligned && !leads_in_appearance(est, options_)) est.reason = TrackingReason::kAmbiguousPose;
      timer.lap(est.timings, "appearance");
    }
    // The rival leads by so much that it, not the winner, may be the pose (rig-a: a winner
    // shifted by whole squares explains 183 of the 365 map points it puts in view, its rival, the
    // true pose, 157 of 217). It is finished as a pose of its own, as strictly as one from
    // clustered candidates, and with no further swap: kept only if it then stands on its own.
    // Only a rival that alone refutes the winner: two of different turns both leading it say the
    // evidence singles out no pose (rig-a seed 14 view 01 warp 80, 120 per view: a winner 0.4 deg
    // / 5.1 % off led by its shifted rival, the true pose, and by its quarter turn, an alias, which
    // led further; swapped, the alias stood against its own rivals and was posed 90 deg off).
    // A rival that the frame's appearance prefers (step 3e) is finished the same way.
    const bool refuted_by_keypoints = rival && rival->margin() <= -options_.rival_sigmas &&
                                      (!options_.rival_swap_needs_sole_leader || rival->leading == 1);
    const bool refuted_by_appearance = rival_looks_better && sole_best_looking;
    if (rival && may_swap && options_.rival_swap && (refuted_by_keypoints || refuted_by_appearance)) {
      const Rival& taken = refuted_by_appearance ? *best_looking : *rival;
      // Under the winner's descriptor cap (from ratio-tested matches, the tighter scale), or where
      // that lets too few through for a pose, under the rival's own: an alias on near-identical
      // corners can have a far tighter cap than the true pose's matches meet (rig-a pair 1 -> 2: a
      // quarter-turn alias whose cap of 0.068 let 3 of them through).
      GuidedPose s = guided_pose(keypoints, descriptors, taken.cam_from_world, max_distance,
                                 static_cast<std::size_t>(options_.min_inliers));
      if (s.pose.inliers.empty() && taken.guided_cap > max_distance) {
        s = guided_pose(keypoints, descriptors, taken.cam_from_world, taken.guided_cap,
                        static_cast<std::size_t>(options_.min_inliers));
      }
      if (!s.pose.inliers.empty()) {
        // Its own trace, kept only with the pose: a refused swap leaves the winner's as it was.
        std::optional<PoseTrace> swap_trace;
        if (trace) swap_trace = *trace;
        PoseEstimate swapped =
            finish_pose(keypoints, descriptors, frame, rival_candidates, std::move(s.pose), std::move(s.matches),
                        std::move(s.points), std::move(s.pixels), est, swap_trace ? &*swap_trace : nullptr, timer,
                        true, false);
        // The pose that replaces a refuted one must itself lead its own best rival (seed 5 of the
        // rig-a warps: a winner 44 deg off, refuted by a rival 97 deg off, whose refinement then
        // stood 1.3 sigmas behind a rival of its own). With no rival found (both counts 0)
        // nothing says it leads, and the frame keeps the refusal.
        // Swapped in on appearance alone, it must itself look clearly better than its own best
        // rival and its twin: where the winner was a few percent off (and so agreed poorly), the
        // best-looking rival could be an alias that merely agreed by chance (rig-a seed 12 view 06
        // warp 15, 120 per view: a winner 4.4 % off swapped for its half turn, 45 % agreeing
        // against its twin's 46 %).
        const bool leads = refuted_by_keypoints ? swapped.winner_only > swapped.rival_only
                                                : leads_in_appearance(swapped, options_);
        if (swapped.cam_from_world && leads) {
          swapped.rival_swapped = true;
          if (trace) {
            *trace = std::move(*swap_trace);
            trace->rival_swapped = true;
          }
          return swapped;
        }
      }
    }
  }
  est.inliers = static_cast<int>(refined.inliers.size());
  est.rms_px = refined.rms_px;
  if (trace) {
    for (const Match& m : final_matches) trace->final_pairs.emplace_back(m.frame, m.map);
    trace->final_inliers = refined.inliers;
  }
  if (est.reason != TrackingReason::kNone) return est;
  est.cam_from_world = refined.cam_from_world;
  for (int i : refined.inliers) {
    est.inlier_pixels.push_back(pixels[i]);
    est.inlier_points.push_back(points[i]);
    est.inlier_map_indices.push_back(final_matches[i].map);
  }
  return est;
}

}  // namespace gridlight

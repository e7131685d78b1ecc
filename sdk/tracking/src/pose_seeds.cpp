// Poses from weak evidence: guided matching around a pose, a weak RANSAC seed grown by guided
// matching (step 2c), seeds from clusters of similar candidate matches (step 2d).
#include "gridlight/tracking/pose_estimator.hpp"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>

#include "pose_solving.hpp"
#include "similarity_votes.hpp"

namespace gridlight {

using namespace detail;  // the estimator's private pieces (pose_solving.hpp)

std::vector<PoseEstimator::Match> PoseEstimator::guided_match(const std::vector<cv::KeyPoint>& keypoints,
                                                             const cv::Mat& descriptors,
                                                             const RigidTransform& cam_from_world,
                                                             float max_distance) const {
  const SurfaceMap& map = *map_;
  std::vector<cv::Point2f> projected;
  cv::projectPoints(map.points, cam_from_world.rodrigues(), cam_from_world.t, K_of(map.camera),
                    map.camera.distortion_mat(), projected);
  // One radius for every map point: the pose is an accepted one, not a weak seed.
  const std::vector<double> radius(projected.size(), options_.guided_radius_px);
  return guided_match_radii(keypoints, descriptors, cam_from_world, projected, radius, options_.guided_radius_px,
                            max_distance);
}

PoseEstimator::GuidedPose PoseEstimator::guided_pose(const std::vector<cv::KeyPoint>& keypoints,
                                                     const cv::Mat& descriptors, const RigidTransform& start,
                                                     float max_distance, std::size_t min_matches) const {
  GuidedPose g;
  g.matches = guided_match(keypoints, descriptors, start, max_distance);
  if (g.matches.size() < min_matches) return g;
  correspondences(g.matches, keypoints, g.points, g.pixels);
  g.pose = refine_pose(g.points, g.pixels, map_->camera, start, options_.ransac_threshold_px, options_.lm_iterations);
  return g;
}

std::vector<PoseEstimator::Match> PoseEstimator::guided_match_radii(const std::vector<cv::KeyPoint>& keypoints,
                                                                   const cv::Mat& descriptors,
                                                                   const RigidTransform& cam_from_world,
                                                                   const std::vector<cv::Point2f>& projected,
                                                                   const std::vector<double>& radius, double max_radius,
                                                                   float max_distance) const {
  const SurfaceMap& map = *map_;
  const cv::Size image = map.camera.image_size;
  const KeypointGrid grid(keypoints, image, max_radius);
  std::vector<Match> out;
  for (std::size_t j = 0; j < projected.size(); ++j) {
    if (!(radius[j] > 0)) continue;
    const cv::Vec3d pc = cam_from_world.apply(cv::Vec3d(map.points[j].x, map.points[j].y, map.points[j].z));
    const cv::Point2f& p = projected[j];
    if (!(pc[2] > 0) || p.x < 0 || p.y < 0 || p.x >= image.width || p.y >= image.height) continue;
    // The ratio is taken among the local candidates of the map point's sign: a checkerboard corner
    // has look-alikes all over the board, but rarely a second one within a few pixels.
    float best = 1e30f, second = 1e30f;
    int best_i = -1;
    grid.near_within(p, radius[j] * radius[j], [&](int i) {
      if (options_.laplacian_sign_culling && sign_bucket(keypoints[i]) != sign_bucket(map.keypoints[j])) return false;
      const float d = descriptor_distance(descriptors.row(i), static_cast<int>(j));
      if (d < best) {
        second = best;
        best = d;
        best_i = i;
      } else if (d < second) {
        second = d;
      }
      return false;
    });
    if (best_i < 0 || best > max_distance || !(best < options_.guided_ratio * second || second == 1e30f)) continue;
    out.push_back({best_i, static_cast<int>(j), best});
  }
  // A frame keypoint serves one map point: the closest in descriptor.
  return closest_per_key(out, [](const Match& m) { return m.frame; });
}

PoseEstimator::WeakSeedPose PoseEstimator::weak_seed_pose(const std::vector<cv::KeyPoint>& keypoints,
                                                          const cv::Mat& descriptors, const RefinedPose& seed,
                                                          const std::vector<cv::Point3f>& seed_points,
                                                          const std::vector<cv::Point2f>& seed_pixels,
                                                          float max_distance) const {
  const SurfaceMap& map = *map_;
  WeakSeedPose out;
  RigidTransform pose = seed.cam_from_world;
  // The pose's covariance from the points it stands on, at their own RMS (no less than half a
  // pixel: five points can fit a wrong pose to 0.1 px).
  std::vector<cv::Point3f> basis_points = seed_points;
  double noise_px = std::max(seed.rms_px, 0.5);
  const double max_r = options_.weak_radius_max_px;
  for (int round = 0; round < options_.weak_rounds; ++round) {
    cv::Mat covariance;
    {
      std::vector<cv::Point2f> proj;
      cv::Mat jacobian;
      cv::projectPoints(basis_points, pose.rodrigues(), pose.t, K_of(map.camera), map.camera.distortion_mat(), proj,
                        jacobian);
      const cv::Mat J = jacobian.colRange(0, 6);
      if (cv::invert(J.t() * J, covariance, cv::DECOMP_SVD) < 1e-12) return out;
      covariance *= noise_px * noise_px;
    }
    std::vector<cv::Point2f> projected;
    cv::Mat jacobian;
    cv::projectPoints(map.points, pose.rodrigues(), pose.t, K_of(map.camera), map.camera.distortion_mat(), projected,
                      jacobian);
    std::vector<double> radius(projected.size(), 0.0);
    for (std::size_t j = 0; j < projected.size(); ++j) {
      const cv::Mat Jj = jacobian(cv::Rect(0, 2 * static_cast<int>(j), 6, 2));
      const cv::Mat S = Jj * covariance * Jj.t();
      const double a = S.at<double>(0, 0), b = S.at<double>(0, 1), d = S.at<double>(1, 1);
      const double largest = 0.5 * (a + d) + std::sqrt(0.25 * (a - d) * (a - d) + b * b);
      const double r = options_.weak_radius_base_px + options_.weak_radius_sigmas * std::sqrt(std::max(0.0, largest));
      // Beyond the cap the seed does not say where the point is; matching there is guessing.
      radius[j] = std::isfinite(r) && r <= max_r ? r : 0.0;
    }
    std::vector<Match> guided =
        guided_match_radii(keypoints, descriptors, pose, projected, radius, max_r, max_distance);
    out.guided = static_cast<int>(guided.size());
    // Every round stands on weak_min_inliers: letting early rounds grow from 15 gave gross pair
    // poses (1 to 2 of 56 on rig-a).
    if (static_cast<int>(guided.size()) < options_.weak_min_inliers) return out;
    std::vector<cv::Point3f> g_points;
    std::vector<cv::Point2f> g_pixels;
    correspondences(guided, keypoints, g_points, g_pixels);
    // RANSAC again: the guided matches near a seed that is a little off hold wrong neighbours,
    // which LM alone would average in. Starting from the seed keeps it local.
    cv::Mat rvec(pose.rodrigues()), tvec(pose.t), inliers;
    bool found = false;
    try {
      found = cv::solvePnPRansac(g_points, g_pixels, K_of(map.camera), map.camera.distortion_mat(), rvec, tvec, true,
                                 options_.ransac_iterations, static_cast<float>(options_.ransac_threshold_px),
                                 options_.ransac_confidence, inliers, solver_flag(options_.solver));
    } catch (const cv::Exception&) {
      found = false;
    }
    RigidTransform start = pose;
    if (found && cv::checkRange(rvec) && cv::checkRange(tvec)) {
      start = RigidTransform::from_rodrigues(cv::Vec3d(rvec), cv::Vec3d(tvec));
    }
    RefinedPose refined = refine_pose(g_points, g_pixels, map.camera, start,
                                  options_.ransac_threshold_px, options_.lm_iterations);
    const RefinedPose from_seed = refine_pose(g_points, g_pixels, map.camera, pose,
                                  options_.ransac_threshold_px, options_.lm_iterations);
    if (from_seed.inliers.size() > refined.inliers.size()) refined = from_seed;
    if (static_cast<int>(refined.inliers.size()) < options_.weak_min_inliers) return out;
    pose = refined.cam_from_world;
    noise_px = std::max(refined.rms_px, 0.5);
    basis_points.clear();
    for (int i : refined.inliers) basis_points.push_back(g_points[i]);
    out.pose = std::move(refined);
    out.matches = std::move(guided);
    out.points = std::move(g_points);
    out.pixels = std::move(g_pixels);
  }
  // The guided pose must still be the seed's: most seed inliers stay inliers (a seed of five may
  // hold one wrong match, which the right pose drops).
  const std::vector<double> r = residuals(seed_points, seed_pixels, map.camera, out.pose.cam_from_world);
  const auto kept = std::count_if(r.begin(), r.end(), [&](double x) { return x < options_.ransac_threshold_px; });
  out.kept = static_cast<double>(kept) >= options_.weak_seed_kept_fraction * static_cast<double>(r.size());
  return out;
}

PoseEstimator::WeakSeedPose PoseEstimator::cluster_seed_pose(const std::vector<cv::KeyPoint>& keypoints,
                                                             const cv::Mat& descriptors,
                                                             const std::vector<Match>& candidates,
                                                             int* clusters_tried, TrackingReason* refusal) const {
  const SurfaceMap& map = *map_;
  const cv::Size image = map.camera.image_size;
  std::vector<std::pair<int, int>> pairs;
  pairs.reserve(candidates.size());
  for (const Match& c : candidates) pairs.emplace_back(c.map, c.frame);
  const detail::SimilarityVoteBins bins{options_.cluster_turn_bin_deg, options_.cluster_scale_bin,
                                        options_.cluster_position_bin_fraction * std::max(image.width, image.height)};
  const std::vector<std::vector<int>> clusters =
      detail::similarity_clusters(map.keypoints, keypoints, pairs, cv::Point2f(image.width * 0.5f, image.height * 0.5f),
                                  bins, options_.cluster_peaks, options_.cluster_seed_inliers);
  const double side =
      options_.weak_seed_spread_fraction * std::min(image.width, image.height);
  std::vector<std::pair<int, RigidTransform>> seeds;  // candidate support and pose of every seed and grown pose
  WeakSeedPose best;
  int best_support = -1;
  *refusal = TrackingReason::kNone;
  for (const std::vector<int>& cluster : clusters) {
    // One pair per frame keypoint and per map point, the closest in descriptor first.
    std::vector<int> order = cluster;
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return candidates[a].distance != candidates[b].distance ? candidates[a].distance < candidates[b].distance : a < b;
    });
    std::vector<char> frame_used(keypoints.size(), 0), map_used(map.points.size(), 0);
    std::vector<Match> picked;
    for (int k : order) {
      const Match& c = candidates[k];
      if (frame_used[c.frame] || map_used[c.map]) continue;
      frame_used[c.frame] = map_used[c.map] = 1;
      picked.push_back(c);
    }
    if (static_cast<int>(picked.size()) < options_.cluster_seed_inliers) continue;
    ++*clusters_tried;
    std::vector<cv::Point3f> points;
    std::vector<cv::Point2f> pixels;
    correspondences(picked, keypoints, points, pixels);
    // No more iterations than finding the smallest usable seed (cluster_seed_inliers of these
    // pairs, the lowest inlier share a seed can have) at the RANSAC confidence needs: a small
    // cluster (most chance bins of a frame with nothing to match hold 12-26 pairs) is done sooner.
    const double share = static_cast<double>(options_.cluster_seed_inliers) / static_cast<double>(picked.size());
    const double all_inliers = std::pow(share, 4);  // AP3P / P3P draw 4 points, EPnP more: a lower bound
    const int needed = all_inliers >= 1 ? 1
                       : static_cast<int>(std::ceil(std::log(1 - options_.ransac_confidence) / std::log(1 - all_inliers)));
    const int iterations = std::max(1, std::min(options_.cluster_ransac_iterations, needed));
    cv::Mat rvec, tvec, inliers;
    bool found = false;
    try {
      found = cv::solvePnPRansac(points, pixels, K_of(map.camera), map.camera.distortion_mat(), rvec, tvec, false,
                                 iterations, static_cast<float>(options_.ransac_threshold_px),
                                 options_.ransac_confidence, inliers, solver_flag(options_.solver));
    } catch (const cv::Exception&) {
      found = false;
    }
    if (!found || inliers.rows < options_.cluster_seed_inliers || !cv::checkRange(rvec) || !cv::checkRange(tvec)) {
      continue;
    }
    RefinedPose seed = refine_pose(points, pixels, map.camera,
                                   RigidTransform::from_rodrigues(cv::Vec3d(rvec), cv::Vec3d(tvec)),
                                   options_.ransac_threshold_px, options_.lm_iterations);
    // cv::solvePnPRansac ends with EPnP on its inliers, which on a planar set can land far off
    // (32 RANSAC inliers, 9 left after LM, on a rig-a warp): those inliers are solved again by
    // SQPnP, and that pose is the seed when LM keeps more of them from it.
    if (seed.inliers.size() < static_cast<std::size_t>(inliers.rows)) {
      std::optional<RefinedPose> again = resolve_by_sqpnp(points, pixels, inliers, map.camera,
                                                          options_.ransac_threshold_px, options_.lm_iterations);
      if (again && again->inliers.size() > seed.inliers.size()) seed = std::move(*again);
    }
    // A seed LM keeps (almost) whole. Every such seed is a pose the frame's candidates argue for.
    if (static_cast<int>(seed.inliers.size()) < options_.cluster_seed_inliers ||
        static_cast<double>(seed.inliers.size()) < options_.min_refined_fraction * inliers.rows) {
      continue;
    }
    // On a checkerboard a corner's orientation is ambiguous by a half turn, so the board's
    // symmetric alias gathers a cluster as well as the true pose, and guided matching finds
    // look-alikes for either. What tells them apart is how many frame keypoints have the pose's
    // map point among their few nearest descriptors (candidate support).
    seeds.push_back({static_cast<int>(candidate_support(keypoints, candidates, seed.cam_from_world).size()),
                     seed.cam_from_world});
    const SeedPairs pairs_of_seed = seed_pairs(seed, points, pixels, picked, side, options_.guided_distance_factor);
    if (!pairs_of_seed.spread) continue;
    WeakSeedPose grown = weak_seed_pose(keypoints, descriptors, seed, pairs_of_seed.points, pairs_of_seed.pixels,
                                        pairs_of_seed.max_distance);
    // A seed of min_inliers stands as a pose of its own when it does not grow, as a ratio-test
    // RANSAC pose of that many would (rig-a: a true seed of 28 inliers found 25 guided matches,
    // under the 30 growth needs, and an alias was posed in its place).
    if (!grown.kept && static_cast<int>(seed.inliers.size()) >= options_.min_inliers) {
      grown.kept = true;
      grown.pose = seed;
      grown.matches = picked;
      grown.points = points;
      grown.pixels = pixels;
    }
    if (!grown.kept) continue;
    const int support = static_cast<int>(candidate_support(keypoints, candidates, grown.pose.cam_from_world).size());
    seeds.push_back({support, grown.pose.cam_from_world});
    if (support > best_support) {
      best_support = support;
      best = std::move(grown);
    }
  }
  if (best_support < 0) return {};
  // A distinct pose, grown or not, with nearly the winner's support makes the choice a guess.
  // Distinct: it moves the winner's inliers by more than cluster_distinct_px (median), which a
  // turned or a shifted alias does and a less precise seed of the same pose does not.
  std::vector<cv::Point3f> best_points;
  std::vector<cv::Point2f> best_pixels;
  for (int i : best.pose.inliers) {
    best_points.push_back(best.points[i]);
    best_pixels.push_back(best.pixels[i]);
  }
  for (const auto& [support, pose] : seeds) {
    std::vector<double> moved = residuals(best_points, best_pixels, map.camera, pose);
    std::nth_element(moved.begin(), moved.begin() + moved.size() / 2, moved.end());
    if (moved[moved.size() / 2] > options_.cluster_distinct_px && support >= options_.cluster_support_ratio * best_support) {
      *refusal = TrackingReason::kAmbiguousPose;
      return {};
    }
  }
  // A shifted alias of a repetitive pattern (the board moved by whole squares) can gather the
  // fullest cluster when the true view is mostly out of the frame; it puts many map points in
  // view that the frame does not show (rig-a: 100 of 254 explained, the true pose 78 of 125).
  // Faint keypoints repeat too seldom for that count (right clustered poses of rig-a view 09
  // explain 40-67 %): with patch_refinement the patches judge the pose instead (steps 3c'', 3e).
  if (!options_.patch_refinement) {
    const Evidence own = evidence(keypoints, best.pose.cam_from_world);
    if (own.explained < options_.cluster_min_explained_fraction * own.in_view) {
      *refusal = TrackingReason::kLowInlierRatio;
      return {};
    }
  }
  return best;
}

}  // namespace gridlight

// The evidence for a pose (map points it puts on a frame keypoint) and the search for its best
// rival (step 3d): the poses a repetitive scene could also explain the frame with.
#include "gridlight/tracking/pose_estimator.hpp"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <climits>
#include <cmath>
#include <unordered_map>

#include "plane_fit.hpp"
#include "pose_solving.hpp"

namespace gridlight {

using namespace detail;  // the estimator's private pieces (pose_solving.hpp)

PoseEstimator::Evidence PoseEstimator::evidence(const std::vector<cv::KeyPoint>& keypoints,
                                                const RigidTransform& cam_from_world,
                                                std::vector<uchar>* explained) const {
  const SurfaceMap& map = *map_;
  std::vector<cv::Point2f> projected;
  cv::projectPoints(map.points, cam_from_world.rodrigues(), cam_from_world.t, K_of(map.camera),
                    map.camera.distortion_mat(), projected);
  const double r = options_.evidence_radius_px;
  const cv::Size image = map.camera.image_size;
  const KeypointGrid grid(keypoints, image, r);
  Evidence out;
  if (explained) explained->assign(projected.size(), 0);
  for (std::size_t j = 0; j < projected.size(); ++j) {
    const cv::Vec3d pc = cam_from_world.apply(cv::Vec3d(map.points[j].x, map.points[j].y, map.points[j].z));
    const cv::Point2f& p = projected[j];
    // Only where a keypoint could have been detected: the detector skips a border about as wide.
    if (!(pc[2] > 0) || p.x < r || p.y < r || p.x >= image.width - r || p.y >= image.height - r) continue;
    ++out.in_view;
    if (explained) (*explained)[j] = 1;
    bool found = false;
    grid.near(p, [&](int i) {
      found = !options_.laplacian_sign_culling || sign_bucket(keypoints[i]) == sign_bucket(map.keypoints[j]);
      return found;
    });
    out.explained += found;
    if (explained && found) (*explained)[j] = 2;
  }
  return out;
}

std::optional<PoseEstimator::Rival> PoseEstimator::best_rival(const std::vector<cv::KeyPoint>& keypoints,
                                                              const cv::Mat& descriptors,
                                                              const std::vector<Match>& candidates,
                                                              const RigidTransform& winner,
                                                              const std::vector<cv::Point3f>& inlier_points,
                                                              float max_distance,
                                                              const std::vector<uchar>& winner_flags,
                                                              PoseTrace* trace, std::vector<Rival>* tried) const {
  const SurfaceMap& map = *map_;
  if (inlier_points.size() < 4 || candidates.empty()) return std::nullopt;
  // The twin test's notion of planar; its default when that test is turned off (a turn about the
  // normal is a symmetry only of a plane, whatever the twin test does).
  const double thickness = options_.planar_thickness_fraction > 0 ? options_.planar_thickness_fraction : 0.15;
  const PlaneFit plane = fit_plane(inlier_points);
  if (!plane.thin(thickness)) return std::nullopt;
  // The inliers' plane (world frame): centroid and normal, and an in-plane basis.
  const cv::Vec3d c = plane.centroid, e1 = plane.axis(0);
  const cv::Vec3d n = cv::normalize(plane.axis(2));
  const cv::Vec3d u = cv::normalize(e1 - n * n.dot(e1)), v = n.cross(u);
  // Vote bins of two inlier thresholds on the plane at the median depth: a right pair's shift
  // differs from its rivals' by its keypoint error only.
  const double bin = 2.0 * options_.ransac_threshold_px * median_depth(winner, inlier_points) / map.camera.fx;
  if (!(bin > 0)) return std::nullopt;
  // Every frame keypoint back-projected onto the plane under the winner: the winner and a
  // symmetric alias put the plane in the same place, so these points serve every rival.
  std::vector<cv::Point2f> pixels, normalized;
  for (const cv::KeyPoint& kp : keypoints) pixels.push_back(kp.pt);
  cv::undistortPoints(pixels, normalized, K_of(map.camera), map.camera.distortion_mat());
  const RigidTransform world_from_cam = winner.inverse();
  const cv::Vec3d centre = world_from_cam.t;
  std::vector<cv::Vec2d> on_plane(keypoints.size());
  std::vector<uchar> hits(keypoints.size(), 0);
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    const cv::Vec3d d = world_from_cam.R * cv::Vec3d(normalized[i].x, normalized[i].y, 1.0);
    const double denom = n.dot(d);
    if (std::abs(denom) < 0.26 * cv::norm(d)) continue;  // within 15 deg of grazing
    const double s = n.dot(c - centre) / denom;
    if (!(s > 0)) continue;
    const cv::Vec3d b = centre + s * d - c;
    on_plane[i] = {b.dot(u), b.dot(v)};
    hits[i] = 1;
  }
  // Map points on the plane (within the vote bin), in plane coordinates.
  std::vector<cv::Vec2d> map_plane(map.points.size());
  std::vector<uchar> map_on(map.points.size(), 0);
  for (std::size_t j = 0; j < map.points.size(); ++j) {
    const cv::Vec3d x = cv::Vec3d(map.points[j].x, map.points[j].y, map.points[j].z) - c;
    if (std::abs(x.dot(n)) > bin) continue;
    map_plane[j] = {x.dot(u), x.dot(v)};
    map_on[j] = 1;
  }
  std::optional<Rival> best;
  int leading = 0;
  for (int turn = 0; turn < 4; ++turn) {
    const double angle = turn * CV_PI / 2;
    const double ca = std::cos(angle), sa = std::sin(angle);
    // The rival maps a plane point X to the winner's view of turn(X) + shift, turn about c: a frame
    // keypoint at plane point B votes shift = turn^-1(B) - X for each of its candidate map points X.
    std::vector<cv::Vec2d> shift(candidates.size());
    std::vector<cv::Point> cell(candidates.size(), cv::Point(INT_MIN, INT_MIN));
    int x0 = INT_MAX, y0 = INT_MAX, x1 = INT_MIN, y1 = INT_MIN;
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      const Match& m = candidates[k];
      if (!hits[m.frame] || !map_on[m.map]) continue;
      const cv::Vec2d& b = on_plane[m.frame];
      const cv::Vec2d back(ca * b[0] + sa * b[1], -sa * b[0] + ca * b[1]);
      shift[k] = back - map_plane[m.map];
      const double fx = std::floor(shift[k][0] / bin), fy = std::floor(shift[k][1] / bin);
      if (!(std::abs(fx) < 1e5 && std::abs(fy) < 1e5)) continue;  // a ray nearly along the plane
      cell[k] = cv::Point(static_cast<int>(fx), static_cast<int>(fy));
      x0 = std::min(x0, cell[k].x), x1 = std::max(x1, cell[k].x);
      y0 = std::min(y0, cell[k].y), y1 = std::max(y1, cell[k].y);
    }
    if (x0 > x1) continue;
    // Counts on a dense grid with a one-bin border, then their 3x3 sums: the bin whose
    // neighbourhood holds the most votes, the winner's own (turn 0, no shift) excepted.
    const int gw = x1 - x0 + 3, gh = y1 - y0 + 3;
    if (static_cast<double>(gw) * gh > 4e6) continue;  // shifts spread over metres: no pattern
    std::vector<int> counts(static_cast<std::size_t>(gw) * gh, 0), rows(counts.size(), 0);
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      if (cell[k].x != INT_MIN) ++counts[static_cast<std::size_t>(cell[k].y - y0 + 1) * gw + (cell[k].x - x0 + 1)];
    }
    for (int gy = 0; gy < gh; ++gy) {
      for (int gx = 1; gx < gw - 1; ++gx) {
        const std::size_t i = static_cast<std::size_t>(gy) * gw + gx;
        rows[i] = counts[i - 1] + counts[i] + counts[i + 1];
      }
    }
    int best_x = 0, best_y = 0, best_count = 0;
    for (int gx = 1; gx < gw - 1; ++gx) {
      for (int gy = 1; gy < gh - 1; ++gy) {
        const std::size_t i = static_cast<std::size_t>(gy) * gw + gx;
        if (counts[i] == 0) continue;
        const int sum = rows[i - gw] + rows[i] + rows[i + gw];
        if (sum <= best_count) continue;
        const int bx = gx - 1 + x0, by = gy - 1 + y0;
        if (turn == 0 && std::hypot(bx + 0.5, by + 0.5) < 3.0) continue;
        best_count = sum, best_x = bx, best_y = by;
      }
    }
    if (best_count < options_.seed_inliers) continue;
    std::vector<cv::Point3f> r_points;
    std::vector<cv::Point2f> r_pixels;
    std::vector<float> r_distances;
    cv::Vec2d mean_shift(0, 0);
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      if (cell[k].x == INT_MIN || std::abs(cell[k].x - best_x) > 1 || std::abs(cell[k].y - best_y) > 1) continue;
      r_points.push_back(map.points[candidates[k].map]);
      r_pixels.push_back(keypoints[candidates[k].frame].pt);
      r_distances.push_back(candidates[k].distance);
      mean_shift += shift[k];
    }
    mean_shift *= 1.0 / r_points.size();
    // world -> world: X -> c + turn(X - c + shift), then the winner's camera.
    const cv::Matx33d turn_R = rotation_from_rodrigues(n * angle);
    const cv::Vec3d shift3 = mean_shift[0] * u + mean_shift[1] * v;
    const RigidTransform motion{turn_R, c + turn_R * (shift3 - c)};
    RefinedPose rival = refine_pose(r_points, r_pixels, map.camera, winner * motion,
                                  options_.ransac_threshold_px, options_.lm_iterations);
    if (static_cast<int>(rival.inliers.size()) < options_.seed_inliers) continue;
    std::vector<float> support;
    for (int i : rival.inliers) support.push_back(r_distances[i]);
    float own_cap = descriptor_cap(std::move(support), options_.guided_distance_factor);
    GuidedPose g = guided_pose(keypoints, descriptors, rival.cam_from_world, max_distance, 4);
    if (g.pose.inliers.size() > rival.inliers.size()) {
      rival = std::move(g.pose);
      std::vector<float> guided;
      for (int i : rival.inliers) guided.push_back(g.matches[i].distance);
      own_cap = descriptor_cap(std::move(guided), options_.guided_distance_factor);
    }
    // A rival that converged back onto the winner is the winner.
    const double moved = cv::norm(rival.cam_from_world.inverse().t - centre);
    if (rotation_angle_between(rival.cam_from_world.R, winner.R) < 1.0 * CV_PI / 180.0 && moved < bin) continue;
    // Both poses are judged on the map points both put in view: a rival turned or shifted over a
    // partial view brings map points into the image that the winner rightly leaves outside, and
    // those land on the visible part of the pattern.
    std::vector<uchar> flags;
    const Evidence e = evidence(keypoints, rival.cam_from_world, &flags);
    Rival candidate{rival.cam_from_world, e, turn * 90.0, 0, 0};
    candidate.guided_cap = own_cap;
    for (std::size_t j = 0; j < flags.size(); ++j) {
      if (flags[j] == 0 || winner_flags[j] == 0) continue;
      candidate.winner_only += winner_flags[j] == 2 && flags[j] != 2;
      candidate.rival_only += flags[j] == 2 && winner_flags[j] != 2;
    }
    if (trace) {
      trace->rival_tries.push_back({turn * 90.0, best_count, static_cast<int>(rival.inliers.size()),
                                    e.explained, candidate.winner_only, candidate.rival_only, rival.cam_from_world});
    }
    if (candidate.margin() <= -options_.rival_sigmas) ++leading;
    if (tried) tried->push_back(candidate);
    if (!best || candidate.margin() < best->margin()) best = candidate;
  }
  if (best) best->leading = leading;
  return best;
}

std::vector<PoseEstimator::Match> PoseEstimator::candidate_support(const std::vector<cv::KeyPoint>& keypoints,
                                                                   const std::vector<Match>& candidates,
                                                                   const RigidTransform& cam_from_world) const {
  const SurfaceMap& map = *map_;
  std::vector<cv::Point2f> projected;
  cv::projectPoints(map.points, cam_from_world.rodrigues(), cam_from_world.t, K_of(map.camera),
                    map.camera.distortion_mat(), projected);
  const double t2 = options_.ransac_threshold_px * options_.ransac_threshold_px;
  // The nearest candidate within the threshold, one per map point, then one per frame keypoint.
  std::unordered_map<int, std::pair<double, std::size_t>> by_map;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const Match& m = candidates[c];
    const cv::Point2f d = keypoints[m.frame].pt - projected[m.map];
    const double r2 = static_cast<double>(d.x) * d.x + static_cast<double>(d.y) * d.y;
    if (!(r2 < t2)) continue;
    auto it = by_map.find(m.map);
    if (it == by_map.end() || r2 < it->second.first) by_map[m.map] = {r2, c};
  }
  std::unordered_map<int, std::pair<double, std::size_t>> by_frame;
  for (const auto& entry : by_map) {
    const std::pair<double, std::size_t>& best = entry.second;
    const int frame = candidates[best.second].frame;
    auto it = by_frame.find(frame);
    if (it == by_frame.end() || best.first < it->second.first) by_frame[frame] = best;
  }
  std::vector<std::size_t> kept;
  for (const auto& [frame, best] : by_frame) kept.push_back(best.second);
  std::sort(kept.begin(), kept.end());  // deterministic order: the hash maps' is not
  std::vector<Match> out;
  for (std::size_t c : kept) out.push_back(candidates[c]);
  return out;
}

}  // namespace gridlight

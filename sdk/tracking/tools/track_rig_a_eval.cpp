// Real-data tracking evaluation on shared/data/procam/rig-a, through the product path: each view
// is scanned by the structured-light Scanner (colorGridNN.png) and its map anchored on that scan,
// with the white-light frame lightGridNN.png as the reference.
//
//  rotation  For views 01-10, the white-light frame warped by a pure camera rotation R (K R K^-1
//            with the camera's distortion: cv::undistortPoints, cv::projectPoints, cv::remap);
//            ground truth [R | 0]. Rotations: yaw and pitch uniform in +-12 deg, roll uniform.
//  pairs     Scan view a (1-8), track lightGrid of every other view b on its own (independent);
//            ground truth cam_b_from_cam_a = T_b * inverse(T_a) from camRvecs/camTvecs.
//
//   gridlight_track_rig_a_eval [--mode rotation|pairs|both] [--per-view 120] [--seed 1] [--views 1,2,..]
//                              [--csv FILE] [--diagnose 1] [--ext-gap G] [--refined-fraction F]
//   --refined-fraction F  PoseEstimatorOptions::min_refined_fraction (0: off).
//   --planar-thickness F  PoseEstimatorOptions::planar_thickness_fraction (0: no twin test).
//   --second-opinion 0|1  PoseEstimatorOptions::second_opinion.
//   --weak-seed 0|1  PoseEstimatorOptions::weak_seed_guided (guided matching from a weak seed);
//                 --weak-seed-inliers N, --weak-min-inliers N, --weak-max-px R, --weak-kept F its
//                 weak_seed_inliers, weak_min_inliers, weak_radius_max_px, weak_seed_kept_fraction;
//                 --guided-rounds N  guided_rounds (1: the single guided pass of before);
//                 --weak-resolve 0|1  weak_seed_resolve (seeds re-solved by SQPnP);
//                 --weak-rounds N  weak_rounds.
//   --cluster 0|1  PoseEstimatorOptions::cluster_seed (seeds from clustered candidates, step 2d);
//                 --cluster-peaks N, --cluster-iterations N, --cluster-inliers N, --cluster-turn DEG,
//                 --cluster-scale F, --cluster-position F, --cluster-support F, --cluster-explained F,
//                 --cluster-rival Z its cluster_peaks, cluster_ransac_iterations, cluster_seed_inliers,
//                 cluster_turn_bin_deg, cluster_scale_bin, cluster_position_bin_fraction,
//                 cluster_support_ratio, cluster_min_explained_fraction, cluster_rival_sigmas.
//   --lm-iterations N  PoseEstimatorOptions::lm_iterations (20: OpenCV's default, the previous pipeline).
//   The previous pipeline as a whole: --weak-seed 0 --guided-rounds 1 --lm-iterations 20.
//   --ext-gap G   the map's plane extension gap in node spacings (0: off; SurfaceMapOptions).
//                 Rotation mode prints, per view, how far the map points lie from the board
//                 plane of the calibration (camRvecs/camTvecs), mesh and extended points apart.
//   --rival-sigmas Z  PoseEstimatorOptions::rival_sigmas (0: no rival search, the previous pipeline).
//   --rival-swap 0|1  PoseEstimatorOptions::rival_swap.
//   --swap-sole 0|1  PoseEstimatorOptions::rival_swap_needs_sole_leader.
//   --weak-strict 0|1  PoseEstimatorOptions::weak_seed_strict_rivals.
//   --quarter-turns 0|1  PoseEstimatorOptions::quarter_turns.
//   --max-pos-sigma P, --max-rot-sigma D, --strict-pos-sigma P  PoseEstimatorOptions::
//                 max_position_sigma_percent, max_rotation_sigma_deg, strict_max_position_sigma_percent.
//   --map-hessian H, --frame-hessian H, --frame-cap N  the SURF thresholds of the map and the
//                 frames, the frames' keypoint cap (SessionOptions::map_features, frame_features).
//                 A map built below the map threshold is tracked as faint (SessionOptions::faint).
//   --max-rms P, --min-inlier-ratio R  PoseEstimatorOptions::max_rms_px, min_inlier_ratio.
//   --evidence 1|2  per frame that passes the verdict (pairs: all; rotation: gross, refused or with
//                 a rival explaining half as much), the map points the pose and its best rival
//                 explain, and both errors; rotation: the distribution of rival / winner. 2: also
//                 every rival tried.
//   --appearance 0|1, --app-margin M  PoseEstimatorOptions::appearance_check, appearance_rival_margin;
//                 --app-corr C, --app-angle D the CSV's appearance columns' correlation and view
//                 angle; --app-contrast G, --app-max N, --app-stride S the map's patches
//                 (SurfaceMapOptions::appearance). The CSV gives the appearance of the pose, of the
//                 truth, and the estimate's own scores of pose, best-looking rival and twin.
//   --alignment 0|1, --align-px P, --align-min N, --align-fraction F, --align-radius R,
//                 --align-corr C, --align-curvature K, --align-peak M  step 3c' (appearance_alignment,
//                 alignment_threshold_px, alignment_min_patches, alignment_min_fraction, alignment.*).
//                 The CSV gives whether the pose was aligned, its located patches and those visible,
//                 and the patches located within 1 px of where the truth and the pose put them.
//   --one-thread 1  OpenCV and SURF on this thread only, so that the printed thread CPU time of
//                 track() is its one-core cost.
//   --diagnose 1  (rotation) per view, where the right matches are lost: map points with a frame
//                 keypoint at their true projection, their descriptor rank, how many of them are a
//                 quarter turn off the frame's usual angle difference and their rank when map
//                 descriptors may take their best quarter turn, and how many right ones the ratio
//                 test, RANSAC, refinement and the final (guided) inliers keep; then the frames
//                 with at least 6 / min_inliers right nearest neighbours and right ratio-test
//                 matches (a ceiling for what the steps after matching can pose), and how far the
//                 right nearest neighbours lie from their true projection.
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/core/error.hpp"
#include "gridlight/features/surf.hpp"
#include "gridlight/tracking/appearance_check.hpp"
#include "gridlight/tracking/pose_estimator.hpp"
#include "gridlight/tracking/session.hpp"
#include "rotated_view.hpp"

using namespace gridlight;

namespace {

bool g_diagnose = false;
bool g_evidence = false, g_evidence_tries = false, g_one_thread = false;
double g_rival_sigmas = -1;
int g_rival_swap = -1, g_swap_sole = -1;
int g_weak_strict = -1;
int g_quarter_turns = -1;
double g_map_hessian = -1, g_frame_hessian = -1, g_ransac_px = -1, g_max_rms = -1, g_min_ratio = -1;
int g_support_inliers = -1;
double g_refined_fraction = -1, g_planar_thickness = -1;
int g_second_opinion = -1;
int g_weak_seed = -1, g_weak_seed_inliers = -1, g_weak_min_inliers = -1, g_guided_rounds = -1;
double g_weak_max_px = -1, g_weak_kept = -1;
int g_weak_resolve = -1, g_lm_iterations = -1, g_weak_rounds = -1;
int g_cluster = -1, g_cluster_peaks = -1, g_cluster_iterations = -1, g_cluster_inliers = -1;
double g_cluster_turn = -1, g_cluster_scale = -1, g_cluster_position = -1, g_cluster_support = -1, g_cluster_explained = -1,
       g_cluster_rival = -1;
int g_frame_cap = -1, g_candidate_k = -1, g_seed_inliers = -1, g_min_inliers = -1;
int g_appearance = -1;
double g_app_margin = -1;
int g_alignment = -1, g_align_min = -1, g_align_radius = -1;
double g_align_px = -1, g_align_fraction = -1, g_align_corr = -1, g_align_curvature = -1, g_align_peak = -1;
double g_colocated_px = -1, g_max_sigma = -1, g_max_rot_sigma = -1, g_strict_sigma = -1, g_ext_gap = -1;

double g_app_contrast = 0;
int g_app_max = -1, g_app_stride = 0;
SessionOptions eval_options() {
  SessionOptions o;
  o.tracker.independent = true;
  if (g_map_hessian > 0) o.map_features.hessian_threshold = g_map_hessian;
  if (g_frame_hessian > 0) o.frame_features.hessian_threshold = g_frame_hessian;
  if (g_frame_cap > 0) o.frame_features.max_keypoints = g_frame_cap;
  if (g_ransac_px > 0) o.tracker.pose.ransac_threshold_px = g_ransac_px;
  if (g_max_rms > 0) o.tracker.pose.max_rms_px = g_max_rms;
  if (g_min_ratio >= 0) o.tracker.pose.min_inlier_ratio = g_min_ratio;
  if (g_candidate_k >= 0) o.tracker.pose.candidate_k = g_candidate_k;
  if (g_min_inliers > 0) o.tracker.pose.min_inliers = g_min_inliers;
  if (g_seed_inliers > 0) o.tracker.pose.seed_inliers = g_seed_inliers;
  if (g_support_inliers > 0) o.tracker.pose.min_support_inliers = g_support_inliers;
  if (g_colocated_px >= 0) o.tracker.pose.colocated_px = g_colocated_px;
  if (g_max_sigma >= 0) o.tracker.pose.max_position_sigma_percent = g_max_sigma;
  if (g_max_rot_sigma >= 0) o.tracker.pose.max_rotation_sigma_deg = g_max_rot_sigma;
  if (g_strict_sigma >= 0) o.tracker.pose.strict_max_position_sigma_percent = g_strict_sigma;
  if (g_appearance >= 0) o.tracker.pose.appearance_check = g_appearance != 0;
  if (g_app_margin > 0) o.tracker.pose.appearance_rival_margin = g_app_margin;
  if (g_alignment >= 0) o.tracker.pose.appearance_alignment = g_alignment != 0;
  if (g_align_min > 0) o.tracker.pose.alignment_min_patches = g_align_min;
  if (g_align_px > 0) o.tracker.pose.alignment_threshold_px = g_align_px;
  if (g_align_radius > 0) o.tracker.pose.alignment.search_radius = g_align_radius;
  if (g_align_fraction >= 0) o.tracker.pose.alignment_min_fraction = g_align_fraction;
  if (g_align_corr > 0) o.tracker.pose.alignment.min_correlation = g_align_corr;
  if (g_align_curvature > 0) o.tracker.pose.alignment.min_curvature = g_align_curvature;
  if (g_align_peak >= 0) o.tracker.pose.alignment.min_peak_margin = g_align_peak;
  if (g_ext_gap >= 0) o.map.extension_gap_spacings = g_ext_gap;
  if (g_app_contrast > 0) o.map.appearance.min_contrast = g_app_contrast;
  if (g_app_max >= 0) o.map.appearance.max_patches = g_app_max;
  if (g_app_stride > 0) o.map.appearance.stride = g_app_stride;
  if (g_refined_fraction >= 0) o.tracker.pose.min_refined_fraction = g_refined_fraction;
  if (g_planar_thickness >= 0) o.tracker.pose.planar_thickness_fraction = g_planar_thickness;
  if (g_second_opinion >= 0) o.tracker.pose.second_opinion = g_second_opinion != 0;
  if (g_rival_sigmas >= 0) o.tracker.pose.rival_sigmas = g_rival_sigmas;
  if (g_rival_swap >= 0) o.tracker.pose.rival_swap = g_rival_swap != 0;
  if (g_swap_sole >= 0) o.tracker.pose.rival_swap_needs_sole_leader = g_swap_sole != 0;
  if (g_weak_strict >= 0) o.tracker.pose.weak_seed_strict_rivals = g_weak_strict != 0;
  if (g_quarter_turns >= 0) o.tracker.pose.quarter_turns = g_quarter_turns != 0;
  if (g_weak_seed >= 0) o.tracker.pose.weak_seed_guided = g_weak_seed != 0;
  if (g_weak_seed_inliers > 0) o.tracker.pose.weak_seed_inliers = g_weak_seed_inliers;
  if (g_weak_min_inliers > 0) o.tracker.pose.weak_min_inliers = g_weak_min_inliers;
  if (g_weak_max_px > 0) o.tracker.pose.weak_radius_max_px = g_weak_max_px;
  if (g_weak_kept >= 0) o.tracker.pose.weak_seed_kept_fraction = g_weak_kept;
  if (g_guided_rounds > 0) o.tracker.pose.guided_rounds = g_guided_rounds;
  if (g_weak_resolve >= 0) o.tracker.pose.weak_seed_resolve = g_weak_resolve != 0;
  if (g_lm_iterations > 0) o.tracker.pose.lm_iterations = g_lm_iterations;
  if (g_weak_rounds > 0) o.tracker.pose.weak_rounds = g_weak_rounds;
  if (g_cluster >= 0) o.tracker.pose.cluster_seed = g_cluster != 0;
  if (g_cluster_peaks > 0) o.tracker.pose.cluster_peaks = g_cluster_peaks;
  if (g_cluster_iterations > 0) o.tracker.pose.cluster_ransac_iterations = g_cluster_iterations;
  if (g_cluster_inliers > 0) o.tracker.pose.cluster_seed_inliers = g_cluster_inliers;
  if (g_cluster_turn > 0) o.tracker.pose.cluster_turn_bin_deg = g_cluster_turn;
  if (g_cluster_scale > 0) o.tracker.pose.cluster_scale_bin = g_cluster_scale;
  if (g_cluster_position > 0) o.tracker.pose.cluster_position_bin_fraction = g_cluster_position;
  if (g_cluster_support > 0) o.tracker.pose.cluster_support_ratio = g_cluster_support;
  if (g_cluster_explained >= 0) o.tracker.pose.cluster_min_explained_fraction = g_cluster_explained;
  if (g_cluster_rival >= 0) o.tracker.pose.cluster_rival_sigmas = g_cluster_rival;
  if (g_one_thread) o.map_features.threads = o.frame_features.threads = 1;
  return o;
}

constexpr double kDeg = CV_PI / 180.0;
const std::string kDir = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/";

std::string view_file(const char* stem, int view) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s%02d.png", stem, view);
  return kDir + buf;
}

cv::Mat read(const std::string& path) {
  cv::Mat m = cv::imread(path, cv::IMREAD_COLOR);
  if (m.empty()) throw FileError(path, "", "cannot be read");
  return m;
}

// This thread's CPU time (OpenCV may run other threads; the estimator runs on this one).
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

struct Error {
  double rotation_deg = 0, translation_percent = 0;
};

Error pose_error(const RigidTransform& est, const RigidTransform& truth, double distance) {
  Error e;
  e.rotation_deg = rotation_angle_between(est.R, truth.R) / kDeg;
  e.translation_percent = 100.0 * cv::norm(est.inverse().t - truth.inverse().t) / distance;
  return e;
}

double scene_distance(const SurfaceMap& map) {
  std::vector<double> z;
  for (const auto& p : map.points) z.push_back(p.z);
  return median(z);
}

std::string reasons_summary(const std::map<std::string, int>& reasons) {
  std::string s;
  for (const auto& [r, n] : reasons) s += (s.empty() ? "" : ", ") + (r.empty() ? std::string("posed") : r) + " " + std::to_string(n);
  return s;
}

// Where the right matches of a warp are lost, counted against the true projection of every map
// point ([R | 0]): a frame keypoint within kHitPx of it is a potential correct match.
constexpr double kHitPx = 2.0;
struct LossCounts {
  int frames = 0;
  double potential = 0, potential_sign = 0, rank0 = 0, rank_lt5 = 0;
  // Right pairs whose keypoint angles differ by a quarter turn from the frame's most common
  // difference (a checkerboard corner's orientation is ambiguous so), and the right map point's
  // rank when every map descriptor may take its best quarter turn (turn_surf_descriptors).
  double quarter_off = 0, rank0_turned = 0, rank_lt5_turned = 0;
  double ratio = 0, ratio_ok = 0, ransac = 0, ransac_ok = 0, refined = 0, refined_ok = 0, final_in = 0, final_ok = 0;
  // Frames (not means) with at least 6 / min_inliers right pairs among the nearest neighbours and
  // among the ratio-test matches: a ceiling on what any seed and verification downstream can pose.
  int rank0_frames[2] = {0, 0}, ratio_ok_frames[2] = {0, 0};
  int min_inliers = 0;
  // Squared offsets of the right nearest-neighbour keypoints from the true projection: how well
  // the keypoints are placed (the hit radius bounds it).
  double rank0_offset_sq = 0;
  std::map<std::string, int> reasons;
};

// `turned`: the map's descriptors at 0, 1, 2, 3 quarter turns (turn_surf_descriptors).
void diagnose_frame(const SurfaceMap& map, const std::vector<cv::Mat>& turned, const PoseEstimator& estimator,
                    cv::Feature2D& detector, const cv::Mat& frame, const RigidTransform& truth, LossCounts& c) {
  cv::Mat grey;
  cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  detector.detectAndCompute(grey, cv::noArray(), kps, desc);
  std::vector<cv::Point2f> truth_px;
  cv::projectPoints(map.points, truth.rodrigues(), truth.t, cv::Mat(map.camera.K()), map.camera.distortion_mat(),
                    truth_px);
  auto correct = [&](int frame_i, int map_j) { return cv::norm(kps[frame_i].pt - truth_px[map_j]) <= kHitPx; };
  ++c.frames;
  const double rank0_before = c.rank0, ratio_ok_before = c.ratio_ok;
  c.min_inliers = estimator.options().min_inliers;
  std::vector<double> turns;  // frame angle - map angle of the right pairs, degrees
  for (std::size_t j = 0; j < map.points.size(); ++j) {
    int hit = -1, hit_sign = -1;
    for (std::size_t i = 0; i < kps.size(); ++i) {
      if (!correct(static_cast<int>(i), static_cast<int>(j))) continue;
      hit = static_cast<int>(i);
      if ((kps[i].class_id > 0) == (map.keypoints[j].class_id > 0)) hit_sign = static_cast<int>(i);
    }
    if (hit >= 0) ++c.potential;
    if (hit_sign < 0) continue;
    ++c.potential_sign;
    // Rank of the right map point among the same-sign map points for that frame keypoint, with
    // the map descriptors as they are and at their best quarter turn.
    auto distances = [&](int k) {
      const double as_is = cv::norm(desc.row(hit_sign), turned[0].row(k), cv::NORM_L2);
      double best = as_is;
      for (std::size_t q = 1; q < turned.size(); ++q)
        best = std::min(best, cv::norm(desc.row(hit_sign), turned[q].row(k), cv::NORM_L2));
      return std::make_pair(as_is, best);
    };
    const auto [d, dt] = distances(static_cast<int>(j));
    int rank = 0, rank_t = 0;
    for (std::size_t k = 0; k < map.points.size(); ++k) {
      if (k == j || (map.keypoints[k].class_id > 0) != (kps[hit_sign].class_id > 0)) continue;
      const auto [dk, dkt] = distances(static_cast<int>(k));
      rank += dk < d;
      rank_t += dkt < dt;
    }
    if (rank == 0) {
      ++c.rank0;
      const cv::Point2f d = kps[hit_sign].pt - truth_px[j];
      c.rank0_offset_sq += static_cast<double>(d.x) * d.x + static_cast<double>(d.y) * d.y;
    }
    if (rank < 5) ++c.rank_lt5;
    c.rank0_turned += rank_t == 0;
    c.rank_lt5_turned += rank_t < 5;
    turns.push_back(std::fmod(kps[hit_sign].angle - map.keypoints[j].angle + 720.0, 360.0));
  }
  {
    // The most common difference in 15 deg bins; a pair a quarter turn (+-20 deg) from it is off.
    std::vector<int> bins(24, 0);
    for (double t : turns) ++bins[static_cast<int>(t / 15.0) % 24];
    const double mode = 15.0 * (std::max_element(bins.begin(), bins.end()) - bins.begin()) + 7.5;
    for (double t : turns) {
      const double off = std::fmod(t - mode + 720.0, 360.0);
      for (double q : {90.0, 270.0}) c.quarter_off += std::abs(off - q) <= 20.0;
    }
  }
  PoseTrace t;
  const PoseEstimate est = kps.size() >= 4 ? estimator.estimate(kps, desc, &t) : PoseEstimate{};
  ++c.reasons[est.cam_from_world ? std::string(t.candidate_kept ? "posed (support)" : "posed")
                                  : std::string(to_string(est.reason))];
  auto count = [&](const std::vector<std::pair<int, int>>& pairs, const std::vector<int>* subset, double& all,
                   double& ok) {
    const std::size_t n = subset ? subset->size() : pairs.size();
    for (std::size_t k = 0; k < n; ++k) {
      const auto& p = pairs[subset ? (*subset)[k] : k];
      all += 1;
      ok += correct(p.first, p.second);
    }
  };
  count(t.matches, nullptr, c.ratio, c.ratio_ok);
  count(t.matches, &t.ransac_inliers, c.ransac, c.ransac_ok);
  count(t.matches, &t.refined_inliers, c.refined, c.refined_ok);
  count(t.final_pairs, &t.final_inliers, c.final_in, c.final_ok);
  for (int k = 0; k < 2; ++k) {
    const double at_least = k == 0 ? 6 : c.min_inliers;
    c.rank0_frames[k] += c.rank0 - rank0_before >= at_least;
    c.ratio_ok_frames[k] += c.ratio_ok - ratio_ok_before >= at_least;
  }
  if (est.cam_from_world && rotation_angle_between(est.cam_from_world->R, truth.R) / kDeg > 5) {
    int right = 0;
    for (int k : t.final_inliers) right += correct(t.final_pairs[k].first, t.final_pairs[k].second);
    std::printf("    gross pose: %zu final inliers, %d of them within %.0f px of the true projection; ratio %zu, "
                "RANSAC %zu, refined %zu, guided %d, support %d, rms %.2f\n", t.final_inliers.size(), right, kHitPx,
                t.matches.size(), t.ransac_inliers.size(), t.refined_inliers.size(), t.guided_kept ? 1 : 0,
                t.candidate_kept ? 1 : 0, est.rms_px);
  }
  if (est.cam_from_world && t.candidate_kept) {
    // Evidence of a support pose, to tune its checks: how many of its inliers are ratio-test
    // matches or nearest neighbours, against the error.
    std::map<std::pair<int, int>, int> ratio_pairs;
    for (const auto& p : t.matches) ratio_pairs[p] = 1;
    int in_ratio = 0, rank0 = 0;
    for (int k : t.final_inliers) {
      const auto& p = t.final_pairs[k];
      in_ratio += ratio_pairs.count(p) > 0;
      const double d = cv::norm(desc.row(p.first), map.descriptors.row(p.second), cv::NORM_L2);
      bool nearest = true;
      for (int j = 0; j < map.descriptors.rows && nearest; ++j) {
        if ((map.keypoints[j].class_id > 0) != (kps[p.first].class_id > 0) || j == p.second) continue;
        nearest = !(cv::norm(desc.row(p.first), map.descriptors.row(j), cv::NORM_L2) < d);
      }
      rank0 += nearest;
    }
    const double err = rotation_angle_between(est.cam_from_world->R, truth.R) / kDeg;
    const double terr = 100.0 * cv::norm(est.cam_from_world->inverse().t) / scene_distance(map);
    std::printf("    support pose: ratio %zu seed %zu refined %zu final %zu (in ratio %d, nearest %d) rms %.2f "
                "sigma %.3f err %.2f deg %.2f%%\n", t.matches.size(), t.ransac_inliers.size(), t.refined_inliers.size(),
                t.final_inliers.size(), in_ratio, rank0, est.rms_px, est.sigma.position_percent, err, terr);
  }
}

void print_losses(int view, const LossCounts& c) {
  const double n = std::max(c.frames, 1);
  std::printf("%02d  %3d  %6.1f %6.1f  %6.1f %6.1f  %5.1f  %6.1f %6.1f   %5.1f/%5.1f  %5.1f/%5.1f  %5.1f/%5.1f  %5.1f/%5.1f  %s\n", view,
              c.frames, c.potential / n, c.potential_sign / n, c.rank0 / n, c.rank_lt5 / n, c.quarter_off / n,
              c.rank0_turned / n, c.rank_lt5_turned / n, c.ratio_ok / n, c.ratio / n,
              c.ransac_ok / n, c.ransac / n, c.refined_ok / n, c.refined / n, c.final_ok / n, c.final_in / n,
              reasons_summary(c.reasons).c_str());
  std::printf("      frames with >= 6 / >= %d right nearest neighbours: %d / %d of %d; right ratio-test matches: %d / %d; "
              "right nearest neighbours %.2f px RMS from the true projection\n",
              c.min_inliers, c.rank0_frames[0], c.rank0_frames[1], c.frames, c.ratio_ok_frames[0], c.ratio_ok_frames[1],
              c.rank0 > 0 ? std::sqrt(c.rank0_offset_sq / c.rank0) : 0.0);
}

std::vector<RigidTransform> board_poses() {
  cv::FileStorage fs(kDir + "calibration.yml", cv::FileStorage::READ);
  std::vector<RigidTransform> board_to_cam;
  cv::FileNode rv = fs["camRvecs"], tv = fs["camTvecs"];
  for (std::size_t i = 0; i < rv.size(); ++i) {
    cv::Mat r, t;
    rv[static_cast<int>(i)] >> r;
    tv[static_cast<int>(i)] >> t;
    r.convertTo(r, CV_64F);
    t.convertTo(t, CV_64F);
    board_to_cam.push_back(RigidTransform::from_rodrigues(cv::Vec3d(r.reshape(1, 3)), cv::Vec3d(t.reshape(1, 3))));
  }
  return board_to_cam;
}

// Distance of the map points from the calibrated board plane (board z = 0), in % of their depth,
// for points on the scan's mesh and for plane-extension points apart: the extension's own error
// against a ground truth (the board is flat; the calibration's board pose has its own error,
// which the mesh points show).
void print_board_plane_error(int view, const SurfaceMap& map, const ScanResult& scan,
                             const std::vector<RigidTransform>& board_to_cam) {
  if (view < 1 || view > static_cast<int>(board_to_cam.size())) return;
  const RigidTransform board_from_cam = board_to_cam[view - 1].inverse();
  std::vector<double> mesh, ext;
  for (std::size_t i = 0; i < map.size(); ++i) {
    const cv::Point3d p(map.points[i].x, map.points[i].y, map.points[i].z);
    const double err = 100.0 * std::abs(board_from_cam.apply(p).z) / p.z;
    double z = 0;
    (interpolate_depth(scan.depth, map.keypoints[i].pt, &z) ? mesh : ext).push_back(err);
  }
  auto q = [](std::vector<double> v, double f) -> double {
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(f * (v.size() - 1))];
  };
  std::printf("    board-plane distance (%% of depth): mesh %zu median %.3f p95 %.3f max %.3f; extended %zu median "
              "%.3f p95 %.3f max %.3f\n", mesh.size(), q(mesh, 0.5), q(mesh, 0.95), q(mesh, 1.0), ext.size(),
              q(ext, 0.5), q(ext, 0.95), q(ext, 1.0));
}

// Negative evidence of one frame (step 3d of the estimator): the pose that passed the verdict,
// the map points it and its best rival explain, and the errors of both against the truth.
struct EvidenceRow {
  bool passed = false;   // a pose passed the verdict (posed without the rival test)
  bool refused = false;  // ... and the rival test refused it
  int in_view = 0, explained = 0, rival = -1, rival_in_view = 0, winner_only = 0, rival_only = 0;
  double error_deg = 0, error_pct = 0, rival_deg = -1, rival_pct = -1, turn = 0;
  int right_inliers = 0, final_inliers = 0;  // final inliers, and those at the true projection
  double truth_rms = 0;                      // RMS of the final inliers under the true pose (px)
  bool weak = false;                         // the pose stands on a weak seed (step 2c)
  bool cluster = false;                      // the pose stands on a seed from clustered candidates (step 2d)
  double margin() const {
    const int n = winner_only + rival_only;
    return rival < 0 ? 1e9 : n == 0 ? 0.0 : (winner_only - rival_only) / std::sqrt(static_cast<double>(n));
  }
};

EvidenceRow evidence_row(const SurfaceMap& map, cv::Feature2D& detector, const cv::Mat& frame,
                         const RigidTransform& truth, double distance) {
  const PoseEstimator estimator(map, detector.defaultNorm(), eval_options().tracker.pose);
  cv::Mat grey;
  cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  detector.detectAndCompute(grey, cv::noArray(), kps, desc);
  PoseTrace t;
  const PoseEstimate est = kps.size() >= 4 ? estimator.estimate(kps, desc, &t) : PoseEstimate{};
  EvidenceRow row;
  if (!t.passed) return row;
  row.passed = true;
  row.refused = !est.cam_from_world;
  row.in_view = est.evidence_in_view, row.explained = est.evidence_explained, row.rival = est.rival_explained;
  row.rival_in_view = est.rival_in_view;
  row.winner_only = est.winner_only, row.rival_only = est.rival_only;
  const Error e = pose_error(*t.passed, truth, distance);
  row.error_deg = e.rotation_deg, row.error_pct = e.translation_percent;
  {
    // How many final inliers lie at their map point's true projection (within kHitPx).
    std::vector<cv::Point2f> truth_px;
    cv::projectPoints(map.points, truth.rodrigues(), truth.t, cv::Mat(map.camera.K()), map.camera.distortion_mat(),
                      truth_px);
    double sum2 = 0;
    for (int k : t.final_inliers) {
      const auto& p = t.final_pairs[k];
      const double d = cv::norm(kps[p.first].pt - truth_px[p.second]);
      row.right_inliers += d <= kHitPx;
      sum2 += d * d;
    }
    row.truth_rms = t.final_inliers.empty() ? 0.0 : std::sqrt(sum2 / t.final_inliers.size());
    row.final_inliers = static_cast<int>(t.final_inliers.size());
    row.weak = t.weak_seed_kept;
    row.cluster = t.cluster_seed_kept;
  }
  if (g_evidence_tries) {
    const PoseEstimator::Evidence te = estimator.evidence(kps, truth);
    std::printf("      truth explains %d of %d in view\n", te.explained, te.in_view);
    for (const auto& r : t.rival_tries) {
      const Error x = pose_error(r.cam_from_world, truth, distance);
      std::printf("      rival turn %3.0f: votes %d, inliers %d, explains %d (only the winner %d, only the rival %d); "
                  "%.2f deg %.2f%%\n", r.turn_deg, r.votes, r.inliers, r.explained, r.winner_only, r.rival_only,
                  x.rotation_deg, x.translation_percent);
    }
  }
  if (t.rival) {
    const Error r = pose_error(*t.rival, truth, distance);
    row.rival_deg = r.rotation_deg, row.rival_pct = r.translation_percent, row.turn = t.rival_turn_deg;
  }
  return row;
}

void print_evidence(const char* label, const EvidenceRow& r) {
  std::printf("    evidence %s: winner %.2f deg %.2f%%, explains %d of %d in view; rival (turn %.0f) %d of %d = %.2f of the "
              "winner's, %.2f deg %.2f%%; only the winner %d, only the rival %d: margin %.2f; %d of %d inliers at the "
              "true projection (RMS %.2f px there)%s%s\n", label, r.error_deg,
              r.error_pct, r.explained, r.in_view, r.turn, r.rival, r.rival_in_view,
              r.explained > 0 ? static_cast<double>(r.rival) / r.explained : 0.0, r.rival_deg, r.rival_pct, r.winner_only,
              r.rival_only, r.rival >= 0 ? r.margin() : 0.0, r.right_inliers, r.final_inliers, r.truth_rms, r.weak ? " (weak seed)" : r.cluster ? " (cluster seed)" : "",
              r.refused ? "  -> refused" : "");
}

// The appearance check's score of the reported pose (when there is one) and of the truth, as CSV
// columns: visible,agreeing fraction,truth visible,truth fraction.
double g_app_corr = 0.6, g_app_angle = 75;
std::string appearance_columns(const SurfaceMap& map, const AppearanceModel& model, const cv::Mat& frame,
                               const FrameResult& r, const RigidTransform& truth) {
  const cv::Mat half = AppearanceModel::half_resolution(grey_frame(frame, map.camera.image_size, "frame"));
  const AppearanceScore t = model.score(half, truth, g_app_corr, g_app_angle);
  AppearanceScore p;
  if (r.has_pose()) p = model.score(half, *r.cam_from_world, g_app_corr, g_app_angle);
  // Patches located (AppearanceModel::locate) within 1 px of where a pose puts them.
  const auto located = [&](const RigidTransform& pose) {
    const AppearanceLocation l = model.locate(half, pose);
    int near = 0;
    for (const AppearanceMatch& m : l.matches) {
      const cv::Vec3d q = pose.apply(cv::Vec3d(m.point.x, m.point.y, m.point.z));
      if (cv::norm(cv::Point2d(project(map.camera, cv::Point3d(q[0], q[1], q[2]))) - cv::Point2d(m.pixel)) < 1.0) ++near;
    }
    return cv::format(",%d,%d", l.visible, near);
  };
  return located(truth) + (r.has_pose() ? located(*r.cam_from_world) : std::string(",0,0")) +
         cv::format(",%d,%.4f,%d,%.4f,%d,%.4f,%d,%.4f,%d,%.4f,%d,%d,%d", p.visible, p.fraction(), t.visible,
                    t.fraction(), r.appearance.visible, r.appearance.fraction(), r.rival_appearance.visible,
                    r.rival_appearance.fraction(), r.twin_appearance.visible, r.twin_appearance.fraction(),
                    r.appearance_aligned ? 1 : 0, r.aligned_patches, r.alignment_visible);
}

bool run_rotation(const RigCalibration& rig, const PatternDescriptor& pattern, int per_view, unsigned seed,
                  const std::vector<int>& views, std::ofstream& csv) {
  std::printf("== pure rotation: %d warped frames per view (yaw, pitch in +-12 deg, any roll)\n", per_view);
  std::printf("view  map  frames half-in-view posed(of half)  rot-med  rot-max  trans-med%%  gross  reasons\n");
  bool pass = true;
  std::vector<double> all_rot, all_trans;
  std::vector<std::pair<int, LossCounts>> diagnosis;
  const std::vector<RigidTransform> board_to_cam = board_poses();
  int all_half = 0, all_posed_half = 0, all_gross = 0;
  std::vector<double> margins, rival_ms, rival_share, track_cpu_ms, alignment_ms, alignment_share,
      alignment_frame_ms;
  // Guided matching from a weak seed: frames where it ran, poses standing on it, their worst error.
  int weak_tried = 0, weak_posed = 0;
  int swapped = 0;
  double swapped_worst_deg = 0, swapped_worst_pct = 0;
  int aligned = 0;
  double aligned_worst_deg = 0, aligned_worst_pct = 0;
  double weak_worst_deg = 0, weak_worst_pct = 0;
  std::vector<double> weak_ms;  // wall-clock time of the stage where it ran
  for (int view : views) {
    Session session(rig, pattern, eval_options());
    const cv::Mat white = read(view_file("lightGrid", view));
    // A view without a map still has the frames it would have been tracked on.
    tracking_testing::EvaluationRotations rotations(seed, view);
    ScanResult scan;
    try {
      scan = session.scan(read(view_file("colorGrid", view)), white);
    } catch (const InvalidArgument& e) {
      // No map is no pose: the view's half-in-view warps count as unposed in the pooled figure, as
      // the bar counts them.
      int half = 0;
      for (int k = 0; k < per_view; ++k) {
        double in_view = 0;
        tracking_testing::rotate_view(white, rig.camera, rotations.next().new_from_old, &in_view);
        if (in_view >= 0.5) ++half;
      }
      std::printf("%02d   no map, %d of %d warps half in view, none posed: %s\n", view, half, per_view, e.what());
      if (view <= 9) {
        all_half += half;
        pass = false;
      }
      continue;
    }
    const double distance = scene_distance(session.map());
    const AppearanceModel appearance(session.map().patches, session.map().reference, session.map().camera);
    const SessionOptions options = eval_options();
    cv::Ptr<Surf> detector = Surf::create(options.frame_features);
    const PoseEstimator estimator(session.map(), detector->defaultNorm(), options.tracker.pose);
    std::vector<cv::Mat> turned;  // for --diagnose
    for (int q = 0; q < 4 && g_diagnose; ++q) turned.push_back(turn_surf_descriptors(session.map().descriptors, q));
    LossCounts losses;
    int half = 0, posed_half = 0, gross = 0, posed = 0;
    std::vector<double> rot, trans;
    std::map<std::string, int> reasons;
    for (int k = 0; k < per_view; ++k) {
      const tracking_testing::WarpRotation warp = rotations.next();
      const cv::Matx33d& R = warp.new_from_old;
      double in_view = 0;
      const cv::Mat frame = tracking_testing::rotate_view(white, rig.camera, R, &in_view);
      const double cpu_start = thread_cpu_ms();
      const FrameResult r = session.track(frame);
      track_cpu_ms.push_back(thread_cpu_ms() - cpu_start);
      const RigidTransform truth{R, {0, 0, 0}};
      const bool alignment_ran = std::any_of(r.timings.stages.begin(), r.timings.stages.end(),
                                             [](const auto& s) { return s.stage == "alignment"; });
      if (alignment_ran) {
        alignment_ms.push_back(r.timings.get("alignment"));
        alignment_share.push_back(r.timings.get("alignment") / r.timings.total());
        alignment_frame_ms.push_back(r.timings.total());
      }
      if (r.rival_explained >= 0) {
        rival_ms.push_back(r.timings.get("rivals"));
        rival_share.push_back(r.timings.get("rivals") / r.timings.total());
      }
      ++reasons[to_string(r.has_pose() ? TrackingReason::kNone : r.reason)];
      Error e;
      if (r.has_pose()) {
        ++posed;
        e = pose_error(*r.cam_from_world, truth, distance);
        if (e.rotation_deg > 5 || e.translation_percent > 5) ++gross;
      }
      if (r.has_pose() && r.appearance_aligned) {
        ++aligned;
        aligned_worst_deg = std::max(aligned_worst_deg, e.rotation_deg);
        aligned_worst_pct = std::max(aligned_worst_pct, e.translation_percent);
      }
      if (r.has_pose() && r.rival_swapped) {
        ++swapped;
        swapped_worst_deg = std::max(swapped_worst_deg, e.rotation_deg);
        swapped_worst_pct = std::max(swapped_worst_pct, e.translation_percent);
      }
      if (r.weak_seed_tried) {
        ++weak_tried;
        weak_ms.push_back(r.timings.get("weak"));
        if (r.has_pose() && r.weak_seed_kept) {
          ++weak_posed;
          weak_worst_deg = std::max(weak_worst_deg, e.rotation_deg);
          weak_worst_pct = std::max(weak_worst_pct, e.translation_percent);
        }
      }
      if (g_evidence) {
        const EvidenceRow row = evidence_row(session.map(), *detector, frame, truth, distance);
        if (row.passed) {
          const bool wrong = row.error_deg > 5 || row.error_pct > 5;
          if (wrong || row.refused || row.margin() < 4 || g_evidence_tries) {
            print_evidence(cv::format("view %02d warp %d%s", view, k, wrong ? " GROSS" : "").c_str(), row);
          }
          margins.push_back(row.margin());
        }
      }
      if (in_view >= 0.5) {
        if (g_diagnose) diagnose_frame(session.map(), turned, estimator, *detector, frame, truth, losses);
        ++half;
        if (r.has_pose()) {
          ++posed_half;
          rot.push_back(e.rotation_deg);
          trans.push_back(e.translation_percent);
        }
      }
      if (csv) {
        csv << "rotation," << view << ",," << k << ',' << warp.yaw_deg << ',' << warp.pitch_deg << ',' << warp.roll_deg << ','
            << in_view << ',' << to_string(r.state) << ",\"" << to_string(r.reason) << "\"," << r.inliers << ','
            << r.rms_px << ',' << (r.has_pose() ? std::to_string(e.rotation_deg) : "") << ','
            << (r.has_pose() ? std::to_string(e.translation_percent) : "") << ',' << r.sigma.rotation_deg << ',' << r.sigma.position_percent
            << ',' << r.weak_seed_tried << ',' << r.weak_seed_inliers << ',' << r.weak_guided_matches << ','
            << r.weak_seed_kept << ',' << r.clusters_tried << ',' << r.cluster_seed_kept << ',' << r.evidence_in_view
            << ',' << r.evidence_explained << appearance_columns(session.map(), appearance, frame, r, truth) << '\n';
      }
    }
    const double max_rot = rot.empty() ? NAN : *std::max_element(rot.begin(), rot.end());
    std::printf("%02d  %4zu  %5d  %5d        %5d (%5.1f%%)  %7.3f  %7.3f  %8.3f   %4d   %s\n", view, session.map().size(),
                per_view, half, posed_half, half ? 100.0 * posed_half / half : 0.0, median(rot), max_rot, median(trans),
                gross, reasons_summary(reasons).c_str());
    if (session.faint_texture()) {
      std::printf("    faint texture: map at Hessian %.0f (SessionOptions::faint), frames at that threshold, poses "
                  "refined on the patches\n", session.options().faint.hessian_threshold);
    }
    print_board_plane_error(view, session.map(), scan, board_to_cam);
    if (g_diagnose) diagnosis.emplace_back(view, losses);
    all_gross += gross;
    if (view <= 9) {
      all_half += half;
      all_posed_half += posed_half;
      all_rot.insert(all_rot.end(), rot.begin(), rot.end());
      all_trans.insert(all_trans.end(), trans.begin(), trans.end());
      const bool ok = gross == 0 && half > 0 && posed_half >= 0.95 * half && median(rot) <= 0.2 && median(trans) <= 0.5;
      if (!ok) std::printf("    ^ view %02d misses a bar\n", view);
      pass = pass && ok;
    } else {
      const bool ok = gross == 0;
      if (!ok) std::printf("    ^ view 10 reported a wrong pose\n");
      pass = pass && ok;
    }
  }
  if (g_diagnose) {
    std::printf("== where the right matches are lost (per frame with half in view, mean; right = within %.0f px of "
                "the true projection)\n", kHitPx);
    std::printf("view  n  potential same-sign  NN-rank0 rank<5  quarter  turned-rank0 <5   ratio ok/all  ransac ok/all  "
                "refined ok/all  final ok/all  outcome\n");
    for (const auto& [view, c] : diagnosis) print_losses(view, c);
  }
  if (g_evidence && !margins.empty()) {
    std::sort(margins.begin(), margins.end());
    auto q = [&](double f) { return margins[static_cast<std::size_t>(f * (margins.size() - 1))]; };
    std::printf("winner's margin over its best rival (sigmas) over %zu poses that passed the verdict: min %.2f, p1 %.2f, "
                "p5 %.2f, p10 %.2f, median %.2f\n", margins.size(), q(0), q(0.01), q(0.05), q(0.1), q(0.5));
  }
  std::printf("track(): median %.2f ms thread CPU time per warp over %zu warps\n", median(track_cpu_ms),
              track_cpu_ms.size());
  if (!rival_ms.empty()) {
    std::printf("rival search (step 3d) on %zu frames: median %.2f ms wall clock, median %.1f%% of the frame's total\n",
                rival_ms.size(), median(rival_ms), 100.0 * median(rival_share));
  }
  std::printf("weak seed (step 2c): tried on %d warps (median %.2f ms wall clock there), %d posed on it (worst %.3f "
              "deg, %.3f%%)\n", weak_tried, median(weak_ms), weak_posed, weak_worst_deg, weak_worst_pct);
  std::printf("alignment by appearance (step 3c'): ran on %zu warps (median %.2f ms wall clock there, %.1f%% of the "
              "frame's total, those frames' total %.1f ms), %d posed on an aligned pose (worst %.3f deg, %.3f%%)\n",
              alignment_ms.size(), median(alignment_ms), 100.0 * median(alignment_share), median(alignment_frame_ms),
              aligned, aligned_worst_deg, aligned_worst_pct);
  std::printf("rival swap (step 3d): %d posed as the rival of a refuted winner (worst %.3f deg, %.3f%%)\n", swapped,
              swapped_worst_deg, swapped_worst_pct);
  std::string pooled;  // the views of 01-09 that ran
  for (int view : views) {
    if (view <= 9) pooled += (pooled.empty() ? "" : ",") + cv::format("%02d", view);
  }
  std::printf("views %s pooled: posed %d of %d half-in-view (%.1f%%), rotation median %.3f deg, translation "
              "median %.3f%%; gross (all views) %d\n", pooled.c_str(), all_posed_half, all_half,
              all_half ? 100.0 * all_posed_half / all_half : 0.0, median(all_rot), median(all_trans), all_gross);
  return pass;
}

bool run_pairs(const RigCalibration& rig, const PatternDescriptor& pattern, std::ofstream& csv) {
  const std::vector<RigidTransform> board_to_cam = board_poses();
  if (board_to_cam.size() < 8) throw FileError(kDir + "calibration.yml", "camRvecs", "fewer than 8 views");
  std::printf("== board pairs: scan view a, track lightGrid of view b (independent); truth T_b * inverse(T_a)\n");
  std::printf(" a  b   truth-rot  state     inliers  rms    rot-err  trans-err%%  reason\n");
  std::vector<double> rot, trans;
  int posed = 0, gross = 0, pairs = 0;
  for (int a = 1; a <= 8; ++a) {
    Session session(rig, pattern, eval_options());
    try {
      session.scan(read(view_file("colorGrid", a)), read(view_file("lightGrid", a)));
    } catch (const InvalidArgument& e) {
      std::printf("%2d  -  no map: %s\n", a, e.what());
      pairs += 7;
      continue;
    }
    const double distance = scene_distance(session.map());
    const AppearanceModel appearance(session.map().patches, session.map().reference, session.map().camera);
    for (int b = 1; b <= 8; ++b) {
      if (b == a) continue;
      ++pairs;
      const RigidTransform truth = board_to_cam[b - 1] * board_to_cam[a - 1].inverse();
      const cv::Mat frame = read(view_file("lightGrid", b));
      const FrameResult r = session.track(frame);
      if (g_evidence) {
        cv::Ptr<Surf> detector = Surf::create(eval_options().frame_features);
        const EvidenceRow row = evidence_row(session.map(), *detector, frame, truth, distance);
        if (row.passed) print_evidence(cv::format("pair %d -> %d", a, b).c_str(), row);
      }
      Error e;
      if (r.has_pose()) {
        ++posed;
        e = pose_error(*r.cam_from_world, truth, distance);
        rot.push_back(e.rotation_deg);
        trans.push_back(e.translation_percent);
        if (e.rotation_deg > 5 || e.translation_percent > 5) ++gross;
      }
      std::printf("%2d %2d  %7.1f    %-9s %5d  %5.2f  %s  %s  %s%s%s\n", a, b, rotation_angle(truth.R) / kDeg,
                  to_string(r.state), r.inliers, r.rms_px,
                  r.has_pose() ? cv::format("%7.3f", e.rotation_deg).c_str() : "      -",
                  r.has_pose() ? cv::format("%9.3f", e.translation_percent).c_str() : "        -",
                  to_string(r.reason),
                  r.weak_seed_tried ? cv::format("  [weak seed %d: %d guided%s]", r.weak_seed_inliers,
                                                 r.weak_guided_matches, r.weak_seed_kept ? ", kept" : "").c_str()
                                    : "",
                  r.rival_swapped ? "  [rival swap]" : "");
      if (csv) {
        csv << "pair," << a << ',' << b << ",,,,,," << to_string(r.state) << ",\"" << to_string(r.reason) << "\","
            << r.inliers << ',' << r.rms_px << ',' << (r.has_pose() ? std::to_string(e.rotation_deg) : "") << ','
            << (r.has_pose() ? std::to_string(e.translation_percent) : "") << ',' << r.sigma.rotation_deg << ',' << r.sigma.position_percent
            << ',' << r.weak_seed_tried << ',' << r.weak_seed_inliers << ',' << r.weak_guided_matches << ','
            << r.weak_seed_kept << ',' << r.clusters_tried << ',' << r.cluster_seed_kept << ',' << r.evidence_in_view
            << ',' << r.evidence_explained << appearance_columns(session.map(), appearance, frame, r, truth) << '\n';
      }
    }
  }
  std::printf("posed %d of %d pairs (%.1f%%); gross (>5 deg or >5%%) %d; median over posed: %.3f deg, %.3f%%\n", posed,
              pairs, 100.0 * posed / pairs, gross, median(rot), median(trans));
  return gross == 0 && (rot.empty() || (median(rot) <= 1.0 && median(trans) <= 1.0));
}

}  // namespace

int main(int argc, char** argv) {
  std::string mode = "both", csv_path;
  int per_view = 120;
  unsigned seed = 1;
  std::vector<int> views = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--mode") mode = v;
    else if (a == "--per-view") per_view = std::atoi(v.c_str());
    else if (a == "--seed") seed = static_cast<unsigned>(std::atoi(v.c_str()));
    else if (a == "--csv") csv_path = v;
    else if (a == "--candidate-k") g_candidate_k = std::atoi(v.c_str());
    else if (a == "--support-inliers") g_support_inliers = std::atoi(v.c_str());
    else if (a == "--seed-inliers") g_seed_inliers = std::atoi(v.c_str());
    else if (a == "--min-inliers") g_min_inliers = std::atoi(v.c_str());
    else if (a == "--max-pos-sigma") g_max_sigma = std::atof(v.c_str());
    else if (a == "--max-rot-sigma") g_max_rot_sigma = std::atof(v.c_str());
    else if (a == "--strict-pos-sigma") g_strict_sigma = std::atof(v.c_str());
    else if (a == "--appearance") g_appearance = std::atoi(v.c_str());
    else if (a == "--app-margin") g_app_margin = std::atof(v.c_str());
    else if (a == "--alignment") g_alignment = std::atoi(v.c_str());
    else if (a == "--align-min") g_align_min = std::atoi(v.c_str());
    else if (a == "--align-px") g_align_px = std::atof(v.c_str());
    else if (a == "--align-radius") g_align_radius = std::atoi(v.c_str());
    else if (a == "--align-fraction") g_align_fraction = std::atof(v.c_str());
    else if (a == "--align-corr") g_align_corr = std::atof(v.c_str());
    else if (a == "--align-curvature") g_align_curvature = std::atof(v.c_str());
    else if (a == "--align-peak") g_align_peak = std::atof(v.c_str());
    else if (a == "--colocated-px") g_colocated_px = std::atof(v.c_str());
    else if (a == "--diagnose") g_diagnose = std::atoi(v.c_str()) != 0;
    else if (a == "--evidence") g_evidence = std::atoi(v.c_str()) != 0, g_evidence_tries = std::atoi(v.c_str()) > 1;
    else if (a == "--rival-sigmas") g_rival_sigmas = std::atof(v.c_str());
    else if (a == "--rival-swap") g_rival_swap = std::atoi(v.c_str());
    else if (a == "--swap-sole") g_swap_sole = std::atoi(v.c_str());
    else if (a == "--weak-strict") g_weak_strict = std::atoi(v.c_str());
    else if (a == "--quarter-turns") g_quarter_turns = std::atoi(v.c_str());
    else if (a == "--one-thread") g_one_thread = std::atoi(v.c_str()) != 0;
    else if (a == "--map-hessian") g_map_hessian = std::atof(v.c_str());
    else if (a == "--frame-hessian") g_frame_hessian = std::atof(v.c_str());
    else if (a == "--frame-cap") g_frame_cap = std::atoi(v.c_str());
    else if (a == "--ransac-px") g_ransac_px = std::atof(v.c_str());
    else if (a == "--max-rms") g_max_rms = std::atof(v.c_str());
    else if (a == "--min-inlier-ratio") g_min_ratio = std::atof(v.c_str());
    else if (a == "--ext-gap") g_ext_gap = std::atof(v.c_str());
    else if (a == "--refined-fraction") g_refined_fraction = std::atof(v.c_str());
    else if (a == "--planar-thickness") g_planar_thickness = std::atof(v.c_str());
    else if (a == "--second-opinion") g_second_opinion = std::atoi(v.c_str());
    else if (a == "--weak-seed") g_weak_seed = std::atoi(v.c_str());
    else if (a == "--weak-seed-inliers") g_weak_seed_inliers = std::atoi(v.c_str());
    else if (a == "--weak-min-inliers") g_weak_min_inliers = std::atoi(v.c_str());
    else if (a == "--weak-max-px") g_weak_max_px = std::atof(v.c_str());
    else if (a == "--weak-kept") g_weak_kept = std::atof(v.c_str());
    else if (a == "--guided-rounds") g_guided_rounds = std::atoi(v.c_str());
    else if (a == "--weak-resolve") g_weak_resolve = std::atoi(v.c_str());
    else if (a == "--lm-iterations") g_lm_iterations = std::atoi(v.c_str());
    else if (a == "--weak-rounds") g_weak_rounds = std::atoi(v.c_str());
    else if (a == "--cluster") g_cluster = std::atoi(v.c_str());
    else if (a == "--cluster-peaks") g_cluster_peaks = std::atoi(v.c_str());
    else if (a == "--cluster-iterations") g_cluster_iterations = std::atoi(v.c_str());
    else if (a == "--cluster-inliers") g_cluster_inliers = std::atoi(v.c_str());
    else if (a == "--cluster-turn") g_cluster_turn = std::atof(v.c_str());
    else if (a == "--cluster-scale") g_cluster_scale = std::atof(v.c_str());
    else if (a == "--cluster-position") g_cluster_position = std::atof(v.c_str());
    else if (a == "--cluster-support") g_cluster_support = std::atof(v.c_str());
    else if (a == "--cluster-explained") g_cluster_explained = std::atof(v.c_str());
    else if (a == "--cluster-rival") g_cluster_rival = std::atof(v.c_str());
    else if (a == "--app-corr") g_app_corr = std::atof(v.c_str());
    else if (a == "--app-contrast") g_app_contrast = std::atof(v.c_str());
    else if (a == "--app-max") g_app_max = std::atoi(v.c_str());
    else if (a == "--app-stride") g_app_stride = std::atoi(v.c_str());
    else if (a == "--app-angle") g_app_angle = std::atof(v.c_str());
    else if (a == "--views") {
      views.clear();
      for (std::size_t at = 0; at < v.size();) {
        const std::size_t comma = std::min(v.find(',', at), v.size());
        views.push_back(std::atoi(v.substr(at, comma - at).c_str()));
        at = comma + 1;
      }
    }
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (g_one_thread) cv::setNumThreads(1);
  try {
    const RigCalibration rig = load_rig(kDir + "calibration.yml").rig;
    const PatternDescriptor pattern = make_pattern(rig.projector.image_size, {1920, 1440});
    std::ofstream csv;
    if (!csv_path.empty()) {
      csv.open(csv_path);
      csv << "kind,view_a,view_b,k,yaw_deg,pitch_deg,roll_deg,in_view,state,reason,inliers,rms_px,rot_err_deg,trans_err_pct,rot_sigma_deg,pos_sigma_pct,weak_tried,weak_seed_inliers,weak_guided,weak_kept,clusters_tried,cluster_kept,evidence_in_view,evidence_explained,truth_loc_visible,truth_located,est_loc_visible,est_located,app_visible,app_fraction,truth_app_visible,truth_app_fraction,est_app_visible,est_app_fraction,rival_app_visible,rival_app_fraction,twin_app_visible,twin_app_fraction,aligned,aligned_patches,alignment_visible\n";
    }
    bool pass = true;
    if (mode == "rotation" || mode == "both") pass = run_rotation(rig, pattern, per_view, seed, views, csv) && pass;
    if (mode == "pairs" || mode == "both") pass = run_pairs(rig, pattern, csv) && pass;
    std::printf("%s\n", pass ? "ALL BARS MET" : "SOME BARS NOT MET");
    return pass ? 0 : 1;
  } catch (const gridlight::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}

#pragma once
// PoseEstimator: the pose of one frame against a SurfaceMap from its keypoints alone (no prior).
//
//  1. match     brute-force 2-NN (descriptor norm of the detector), Lowe ratio test (0.7, the
//               thesis' choice), optionally restricted to keypoints of the same Laplacian sign
//               (class_id, as SURF sets it); when two frame keypoints pick the same map point only
//               the closer one is kept, since a map point can be seen once.
//  2. ransac    cv::solvePnPRansac with a minimal solver (P3P/AP3P/EPnP) and a pixel threshold.
//  2b. support  (when the ratio-test inliers are too few for a pose but enough for a seed) the seed
//               pose is tested against each frame keypoint's few nearest map points, not only the
//               first: a checkerboard corner's right map point is often not its nearest. The pairs
//               within the threshold, one per map point and per keypoint, are refined on; the
//               pose then needs min_inliers of them, as a ratio-test pose does. A seed that loses
//               inliers under refinement, or a support pose that drops a seed inlier, is no pose.
//  2c. weak     (when 2b did not reach a pose either) a RANSAC seed of a handful of inliers, spread
//               over the image, projects every map point; each is matched by descriptor among the
//               frame keypoints near its projection only (radius from the seed's predicted
//               uncertainty), with a ratio test among those local candidates: the checkerboard's
//               corners all look alike globally, but rarely within a few pixels. RANSAC + LM on
//               these, twice; the pose then needs many inliers and the usual chain below.
//  2d. cluster  (cluster_seed, on by default; when 1-2c gave no pose, whatever stopped them) every
//               frame keypoint's candidate_k nearest map points vote, Hough-style, for the 2D
//               similarity (turn, scale, shift) that carries the reference image onto the frame;
//               the fullest bins, one pair per keypoint and per map point, are each a RANSAC
//               problem of their own, far cleaner than all the candidates together: a wrong
//               candidate on repetitive texture points at a look-alike elsewhere, each at its own
//               offset, while the right ones agree. A seed found there is grown as in 2c and
//               judged like any other pose.
//  3. refine    cv::solvePnPRefineLM on the inliers, then the inliers are recounted with the refined
//               pose (threshold again) and refined once more; RMS is over the final inliers.
//  3b. guided   (optional, on by default) with the refined pose, every map point is projected and
//               matched to the frame keypoints within guided_radius_px of it (same sign, a looser
//               ratio among those candidates, a distance cap relative to the first inliers), then
//               the pose is refined on these matches. Repetitive texture (a checkerboard) fails
//               the global ratio test, but not the local one; a wrong pose gains no support here.
//  3c. planar   when the inliers' 3D points are nearly coplanar, a pose from a narrow view has a
//               twin (the plane tilted the other way, cv::solvePnPGeneric IPPE gives both) that
//               fits almost as well; both are refined and the better is kept only when its RMS is
//               clearly lower (planar_ambiguity_ratio), else there is no pose (kAmbiguousPose).
//               For any shape (second_opinion), an EPnP pose of the inliers, refined, is one more
//               candidate: LM from a poor RANSAC start can stop tens of degrees off.
//  3c'. aligned (when estimate() has the frame and the map has appearance patches) a pose refused
//               for its conditioning alone (keypoints bunched in part of the image let rotation
//               and translation trade) is refined again on its keypoint inliers and the map's
//               appearance patches, each found in the frame by sliding it around where the pose
//               puts it (AppearanceModel::locate); kept when enough patches over the view fit it
//               and the joint pairs pin it (options: appearance_alignment). The patches fit an
//               alias of a repetitive pattern as well, so an aligned pose must also look clearly
//               better than its rivals and twin at step 3e.
//  3c''. patches (patch_refinement: off by default, on for a map of faint texture, see Session)
//               the pose is placed on the appearance patches alone, the keypoints having only
//               chosen it, and refused when they do not fit it; a twin refusal of 3c is lifted
//               when the patches bring pose and twin onto one pose or clearly prefer one; and 3e
//               compares poses by the patches located where each puts them.
//  3d. rivals   (planar inliers, rival_sigmas > 0) negative evidence against a symmetric alias: a
//               repetitive planar pattern (a checkerboard) fits the pose turned by a quarter or half
//               turn about the plane normal, or shifted by a period, as well as the true one, on
//               as many inliers. What differs is the rest of the map: the aliased pose puts map
//               points where the frame has no matching keypoint (the white margin around the
//               pattern). For each turn (0, 90, 180, 270 deg about the inlier plane's normal) the
//               in-plane shift best supported by the frame keypoints' candidate matches is found
//               by voting; each such rival is refined and guided-matched like the winner, and the
//               map points each explains (a frame keypoint of the same sign at its projection) are
//               compared where the two disagree; a rival clearly ahead (a sign test) makes the
//               pose ambiguous (kAmbiguousPose), or with rival_swap is finished as the pose in its
//               place and kept when it stands on its own.
//  3e. appearance (when estimate() has the frame and the map has appearance patches) the map's
//               textured reference patches, laid on the scanned surface, are correlated with the
//               frame where the pose puts them, and where each rival of step 3d and the planar twin
//               of step 3c put them (appearance_check.hpp). A rival or twin whose patches agree
//               clearly more often makes the pose ambiguous; a rival that also looks clearly better
//               than every other rival is swapped in (rival_swap) and judged as above. The
//               keypoints cannot tell a checkerboard from its half turn; the marks around it can.
//  4. verdict   a pose is only returned when every check holds: enough matches, enough inliers,
//               enough of the matches are inliers, the RMS is low, all inliers lie in front of the
//               camera and they are not bunched in a small patch of the image. Otherwise the result
//               carries no pose and the first check that failed as its reason: a wrong pose is
//               worse than none.

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include <optional>
#include <utility>
#include <vector>

#include "gridlight/core/stage_timer.hpp"
#include "gridlight/geometry/rigid_transform.hpp"
#include "gridlight/tracking/appearance_check.hpp"
#include "gridlight/tracking/surface_map.hpp"
#include "gridlight/tracking/tracking_state.hpp"

namespace gridlight {

enum class MatcherKind { kBruteForce, kFlann };
enum class MinimalSolver { kP3P, kAP3P, kEPnP };

struct PoseSigma {
  double rotation_deg = 0.0;
  double position_percent = 0.0;
};

// Levenberg-Marquardt iterations of each refinement (OpenCV's own default is 20).
constexpr int kDefaultLmIterations = 100;

struct PoseEstimatorOptions {
  MatcherKind matcher = MatcherKind::kBruteForce;
  double ratio = 0.7;                 // Lowe ratio: best distance < ratio * second best
  bool laplacian_sign_culling = true; // only match keypoints whose class_id agree (when both set)
  // A second neighbour whose reference keypoint lies within this many pixels of the first's is the
  // same blob detected twice (another scale or orientation), not a rival: the ratio is taken
  // against the next neighbour elsewhere. 0 turns this off.
  double colocated_px = 2.0;
  // SURF maps only: guided matching (steps 2c, 2d, 3b, 3d) compares a frame keypoint
  // with a map point's descriptor as it would be with its keypoint turned by 0, 1, 2 or 3 quarter
  // turns (gridlight::turn_surf_descriptors), the closest standing for the point. A checkerboard
  // corner's orientation is ambiguous by quarter turns: on the rig-a warps a third of the right
  // pairs had angles 90 deg apart, and their descriptors did not match. The global ratio test is
  // left at one turn (four would double a full track's time for one warp in 351). Ignored for
  // descriptors other than SURF's (64 or 128 floats).
  bool quarter_turns = true;
  // Candidate support (step 2b): when the ratio-test inliers are fewer than min_inliers but at least
  // seed_inliers, every frame keypoint's candidate_k nearest map points are tested against the
  // seed pose; on repetitive texture the right map point is often the 2nd-4th neighbour. 0 = off.
  int candidate_k = 4;
  // seed_inliers: a seed also must keep all its RANSAC inliers when refined, and the support
  // pose must keep all the seed's.
  int seed_inliers = 8;
  // A pose standing on candidate support needs this many inliers (every gross support pose on the
  // rig-a warps had 15-26, the right ones up to 100).
  int min_support_inliers = 30;
  // A RANSAC pose whose LM refinement keeps fewer than this fraction of its inliers is no pose:
  // the minimal solution was ill-conditioned (on the rig-a warps with the plane-extended maps, a
  // 78 deg-off pose kept 18 of 27 right inliers, then guided matching restored all 27).
  double min_refined_fraction = 0.85;
  // Iterations of every LM refinement (cv::solvePnPRefineLM; it stops earlier once converged).
  // OpenCV's 20 are too few where rotation and translation trade along a narrow valley (a plane
  // seen obliquely): rig-a pair 1 -> 7 stopped 4.1 deg off at 0.91 px RMS with all 160 inliers
  // right correspondences, where the true pose fits them to 0.53 px; with 100 it is 1.0 deg off.
  int lm_iterations = kDefaultLmIterations;
  MinimalSolver solver = MinimalSolver::kAP3P;
  int ransac_iterations = 300;
  double ransac_threshold_px = 2.0;
  double ransac_confidence = 0.999;
  int min_matches = 12;               // fewer -> kTooFewMatches
  int min_inliers = 15;               // fewer ratio-test inliers (before guided matching) -> kTooFewInliers
  int good_inliers = 30;              // at least this many -> TRACKING, else LIMITED
  double min_inlier_ratio = 0.15;     // inliers / matches below this -> kLowInlierRatio
  double max_rms_px = 1.0;            // inlier RMS above this -> kHighReprojectionError
  // The inliers' bounding box must be at least this fraction of the image's shorter side in both
  // directions: a pose from a small patch is badly conditioned and is the usual false positive.
  double min_spread_fraction = 0.08;
  // Inliers whose 3D spread across their best-fit plane is below this fraction of their spread
  // along it are treated as planar; 0 turns the twin-pose test off.
  double planar_thickness_fraction = 0.15;
  // The twin must have at least this times the RMS of the chosen pose.
  double planar_ambiguity_ratio = 1.6;
  // Step 3c also refines an EPnP pose of the final inliers (any shape) as a further candidate: the
  // better-fitting one is kept, and a distinct one fitting about as well makes the pose ambiguous.
  bool second_opinion = true;
  // Conditioning: the standard deviations of the rotation (deg) and of the camera centre (% of
  // the inliers' median depth) predicted from the inliers' geometry (Gauss-Newton covariance at
  // 1 px keypoint noise) must stay below these; 0 = off. A small or distant patch lets rotation
  // and translation trade against each other: such poses are refused (kAmbiguousPose) rather
  // than reported degrees or percent off.
  double max_rotation_sigma_deg = 0.0;
  double max_position_sigma_percent = 2.0;
  bool guided_matching = true;
  double guided_radius_px = 5.0;
  double guided_ratio = 0.85;
  // A guided match must be closer than this times the median descriptor distance of the
  // ratio-test inliers (detector-agnostic: no absolute L2 or Hamming threshold).
  double guided_distance_factor = 1.6;
  // Rounds of guided matching + refinement after a pose (step 3b); a round that adds no inlier
  // ends it. The refined pose of a round projects the map closer to its keypoints than the last.
  int guided_rounds = 2;
  // Step 2c, guided matching from a weak seed: when neither the ratio-test inliers nor candidate
  // support reach a pose, a RANSAC seed of at least weak_seed_inliers inliers (all kept by LM,
  // spread over weak_seed_spread_fraction of the shorter image side in both directions) projects
  // every map point; each is matched among the frame keypoints within a radius of its projection
  // (weak_radius_base_px + weak_radius_sigmas x the seed's predicted projection sigma at its RMS,
  // points whose radius would exceed weak_radius_max_px are left out), by descriptor with the
  // local ratio (guided_ratio) and the distance cap (guided_distance_factor x the seed inliers'
  // median). RANSAC + LM on those matches, weak_rounds times (the radius shrinks as the pose
  // firms up); every round needs weak_min_inliers guided matches and inliers, the result must
  // keep weak_seed_kept_fraction of the seed inliers, then passes the same chain as any pose
  // (guided, twin, verdict, rivals). On rig-a: pairs 7 -> 11 of 56 posed, warps 67 -> 72 % and
  // 76 -> 80 %, no gross pose (docs/tracking.md).
  bool weak_seed_guided = true;
  int weak_seed_inliers = 5;
  double weak_seed_spread_fraction = 0.15;
  double weak_radius_base_px = 2.0;
  double weak_radius_sigmas = 3.0;
  double weak_radius_max_px = 12.0;
  int weak_rounds = 2;
  int weak_min_inliers = 30;
  double weak_seed_kept_fraction = 0.8;
  // When LM loses RANSAC inliers (cv::solvePnPRansac ends with EPnP on its inliers, which can land
  // far off on a planar handful), re-solve those inliers by SQPnP for the weak seed. Off: on rig-a
  // it poses far more (pairs 16 of 56, warps 82 % / 86 %) with no gross pose at these defaults,
  // but with weak_rounds = 3 a quarter-turn alias got through that the rival test missed.
  bool weak_seed_resolve = false;
  // Step 2d, a seed from clustered candidates: the candidate_k nearest map points of every frame
  // keypoint vote in bins of cluster_turn_bin_deg, a size ratio of cluster_scale_bin and
  // cluster_position_bin_fraction of the image's longer side (where the similarity puts the
  // reference image's centre); the cluster_peaks fullest distinct bins, in turn, get RANSAC (at
  // most cluster_ransac_iterations, fewer where finding a seed of cluster_seed_inliers among the
  // bin's pairs at ransac_confidence needs fewer), and a seed of cluster_seed_inliers inliers that
  // LM keeps (min_refined_fraction) and that spreads like a weak seed is grown by step 2c's guided
  // matching; a seed of min_inliers that does not grow is a pose of its own. Costs a frame with
  // nothing to match ~2x its detection (BM_LostFrames). Needs candidate_k >= 1.
  bool cluster_seed = true;
  double cluster_turn_bin_deg = 30.0;
  double cluster_scale_bin = 2.0;
  double cluster_position_bin_fraction = 0.125;
  int cluster_peaks = 3;
  int cluster_ransac_iterations = 1000;
  int cluster_seed_inliers = 8;
  // Every cluster's seed is grown; the grown pose with the most candidate support (frame
  // keypoints whose candidate_k nearest map points hold one it projects within the RANSAC
  // threshold) is kept, unless another seed or grown pose that moves its inliers by more than
  // cluster_distinct_px (median) has cluster_support_ratio of that support (kAmbiguousPose).
  double cluster_distinct_px = 8.0;
  double cluster_support_ratio = 0.7;
  // The kept pose must explain (step 3d's evidence) at least this share of the map points it puts
  // in view, else kLowInlierRatio.
  double cluster_min_explained_fraction = 0.5;
  // Step 3d refuses a pose from step 2d when its best rival leads by this many sigmas (instead of
  // rival_sigmas): such a pose stood on no ratio test.
  double cluster_rival_sigmas = 2.0;
  // Step 3d judges a pose from a weak seed (step 2c) at cluster_rival_sigmas too: its seed had
  // fewer ratio-test inliers than a pose needs (rig-a hold-out warp: a weak-seed pose shifted by
  // whole squares, 9 % off, was 3.8 sigmas behind its rival).
  bool weak_seed_strict_rivals = true;
  // The poses held to cluster_rival_sigmas (clustered candidates, swapped rivals, and weak seeds
  // while weak_seed_strict_rivals is on: none stood on a ratio-test majority) must also be better
  // conditioned than max_position_sigma_percent asks: the 5 % gross-error line at least 5
  // predicted sigmas away, else kAmbiguousPose (or step 3c' aligns them); 0 = off. On the rig-a
  // warps every gross pose that was not an alias came from these paths: nearly all inliers right
  // but bunched in a third of the image, 1.43-1.94 % predicted sigma, 3-49 deg off; and a shifted
  // alias at 1.23 % (fresh seed 52 view 08 warp 6, 5.4 % off), which, aligned, does not lead its
  // rivals. Since step 3c' recovers the right poses it refuses, the limit costs little.
  double strict_max_position_sigma_percent = 1.0;
  // Step 3d: among the map points both the winner and its best rival put in view, those only one
  // of them explains (a frame keypoint of the point's sign within evidence_radius_px of its
  // projection) are counted; when they favour the rival by this many standard deviations of an
  // even split ((only rival - only winner) / sqrt(only winner + only rival)), the pose is
  // kAmbiguousPose. 0 turns the rival search off. On rig-a the aliased poses were 6.2 and 8.5
  // sigmas behind their rivals, right poses at most 3.3 (warps) and never behind on the pairs.
  double rival_sigmas = 4.0;
  // Step 3d: a rival that leads by rival_sigmas is finished as the pose in the winner's place:
  // guided matching from it, steps 3b-4, its own rivals judged at cluster_rival_sigmas, no second
  // swap; kept only when it then leads its own best rival, else kAmbiguousPose. On rig-a a
  // winner shifted by whole squares puts map points in view that the frame does not show, and its
  // rival was the true pose (2-3 warps per seed and 4 board pairs posed, none wrong).
  bool rival_swap = true;
  // ... and only when that rival is the one rival (of the four turns) leading the winner by
  // rival_sigmas; with two, the winner is refused and nothing is swapped in.
  bool rival_swap_needs_sole_leader = true;
  double evidence_radius_px = 3.0;
  // Step 3e, the appearance check (appearance_check.hpp; only when estimate() is given the frame
  // and the map has patches): the map's textured reference patches are projected with the pose and
  // with its best rival of step 3d, and each correlated with the frame; a patch agrees at
  // appearance_min_correlation. When the rival's agreeing share exceeds the pose's by
  // appearance_rival_margin (both with appearance_min_visible patches in view), the pose is
  // kAmbiguousPose.
  bool appearance_check = true;
  double appearance_min_correlation = 0.6;
  double appearance_max_view_angle_deg = 75.0;
  int appearance_min_visible = 20;
  double appearance_rival_margin = 0.05;
  // Each frame keypoint's this many nearest map points vote for the rivals' shifts: on a
  // checkerboard a corner's right map point is rarely among its first few.
  int rival_k = 16;
  // Step 3c', alignment by appearance (only with the frame and map patches, as step 3e): a pose
  // refused for its conditioning alone (max_position_sigma_percent, or for the strict paths
  // strict_max_position_sigma_percent) is refined again on its keypoint inliers together with the
  // map's appearance patches located in the frame around where it puts them
  // (AppearanceModel::locate, `alignment`), alignment_rounds times, each round from the last
  // one's pose. Keypoints bunched in a third of the image leave rotation and translation free to
  // trade; the patches cover all the lit surface in view. The aligned pose is kept when at least
  // alignment_min_patches patches, and alignment_min_fraction of those visible, fit it within
  // ransac_threshold_px, when it keeps weak_seed_kept_fraction of the keypoint inliers, and when
  // the joint pairs predict a sigma within the limit the pose failed; it then goes on through
  // steps 3d-3e like any pose. The fraction matters more than the sigma: a pose degrees off
  // still finds the patches near its keypoints, but not those far from them, and a thousand
  // patches bunched like the keypoints would predict a small sigma from their number alone.
  bool appearance_alignment = true;
  int alignment_rounds = 3;
  double alignment_threshold_px = 1.0;  // a located patch fits the pose within this (keypoints: ransac_threshold_px)
  int alignment_min_patches = 40;
  double alignment_min_fraction = 0.2;
  AppearanceLocateOptions alignment;
  // Refinement on the patches, for faint texture (off by default; the Session turns it on for a
  // map of faint texture, SessionOptions::faint). Faint keypoints (rig-a view 09's calendar lines
  // at Hessian 15 sit ~1 px from their true place, the board's corners 0.5 px) give poses 1-4 deg
  // off that fit them better than the truth does; the patches, located to a fraction of a pixel
  // over all the surface in view, place the pose instead. Needs the frame (estimate() without one
  // runs none of this). Four changes:
  // - Step 3c'', after step 3c': the pose is refined on the map's appearance patches alone
  //   (alignment_rounds rounds as in step 3c', without the keypoints) and replaced by that pose
  //   when the last round fits alignment_min_patches patches and alignment_min_fraction of those
  //   visible, and when the frame then shows patch_refinement_min_fraction of the visible
  //   patches where it puts them (located_score); otherwise it is refused (kImplausiblePose).
  //   Then steps 3d-3e judge it. The floor stands on one sheet: over 1,158 posed rig-a view-09
  //   warps the right poses located 0.50 or more, the three wrong ones (4-5 deg off, the
  //   patches aligned onto look-alike lines) 0.28-0.38.
  // - Step 3c: a pose refused for its planar twin is kept when the patches, aligned from the pose
  //   and from the twin, either bring both onto one pose (within a degree) or fit one of them by
  //   appearance_rival_margin of the visible patches more.
  // - Step 2d's floor on the map points a clustered pose explains (cluster_min_explained_fraction)
  //   is not applied: faint keypoints repeat too seldom for it, and the patches judge the pose.
  // - Step 3e compares poses by located_score() (patches found within alignment_threshold_px of
  //   where a pose puts them) instead of the agreement, which blank paper gives any pose.
  bool patch_refinement = false;
  double patch_refinement_min_fraction = 0.45;

  // Throws InvalidArgument naming the field.
  void check() const;
};

// A pose refined on its inliers (indices into the pairs it was refined on) and their RMS.
struct RefinedPose {
  RigidTransform cam_from_world;
  std::vector<int> inliers;
  double rms_px = 0.0;
};

// The outcome of one estimate. Matched pairs are kept so a frame-to-frame tracker can take over.
struct PoseEstimate {
  std::optional<RigidTransform> cam_from_world;
  TrackingReason reason = TrackingReason::kNone;  // why there is no pose (kNone when there is one)
  int keypoints = 0;
  int matches = 0;
  int inliers = 0;
  double rms_px = 0.0;  // over the final inliers (also filled when the pose was refused)
  PoseSigma sigma;  // predicted uncertainty of the final pose (see options)
  // Step 3d: map points the final pose puts in view, those it explains, and the most any rival
  // explains (-1 when no rival was searched).
  int evidence_in_view = 0;
  int evidence_explained = 0;
  int rival_explained = -1;
  int rival_in_view = 0;
  bool rival_swapped = false;  // the pose is the first winner's best rival (rival_swap)
  // Of the map points both put in view: explained by the winner only, by the rival only.
  int winner_only = 0, rival_only = 0;
  // Step 3e: the appearance of the pose, of its best-looking rival and of its planar twin (empty
  // when not checked: no frame, no patches, or neither rival nor twin to compare with).
  AppearanceScore appearance, rival_appearance, twin_appearance;
  // Step 3c': located patches that the aligned pose fits, of those visible (0 when the step did not
  // run or a round located too few; also filled when the aligned pose was then not kept); the pose
  // is the aligned one when appearance_aligned.
  bool appearance_aligned = false;
  int aligned_patches = 0, alignment_visible = 0;
  // Step 3c'' (patch_refinement): the pose is the one refined on the patches; its located patches
  // that fit it, of those visible (also filled when the refinement refused the pose).
  bool patch_refined = false;
  int refined_patches = 0, refinement_visible = 0;
  // Step 2c: whether a weak seed was tried, its inliers, and the guided matches of its last round
  // (0 when not tried); the pose stands on it when weak_seed_kept.
  bool weak_seed_tried = false, weak_seed_kept = false;
  int weak_seed_inliers = 0, weak_guided_matches = 0;
  // Step 2d: the clusters whose RANSAC was tried (0 when the step did not run); the pose stands on
  // one when cluster_seed_kept.
  int clusters_tried = 0;
  bool cluster_seed_kept = false;
  // Step 3b: guided matches of the last round (0 when it did not run).
  int guided_matches = 0;
  // The final inliers: frame pixel and map point.
  std::vector<cv::Point2f> inlier_pixels;
  std::vector<cv::Point3f> inlier_points;
  std::vector<int> inlier_map_indices;
  StageTimings timings;  // "match", "pnp", and those of the steps that ran: "support", "weak", "cluster", "guided", "planar", "alignment", "rivals", "appearance", "refinement"
};

// What each step of one estimate kept, for evaluation against ground truth (where the right
// matches are lost). Pairs are (frame keypoint, map point); indices into the pair lists.
struct PoseTrace {
  std::vector<std::pair<int, int>> matches;   // after the ratio test and the one-per-map-point rule
  std::vector<int> ransac_inliers;            // into `matches`, as cv::solvePnPRansac returned them
  std::vector<int> refined_inliers;           // into `matches`, after LM and recounting
  std::vector<std::pair<int, int>> final_pairs;  // the pairs the verdict saw (guided ones when kept)
  std::vector<int> final_inliers;             // into `final_pairs`
  bool candidate_kept = false;  // the pose stands on candidate support (step 2b)
  bool weak_seed_kept = false;  // the pose stands on guided matching from a weak seed (step 2c)
  bool cluster_seed_kept = false;  // the pose stands on a seed from clustered candidates (step 2d)
  std::optional<RigidTransform> weak_seed;  // the weak seed's pose, when step 2c ran
  bool guided_kept = false;
  std::optional<RigidTransform> passed;  // the pose that passed the verdict, before step 3d
  std::optional<RigidTransform> rival;  // the best rival of step 3d, when one was found
  double rival_turn_deg = 0;            // its turn about the inlier plane's normal
  bool rival_swapped = false;           // the pose is the first winner's rival
  struct RivalTry {
    double turn_deg = 0;
    int votes = 0, inliers = 0, explained = 0, winner_only = 0, rival_only = 0;
    RigidTransform cam_from_world;
  };
  std::vector<RivalTry> rival_tries;  // every rival of step 3d that was refined
};

class PoseEstimator {
 public:
  // `norm` is the detector's defaultNorm() (NORM_L2 for SURF, NORM_HAMMING for ORB).
  PoseEstimator(const SurfaceMap& map, int norm, PoseEstimatorOptions options = {});

  // Pose of a frame from its keypoints and descriptors (as the detector gave them).
  // `trace`, when given, receives what each step kept.
  PoseEstimate estimate(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                        PoseTrace* trace = nullptr) const;
  // The same with the frame the keypoints came from (CV_8UC1, camera-sized; else InvalidArgument),
  // so that poses are also judged by their appearance (step 3e).
  PoseEstimate estimate(const cv::Mat& frame, const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                        PoseTrace* trace = nullptr) const;

  const PoseEstimatorOptions& options() const { return options_; }

  // Negative evidence of a pose (step 3d): the map points it puts in view (inside the image by
  // evidence_radius_px, in front) and those it explains: a frame keypoint of the same Laplacian
  // sign lies within evidence_radius_px of the projection. No descriptor test: on a checkerboard
  // an aliased match can be closer in descriptor than the right one (pair 1 -> 2 of rig-a), while
  // what an alias cannot fake is a keypoint where the frame has none (the white margin).
  struct Evidence {
    int in_view = 0, explained = 0;
  };
  // `explained`, when given, gets one flag per map point: 0 out of view, 1 in view, 2 explained.
  Evidence evidence(const std::vector<cv::KeyPoint>& keypoints, const RigidTransform& cam_from_world,
                    std::vector<uchar>* explained = nullptr) const;

 private:
  struct Match {
    int frame = -1, map = -1;
    float distance = 0;
  };
  // Ratio-test matches; `candidates` / `rival_candidates`, when given, get every frame keypoint's
  // candidate_k / rival_k nearest same-sign map points.
  std::vector<Match> match(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                           std::vector<Match>* candidates, std::vector<Match>* rival_candidates) const;
  std::vector<Match> candidate_support(const std::vector<cv::KeyPoint>& keypoints, const std::vector<Match>& candidates,
                                      const RigidTransform& cam_from_world) const;
  std::vector<Match> guided_match(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                                  const RigidTransform& cam_from_world, float max_distance) const;
  // Guided matching from `start` and the pose refined on its matches (points / pixels parallel to
  // them); with fewer than `min_matches` matches nothing is refined (no pose inliers).
  struct GuidedPose {
    std::vector<Match> matches;
    std::vector<cv::Point3f> points;
    std::vector<cv::Point2f> pixels;
    RefinedPose pose;
  };
  GuidedPose guided_pose(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                         const RigidTransform& start, float max_distance, std::size_t min_matches) const;
  // The map points and frame keypoint positions of `matches`, in their order.
  void correspondences(const std::vector<Match>& matches, const std::vector<cv::KeyPoint>& keypoints,
                       std::vector<cv::Point3f>& points, std::vector<cv::Point2f>& pixels) const;
  // Step 2c's matching: each map point within its own radius (`radius`, one per map point; <= 0:
  // left out) of its projection; the grid's cell is `max_radius`.
  std::vector<Match> guided_match_radii(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                                        const RigidTransform& cam_from_world, const std::vector<cv::Point2f>& projected,
                                        const std::vector<double>& radius, double max_radius,
                                        float max_distance) const;
  // Step 2c from `seed` (refined, its inliers into `seed_points` / `seed_pixels`); the guided
  // pose and its matches when it holds (`kept`), the guided matches of the last round in `guided`.
  struct WeakSeedPose {
    bool kept = false;
    int guided = 0;
    RefinedPose pose;
    std::vector<Match> matches;
    std::vector<cv::Point3f> points;
    std::vector<cv::Point2f> pixels;
  };
  WeakSeedPose weak_seed_pose(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                              const RefinedPose& seed, const std::vector<cv::Point3f>& seed_points,
                              const std::vector<cv::Point2f>& seed_pixels, float max_distance) const;
  // Step 2d from the candidates; a kept pose when one of the clusters' seeds grows (step 2c).
  WeakSeedPose cluster_seed_pose(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                                 const std::vector<Match>& candidates, int* clusters_tried,
                                 TrackingReason* refusal) const;
  // Steps 3b-4 on a pose that has its support (refined on `final_matches`, parallel to
  // points/pixels); `strict`: its rivals are judged at cluster_rival_sigmas and its conditioning
  // at strict_max_position_sigma_percent (a pose from
  // step 2d, 2c or a swap); `may_swap`: a rival far ahead may take its place (rival_swap).
  // The frame for step 3e (`grey` empty: not checked), brought to half resolution on first use:
  // most frames never reach the step.
  struct AppearanceFrame {
    cv::Mat grey, half;
    const cv::Mat& half_resolution() {
      if (half.empty()) half = AppearanceModel::half_resolution(grey);
      return half;
    }
  };
  PoseEstimate estimate_on(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                           AppearanceFrame& frame, PoseTrace* trace) const;
  PoseEstimate finish_pose(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                           AppearanceFrame& frame, const std::vector<Match>& rival_candidates, RefinedPose refined,
                           std::vector<Match> final_matches, std::vector<cv::Point3f> points,
                           std::vector<cv::Point2f> pixels, PoseEstimate est, PoseTrace* trace,
                           StageTimer& timer, bool strict, bool may_swap) const;
  // Step 3c': the pose aligned on its keypoint inliers and the located appearance patches, or
  // nothing when it does not meet the options' tests; `limit` is the position sigma (%) it failed.
  // Fills est.aligned_patches and alignment_visible whenever the rounds ran.
  struct AlignedPose {
    RefinedPose pose;  // inliers into the keypoint pairs
    PoseSigma sigma;   // of the joint pairs
  };
  // The alignment rounds from `start`, on the given keypoint pairs (none for a rival) and the
  // patches located around each round's pose; `aligned` false when a round locates too few.
  struct PatchAlignment {
    bool aligned = false;
    RefinedPose pose;  // inliers into the joint pairs: the keypoints given, then the patches
    PoseSigma sigma;
    int patches = 0, visible = 0;
  };
  // The patches visible under `pose` (located with room to slide) and, as `agreeing`, those the
  // frame shows within alignment_threshold_px of where the pose puts them (AppearanceModel::locate).
  AppearanceScore located_score(const cv::Mat& frame_half, const RigidTransform& pose) const;
  // Whether an alignment's last round fits alignment_min_patches patches and alignment_min_fraction
  // of those visible (steps 3c' and 3c'').
  bool holds_on_patches(const PatchAlignment& a) const;
  PatchAlignment align_on_patches(const cv::Mat& frame_half, const RigidTransform& start,
                                  std::vector<cv::Point3f> keypoint_points,
                                  std::vector<cv::Point2f> keypoint_pixels) const;
  std::optional<AlignedPose> align_by_appearance(AppearanceFrame& frame, const RefinedPose& refined,
                                                 const std::vector<cv::Point3f>& points,
                                                 const std::vector<cv::Point2f>& pixels, double limit,
                                                 PoseEstimate& est) const;
  struct Rival {
    RigidTransform cam_from_world;
    Evidence evidence;
    double turn_deg = 0;
    // Over the map points both poses put in view: explained by the winner only, by the rival only.
    int winner_only = 0, rival_only = 0;
    // Rivals (of the up to four turns) that lead the winner by rival_sigmas, this one included.
    int leading = 0;
    // Its own descriptor cap for guided matching (guided_distance_factor x the median distance of
    // the matches it stands on): a refuted winner's says nothing of it.
    float guided_cap = 0;
    // The winner's lead in standard deviations of a fair split (negative: the rival leads).
    double margin() const {
      const int n = winner_only + rival_only;
      return n == 0 ? 0.0 : (winner_only - rival_only) / std::sqrt(static_cast<double>(n));
    }
  };
  // Step 3d: the rival of `winner` (turned about `inlier_points`' plane) furthest ahead of it (`tried`, when given, gets every rival refined); none when the inliers are not planar or no rival gathers a seed's worth of votes.
  // `winner_flags`: the winner's evidence per map point (0 out of view, 1 in view, 2 explained).
  std::optional<Rival> best_rival(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                                  const std::vector<Match>& candidates, const RigidTransform& winner,
                                  const std::vector<cv::Point3f>& inlier_points, float max_distance,
                                  const std::vector<uchar>& winner_flags, PoseTrace* trace,
                                  std::vector<Rival>* tried = nullptr) const;

  const SurfaceMap* map_;
  int norm_;
  PoseEstimatorOptions options_;
  // Map descriptors split by Laplacian sign (index 0: class_id <= 0 ... see .cpp) with the map
  // index of each row, so sign culling costs nothing and halves the matching work.
  struct Partition {
    cv::Mat descriptors;
    std::vector<int> map_index;
  };
  std::vector<Partition> partitions_;
  // The map's descriptors at 0, 1, 2, 3 quarter turns (quarter_turns), else only at 0.
  std::vector<cv::Mat> turned_;
  AppearanceModel appearance_;  // the map's patches (step 3e); empty when off or the map has none
  // Distance between a frame descriptor and map point j's descriptor at its best turn.
  float descriptor_distance(const cv::Mat& frame_row, int j) const;
};

// One Levenberg-Marquardt refinement of `cam_from_world` on all the pairs (no selection).
RigidTransform fit_pose_lm(const std::vector<cv::Point3f>& points, const std::vector<cv::Point2f>& pixels,
                           const CameraIntrinsics& camera, const RigidTransform& cam_from_world,
                           int lm_iterations = kDefaultLmIterations);

// Pose refinement and the checks above, shared with the frame-to-frame tracker: refines
// `cam_from_world` on the pairs, keeps those within `threshold_px`, refines again. Returns the
// final inlier indices into the inputs and their RMS (RefinedPose, above PoseEstimator).
RefinedPose refine_pose(const std::vector<cv::Point3f>& points, const std::vector<cv::Point2f>& pixels,
                        const CameraIntrinsics& camera, const RigidTransform& cam_from_world, double threshold_px,
                        int lm_iterations = kDefaultLmIterations);

// Step 3c on a refined pose: may replace `pose` by its better planar twin or by the refined EPnP
// pose of its inliers (second_opinion); kAmbiguousPose when a distinct one fits about equally,
// kNone otherwise.
// `twin`, when given, gets the nearest distinct solution however much worse it fits (none when
// there was no other solution).
TrackingReason resolve_planar_twin(const std::vector<cv::Point3f>& points, const std::vector<cv::Point2f>& pixels,
                                   const CameraIntrinsics& camera, const PoseEstimatorOptions& options,
                                   RefinedPose& pose, std::optional<RigidTransform>* twin = nullptr);

// Median depth (camera Z) of world points under `cam_from_world`: the scene distance the
// position figures are percentages of. `points_in_world` must not be empty.
double median_depth(const RigidTransform& cam_from_world, const std::vector<cv::Point3f>& points_in_world);

// Predicted standard deviations of `pose` from its inliers at 1 px noise per coordinate: the
// largest marginal of (J^T J)^-1 for the rotation (deg) and for the camera centre (% of the
// inliers' median depth). Infinite when the inliers do not constrain the pose.
PoseSigma pose_sigma(const RefinedPose& pose, const std::vector<cv::Point3f>& points, const CameraIntrinsics& camera);

// The checks of step 4 on a refined pose (inliers only); kNone when the pose holds.
TrackingReason verdict(const RefinedPose& pose, const std::vector<cv::Point3f>& points,
                       const std::vector<cv::Point2f>& pixels, int matches, const CameraIntrinsics& camera,
                       const PoseEstimatorOptions& options);

}  // namespace gridlight

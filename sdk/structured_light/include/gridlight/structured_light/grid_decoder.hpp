#pragma once
// GridDecoder: one BGR camera frame of the colour grid -> labelled grid nodes.
//
// Pipeline (each stage is timed in ScanResult::timings):
//  1. ridges     Brightness = max(B,G,R); Gaussian second derivatives d2/dx2 and d2/dy2 at the
//                stripe scale (with a rig, a second coarser scale where stripes are too wide). A vertical stripe is a ridge across x, a horizontal one across y,
//                so the two families separate by filter direction, not by colour. Replaces the
//                thesis' adaptive threshold + thinning: thinning is slow (iterative), merges both
//                directions into one skeleton that must be untangled again, and leaves spurs at
//                every crossing; the ridge filter gives sub-pixel stripe centres directly, one
//                pass per direction, and keeps its contrast on stripes crossing dark print.
//  2. stripes    Non-maximum suppression across the stripe, then greedy linking of centre
//                samples along it into stripe curves, bridging the short gaps where the other
//                family crosses.
//  3. crossings  Every crossing of a vertical and a horizontal curve is a node candidate; its
//                sub-pixel position is the intersection of two local line fits (one per stripe),
//                which uses ~20 centre samples instead of the few pixels of a skeleton junction.
//                Crossings where a stripe does not continue on both sides (three arms, typical of
//                a stripe ending at an occlusion edge beside another surface's stripe) are
//                dropped without a rig and held to a stricter epipolar test with one.
//  4. colours    Each curve's colour is voted from all its samples (the colour integrated across
//                the stripe minus the background beside it: lateral chromatic aberration shifts
//                the channels apart, so the centre pixel alone drifts in hue across the frame),
//                after a per-frame calibration: the hues of the curves of each family are
//                clustered into 4 (k-means on the hue circle, seeded by the nominal hues, keeping
//                their cyclic order), and after a first decode the decoded curves teach each
//                class its hue and everything is decoded again.
//  5. code       Neighbouring curves (from the order of crossings along the other family) must
//                carry consecutive stripe indices. A weighted union-find fixes relative indices
//                over connected sets of stripes; the absolute offset of each set is the one where
//                the De Bruijn sequence best agrees with the curves' colours. Two sets that decode
//                on their own are joined only when their codes agree with the link (occlusion
//                edges); sets that fail get further passes over stronger links only. This is the
//                thesis' window decoding, Hamming amendment and neighbour consistency done once
//                per set of stripes instead of per node: a single wrong colour no longer
//                mislabels a node, it is outvoted (and counted as amended).
//  5b. epipolar decoding (rig only) Every crossing of a stripe with a stripe of the other family
//                whose index is known says, through its epipolar line, which index the stripe
//                must have. Sets the colour code could not decode (1-3 stripes, misread colours)
//                are decoded, and sets whose offset their crossings contradict (typically a set
//                joined across an occlusion edge with a wrong step) re-decoded, per stripe first,
//                at the offset the lines agree on, when the set's own colours do not contradict it.
//  6. epipolar   With a rig, nodes farther than max_epipolar_px from their epipolar line are
//                rejected; of two claims of one (col, row) far apart, the one off its line goes.
//  6b. propagation (rig only) Crossings still unlabelled take the label their decoded grid
//                neighbours imply, verified on the epipolar line, repeated so labels travel
//                along stripes the code never indexed.

#include <opencv2/core.hpp>

#include <optional>

#include "gridlight/geometry/rig.hpp"
#include "gridlight/structured_light/pattern.hpp"
#include "gridlight/structured_light/scan_result.hpp"

namespace gridlight {

struct GridDecoderOptions {
  double ridge_sigma_px = 1.0;        // Gaussian scale of the ridge filter (stripes ~2-4 px wide)
  // Rig only: a second, coarser scale for stripes too wide for the first (near surfaces,
  // defocus: 5-8 px), used where its strongest response nearby exceeds wide_ridge_ratio times
  // the fine one's. 0 disables it. Without a rig it is off (nothing would police its extra labels).
  double wide_ridge_sigma_px = 2.0;
  double wide_ridge_ratio = 1.8;
  double min_ridge_strength = 1.5;    // 8-bit levels (scale-normalised second derivative)
  double relative_ridge_strength = 0.12;  // ... and this fraction of the strongest ridge nearby
  int local_window_px = 31;           // neighbourhood of "nearby" above
  double ridge_anisotropy = 1.0;      // across-stripe curvature must exceed this times along-stripe
  int max_gap_px = 6;                 // gaps bridged along a stripe (crossings, noise)
  // Sideways jump allowed between linked centre samples (1.5 before curves were searched as far
  // as the slope can carry them: 1.8 then gained 0.2% on the sweep with no new wrong label).
  double link_tolerance_px = 1.8;
  int min_stripe_samples = 6;         // shorter curves are noise
  double fit_radius_px = 6.0;         // half-length of the stripe pieces fitted at a crossing
  double max_spacing_ratio = 1.5;     // a gap this much wider than the curve's typical one skips a stripe
  int min_code_matches = 4;           // stripes agreeing with the code before a set is trusted
  double min_code_agreement = 0.7;    // fraction of a set's coloured stripes that must agree
  double max_epipolar_px = 2.0;       // rig only: reject nodes farther from their epipolar line
  // Rig only: decode stripe sets the colour code could not (1-3 stripes, misread colours) and
  // re-decode sets whose offset most of their crossings' epipolar lines contradict, at the offset
  // those lines agree on (when the set's own colours do not contradict it).
  bool epipolar_decoding = true;
  // Rig only, with epipolar_decoding: islands, stripe sets of both families that cross each other
  // but none of which could be decoded (too few stripes for the code, no link to a decoded set),
  // are decoded together: each crossing's epipolar line ties the offsets of its two sets, and the
  // island's colours must make one choice of offsets 100 times likelier than any other the lines
  // allow. Stripes placed from a single crossing whose own colour disagrees stay undecoded.
  bool island_decoding = true;
  // Rig only: a crossing left unlabelled (its stripe got no index, or an index that lost to
  // another claim or to the epipolar test) takes the label its decoded grid neighbours imply,
  // when they agree, the label is free, on its epipolar line (the labels one stripe off are not)
  // and not both its stripes read as other colours.
  bool node_propagation = true;
  // With node_propagation: two neighbours against one still label the crossing when the one's
  // label lies clearly off the epipolar line (at an occlusion edge the neighbour on the other
  // surface proposes that surface's label).
  bool propagation_arbitration = true;
  // With node_propagation: of two crossings proposing one label, the one more of whose
  // neighbours agree takes it, or on a tie between two well-supported ones whose colours agree,
  // the one nearer its epipolar line (a node on an occluding edge lights both surfaces, and
  // either piece is the node). Off: neither is labelled.
  bool propagation_conflicts = true;
  // With node_propagation: a four-armed crossing with no labelled neighbour takes the one label
  // its stripes' colours allow near its epipolar line (none other within twice max_epipolar_px,
  // it within 0.3 px), when most crossings are labelled; propagation goes on from it.
  bool lone_crossings = true;
  // Keep only crossings where both stripes continue on both sides (two samples each within
  // fit_radius_px). A stripe ending at an occlusion edge beside a stripe of another surface makes
  // a three-armed "crossing" of two unrelated stripes; its label would be wrong.
  // With a rig, three-armed crossings are kept when this close to their epipolar line instead.
  bool require_four_arms = true;
  double three_arm_max_epipolar_px = 0.75;
  // Rig only: at a crease both stripes step sideways where they cross; a three-armed crossing
  // found at the end of one piece is taken as a four-armed one in the middle of the break when
  // its label's epipolar line passes nearer there.
  bool bridge_creases = true;
  long long max_frame_pixels = 4096LL * 4096LL;
  int min_frame_side = 16;

  // Throws InvalidArgument naming the field.
  void check() const;
};

class GridDecoder {
 public:
  explicit GridDecoder(PatternDescriptor pattern, GridDecoderOptions options = {});

  // Enables the epipolar constraint (rejection of nodes off their epipolar lines). Checks the rig.
  void set_rig(const RigCalibration& rig);
  const std::optional<RigCalibration>& rig() const { return rig_; }
  const PatternDescriptor& pattern() const { return pattern_; }
  const GridDecoderOptions& options() const { return options_; }

  // Decodes a CV_8UC3 BGR frame (CV_8UC4 BGRA accepted). `mask` (optional, CV_8UC1, frame size):
  // only non-zero pixels are searched. Throws InvalidArgument for an unusable type or size
  // (including larger than max_frame_pixels); a frame without a decodable grid gives an empty
  // result whose `reason` says why. Fills nodes, counts and timings (no 3D: see Scanner).
  ScanResult decode(const cv::Mat& frame, const cv::Mat& mask = {}) const;

 private:
  PatternDescriptor pattern_;
  GridDecoderOptions options_;
  std::optional<RigCalibration> rig_;
  cv::Matx33d fundamental_ = cv::Matx33d::zeros();
};

}  // namespace gridlight

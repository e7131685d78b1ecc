#pragma once
// Stage 6b of the decoder (rig only): labels of crossings from their decoded grid neighbours.
// Internal to gridlight_structured_light.

#include <opencv2/core.hpp>

#include <vector>

#include "gridlight/geometry/camera_model.hpp"
#include "grid_topology.hpp"
#include "stripe_detection.hpp"

namespace gridlight::detail {

struct NodePropagationParams {
  double max_epipolar_px = 2.0;         // the proposed label must lie this close to the line ...
  double three_arm_max_epipolar_px = 0.75;  // ... this close for a three-armed crossing
  // ... and the labels one stripe off in either family this far at least: the neighbours only
  // fix the label up to the stripe the propagation may have skipped or doubled.
  double min_alternative_px = 4.0;  // twice max_epipolar_px
  double max_spacing_ratio = 1.5;  // a step to a neighbour must be as long as the curve's others
  int rounds = 6;                  // labelled crossings teach their neighbours in turn
  // Two neighbours against one: the two win when the one's label lies off the epipolar line
  // (beyond min_alternative_px); otherwise disagreeing neighbours propose nothing.
  bool arbitrate_disagreement = true;
  // Two crossings proposing one label in one round: the one with more agreeing neighbours takes
  // it; on a tie, when each has two or more and neither stripe's colour contradicts it, the one
  // nearer its epipolar line. Otherwise (and with this off) neither.
  bool resolve_conflicts = true;
  // Lone crossings (four-armed, no labelled neighbour on either curve, after the rounds above)
  // take the one label their two stripes' colours allow within min_alternative_px of their
  // epipolar line, when there is exactly one and it lies within `lone_max_epipolar_px`, and at
  // least `lone_min_labelled_share` of all crossings are labelled. Then the rounds run again.
  bool lone_crossings = true;
  double lone_min_labelled_share = 0.5;
  double lone_max_epipolar_px = 0.3;
};

struct PropagatedLabel {
  int crossing = -1;
  int col = -1, row = -1;
  int support = 0;         // neighbours that proposed this label
  double epipolar_px = 0;  // of the label at the crossing
  int colour_mismatches = 0;  // of the crossing's two stripes, read as another colour than the label's
};

// The set decoding labels whole stripes, so a crossing whose stripe got no index, or an index
// that lost to another claim or to the epipolar test, stays unlabelled even when the crossings
// beside it on both its stripes are decoded. Here each unlabelled crossing takes the label its
// decoded neighbours along its two curves imply (west + 1 column, north + 1 row, ...) when they
// agree, no other crossing holds that label, it lies on the crossing's epipolar line while the
// labels one stripe off do not, and not both its stripes read as other colours. Repeated, so a
// label travels along a stripe that was never indexed.
// `label_col/label_row[k]`: label of crossing k (-1 when none), updated in place for the ones
// returned; `cam_u`: undistorted camera pixel of each crossing; `prj_u(row, col)`: undistorted
// projector pixel of node (col, row) (CV_64FC2); `expected_cols/rows[i]`: colour label of stripe i.
std::vector<PropagatedLabel> propagate_labels(const std::vector<StripeCurve>& vcurves, const std::vector<StripeCurve>& hcurves,
                                              const std::vector<Crossing>& crossings, const std::vector<cv::Point2d>& cam_u,
                                              const cv::Mat& prj_u, const cv::Matx33d& fundamental,
                                              const std::vector<int>& expected_cols, const std::vector<int>& expected_rows,
                                              const NodePropagationParams& params, std::vector<int>& label_col,
                                              std::vector<int>& label_row);

struct StripeNodeParams {
  double max_epipolar_px = 2.0;
  // The node found on the stripe must lie this close (in grid steps) to where the spacing of the
  // stripe's labelled crossings puts the next one.
  double max_step_error = 0.35;
  // The epipolar line must cross the stripe at least this steeply (sine of the angle): where they
  // run nearly parallel the crossing point is ill-defined.
  double min_sine = 0.3;
  // How far past the stripe's last sample the node may lie, in grid steps: at the frame border
  // the stripe's last few pixels are often lost in the gap its cut crossing leaves.
  double max_beyond_steps = 0.5;
  // Stripe ends are extended only this close to the frame border (grid steps), where the frame
  // cut the other family's stripe.
  double border_steps = 0.5;
  int rounds = 2;
};

struct StripeNode {
  cv::Point2d cam_px;  // raw (distorted) camera pixel
  int col = -1, row = -1;
  double epipolar_px = 0;
};

// Nodes where a labelled stripe shows but the other family's stripe was not detected: cut by the
// frame border, too dark, too thin. On a stripe whose crossings carry one consistent label, the
// node (col, row) one grid step past its last labelled crossing (or in a gap between two) is where
// the camera-side epipolar line of projector node (col, row) crosses the stripe: the projector
// pixel of that camera point lies on row `row` and on the line through (col, row), i.e. it is that
// node. Accepted when that point is where the stripe's spacing expects it, the label is free and
// no other crossing sits there. `holder_col/row`: labels of the crossings (-1: none).
std::vector<StripeNode> nodes_on_labelled_stripes(const std::vector<StripeCurve>& vcurves,
                                                  const std::vector<StripeCurve>& hcurves,
                                                  const std::vector<Crossing>& crossings, const std::vector<int>& label_col,
                                                  const std::vector<int>& label_row, const CameraIntrinsics& camera,
                                                  const cv::Mat& prj_u, const cv::Matx33d& fundamental, cv::Size frame_size,
                                                  const StripeNodeParams& params);

}  // namespace gridlight::detail

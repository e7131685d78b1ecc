#pragma once
// Stage 3 of the decoder: crossings of the two stripe families and the neighbour relations they
// imply. Internal to gridlight_structured_light.

#include <opencv2/core.hpp>

#include <optional>
#include <utility>
#include <vector>

#include "stripe_detection.hpp"

namespace gridlight::detail {

struct Crossing {
  int v = -1;  // vertical curve
  int h = -1;  // horizontal curve
  cv::Point2d pos;  // sub-pixel, frame coordinates
  bool four_arms = true;  // both stripes continue on both sides (false at stripe ends)
  // Three-armed crossings at a crease (bridge_broken_crossings): where the node lies if the
  // broken stripe's two pieces are one stripe. Unset otherwise.
  std::optional<cv::Point2d> bridged;
};

// "Curve b is the next stripe after curve a" (east of it for vertical curves, south of it for
// horizontal ones), seen `weight` times along the other family.
struct CurveLink {
  int a = -1, b = -1;
  int weight = 0;
};

struct GridTopology {
  std::vector<Crossing> crossings;
  std::vector<CurveLink> vertical_links;
  std::vector<CurveLink> horizontal_links;
};

// Sorts `ordered` (position along one curve, crossing index) and says, for each step k between
// ordered[k] and ordered[k + 1], whether it is regular: within `max_ratio` of the median of the
// curve's up to four steps nearby. A much longer step skips an undetected stripe; a much shorter
// one joins two crossings of one node through overlapping curve pieces. Neither is a grid link.
std::vector<bool> regular_steps_along_curve(std::vector<std::pair<double, int>>& ordered,
                                            const std::vector<Crossing>& crossings, double max_ratio);

// `vertical` in frame coordinates (along = y), `horizontal` in transposed coordinates (along = x).
GridTopology build_topology(const std::vector<StripeCurve>& vertical, const std::vector<StripeCurve>& horizontal,
                            cv::Size frame_size, double fit_radius, double max_spacing_ratio);

struct BridgeParams {
  double fit_radius = 6.0;   // as build_topology's: the arms counted on each side
  // Crossings this close to the frame border are left alone: there the frame cut the stripe, and
  // the break's middle fell on the outermost pixel column or row for nodes that lie beyond it
  // (14 such nodes on the sweep, 2 on the head scene).
  double border_px = 6.0;
  double max_gap_px = 8.0;   // between the two pieces' ends, along the stripe
  double max_step_px = 6.0;  // between them across the stripe (well under a stripe spacing)
};

// A crease in the surface running through a node steps one stripe sideways where it crosses the
// other: the stripe is detected as two pieces, one ending on each side of the other stripe, and
// the node is found as a three-armed crossing at the end of one piece, a few pixels from the true
// node (the default scene's nodes 29,5 and 29,8 at 3.7-3.9 px, so 1-1.6 px off their epipolar
// lines and refused by the three-armed limit). Where the ended piece has a continuation of the
// same colour label starting across the through stripe, or the stripe itself jumps there (a gap
// of at most `max_gap_px` along and `max_step_px` across), the crossing may have its four arms:
// `bridged` is set to the middle of the break (of both breaks when both stripes break). The
// decoder takes it when the label's epipolar line says so. Curves need their colour labels.
// Returns the number of crossings bridged.
int bridge_broken_crossings(const std::vector<StripeCurve>& vertical, const std::vector<StripeCurve>& horizontal,
                            cv::Size frame_size, const BridgeParams& params, std::vector<Crossing>& crossings);

}  // namespace gridlight::detail

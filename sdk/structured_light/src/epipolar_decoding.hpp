#pragma once
// Stage 5b of the decoder (rig only): epipolar decoding of stripe sets. Internal to
// gridlight_structured_light.

#include <opencv2/core.hpp>

#include <vector>

#include "grid_topology.hpp"
#include "stripe_indexing.hpp"

namespace gridlight::detail {

struct EpipolarDecodingParams {
  double max_epipolar_px = 2.0;    // a crossing supports an offset when its node lies this close
  // Crossings that must support the chosen offset (3 before: a set of one or two short stripes
  // crossing two decoded ones stayed undecoded; the sweep went 94.9 -> 95.1% found, the same
  // wrong labels, the colours and the twice-the-runner-up rule still apply).
  int min_votes = 2;
  double min_vote_share = 0.6;     // ... of the set's crossings with a decoded partner
  double max_current_share = 0.3;  // a decoded set is re-decoded only when its offset has less
  double min_colour_agreement = 0.5;  // the set's own colours must mostly agree at the new offset
  int rounds = 2;
  // Islands (stripe sets of both families crossing each other, none decoded) are decoded jointly
  // when `islands` is set. An island needs this many crossings, this share of them on their
  // epipolar lines, this many colour-labelled stripes, and its labels must make the chosen
  // offsets this much likelier (natural log) than any other offsets the lines allow, a label
  // being read right with probability `island_colour_reliability`.
  bool islands = true;
  double island_min_labelled_share = 0.5;  // of all crossings, labelled before islands are tried
  int island_min_crossings = 3;
  double island_min_line_share = 0.9;
  int island_min_colours = 4;
  double island_colour_reliability = 0.85;
  double island_min_log_ratio = 4.6;  // 100 : 1
};

// The colour code alone fixes a set's offset from 4+ stripes and can pick a wrong one when
// colours are misread (textured or tinted surfaces); it cannot decode sets of 1-3 stripes. With a
// rig, every crossing of a set's stripe with a stripe of the other family whose index is known
// says, through its epipolar line, which index the set's stripe must have. Sets are decoded (or
// re-decoded) at the offset most crossings agree on when their colours do not contradict it.
// `cam_u`: undistorted camera pixel of each crossing; `prj_u(col, row)`: undistorted projector
// pixel of node (col, row) (visible_rows x visible_cols, CV_64FC2); `fundamental`: the rig's F.
// Returns the number of curves whose index was set or changed.
int decode_with_epipolar(const std::vector<StripeCurve>& vcurves, const std::vector<StripeCurve>& hcurves,
                         const std::vector<Crossing>& crossings, const std::vector<cv::Point2d>& cam_u,
                         const cv::Mat& prj_u, const cv::Matx33d& fundamental, const std::vector<int>& expected_cols,
                         const std::vector<int>& expected_rows, const EpipolarDecodingParams& params,
                         std::vector<CurveIndex>& col_of, std::vector<CurveIndex>& row_of);

}  // namespace gridlight::detail

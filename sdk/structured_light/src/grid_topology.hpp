#pragma once
// Stage 3 of the decoder: crossings of the two stripe families and the neighbour relations they
// imply. Internal to gridlight_structured_light.

#include <opencv2/core.hpp>

#include <utility>
#include <vector>

#include "stripe_detection.hpp"

namespace gridlight::detail {

struct Crossing {
  int v = -1;  // vertical curve
  int h = -1;  // horizontal curve
  cv::Point2d pos;  // sub-pixel, frame coordinates
  bool four_arms = true;  // both stripes continue on both sides (false at stripe ends)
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

}  // namespace gridlight::detail

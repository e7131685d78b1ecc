#include "node_propagation.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace gridlight::detail {
namespace {

// Grid neighbours of every crossing along its two curves; -1 where there is none or where the
// step is much longer or shorter than the curve's other steps nearby (a skipped stripe, or two
// crossings of one node through overlapping curve pieces).
struct Neighbours {
  int west = -1, east = -1, north = -1, south = -1;
};

void link_curve(std::vector<std::pair<double, int>>& ordered, const std::vector<Crossing>& crossings, double max_ratio,
                std::vector<Neighbours>& nb, bool along_horizontal) {
  std::sort(ordered.begin(), ordered.end());
  const size_t n = ordered.size();
  if (n < 2) return;
  std::vector<double> gaps(n - 1);
  for (size_t k = 0; k + 1 < n; ++k)
    gaps[k] = cv::norm(crossings[ordered[k + 1].second].pos - crossings[ordered[k].second].pos);
  std::vector<double> near;
  for (size_t k = 0; k + 1 < n; ++k) {
    near.clear();
    for (int dk = -2; dk <= 2; ++dk) {
      const long idx = static_cast<long>(k) + dk;
      if (dk != 0 && idx >= 0 && idx < static_cast<long>(gaps.size())) near.push_back(gaps[idx]);
    }
    if (!near.empty()) {
      std::sort(near.begin(), near.end());
      const double ref = near[near.size() / 2];
      if (gaps[k] > max_ratio * ref || gaps[k] * max_ratio < ref) continue;
    }
    const int a = ordered[k].second, b = ordered[k + 1].second;
    if (along_horizontal) nb[a].east = b, nb[b].west = a;
    else nb[a].south = b, nb[b].north = a;
  }
}

}  // namespace

std::vector<PropagatedLabel> propagate_labels(const std::vector<StripeCurve>& vcurves, const std::vector<StripeCurve>& hcurves,
                                              const std::vector<Crossing>& crossings, const std::vector<cv::Point2d>& cam_u,
                                              const cv::Mat& prj_u, const cv::Matx33d& fundamental,
                                              const std::vector<int>& expected_cols, const std::vector<int>& expected_rows,
                                              const NodePropagationParams& params, std::vector<int>& label_col,
                                              std::vector<int>& label_row) {
  const int n = static_cast<int>(crossings.size());
  const int cols = static_cast<int>(expected_cols.size()), rows = static_cast<int>(expected_rows.size());
  std::vector<Neighbours> nb(n);
  {
    std::vector<std::vector<std::pair<double, int>>> by_h(hcurves.size()), by_v(vcurves.size());
    for (int k = 0; k < n; ++k) {
      by_h[crossings[k].h].push_back({crossings[k].pos.x, k});
      by_v[crossings[k].v].push_back({crossings[k].pos.y, k});
    }
    for (auto& list : by_h) link_curve(list, crossings, params.max_spacing_ratio, nb, true);
    for (auto& list : by_v) link_curve(list, crossings, params.max_spacing_ratio, nb, false);
  }

  // Who holds each label: a proposal must not take a label another crossing already carries.
  std::map<std::pair<int, int>, int> holder;
  for (int k = 0; k < n; ++k)
    if (label_col[k] >= 0 && label_row[k] >= 0) holder[{label_col[k], label_row[k]}] = k;

  auto distance = [&](int k, int col, int row) {
    const cv::Vec3d line = fundamental * cv::Vec3d(cam_u[k].x, cam_u[k].y, 1.0);
    const double norm = std::hypot(line[0], line[1]);
    const cv::Vec2d p = prj_u.at<cv::Vec2d>(row, col);
    return norm > 0 ? std::abs(line[0] * p[0] + line[1] * p[1] + line[2]) / norm : 1e9;
  };

  std::vector<PropagatedLabel> out;
  for (int round = 0; round < params.rounds; ++round) {
    std::vector<PropagatedLabel> proposals;
    for (int k = 0; k < n; ++k) {
      if (label_col[k] >= 0 && label_row[k] >= 0) continue;
      // (col, row) implied by each decoded neighbour.
      std::pair<int, int> hyp[4];
      int count = 0;
      bool from[4] = {false, false, false, false};  // west, east, north, south
      auto add = [&](int side, int other, int dc, int dr) {
        if (other < 0 || label_col[other] < 0 || label_row[other] < 0) return;
        hyp[count++] = {label_col[other] + dc, label_row[other] + dr};
        from[side] = true;
      };
      add(0, nb[k].west, 1, 0);
      add(1, nb[k].east, -1, 0);
      add(2, nb[k].north, 0, 1);
      add(3, nb[k].south, 0, -1);
      if (count == 0) continue;
      // Neighbours that disagree mean one of them (or the topology) is wrong here: no guess.
      if (!std::all_of(hyp, hyp + count, [&](const std::pair<int, int>& h) { return h == hyp[0]; })) continue;
      const auto [col, row] = hyp[0];
      if (col < 0 || col >= cols || row < 0 || row >= rows) continue;
      if (holder.count({col, row})) continue;
      const double limit = crossings[k].four_arms ? params.max_epipolar_px : params.three_arm_max_epipolar_px;
      const double d = distance(k, col, row);
      if (d > limit) continue;
      bool unique = true;
      for (const auto& [dc, dr] : {std::pair<int, int>{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int c2 = col + dc, r2 = row + dr;
        if (c2 < 0 || c2 >= cols || r2 < 0 || r2 >= rows) continue;
        if (distance(k, c2, r2) < params.min_alternative_px) unique = false;
      }
      if (!unique) continue;
      // The crossing's own stripes must not both read as other colours: a neighbour across an
      // occlusion edge proposes a label shifted along the epipolar line, which the line cannot
      // see, but the De Bruijn colours of both families usually can. One misread stripe is
      // allowed (that is often why it lost its index in the first place), except at a
      // three-armed crossing with a single neighbour (a stripe end: where occlusion edges are;
      // on rig-a view 10 such a label was wrong by a shift along the line); two only for a
      // crossing between two agreeing neighbours on opposite sides, which the grid pins down.
      const bool between = (from[0] && from[1]) || (from[2] && from[3]);
      const int vl = vcurves[crossings[k].v].label, hl = hcurves[crossings[k].h].label;
      const int mismatches = (vl >= 0 && vl != expected_cols[col]) + (hl >= 0 && hl != expected_rows[row]);
      if (!between && (mismatches > 1 || (mismatches == 1 && count < 2 && !crossings[k].four_arms))) continue;
      proposals.push_back({k, col, row, count, d});
    }
    if (proposals.empty()) break;
    // Two crossings proposing one label in the same round: neither is trusted.
    std::map<std::pair<int, int>, int> claims;
    for (const PropagatedLabel& p : proposals) ++claims[{p.col, p.row}];
    int accepted = 0;
    for (const PropagatedLabel& p : proposals) {
      if (claims[{p.col, p.row}] > 1) continue;
      label_col[p.crossing] = p.col;
      label_row[p.crossing] = p.row;
      holder[{p.col, p.row}] = p.crossing;
      out.push_back(p);
      ++accepted;
    }
    if (accepted == 0) break;
  }
  return out;
}

}  // namespace gridlight::detail

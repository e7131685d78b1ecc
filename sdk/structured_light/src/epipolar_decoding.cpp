#include "epipolar_decoding.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace gridlight::detail {
namespace {

struct Group {
  std::vector<int> curves;
  bool decoded = false;
  int offset = 0;  // index = relative + offset, when decoded
};

// Groups of one family: a set of linked curves shares one unknown offset.
std::map<int, Group> groups_of(const std::vector<CurveIndex>& indices) {
  std::map<int, Group> groups;
  for (size_t c = 0; c < indices.size(); ++c) {
    const CurveIndex& ci = indices[c];
    if (ci.group < 0) continue;
    Group& g = groups[ci.group];
    g.curves.push_back(static_cast<int>(c));
    if (ci.index >= 0) g.decoded = true, g.offset = ci.index - ci.relative;
  }
  return groups;
}

struct Votes {
  std::map<int, int> by_offset;  // offset -> crossings whose epipolar line supports it
  int partners = 0;              // crossings with a decoded partner
  void add(const Votes& o) {
    for (const auto& [k, n] : o.by_offset) by_offset[k] += n;
    partners += o.partners;
  }
  int at(int offset) const {
    const auto it = by_offset.find(offset);
    return it == by_offset.end() ? 0 : it->second;
  }
  // The clear winner, if any: enough votes, most of the partners, and twice the runner-up.
  bool clear(const EpipolarDecodingParams& p, int min_votes, int& best) const {
    int best_votes = 0, second = 0;
    for (const auto& [offset, n] : by_offset) {
      if (n > best_votes) second = best_votes, best_votes = n, best = offset;
      else if (n > second) second = n;
    }
    return best_votes >= min_votes && best_votes >= p.min_vote_share * partners && best_votes >= 2 * second + 1;
  }
};

// One family's sets against the other family's decoded stripes. `vertical`: the sets are of
// vertical curves (their index is the column).
int decode_family(bool vertical, const std::vector<StripeCurve>& curves, const std::vector<std::vector<int>>& crossings_of,
                  const std::vector<Crossing>& crossings, const std::vector<cv::Point2d>& cam_u, const cv::Mat& prj_u,
                  const cv::Matx33d& F, const std::vector<int>& expected, const EpipolarDecodingParams& params,
                  std::vector<CurveIndex>& own, const std::vector<CurveIndex>& other) {
  const int visible = static_cast<int>(expected.size());
  int changed = 0;
  // Votes of each curve's crossings for its set's offset (at most once per crossing and offset).
  std::vector<Votes> curve_votes(curves.size());
  for (size_t c = 0; c < curves.size(); ++c) {
    if (own[c].group < 0) continue;
    for (int k : crossings_of[c]) {
      const Crossing& cr = crossings[k];
      const int partner = other[vertical ? cr.h : cr.v].index;
      if (partner < 0) continue;
      ++curve_votes[c].partners;
      const cv::Vec3d line = F * cv::Vec3d(cam_u[k].x, cam_u[k].y, 1.0);
      const double norm = std::hypot(line[0], line[1]);
      if (!(norm > 0)) continue;
      for (int idx = 0; idx < visible; ++idx) {
        const cv::Vec2d p = vertical ? prj_u.at<cv::Vec2d>(partner, idx) : prj_u.at<cv::Vec2d>(idx, partner);
        const double d = std::abs(line[0] * p[0] + line[1] * p[1] + line[2]) / norm;
        if (d <= params.max_epipolar_px) ++curve_votes[c].by_offset[idx - own[c].relative];
      }
    }
  }
  // Assigns `members` the offset when the votes and their colours agree with it.
  auto apply = [&](const std::vector<int>& members, int offset, const Votes& votes) {
    int known = 0, matches = 0, current = 0;
    for (int c : members) {
      if (own[c].index >= 0) current += curve_votes[c].at(own[c].index - own[c].relative);
      if (curves[c].label < 0) continue;
      const int k = own[c].relative + offset;
      ++known;
      if (k >= 0 && k < visible && expected[k] == curves[c].label) ++matches;
    }
    // A decoded stripe whose own crossings support its index keeps it.
    if (current > params.max_current_share * votes.partners) return;
    if (known == 0 || matches < params.min_colour_agreement * known) return;
    const float share = static_cast<float>(votes.at(offset)) / std::max(1, votes.partners);
    for (int c : members) {
      const int k = own[c].relative + offset;
      CurveIndex& ci = own[c];
      if (k < 0 || k >= visible) {
        if (ci.index >= 0) ci.index = -1, ++changed;
        continue;
      }
      if (ci.index == k) continue;
      const bool own_match = curves[c].label == expected[k];
      ci.index = k;
      ci.amended = !own_match;
      ci.confidence = share * (own_match ? curves[c].label_votes : 0.5f);
      ++changed;
    }
  };
  for (auto& [id, group] : groups_of(own)) {
    // A set can mix surfaces (a link across an occlusion edge with a wrong step): its stripes are
    // first decided on their own crossings' votes, in sub-sets of equal offset; the rest of the
    // set follows the set's overall vote.
    std::map<int, std::vector<int>> by_offset;
    std::map<int, Votes> sub_votes;
    std::vector<int> rest;
    Votes all;
    for (int c : group.curves) {
      all.add(curve_votes[c]);
      int best = 0;
      if (curve_votes[c].clear(params, 2, best)) {
        by_offset[best].push_back(c);
        sub_votes[best].add(curve_votes[c]);
      } else {
        rest.push_back(c);
      }
    }
    for (const auto& [offset, members] : by_offset) {
      int best = 0;
      if (sub_votes[offset].clear(params, params.min_votes, best) && best == offset) apply(members, offset, sub_votes[offset]);
    }
    int best = 0;
    if (!rest.empty() && all.clear(params, params.min_votes, best)) apply(rest, best, all);
  }
  return changed;
}

}  // namespace

int decode_with_epipolar(const std::vector<StripeCurve>& vcurves, const std::vector<StripeCurve>& hcurves,
                         const std::vector<Crossing>& crossings, const std::vector<cv::Point2d>& cam_u,
                         const cv::Mat& prj_u, const cv::Matx33d& fundamental, const std::vector<int>& expected_cols,
                         const std::vector<int>& expected_rows, const EpipolarDecodingParams& params,
                         std::vector<CurveIndex>& col_of, std::vector<CurveIndex>& row_of) {
  std::vector<std::vector<int>> by_v(vcurves.size()), by_h(hcurves.size());
  for (size_t k = 0; k < crossings.size(); ++k) {
    by_v[crossings[k].v].push_back(static_cast<int>(k));
    by_h[crossings[k].h].push_back(static_cast<int>(k));
  }
  int changed = 0;
  for (int round = 0; round < params.rounds; ++round) {
    const int before = changed;
    changed += decode_family(false, hcurves, by_h, crossings, cam_u, prj_u, fundamental, expected_rows, params, row_of, col_of);
    changed += decode_family(true, vcurves, by_v, crossings, cam_u, prj_u, fundamental, expected_cols, params, col_of, row_of);
    if (changed == before) break;
  }
  return changed;
}

}  // namespace gridlight::detail

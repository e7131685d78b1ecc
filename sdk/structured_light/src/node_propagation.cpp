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
  const std::vector<bool> regular = regular_steps_along_curve(ordered, crossings, max_ratio);
  for (size_t k = 0; k < regular.size(); ++k) {
    if (!regular[k]) continue;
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
  auto propagate_rounds = [&]() {
    for (int round = 0; round < params.rounds; ++round) {
      std::vector<PropagatedLabel> proposals;
      for (int k = 0; k < n; ++k) {
        if (label_col[k] >= 0 && label_row[k] >= 0) continue;
        // (col, row) implied by each decoded neighbour.
        std::pair<int, int> hyp[4];
        int count = 0;
        int side_of[4] = {0, 0, 0, 0};  // 0 west, 1 east, 2 north, 3 south
        auto add = [&](int side, int other, int dc, int dr) {
          if (other < 0 || label_col[other] < 0 || label_row[other] < 0) return;
          side_of[count] = side;
          hyp[count++] = {label_col[other] + dc, label_row[other] + dr};
        };
        add(0, nb[k].west, 1, 0);
        add(1, nb[k].east, -1, 0);
        add(2, nb[k].north, 0, 1);
        add(3, nb[k].south, 0, -1);
        if (count == 0) continue;
        // Neighbours that disagree mean one of them (or the topology) is wrong here: no guess,
        // unless three outvote one.
        int best = 0, best_votes = 0;
        for (int i = 0; i < count; ++i) {
          const int votes = static_cast<int>(std::count(hyp, hyp + count, hyp[i]));
          if (votes > best_votes) best_votes = votes, best = i;
        }
        if (best_votes < count && best_votes < 3) {
          // Outvoted two to one: the epipolar line decides when it rules the minority out. At an
          // occlusion edge the neighbour on the other surface proposes its own surface's label (the
          // default scene's bunny against the backdrop: (20,10) beside (25,5), 5.6 px off the line).
          if (best_votes < 2 || !params.arbitrate_disagreement) continue;
          bool minority_off = true;
          for (int i = 0; i < count; ++i) {
            if (hyp[i] == hyp[best]) continue;
            const auto [c2, r2] = hyp[i];
            if (c2 >= 0 && c2 < cols && r2 >= 0 && r2 < rows && distance(k, c2, r2) < params.min_alternative_px)
              minority_off = false;
          }
          if (!minority_off) continue;
        }
        const auto [col, row] = hyp[best];
        bool from[4] = {false, false, false, false};  // sides whose neighbour agrees
        for (int i = 0; i < count; ++i)
          if (hyp[i] == hyp[best]) from[side_of[i]] = true;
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
        if (!between && (mismatches > 1 || (mismatches == 1 && best_votes < 2 && !crossings[k].four_arms))) continue;
        proposals.push_back({k, col, row, best_votes, d, mismatches});
      }
      if (proposals.empty()) break;
      // Two crossings proposing one label in the same round. A projector node on an occluding
      // edge lights both surfaces, a piece of its crossing on each, both on the node's epipolar
      // line with neighbours that agree (the default scene's node (31,5) on the bunny's rim and on
      // the backdrop 150 px away): either piece is the node, and dropping both lost it. So the
      // better supported proposal takes the label; a tie only between well-supported proposals
      // whose colours agree, by the epipolar line; anything else stays unlabelled.
      std::map<std::pair<int, int>, std::vector<int>> claims;
      for (int i = 0; i < static_cast<int>(proposals.size()); ++i)
        claims[{proposals[i].col, proposals[i].row}].push_back(i);
      auto wins = [&](int i) {
        const PropagatedLabel& p = proposals[i];
        for (int j : claims[{p.col, p.row}]) {
          if (j == i) continue;
          const PropagatedLabel& q = proposals[j];
          if (!params.resolve_conflicts || q.support > p.support) return false;
          if (q.support < p.support) continue;
          if (p.support < 2 || p.colour_mismatches > 0 || q.colour_mismatches > 0) return false;
          if (!(p.epipolar_px < q.epipolar_px)) return false;
        }
        return true;
      };
      int accepted = 0;
      for (int i = 0; i < static_cast<int>(proposals.size()); ++i) {
        const PropagatedLabel& p = proposals[i];
        if (!wins(i)) continue;
        label_col[p.crossing] = p.col;
        label_row[p.crossing] = p.row;
        holder[{p.col, p.row}] = p.crossing;
        out.push_back(p);
        ++accepted;
      }
      if (accepted == 0) break;
    }
  };
  propagate_rounds();

  // Lone crossings: no labelled neighbour along either curve, so nothing above reaches them.
  // Their own stripes' colours leave one label in four per family; when exactly one of those
  // lies anywhere near the crossing's epipolar line, and on it, that is the node. Only where
  // most crossings are labelled already: in a frame that is mostly not the pattern, chance
  // crossings would pass this as easily.
  int labelled_count = 0;
  for (int k = 0; k < n; ++k) labelled_count += label_col[k] >= 0 && label_row[k] >= 0;
  if (!params.lone_crossings || labelled_count < params.lone_min_labelled_share * n) return out;
  std::vector<PropagatedLabel> lone;
  for (int k = 0; k < n; ++k) {
    if (label_col[k] >= 0 || !crossings[k].four_arms) continue;
    bool has_labelled_neighbour = false;
    for (int other : {nb[k].west, nb[k].east, nb[k].north, nb[k].south})
      has_labelled_neighbour |= other >= 0 && label_col[other] >= 0;
    if (has_labelled_neighbour) continue;
    const int vl = vcurves[crossings[k].v].label, hl = hcurves[crossings[k].h].label;
    if (vl <= 0 || hl <= 0) continue;
    int near_line = 0;
    PropagatedLabel pick;
    for (int col = 0; col < cols; ++col) {
      if (expected_cols[col] != vl) continue;
      for (int row = 0; row < rows; ++row) {
        if (expected_rows[row] != hl) continue;
        const double d = distance(k, col, row);
        if (d >= params.min_alternative_px) continue;
        ++near_line;
        pick = {k, col, row, 0, d, 0};
      }
    }
    if (near_line != 1 || pick.epipolar_px > params.lone_max_epipolar_px || holder.count({pick.col, pick.row})) continue;
    lone.push_back(pick);
  }
  // Two lone crossings wanting one label: neither.
  std::map<std::pair<int, int>, int> wanted;
  for (const PropagatedLabel& p : lone) ++wanted[{p.col, p.row}];
  int added = 0;
  for (const PropagatedLabel& p : lone) {
    if (wanted[{p.col, p.row}] > 1) continue;
    label_col[p.crossing] = p.col;
    label_row[p.crossing] = p.row;
    holder[{p.col, p.row}] = p.crossing;
    out.push_back(p);
    ++added;
  }
  if (added > 0) propagate_rounds();
  return out;
}

}  // namespace gridlight::detail

namespace gridlight::detail {

std::vector<StripeNode> nodes_on_labelled_stripes(const std::vector<StripeCurve>& vcurves,
                                                  const std::vector<StripeCurve>& hcurves,
                                                  const std::vector<Crossing>& crossings, const std::vector<int>& label_col,
                                                  const std::vector<int>& label_row, const CameraIntrinsics& camera,
                                                  const cv::Mat& prj_u, const cv::Matx33d& fundamental, cv::Size frame_size,
                                                  const StripeNodeParams& params) {
  const int cols = prj_u.cols, rows = prj_u.rows;
  // Family 0: horizontal curves (own label = row, along = x); family 1: vertical (col, along = y).
  struct Mark {
    double along;
    int other;  // the other family's index at this node (-1: an unlabelled crossing)
  };
  std::vector<std::vector<Mark>> marks[2] = {std::vector<std::vector<Mark>>(hcurves.size()),
                                              std::vector<std::vector<Mark>>(vcurves.size())};
  std::vector<int> own[2] = {std::vector<int>(hcurves.size(), -1), std::vector<int>(vcurves.size(), -1)};
  std::vector<char> mixed[2] = {std::vector<char>(hcurves.size(), 0), std::vector<char>(vcurves.size(), 0)};
  std::map<std::pair<int, int>, cv::Point2d> holder;
  for (size_t k = 0; k < crossings.size(); ++k) {
    const Crossing& cr = crossings[k];
    const bool labelled = label_col[k] >= 0 && label_row[k] >= 0;
    if (labelled) holder[{label_col[k], label_row[k]}] = cr.pos;
    for (int f = 0; f < 2; ++f) {
      const int curve = f == 0 ? cr.h : cr.v;
      const double along = f == 0 ? cr.pos.x : cr.pos.y;
      marks[f][curve].push_back({along, labelled ? (f == 0 ? label_col[k] : label_row[k]) : -1});
      if (!labelled) continue;
      const int mine = f == 0 ? label_row[k] : label_col[k];
      if (own[f][curve] < 0) own[f][curve] = mine;
      else if (own[f][curve] != mine) mixed[f][curve] = 1;
    }
  }

  struct Candidate {
    int family, curve, col, row;
    double predicted, step;  // along-coordinate expected, |along per grid step|
  };
  std::vector<StripeNode> out;
  for (int round = 0; round < params.rounds; ++round) {
    std::vector<Candidate> cands;
    for (int f = 0; f < 2; ++f) {
      const std::vector<StripeCurve>& curves = f == 0 ? hcurves : vcurves;
      for (size_t c = 0; c < curves.size(); ++c) {
        if (own[f][c] < 0 || mixed[f][c] || curves[c].samples.size() < 2) continue;
        std::vector<Mark> lab;
        for (const Mark& m : marks[f][c])
          if (m.other >= 0) lab.push_back(m);
        if (lab.size() < 2) continue;
        std::sort(lab.begin(), lab.end(), [](const Mark& a, const Mark& b) { return a.along < b.along; });
        // The other family's index must run monotonically along the stripe, at a steady pace.
        std::vector<double> pace;
        int dir = 0;
        bool monotonic = true;
        for (size_t i = 0; i + 1 < lab.size(); ++i) {
          const int d = lab[i + 1].other - lab[i].other;
          const int sign = d > 0 ? 1 : d < 0 ? -1 : 0;
          if (sign == 0 || (dir != 0 && sign != dir)) monotonic = false;
          dir = sign;
          pace.push_back((lab[i + 1].along - lab[i].along) / d);
        }
        if (!monotonic) continue;
        std::sort(pace.begin(), pace.end());
        const double s = pace[pace.size() / 2];  // along per unit of the other index
        if (!(std::abs(s) > 2.0)) continue;
        const int own_label = own[f][c];
        auto add = [&](int other, double predicted, bool end) {
          const int col = f == 0 ? other : own_label, row = f == 0 ? own_label : other;
          // Past a stripe's labelled end it may run on over an occlusion edge onto another
          // surface, where its label is wrong by a shift along the epipolar lines that the line
          // cannot see (the default scene got 4 such nodes); only where the frame cut the other
          // family's stripe, i.e. within a grid step of the border, is the end extended.
          if (end) {
            // The border the stripe runs into, not the one beside it.
            const double extent_along = f == 0 ? frame_size.width : frame_size.height;
            const double margin = std::min(predicted, extent_along - 1.0 - predicted);
            if (margin > params.border_steps * std::abs(s)) return;
          }
          if (col < 0 || col >= cols || row < 0 || row >= rows || holder.count({col, row})) return;
          cands.push_back({f, static_cast<int>(c), col, row, predicted, std::abs(s)});
        };
        for (size_t i = 0; i + 1 < lab.size(); ++i) {
          const int d = std::abs(lab[i + 1].other - lab[i].other);
          if (d < 2 || d > 3) continue;
          const double local = (lab[i + 1].along - lab[i].along) / (lab[i + 1].other - lab[i].other);
          if (std::abs(local - s) > params.max_step_error * std::abs(s)) continue;
          for (int o = lab[i].other + dir; o != lab[i + 1].other; o += dir) add(o, lab[i].along + (o - lab[i].other) * local, false);
        }
        add(lab.front().other - dir, lab.front().along - dir * s, true);
        add(lab.back().other + dir, lab.back().along + dir * s, true);
      }
    }
    if (cands.empty()) break;

    // Two probes on the stripe around the expected place; the epipolar line crosses between them.
    auto cam_point = [&](int f, int curve, double along, double step, cv::Point2d& p) {
      const StripeCurve& sc = f == 0 ? hcurves[curve] : vcurves[curve];
      float across;
      if (!sc.across_at(static_cast<float>(along), static_cast<float>(params.max_beyond_steps * step + 2.0), across)) return false;
      p = f == 0 ? cv::Point2d(along, across) : cv::Point2d(across, along);
      return true;
    };
    std::vector<cv::Point2d> probes;
    std::vector<int> probe_of(cands.size(), -1);
    for (size_t i = 0; i < cands.size(); ++i) {
      cv::Point2d a, b;
      if (!cam_point(cands[i].family, cands[i].curve, cands[i].predicted - 2.0, cands[i].step, a) ||
          !cam_point(cands[i].family, cands[i].curve, cands[i].predicted + 2.0, cands[i].step, b))
        continue;
      probe_of[i] = static_cast<int>(probes.size());
      probes.push_back(a);
      probes.push_back(b);
    }
    if (probes.empty()) break;
    const std::vector<cv::Point2d> probes_u = undistort_pixels(camera, probes);
    std::vector<StripeNode> found;
    std::vector<Candidate> found_from;
    for (size_t i = 0; i < cands.size(); ++i) {
      if (probe_of[i] < 0) continue;
      const Candidate& cd = cands[i];
      const StripeCurve& sc = cd.family == 0 ? hcurves[cd.curve] : vcurves[cd.curve];
      const cv::Vec2d q = prj_u.at<cv::Vec2d>(cd.row, cd.col);
      // Camera-side epipolar line of the projector node: x_prj^T F x_cam = 0.
      const cv::Vec3d l = fundamental.t() * cv::Vec3d(q[0], q[1], 1.0);
      const double norm = std::hypot(l[0], l[1]);
      if (!(norm > 0)) continue;
      const cv::Point2d u0 = probes_u[probe_of[i]], u1 = probes_u[probe_of[i] + 1];
      const double s0 = (l[0] * u0.x + l[1] * u0.y + l[2]) / norm, s1 = (l[0] * u1.x + l[1] * u1.y + l[2]) / norm;
      const double len = cv::norm(u1 - u0);
      if (!(len > 0) || std::abs(s0 - s1) < params.min_sine * len) continue;
      const double t = cd.predicted - 2.0 + 4.0 * s0 / (s0 - s1);
      if (std::abs(t - cd.predicted) > params.max_step_error * cd.step) continue;
      const double beyond = params.max_beyond_steps * cd.step;
      if (t < sc.samples.front().along - beyond || t > sc.samples.back().along + beyond) continue;
      // A crossing already there (labelled or not) had its chance: its own evidence decides.
      bool occupied = false;
      for (const Mark& m : marks[cd.family][cd.curve]) occupied |= std::abs(m.along - t) < 0.3 * cd.step;
      if (occupied) continue;
      cv::Point2d p;
      if (!cam_point(cd.family, cd.curve, t, cd.step, p)) continue;
      // Inside the frame's pixels: callers round node positions to index the frame, and a node
      // on the outermost pixels (its other stripe cut by the border) rounds onto them.
      const double w = frame_size.width - 0.5, h = frame_size.height - 0.5;
      if (!(p.x > -0.5 && p.y > -0.5 && p.x < w && p.y < h)) continue;
      found.push_back({p, cd.col, cd.row, 0.0});
      found_from.push_back(cd);
    }
    if (found.empty()) break;
    std::vector<cv::Point2d> cam;
    for (const StripeNode& n : found) cam.push_back(n.cam_px);
    const std::vector<cv::Point2d> cam_u = undistort_pixels(camera, cam);
    // One node found from both its stripes is the same node; two different places are neither.
    std::map<std::pair<int, int>, std::vector<int>> by_label;
    for (size_t i = 0; i < found.size(); ++i) {
      const cv::Vec3d line = fundamental * cv::Vec3d(cam_u[i].x, cam_u[i].y, 1.0);
      const cv::Vec2d q = prj_u.at<cv::Vec2d>(found[i].row, found[i].col);
      const double norm = std::hypot(line[0], line[1]);
      found[i].epipolar_px = norm > 0 ? std::abs(line[0] * q[0] + line[1] * q[1] + line[2]) / norm : 1e9;
      if (found[i].epipolar_px > 0.5 * params.max_epipolar_px) continue;
      by_label[{found[i].col, found[i].row}].push_back(static_cast<int>(i));
    }
    int accepted = 0;
    for (const auto& [key, members] : by_label) {
      bool together = true;
      for (int i : members) together &= cv::norm(found[i].cam_px - found[members.front()].cam_px) <= 1.5;
      if (!together) continue;
      const StripeNode& n = found[members.front()];
      out.push_back(n);
      holder[key] = n.cam_px;
      for (int i : members) {
        const Candidate& cd = found_from[i];
        marks[cd.family][cd.curve].push_back({cd.family == 0 ? found[i].cam_px.x : found[i].cam_px.y, cd.family == 0 ? n.col : n.row});
      }
      ++accepted;
    }
    if (accepted == 0) break;
  }
  return out;
}

}  // namespace gridlight::detail

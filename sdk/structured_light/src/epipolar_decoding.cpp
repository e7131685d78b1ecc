#include "epipolar_decoding.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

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

std::map<int, Group> undecoded_parts(const std::vector<CurveIndex>& indices) {
  std::map<int, Group> parts;
  for (size_t c = 0; c < indices.size(); ++c)
    if (indices[c].group >= 0 && indices[c].index < 0) parts[indices[c].group].curves.push_back(static_cast<int>(c));
  return parts;
}

// Adds the colour agreement of a set at an offset to `matches` / `known`; false when one of its
// stripes would fall outside the projected ones.
bool set_colours(const Group& group, const std::vector<CurveIndex>& index, const std::vector<StripeCurve>& curves,
                 const std::vector<int>& expected, int offset, int& matches, int& known) {
  for (int c : group.curves) {
    const int k = index[c].relative + offset;
    if (k < 0 || k >= static_cast<int>(expected.size())) return false;
    if (curves[c].label < 0) continue;
    ++known;
    if (expected[k] == curves[c].label) ++matches;
  }
  return true;
}

int assign_offset(const Group& group, const std::vector<StripeCurve>& curves, const std::vector<int>& expected, int offset,
                  float share, std::vector<CurveIndex>& index) {
  for (int c : group.curves) {
    CurveIndex& ci = index[c];
    ci.index = ci.relative + offset;
    const bool own_match = curves[c].label == expected[ci.index];
    ci.amended = !own_match;
    // Read from geometry and a few colours, not from a full code window: below a coded set.
    ci.confidence = 0.5f * share * (own_match ? curves[c].label_votes : 0.5f);
  }
  return static_cast<int>(group.curves.size());
}

// Islands: sets of stripes of both families that cross each other but none of which is decoded
// (too few stripes for the colour code, no link to a decoded set) get no vote from the family
// decoding above, which needs a decoded partner. Each crossing's epipolar line still ties the
// offsets of its two sets: given one, the line picks the other. So one set's offset, tried over
// every value, fixes the whole island through its crossings; the line runs through many
// projector nodes, so geometry alone leaves aliases (offsets along the line, e.g. (+6, -7) on the
// thesis rig), and the island's own colours pick among them. Both must hold clearly: nearly
// every crossing on its line, and the colours agreeing with one hypothesis far better than with
// any other the geometry allows.
int decode_islands(const std::vector<StripeCurve>& vcurves, const std::vector<StripeCurve>& hcurves,
                   const std::vector<Crossing>& crossings, const std::vector<cv::Point2d>& cam_u, const cv::Mat& prj_u,
                   const cv::Matx33d& F, const std::vector<int>& expected_cols, const std::vector<int>& expected_rows,
                   const EpipolarDecodingParams& params, std::vector<CurveIndex>& col_of, std::vector<CurveIndex>& row_of) {
  const int cols = static_cast<int>(expected_cols.size()), rows = static_cast<int>(expected_rows.size());
  // The undecoded stripes of each set: a whole set nobody decoded, or the part of a decoded set
  // that was linked to it across an occlusion edge and so lost its index (its step there is
  // wrong, but its stripes' steps among themselves still hold). Parts are numbered vertical
  // first, then horizontal.
  const std::map<int, Group> vparts = undecoded_parts(col_of), hparts = undecoded_parts(row_of);
  std::vector<const Group*> parts;
  std::map<int, int> vpart_of, hpart_of;  // group id -> part number
  for (const auto& [id, g] : vparts) vpart_of[id] = static_cast<int>(parts.size()), parts.push_back(&g);
  const int first_h = static_cast<int>(parts.size());
  for (const auto& [id, g] : hparts) hpart_of[id] = static_cast<int>(parts.size()), parts.push_back(&g);
  const int n_parts = static_cast<int>(parts.size());
  if (n_parts == 0) return 0;
  // An alias agrees with a stripe's colour by chance as often as the family's colours allow.
  const int n_colours = static_cast<int>(std::set<int>(expected_cols.begin(), expected_cols.end()).size());
  const double chance = 1.0 / std::max(2, n_colours);

  struct Edge {
    int crossing, v, h;  // v, h: part numbers
    cv::Vec3d line;      // in the projector image, normalised so that line . (x, y, 1) is a distance
  };
  std::vector<Edge> edges;
  std::vector<std::vector<int>> edges_of(n_parts);
  std::vector<int> root(n_parts);
  for (int k = 0; k < n_parts; ++k) root[k] = k;
  auto find = [&](int x) {
    while (root[x] != x) x = root[x] = root[root[x]];
    return x;
  };
  for (size_t k = 0; k < crossings.size(); ++k) {
    const CurveIndex& ci = col_of[crossings[k].v];
    const CurveIndex& ri = row_of[crossings[k].h];
    if (ci.group < 0 || ri.group < 0 || ci.index >= 0 || ri.index >= 0) continue;
    cv::Vec3d line = F * cv::Vec3d(cam_u[k].x, cam_u[k].y, 1.0);
    const double norm = std::hypot(line[0], line[1]);
    if (!(norm > 0)) continue;
    line *= 1.0 / norm;
    const Edge e{static_cast<int>(k), vpart_of.at(ci.group), hpart_of.at(ri.group), line};
    edges_of[e.v].push_back(static_cast<int>(edges.size()));
    edges_of[e.h].push_back(static_cast<int>(edges.size()));
    edges.push_back(e);
    root[find(e.v)] = find(e.h);
  }
  auto relative_of = [&](int part, int crossing) {
    return part < first_h ? col_of[crossings[crossing].v].relative : row_of[crossings[crossing].h].relative;
  };
  auto fits = [&](const Edge& e, int col, int row) {
    if (col < 0 || col >= cols || row < 0 || row >= rows) return false;
    const cv::Vec2d p = prj_u.at<cv::Vec2d>(row, col);
    return std::abs(e.line[0] * p[0] + e.line[1] * p[1] + e.line[2]) <= params.max_epipolar_px;
  };

  std::map<int, std::vector<int>> components;  // root -> parts
  for (int k = 0; k < n_parts; ++k)
    if (!edges_of[k].empty()) components[find(k)].push_back(k);
  int changed = 0;
  std::vector<int> offset(n_parts, 0);
  std::vector<char> placed(n_parts, 0);
  std::vector<int> support(n_parts, 0);  // crossings agreeing with a part's offset when placed
  for (const auto& component : components) {
    // A named reference: a lambda may not capture structured bindings in C++17.
    const std::vector<int>& members = component.second;
    // The island's crossings, each once (through its vertical part).
    std::vector<int> island_edges;
    int anchor = members.front();
    for (int m : members) {
      for (int ei : edges_of[m])
        if (edges[ei].v == m) island_edges.push_back(ei);
      if (edges_of[m].size() > edges_of[anchor].size()) anchor = m;
    }
    if (static_cast<int>(island_edges.size()) < params.island_min_crossings) continue;
    // Places the island from the anchor's offset outwards; each newly reached part takes the
    // offset most of its crossings with placed parts allow. Parts no line reaches, or whose
    // stripes would fall outside the projected ones, stay unplaced. The score: crossings between
    // placed parts, those on their lines, colours agreeing.
    auto place = [&](int anchor_offset, std::vector<int>& result, int& placed_edges, int& on_line, int& matches,
                     int& known) {
      for (int m : members) placed[m] = 0;
      result.assign(n_parts, 0);
      result[anchor] = anchor_offset, placed[anchor] = 1;
      std::vector<int> queue{anchor};
      for (size_t q = 0; q < queue.size(); ++q) {
        for (int ei : edges_of[queue[q]]) {
          const Edge& e = edges[ei];
          const int next = placed[e.v] ? e.h : e.v;
          if (placed[next]) continue;
          std::map<int, int> votes;
          for (int ej : edges_of[next]) {
            const Edge& f = edges[ej];
            const int known_part = next == f.v ? f.h : f.v;
            if (!placed[known_part]) continue;
            const int known_index = relative_of(known_part, f.crossing) + result[known_part];
            const int rel = relative_of(next, f.crossing);
            if (next < first_h) {
              for (int i = 0; i < cols; ++i)
                if (fits(f, i, known_index)) ++votes[i - rel];
            } else {
              for (int j = 0; j < rows; ++j)
                if (fits(f, known_index, j)) ++votes[j - rel];
            }
          }
          // Two offsets its lines allow equally (nodes next to each other along a line): which
          // one is unknown, so the part stays out.
          int best = 0, best_votes = 0, second_votes = 0;
          for (const auto& [o, v] : votes) {
            if (v > best_votes) second_votes = best_votes, best = o, best_votes = v;
            else if (v > second_votes) second_votes = v;
          }
          if (best_votes == 0 || second_votes == best_votes) continue;
          result[next] = best, placed[next] = 1, support[next] = best_votes;
          queue.push_back(next);
        }
      }
      // The evidence is everything the hypothesis implies: every part it reaches in range.
      placed_edges = on_line = matches = known = 0;
      std::vector<char> confirmed(n_parts, 0);
      for (int m : members) {
        if (!placed[m]) continue;
        int part_matches = 0, part_known = 0;
        const bool in_range =
            m < first_h ? set_colours(*parts[m], col_of, vcurves, expected_cols, result[m], part_matches, part_known)
                        : set_colours(*parts[m], row_of, hcurves, expected_rows, result[m], part_matches, part_known);
        if (!in_range) {
          if (m == anchor) return false;
          placed[m] = 0;
          continue;
        }
        matches += part_matches, known += part_known;
        // A part placed from the others is decoded only when it shows it belongs: its own colours
        // not mostly against it, and, without colours, two crossings agreeing. (One crossing
        // always agrees: the offset was read from it; a wrong step inside the island, e.g. a
        // stripe linked across an occlusion edge, would pass on unseen.)
        confirmed[m] = m == anchor || (part_known > 0 ? 2 * part_matches >= part_known : support[m] >= 2);
      }
      for (int ei : island_edges) {
        const Edge& e = edges[ei];
        if (!placed[e.v] || !placed[e.h]) continue;
        ++placed_edges;
        on_line += fits(e, relative_of(e.v, e.crossing) + result[e.v], relative_of(e.h, e.crossing) + result[e.h]);
      }
      for (int m : members) placed[m] = placed[m] && confirmed[m];
      return placed_edges >= params.island_min_crossings && on_line >= params.island_min_line_share * placed_edges;
    };
    // Colours weigh as evidence: a stripe agreeing with a hypothesis is `reliability` / `chance`
    // times likelier under it than under an alias, one disagreeing (1 - reliability) / (1 - chance).
    const double agree = std::log(params.island_colour_reliability / chance);
    const double disagree = std::log((1.0 - params.island_colour_reliability) / (1.0 - chance));
    const int anchor_size = anchor < first_h ? cols : rows;
    double best = -1e18, second = -1e18;
    int best_known = 0, best_matches = 0;
    std::vector<char> best_placed;
    for (int o = -anchor_size; o < anchor_size; ++o) {
      std::vector<int> result;
      int placed_edges = 0, on_line = 0, matches = 0, known = 0;
      if (!place(o, result, placed_edges, on_line, matches, known)) continue;
      const double score = matches * agree + (known - matches) * disagree;
      if (score > best) {
        second = best, best = score, best_known = known, best_matches = matches, offset = result, best_placed = placed;
      } else if (score > second) {
        second = score;
      }
    }
    // The winner must be likelier than not on its own colours and `island_min_log_ratio` likelier
    // than the runner-up.
    if (best_known < params.island_min_colours || best <= 0.0 || best - second < params.island_min_log_ratio) continue;
    const float share = static_cast<float>(best_matches) / best_known;
    for (int m : members)
      if (best_placed[m])
        changed += m < first_h ? assign_offset(*parts[m], vcurves, expected_cols, offset[m], share, col_of)
                             : assign_offset(*parts[m], hcurves, expected_rows, offset[m], share, row_of);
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
  // Islands are read on the assumption that the frame shows this pattern, which the code itself
  // must first have shown over most of the frame: a mirrored or foreign grid decodes almost
  // nothing by its code, and its islands would then be read from chance colours alone.
  int labelled = 0;
  for (const Crossing& c : crossings) labelled += col_of[c.v].index >= 0 && row_of[c.h].index >= 0;
  if (params.islands && labelled >= params.island_min_labelled_share * static_cast<double>(crossings.size())) {
    const int islands = decode_islands(vcurves, hcurves, crossings, cam_u, prj_u, fundamental, expected_cols, expected_rows,
                                       params, col_of, row_of);
    changed += islands;
    // Sets crossing a newly decoded island decode from it as from any decoded set.
    for (int round = 0; islands > 0 && round < params.rounds; ++round) {
      const int before = changed;
      changed += decode_family(false, hcurves, by_h, crossings, cam_u, prj_u, fundamental, expected_rows, params, row_of, col_of);
      changed += decode_family(true, vcurves, by_v, crossings, cam_u, prj_u, fundamental, expected_cols, params, col_of, row_of);
      if (changed == before) break;
    }
  }
  return changed;
}

}  // namespace gridlight::detail

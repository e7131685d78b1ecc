#include "stripe_indexing.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace gridlight::detail {
namespace {

// Union-find whose elements carry an integer offset to their root: index(x) = index(root) + pot(x).
class OffsetUnionFind {
 public:
  explicit OffsetUnionFind(int n) : parent_(n), pot_(n, 0) {
    for (int k = 0; k < n; ++k) parent_[k] = k;
  }
  int find(int x) {
    if (parent_[x] == x) return x;
    const int root = find(parent_[x]);
    pot_[x] += pot_[parent_[x]];
    parent_[x] = root;
    return root;
  }
  int pot(int x) {
    find(x);
    return pot_[x];
  }
  // Requires index(b) - index(a) == delta; false when that contradicts what is already joined.
  bool unite(int a, int b, int delta) {
    const int ra = find(a), rb = find(b);
    if (ra == rb) return pot_[b] - pot_[a] == delta;
    parent_[rb] = ra;
    pot_[rb] = pot_[a] + delta - pot_[b];
    return true;
  }

 private:
  std::vector<int> parent_;
  std::vector<int> pot_;
};

struct OffsetScore {
  double value = -1e18;
  int offset = 0;
  int matches = 0;
  int known = 0;
  double second = -1e18;
};

// Best absolute offset of a set of curves with relative indices: colour agreement minus
// disagreement (a member outside the projected stripes disagrees), weighted by each curve's
// colour certainty.
OffsetScore best_offset(const std::vector<int>& members, OffsetUnionFind& uf, const std::vector<StripeCurve>& curves,
                        const std::vector<int>& expected_labels) {
  const int visible = static_cast<int>(expected_labels.size());
  int umin = 1 << 30, umax = -(1 << 30);
  for (int c : members) umin = std::min(umin, uf.pot(c)), umax = std::max(umax, uf.pot(c));
  OffsetScore best;
  for (int offset = -umax; offset <= visible - 1 - umin; ++offset) {
    double value = 0.0;
    int matches = 0, known = 0;
    for (int c : members) {
      if (curves[c].label < 0) continue;
      ++known;
      const int k = uf.pot(c) + offset;
      const double w = 0.5 + 0.5 * curves[c].label_votes;
      if (k >= 0 && k < visible && expected_labels[k] == curves[c].label) {
        value += w;
        ++matches;
      } else {
        value -= w;
      }
    }
    if (value > best.value) {
      const double previous = best.value;
      best = {value, offset, matches, known, std::max(previous, best.second)};
    } else if (value > best.second) {
      best.second = value;
    }
  }
  return best;
}

// A set decodes on its own when its best offset is clear: enough agreeing stripes, most of its
// coloured stripes agreeing, and a winner by two well-coloured stripes.
bool decodes_alone(const OffsetScore& s, const IndexingParams& params) {
  if (s.known == 0 || s.matches < params.min_matches) return false;
  if (static_cast<double>(s.matches) / s.known < params.min_agreement) return false;
  return s.second < -1e17 || s.value - s.second >= 2.0;
}

}  // namespace

// One decoding pass over the given links (see index_curves).
static std::vector<CurveIndex> index_pass(const std::vector<StripeCurve>& curves, const std::vector<CurveLink>& links,
                                   const std::vector<int>& expected_labels, const IndexingParams& params,
                                   IndexingStats* stats) {
  const int n = static_cast<int>(curves.size());
  const int visible = static_cast<int>(expected_labels.size());
  std::vector<CurveIndex> result(n);
  IndexingStats st;

  // Strongest links first, so a wrong link seen once cannot override one seen along many stripes.
  std::vector<CurveLink> sorted = links;
  std::stable_sort(sorted.begin(), sorted.end(), [](const CurveLink& x, const CurveLink& y) { return x.weight > y.weight; });
  OffsetUnionFind uf(n);
  std::vector<std::vector<int>> members_of(n);
  for (int c = 0; c < n; ++c) members_of[c] = {c};
  for (const CurveLink& link : sorted) {
    const int ra = uf.find(link.a), rb = uf.find(link.b);
    if (ra == rb) {
      if (uf.pot(link.b) - uf.pot(link.a) != 1) ++st.link_conflicts;
      continue;
    }
    // Two sets that each decode on their own join only if their codes agree with the link: a
    // link across an occlusion edge (a stripe on the object next to one on the background) would
    // otherwise merge two surfaces with unrelated offsets and spoil both.
    if (static_cast<int>(members_of[ra].size()) >= params.min_matches &&
        static_cast<int>(members_of[rb].size()) >= params.min_matches) {
      const OffsetScore sa = best_offset(members_of[ra], uf, curves, expected_labels);
      const OffsetScore sb = best_offset(members_of[rb], uf, curves, expected_labels);
      if (decodes_alone(sa, params) && decodes_alone(sb, params)) {
        const int index_a = uf.pot(link.a) + sa.offset, index_b = uf.pot(link.b) + sb.offset;
        if (index_b != index_a + 1) {
          ++st.link_conflicts;
          continue;
        }
      }
    }
    uf.unite(link.a, link.b, 1);
    const int root = uf.find(link.a);
    const int other = root == ra ? rb : ra;
    members_of[root].insert(members_of[root].end(), members_of[other].begin(), members_of[other].end());
    members_of[other].clear();
  }

  std::map<int, std::vector<int>> sets;
  for (int c = 0; c < n; ++c) sets[uf.find(c)].push_back(c);

  for (int c = 0; c < n; ++c) result[c].group = uf.find(c), result[c].relative = uf.pot(c);
  // Direct neighbours by a link the set agrees with.
  std::vector<std::vector<int>> linked(n);
  for (const CurveLink& link : links)
    if (uf.find(link.a) == uf.find(link.b) && uf.pot(link.b) - uf.pot(link.a) == 1)
      linked[link.a].push_back(link.b), linked[link.b].push_back(link.a);
  int set_id = 0;
  for (auto& [root, members] : sets) {
    ++st.sets;
    const int id = set_id++;
    if (static_cast<int>(members.size()) < params.min_matches) continue;
    const OffsetScore best = best_offset(members, uf, curves, expected_labels);
    if (!decodes_alone(best, params)) continue;
    const double agreement = static_cast<double>(best.matches) / best.known;
    ++st.decoded_sets;

    std::map<int, int> by_index;  // stripe index -> curve, to check local support
    for (int c : members) by_index[uf.pot(c) + best.offset] = c;
    for (int c : members) {
      const int k = uf.pot(c) + best.offset;
      if (k < 0 || k >= visible) continue;
      const bool own_match = curves[c].label == expected_labels[k];
      // Local support: neighbours within two stripes that agree with the code.
      int support = 0, neighbours = 0;
      for (int dk = -2; dk <= 2; ++dk) {
        if (dk == 0) continue;
        auto it = by_index.find(k + dk);
        if (it == by_index.end() || k + dk < 0 || k + dk >= visible) continue;
        const StripeCurve& other = curves[it->second];
        if (other.label < 0) continue;
        ++neighbours;
        if (other.label == expected_labels[k + dk]) ++support;
      }
      if (!own_match && (support < 3 || support < neighbours - 1)) continue;
      // Two linked stripes that both contradict the code: more likely a piece of another surface
      // joined to the set with a wrong step than two misread colours side by side.
      if (!own_match) {
        bool pair = false;
        for (int o : linked[c]) {
          const int ko = uf.pot(o) + best.offset;
          pair |= curves[o].label >= 0 && ko >= 0 && ko < visible && curves[o].label != expected_labels[ko];
        }
        if (pair) continue;
      }
      if (own_match && neighbours > 0 && support == 0) continue;
      CurveIndex& ci = result[c];
      ci.index = k;
      ci.amended = !own_match;
      ci.set_id = id;
      const float colour_conf = own_match ? curves[c].label_votes : 0.5f * (1.0f - curves[c].label_votes);
      ci.confidence = static_cast<float>(std::clamp(colour_conf * agreement, 0.0, 1.0));
    }
  }
  if (stats) *stats = st;
  return result;
}

std::vector<CurveIndex> index_curves(const std::vector<StripeCurve>& curves, const std::vector<CurveLink>& links,
                                     const std::vector<int>& expected_labels, const IndexingParams& params,
                                     IndexingStats* stats) {
  IndexingStats total;
  std::vector<CurveIndex> result = index_pass(curves, links, expected_labels, params, &total);
  // A set that mixes surfaces (joined through weak links before either part could decode alone)
  // fails as a whole. Its curves get further passes that trust only links seen along more and
  // more stripes: the surfaces fall apart into sets that decode.
  int pass = 1;
  for (int min_weight : {2, 3, 5, 8}) {
    std::vector<char> open(curves.size(), 0);
    int n_open = 0;
    for (size_t c = 0; c < curves.size(); ++c) n_open += open[c] = result[c].index < 0;
    if (n_open < params.min_matches) break;
    std::vector<CurveLink> strong;
    for (const CurveLink& link : links)
      if (link.weight >= min_weight && open[link.a] && open[link.b]) strong.push_back(link);
    if (strong.empty()) break;
    IndexingStats st;
    const std::vector<CurveIndex> more = index_pass(curves, strong, expected_labels, params, &st);
    for (size_t c = 0; c < curves.size(); ++c) {
      if (!open[c]) continue;
      // Curves still undecoded take this pass's (purer) sets.
      result[c].group = more[c].group + 100000 * pass;
      result[c].relative = more[c].relative;
      if (more[c].index < 0) continue;
      result[c] = more[c];
      result[c].set_id += 100000 * pass;
      result[c].group += 100000 * pass;
    }
    total.decoded_sets += st.decoded_sets;
    ++pass;
  }
  if (stats) *stats = total;
  return result;
}

}  // namespace gridlight::detail

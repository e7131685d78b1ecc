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

}  // namespace

std::vector<CurveIndex> index_curves(const std::vector<StripeCurve>& curves, const std::vector<CurveLink>& links,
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
  for (const CurveLink& link : sorted)
    if (!uf.unite(link.a, link.b, 1)) ++st.link_conflicts;

  std::map<int, std::vector<int>> sets;
  for (int c = 0; c < n; ++c) sets[uf.find(c)].push_back(c);

  int set_id = 0;
  for (auto& [root, members] : sets) {
    ++st.sets;
    const int id = set_id++;
    if (static_cast<int>(members.size()) < params.min_matches) continue;
    int umin = 1 << 30, umax = -(1 << 30);
    for (int c : members) umin = std::min(umin, uf.pot(c)), umax = std::max(umax, uf.pot(c));

    // Score every absolute offset: colour agreement minus disagreement (a member outside the
    // projected stripes is a disagreement), weighted by each curve's colour certainty.
    struct Score {
      double value = -1e18;
      int offset = 0;
      int matches = 0;
      int known = 0;
    };
    Score best, second;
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
        second = best;
        best = {value, offset, matches, known};
      } else if (value > second.value) {
        second = {value, offset, matches, known};
      }
    }
    if (best.known == 0 || best.matches < params.min_matches) continue;
    const double agreement = static_cast<double>(best.matches) / best.known;
    if (agreement < params.min_agreement) continue;
    // The winning offset must beat the runner-up clearly: by two well-coloured stripes.
    if (second.value > -1e17 && best.value - second.value < 2.0) continue;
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

}  // namespace gridlight::detail

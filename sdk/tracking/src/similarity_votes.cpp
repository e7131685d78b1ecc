#include "similarity_votes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace gridlight::detail {

namespace {

constexpr double kPi = 3.14159265358979323846;

double wrapped_degrees(double a) {
  a = std::fmod(a, 360.0);
  return a < 0 ? a + 360.0 : a;
}

std::uint64_t bin_key(int turn, int scale, int x, int y) {
  // 16 bits a dimension (positions may be negative: offset, then masked).
  const auto u = [](int v) { return static_cast<std::uint64_t>(static_cast<std::uint16_t>(v + 32768)); };
  return u(turn) | u(scale) << 16 | u(x) << 32 | u(y) << 48;
}

}  // namespace

std::vector<std::vector<int>> similarity_clusters(const std::vector<cv::KeyPoint>& reference,
                                                  const std::vector<cv::KeyPoint>& frame,
                                                  const std::vector<std::pair<int, int>>& pairs,
                                                  const cv::Point2f& reference_centre, const SimilarityVoteBins& bins,
                                                  int max_clusters, int min_members) {
  const int turn_bins = std::max(1, static_cast<int>(std::lround(360.0 / bins.turn_deg)));
  const double turn_width = 360.0 / turn_bins;
  const double log_width = std::log(bins.scale_factor);
  // (bin, pair) entries, sorted by bin then pair: a flat sort is far cheaper than a map of lists
  // for the 16 x 2,000 votes of a frame.
  std::vector<std::pair<std::uint64_t, int>> votes;
  votes.reserve(16 * pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const cv::KeyPoint& r = reference[pairs[k].first];
    const cv::KeyPoint& f = frame[pairs[k].second];
    if (!(r.size > 0) || !(f.size > 0)) continue;
    const double turn = wrapped_degrees(std::max(f.angle, 0.0f) - std::max(r.angle, 0.0f));
    const double scale = static_cast<double>(f.size) / r.size;
    // Keypoint angles and the image both use x right, y down, so the same turn applies to both.
    const double c = std::cos(turn * kPi / 180.0), s = std::sin(turn * kPi / 180.0);
    const double vx = reference_centre.x - r.pt.x, vy = reference_centre.y - r.pt.y;
    const double px = f.pt.x + scale * (c * vx - s * vy), py = f.pt.y + scale * (s * vx + c * vy);
    if (!std::isfinite(px) || !std::isfinite(py)) continue;
    // Fractional bin coordinates; the two nearest bins are floor(u - 0.5) and the next.
    const double u[4] = {turn / turn_width, std::log(scale) / log_width, px / bins.position_px, py / bins.position_px};
    int lo[4];
    bool in_range = true;
    for (int d = 0; d < 4; ++d) {
      const double b = std::floor(u[d] - 0.5);
      in_range = in_range && std::abs(b) < 30000;
      lo[d] = static_cast<int>(b);
    }
    if (!in_range) continue;
    for (int corner = 0; corner < 16; ++corner) {
      int turn_bin = lo[0] + (corner & 1);
      turn_bin = ((turn_bin % turn_bins) + turn_bins) % turn_bins;
      votes.emplace_back(bin_key(turn_bin, lo[1] + (corner >> 1 & 1), lo[2] + (corner >> 2 & 1), lo[3] + (corner >> 3 & 1)),
                         static_cast<int>(k));
    }
  }
  std::sort(votes.begin(), votes.end());
  // Each bin's run of entries; its size is the number of distinct frame keypoints among its pairs.
  struct Bin {
    int distinct;
    std::uint64_t key;
    std::size_t begin, end;
  };
  std::vector<Bin> ranked;
  std::vector<int> frames;
  for (std::size_t begin = 0; begin < votes.size();) {
    std::size_t end = begin;
    frames.clear();
    for (; end < votes.size() && votes[end].first == votes[begin].first; ++end) frames.push_back(pairs[votes[end].second].second);
    std::sort(frames.begin(), frames.end());
    const int distinct = static_cast<int>(std::unique(frames.begin(), frames.end()) - frames.begin());
    if (distinct >= min_members) ranked.push_back({distinct, votes[begin].first, begin, end});
    begin = end;
  }
  // Ties by key, so that the order does not depend on the input's.
  std::sort(ranked.begin(), ranked.end(),
            [](const Bin& a, const Bin& b) { return a.distinct != b.distinct ? a.distinct > b.distinct : a.key < b.key; });
  // Each pair votes into 16 neighbouring bins, so the runners-up of a peak are mostly the peak
  // again: a bin most of whose pairs an earlier cluster holds is skipped.
  std::vector<std::vector<int>> out;
  std::vector<char> taken(pairs.size(), 0);
  for (std::size_t i = 0; i < ranked.size() && static_cast<int>(out.size()) < max_clusters; ++i) {
    std::vector<int> members;
    for (std::size_t e = ranked[i].begin; e < ranked[i].end; ++e) members.push_back(votes[e].second);
    const auto repeated = std::count_if(members.begin(), members.end(), [&](int k) { return taken[k] != 0; });
    if (2 * repeated > static_cast<long>(members.size())) continue;
    for (int k : members) taken[k] = 1;
    out.push_back(std::move(members));
  }
  return out;
}

}  // namespace gridlight::detail

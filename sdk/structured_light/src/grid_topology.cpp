#include "grid_topology.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

namespace gridlight::detail {
namespace {

constexpr float kEndExtension = 3.0f;  // curves are followed this far past their last sample

// Least-squares line across = a + b * (along - along0) through the samples within `radius`.
bool fit_local_line(const StripeCurve& curve, double along0, double radius, double& a, double& b) {
  double sw = 0, st = 0, stt = 0, sx = 0, stx = 0;
  int n = 0, before = 0, after = 0;
  auto lo = std::lower_bound(curve.samples.begin(), curve.samples.end(), static_cast<float>(along0 - radius),
                             [](const StripeSample& s, float v) { return s.along < v; });
  for (auto it = lo; it != curve.samples.end() && it->along <= along0 + radius; ++it) {
    const double t = it->along - along0;
    const double w = it->strength;
    sw += w, st += w * t, stt += w * t * t, sx += w * it->across, stx += w * t * it->across;
    ++n;
    if (t < 0) ++before;
    else if (t > 0) ++after;
  }
  if (n < 3 || before == 0 || after == 0) {
    if (n < 4) return false;
  }
  const double det = sw * stt - st * st;
  if (std::abs(det) < 1e-9) return false;
  b = (sw * stx - st * sx) / det;
  a = (sx - b * st) / sw;
  return std::abs(b) < 1.5;
}

// True when the curve has at least `min_each` samples on both sides of `along0` within `radius`
// (gaps of the crossing itself excluded): a real crossing has four arms; a "crossing" made by a
// stripe that ends at an occlusion edge next to a stripe of another surface has only three.
bool has_both_arms(const StripeCurve& curve, double along0, double radius, int min_each) {
  int before = 0, after = 0;
  auto lo = std::lower_bound(curve.samples.begin(), curve.samples.end(), static_cast<float>(along0 - radius),
                             [](const StripeSample& s, float v) { return s.along < v; });
  for (auto it = lo; it != curve.samples.end() && it->along <= along0 + radius; ++it) {
    if (it->along < along0 - 1.0) ++before;
    else if (it->along > along0 + 1.0) ++after;
  }
  return before >= min_each && after >= min_each;
}

// Sub-pixel crossing: intersection of x = a + b (y - y0) and y = c + d (x - x0).
cv::Point2d refine(const StripeCurve& v, const StripeCurve& h, cv::Point2d p, double radius) {
  for (int iter = 0; iter < 2; ++iter) {
    double a, b, c, d;
    if (!fit_local_line(v, p.y, radius, a, b) || !fit_local_line(h, p.x, radius, c, d)) return p;
    const double denom = 1.0 - b * d;
    if (std::abs(denom) < 1e-6) return p;
    const double ap = a - p.x, cp = c - p.y;
    const double dx = (ap + b * cp) / denom;
    const double dy = cp + d * dx;
    if (std::abs(dx) > radius || std::abs(dy) > radius) return p;
    p = {p.x + dx, p.y + dy};
  }
  return p;
}

// Links consecutive crossings along one curve; a gap much wider than its neighbours' skips a
// stripe that was not detected, so it is not a link.
void link_along(std::vector<std::pair<double, int>>& ordered, const std::vector<Crossing>& crossings, bool link_vertical,
                double max_ratio, std::map<std::pair<int, int>, int>& votes) {
  const std::vector<bool> regular = regular_steps_along_curve(ordered, crossings, max_ratio);
  for (size_t k = 0; k < regular.size(); ++k) {
    if (!regular[k]) continue;
    const Crossing& p = crossings[ordered[k].second];
    const Crossing& q = crossings[ordered[k + 1].second];
    const int a = link_vertical ? p.v : p.h;
    const int b = link_vertical ? q.v : q.h;
    if (a == b) continue;
    ++votes[{a, b}];
  }
}

}  // namespace

std::vector<bool> regular_steps_along_curve(std::vector<std::pair<double, int>>& ordered,
                                            const std::vector<Crossing>& crossings, double max_ratio) {
  std::sort(ordered.begin(), ordered.end());
  const size_t n = ordered.size();
  if (n < 2) return {};
  std::vector<double> gaps(n - 1);
  for (size_t k = 0; k + 1 < n; ++k)
    gaps[k] = cv::norm(crossings[ordered[k + 1].second].pos - crossings[ordered[k].second].pos);
  std::vector<bool> regular(n - 1, true);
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
      regular[k] = !(gaps[k] > max_ratio * ref || gaps[k] * max_ratio < ref);
    }
  }
  return regular;
}

GridTopology build_topology(const std::vector<StripeCurve>& vertical, const std::vector<StripeCurve>& horizontal,
                            cv::Size frame_size, double fit_radius, double max_spacing_ratio) {
  GridTopology topo;
  const int width = frame_size.width, height = frame_size.height;
  cv::Mat vmap(frame_size, CV_32S, cv::Scalar(-1));
  for (size_t id = 0; id < vertical.size(); ++id) {
    const StripeCurve& c = vertical[id];
    const int y0 = std::max(0, static_cast<int>(std::floor(c.samples.front().along - kEndExtension)));
    const int y1 = std::min(height - 1, static_cast<int>(std::ceil(c.samples.back().along + kEndExtension)));
    for (int y = y0; y <= y1; ++y) {
      float x;
      if (!c.across_at(static_cast<float>(y), kEndExtension, x)) continue;
      const int xi = static_cast<int>(std::lround(x));
      if (xi >= 0 && xi < width) vmap.at<int>(y, xi) = static_cast<int>(id);
    }
  }

  for (size_t hid = 0; hid < horizontal.size(); ++hid) {
    const StripeCurve& c = horizontal[hid];
    const int x0 = std::max(0, static_cast<int>(std::floor(c.samples.front().along - kEndExtension)));
    const int x1 = std::min(width - 1, static_cast<int>(std::ceil(c.samples.back().along + kEndExtension)));
    int last_v = -1;
    std::vector<int> seen;
    for (int x = x0; x <= x1; ++x) {
      float y;
      if (!c.across_at(static_cast<float>(x), kEndExtension, y)) continue;
      const int yi = static_cast<int>(std::lround(y));
      for (int dy : {0, -1, 1}) {
        const int yy = yi + dy;
        if (yy < 0 || yy >= height) continue;
        const int vid = vmap.at<int>(yy, x);
        if (vid < 0 || vid == last_v) continue;
        if (std::find(seen.begin(), seen.end(), vid) != seen.end()) continue;
        seen.push_back(vid);
        last_v = vid;
        Crossing cr;
        cr.v = vid;
        cr.h = static_cast<int>(hid);
        cr.pos = refine(vertical[vid], c, cv::Point2d(x, y), fit_radius);
        cr.four_arms = has_both_arms(vertical[vid], cr.pos.y, fit_radius, 2) && has_both_arms(c, cr.pos.x, fit_radius, 2);
        // The horizontal curve's fit lives in transposed coordinates: refine() fits it as
        // y = c + d (x - x0) with along = x, which is exactly the transposed convention.
        topo.crossings.push_back(cr);
        break;
      }
    }
  }

  // Neighbour links: along each horizontal curve the vertical curves come in order, and vice versa.
  std::vector<std::vector<std::pair<double, int>>> by_h(horizontal.size()), by_v(vertical.size());
  for (size_t k = 0; k < topo.crossings.size(); ++k) {
    const Crossing& cr = topo.crossings[k];
    by_h[cr.h].push_back({cr.pos.x, static_cast<int>(k)});
    by_v[cr.v].push_back({cr.pos.y, static_cast<int>(k)});
  }
  std::map<std::pair<int, int>, int> vvotes, hvotes;
  for (auto& list : by_h) link_along(list, topo.crossings, true, max_spacing_ratio, vvotes);
  for (auto& list : by_v) link_along(list, topo.crossings, false, max_spacing_ratio, hvotes);
  for (const auto& [ab, w] : vvotes) topo.vertical_links.push_back({ab.first, ab.second, w});
  for (const auto& [ab, w] : hvotes) topo.horizontal_links.push_back({ab.first, ab.second, w});
  return topo;
}

int bridge_broken_crossings(const std::vector<StripeCurve>& vertical, const std::vector<StripeCurve>& horizontal,
                            cv::Size frame_size, const BridgeParams& params, std::vector<Crossing>& crossings) {
  auto near_border = [&](const cv::Point2d& p) {
    return p.x < params.border_px || p.y < params.border_px || p.x > frame_size.width - 1 - params.border_px ||
           p.y > frame_size.height - 1 - params.border_px;
  };
  std::set<std::pair<int, int>> crossed;  // (v, h) of every crossing
  for (const Crossing& cr : crossings) crossed.insert({cr.v, cr.h});
  // Where curve `id` of `family` is broken at `along0`, the middle of the break in its own
  // (along, across) coordinates: the gap within the curve, or the gap to a piece of the same
  // colour continuing it (one that does not cross `other`, the other family's curve, already).
  auto break_centre = [&](const std::vector<StripeCurve>& family, int id, bool is_vertical, int other, double along0,
                          cv::Point2d& centre) {
    const StripeCurve& curve = family[id];
    auto lo = std::lower_bound(curve.samples.begin(), curve.samples.end(), static_cast<float>(along0),
                               [](const StripeSample& s, float v) { return s.along < v; });
    if (lo != curve.samples.begin() && lo != curve.samples.end()) {
      const StripeSample& before = *(lo - 1);
      const StripeSample& after = *lo;
      if (after.along - before.along > params.max_gap_px || std::abs(after.across - before.across) > params.max_step_px)
        return false;
      centre = {0.5 * (before.along + after.along), 0.5 * (before.across + after.across)};
      return true;
    }
    if (curve.label <= 0) return false;
    const bool ends_after = lo == curve.samples.end();
    const StripeSample& end = ends_after ? curve.samples.back() : curve.samples.front();
    double best_step = params.max_step_px;
    bool found = false;
    for (size_t c = 0; c < family.size(); ++c) {
      const StripeCurve& piece = family[c];
      if (static_cast<int>(c) == id || piece.label != curve.label) continue;
      if (crossed.count(is_vertical ? std::make_pair(static_cast<int>(c), other) : std::make_pair(other, static_cast<int>(c))))
        continue;
      const StripeSample& start = ends_after ? piece.samples.front() : piece.samples.back();
      const double gap = ends_after ? start.along - end.along : end.along - start.along;
      const double step = std::abs(start.across - end.across);
      if (gap <= 0.0 || gap > params.max_gap_px || step > best_step) continue;
      if ((start.along - along0) * (along0 - end.along) < 0.0) continue;  // the break holds the crossing
      best_step = step, found = true;
      centre = {0.5 * (end.along + start.along), 0.5 * (end.across + start.across)};
    }
    return found;
  };
  int bridged = 0;
  for (Crossing& cr : crossings) {
    if (cr.four_arms || near_border(cr.pos)) continue;
    const bool v_whole = has_both_arms(vertical[cr.v], cr.pos.y, params.fit_radius, 2);
    const bool h_whole = has_both_arms(horizontal[cr.h], cr.pos.x, params.fit_radius, 2);
    cv::Point2d v_centre, h_centre;  // frame coordinates (x, y)
    if (!v_whole) {
      cv::Point2d c;
      if (!break_centre(vertical, cr.v, true, cr.h, cr.pos.y, c)) continue;
      v_centre = {c.y, c.x};
    }
    if (!h_whole) {
      cv::Point2d c;
      if (!break_centre(horizontal, cr.h, false, cr.v, cr.pos.x, c)) continue;
      h_centre = c;
    }
    // The node lies on a whole curve, and in the middle of a broken one's break.
    cv::Point2d pos;
    float across;
    if (v_whole) {
      if (!vertical[cr.v].across_at(static_cast<float>(h_centre.y), 0.0f, across)) continue;
      pos = {across, h_centre.y};
    } else if (h_whole) {
      if (!horizontal[cr.h].across_at(static_cast<float>(v_centre.x), 0.0f, across)) continue;
      pos = {v_centre.x, across};
    } else {
      if (cv::norm(v_centre - h_centre) > params.max_step_px) continue;
      pos = 0.5 * (v_centre + h_centre);
    }
    if (cv::norm(pos - cr.pos) > params.max_step_px || near_border(pos)) continue;
    cr.bridged = pos;
    ++bridged;
  }
  return bridged;
}

}  // namespace gridlight::detail

#include "stripe_colours.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace gridlight::detail {
namespace {

// Signed smallest difference a - b on the hue circle, in (-180, 180].
float hue_diff(float a, float b) {
  float d = std::fmod(a - b, 360.0f);
  if (d > 180.0f) d -= 360.0f;
  if (d <= -180.0f) d += 360.0f;
  return d;
}

constexpr float kMinChroma = 15.0f;       // 8-bit levels summed over 5 px: below, a sample carries no hue
constexpr float kMinCentreGap = 25.0f;    // degrees between neighbouring class centres

// The class of a sample's colour: the nearest of the four hue centres; -1 when the sample has
// too little chroma to carry a hue.
int colour_class(const StripeSample& s, const std::vector<float>& centres) {
  float chroma = 0;
  const float h = hue_degrees(s.colour, &chroma);
  if (chroma < kMinChroma) return -1;
  int best = 0;
  float best_d = 1e9f;
  for (int k = 0; k < 4; ++k) {
    const float d = std::abs(hue_diff(h, centres[k]));
    if (d < best_d) best_d = d, best = k;
  }
  return best;
}

}  // namespace

float hue_degrees(const cv::Vec3f& bgr, float* chroma) {
  const float b = bgr[0], g = bgr[1], r = bgr[2];
  const float mx = std::max({r, g, b}), mn = std::min({r, g, b});
  const float c = mx - mn;
  if (chroma) *chroma = c;
  if (c <= 0.0f) return 0.0f;
  float h;
  if (mx == r) h = 60.0f * std::fmod((g - b) / c + 6.0f, 6.0f);
  else if (mx == g) h = 60.0f * ((b - r) / c + 2.0f);
  else h = 60.0f * ((r - g) / c + 4.0f);
  return std::fmod(h + 360.0f, 360.0f);
}

std::vector<float> classify_curve_colours(std::vector<StripeCurve>& curves, const PatternDescriptor& pattern,
                                          bool vertical_family, const std::vector<float>* given_centres) {
  std::array<int, 4> labels;
  std::vector<float> centres(4);
  for (int k = 0; k < 4; ++k) {
    labels[k] = vertical_family ? 2 * (k + 1) : 2 * (k + 1) - 1;
    const cv::Vec3f rgb = pattern.colours[labels[k] - 1];
    centres[k] = hue_degrees(cv::Vec3f(rgb[2], rgb[1], rgb[0]));
  }

  // Mean colour per curve (clean samples, i.e. away from crossings).
  std::vector<float> curve_hue(curves.size(), -1.0f);
  std::vector<float> curve_weight(curves.size(), 0.0f);
  for (size_t c = 0; c < curves.size(); ++c) {
    cv::Vec3f sum(0, 0, 0);
    int n = 0;
    for (const StripeSample& s : curves[c].samples) {
      if (!s.clean) continue;
      sum += s.colour;
      ++n;
    }
    if (n == 0) {
      for (const StripeSample& s : curves[c].samples) sum += s.colour;
      n = static_cast<int>(curves[c].samples.size());
    }
    curves[c].mean_colour = sum / static_cast<float>(std::max(1, n));
    float chroma = 0;
    const float h = hue_degrees(curves[c].mean_colour, &chroma);
    curves[c].hue = -1.0f;
    if (chroma >= kMinChroma) {
      curve_hue[c] = h;
      curve_weight[c] = static_cast<float>(n);
      curves[c].hue = h;
    }
  }

  if (given_centres) {
    centres = *given_centres;
  } else {
    // k-means on the hue circle, seeded at the nominal hues. Centres move freely (cameras shift
    // hues by 40 degrees and more: magenta often lands near 270) but must keep the family's cyclic
    // order and stay apart; an update that breaks that is refused, so a frame missing a colour
    // cannot collapse two classes into one.
    for (int iter = 0; iter < 10; ++iter) {
      std::array<double, 4> sum_d{}, sum_w{};
      for (size_t c = 0; c < curves.size(); ++c) {
        if (curve_hue[c] < 0) continue;
        int best = 0;
        float best_d = 1e9f;
        for (int k = 0; k < 4; ++k) {
          const float d = std::abs(hue_diff(curve_hue[c], centres[k]));
          if (d < best_d) best_d = d, best = k;
        }
        sum_d[best] += curve_weight[c] * hue_diff(curve_hue[c], centres[best]);
        sum_w[best] += curve_weight[c];
      }
      std::vector<float> moved = centres;
      for (int k = 0; k < 4; ++k)
        if (sum_w[k] > 0) moved[k] = std::fmod(centres[k] + static_cast<float>(sum_d[k] / sum_w[k]) + 360.0f, 360.0f);
      bool ordered = true;
      for (int k = 0; k < 4; ++k) {
        const float gap = std::fmod(moved[(k + 1) % 4] - moved[k] + 720.0f, 360.0f);
        if (gap < kMinCentreGap) ordered = false;
      }
      if (!ordered) break;
      centres = moved;
    }
  }

  // Per-sample votes against the calibrated centres.
  for (StripeCurve& curve : curves) {
    std::array<int, 4> votes{};
    int total = 0;
    for (int pass = 0; pass < 2 && total == 0; ++pass) {
      for (const StripeSample& s : curve.samples) {
        if (pass == 0 && !s.clean) continue;
        const int best = colour_class(s, centres);
        if (best < 0) continue;
        ++votes[best];
        ++total;
      }
    }
    curve.label = -1;
    curve.label_votes = 0.0f;
    if (total == 0) continue;
    const int best = static_cast<int>(std::max_element(votes.begin(), votes.end()) - votes.begin());
    curve.label = labels[best];
    curve.label_votes = static_cast<float>(votes[best]) / total;
  }
  return centres;
}

std::vector<float> learn_centres(const std::vector<StripeCurve>& curves, const std::vector<int>& decoded_labels,
                                 bool vertical_family, const std::vector<float>& fallback) {
  std::vector<float> centres = fallback;
  for (int k = 0; k < 4; ++k) {
    const int label = vertical_family ? 2 * (k + 1) : 2 * (k + 1) - 1;
    double sx = 0, sy = 0;
    int n = 0;
    for (size_t c = 0; c < curves.size(); ++c) {
      if (decoded_labels[c] != label || curves[c].hue < 0) continue;
      const double w = static_cast<double>(curves[c].samples.size());
      sx += w * std::cos(curves[c].hue * CV_PI / 180.0);
      sy += w * std::sin(curves[c].hue * CV_PI / 180.0);
      ++n;
    }
    if (n >= 2) centres[k] = static_cast<float>(std::fmod(std::atan2(sy, sx) * 180.0 / CV_PI + 360.0, 360.0));
  }
  return centres;
}

int split_at_colour_changes(std::vector<StripeCurve>& curves, const std::vector<float>& centres, int window,
                            int min_run) {
  int cuts = 0;
  std::vector<StripeCurve> out;
  out.reserve(curves.size());
  for (StripeCurve& curve : curves) {
    // Class of each clean, coloured sample (-1 otherwise).
    const int n = static_cast<int>(curve.samples.size());
    std::vector<int> cls(n, -1);
    for (int k = 0; k < n; ++k)
      if (curve.samples[k].clean) cls[k] = colour_class(curve.samples[k], centres);
    // Majority over the `window` coloured samples around each one: single misread samples do not
    // cut a curve.
    std::vector<int> coloured;
    for (int k = 0; k < n; ++k)
      if (cls[k] >= 0) coloured.push_back(k);
    const int m = static_cast<int>(coloured.size());
    std::vector<int> smooth(m, -1);
    for (int i = 0; i < m; ++i) {
      std::array<int, 4> votes{};
      for (int j = std::max(0, i - window / 2); j <= std::min(m - 1, i + window / 2); ++j) ++votes[cls[coloured[j]]];
      const int best = static_cast<int>(std::max_element(votes.begin(), votes.end()) - votes.begin());
      if (2 * votes[best] > std::min(m, window)) smooth[i] = best;
    }
    // Runs of one smoothed class; a cut between two long runs of different classes.
    std::vector<int> cut_at;  // sample index where a new piece starts
    int run_class = -1, run_start = 0, run_len = 0, prev_class = -1, prev_end = -1;
    auto close_run = [&]() {
      if (run_class >= 0 && run_len >= min_run) {
        if (prev_class >= 0 && prev_class != run_class)
          cut_at.push_back((coloured[prev_end] + coloured[run_start]) / 2 + 1);
        prev_class = run_class;
        prev_end = run_start + run_len - 1;
      }
    };
    for (int i = 0; i < m; ++i) {
      if (smooth[i] == run_class) {
        ++run_len;
        continue;
      }
      close_run();
      run_class = smooth[i], run_start = i, run_len = 1;
    }
    close_run();
    if (cut_at.empty()) {
      out.push_back(std::move(curve));
      continue;
    }
    int begin = 0;
    cut_at.push_back(n);
    for (int end : cut_at) {
      StripeCurve piece;
      piece.samples.assign(curve.samples.begin() + begin, curve.samples.begin() + end);
      out.push_back(std::move(piece));
      begin = end;
    }
    cuts += static_cast<int>(cut_at.size()) - 1;
  }
  curves.swap(out);
  return cuts;
}

}  // namespace gridlight::detail

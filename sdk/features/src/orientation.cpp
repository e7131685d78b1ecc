#include "orientation.hpp"

#include <array>
#include <cmath>

#include "cpu_dispatch.hpp"
#include "subpixel_sums.hpp"
#include "surf_geometry.hpp"

namespace gridlight::surf_detail {
namespace {

constexpr int kRadius = 6;           // disc radius, in units of s
// Gaussian weight, in units of s. The paper's text says 2s; 2.5s (what the original implementation
// is known to use) met the Oxford bar on 24 of 24 pairs against 22 for 2s (docs/features.md).
constexpr float kSigma = 2.5f;
constexpr int kBinDegrees = 5;       // the 60-degree window slides in 5-degree steps
constexpr int kBins = 360 / kBinDegrees;
constexpr int kWindowBins = 60 / kBinDegrees;
constexpr int kMaxSamples = (2 * kRadius + 1) * (2 * kRadius + 1);

// The disc's sample offsets (units of s) and Gaussian weights, the same for every keypoint.
struct Disc {
  int count = 0;
  alignas(16) float i[kMaxSamples];
  alignas(16) float j[kMaxSamples];
  alignas(16) float weight[kMaxSamples];
};

const Disc& disc() {
  static const Disc samples = [] {
    Disc d;
    for (int j = -kRadius; j <= kRadius; ++j)
      for (int i = -kRadius; i <= kRadius; ++i)
        if (i * i + j * j <= kRadius * kRadius) {
          d.i[d.count] = static_cast<float>(i);
          d.j[d.count] = static_cast<float>(j);
          d.weight[d.count] = std::exp(-static_cast<float>(i * i + j * j) / (2.f * kSigma * kSigma));
          ++d.count;
        }
    return d;
  }();
  return samples;
}

// Histogram bin (5 degrees wide) of the direction of (x, y). Branch-free so that the loop over the
// disc vectorises: octant reduction, then a minimax polynomial for atan on [0, 1] (error ~1e-5 rad).
inline int direction_bin(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float hi = std::max(ax, ay), lo = std::min(ax, ay);
  const float a = lo / std::max(hi, 1e-30f);
  const float a2 = a * a;
  float r = ((-0.0464964749f * a2 + 0.15931422f) * a2 - 0.327622764f) * a2 * a + a;
  r = ay > ax ? 1.57079637f - r : r;
  r = x < 0.f ? 3.14159274f - r : r;
  r = y < 0.f ? 6.28318548f - r : r;
  const int bin = static_cast<int>(r * (57.2957795f / kBinDegrees));
  return bin < kBins ? bin : kBins - 1;
}

#if defined(__SSE2__)
// direction_bin for four vectors at once, with the same operations in the same order, so that the
// bins (and hence the angles) do not depend on which path a sample took.
inline __m128i direction_bins4(__m128 y, __m128 x) {
  const __m128 sign = _mm_set1_ps(-0.f);
  const __m128 ax = _mm_andnot_ps(sign, x), ay = _mm_andnot_ps(sign, y);
  const __m128 hi = _mm_max_ps(ax, ay), lo = _mm_min_ps(ax, ay);
  const __m128 a = _mm_div_ps(lo, _mm_max_ps(hi, _mm_set1_ps(1e-30f)));
  const __m128 a2 = _mm_mul_ps(a, a);
  __m128 r = _mm_add_ps(_mm_mul_ps(_mm_set1_ps(-0.0464964749f), a2), _mm_set1_ps(0.15931422f));
  r = _mm_sub_ps(_mm_mul_ps(r, a2), _mm_set1_ps(0.327622764f));
  r = _mm_add_ps(_mm_mul_ps(_mm_mul_ps(r, a2), a), a);
  auto select = [](__m128 mask, __m128 yes, __m128 no) {
    return _mm_or_ps(_mm_and_ps(mask, yes), _mm_andnot_ps(mask, no));
  };
  r = select(_mm_cmpgt_ps(ay, ax), _mm_sub_ps(_mm_set1_ps(1.57079637f), r), r);
  r = select(_mm_cmplt_ps(x, _mm_setzero_ps()), _mm_sub_ps(_mm_set1_ps(3.14159274f), r), r);
  r = select(_mm_cmplt_ps(y, _mm_setzero_ps()), _mm_sub_ps(_mm_set1_ps(6.28318548f), r), r);
  const __m128i bin = _mm_cvttps_epi32(_mm_mul_ps(r, _mm_set1_ps(57.2957795f / kBinDegrees)));
  const __m128i in_range = _mm_cmplt_epi32(bin, _mm_set1_epi32(kBins));
  return _mm_or_si128(_mm_and_si128(in_range, bin), _mm_andnot_si128(in_range, _mm_set1_epi32(kBins - 1)));
}
#endif

template <bool CheckBounds>
float orientation_of(const IntegralImage& ii, const cv::KeyPoint& kp) {
  const Disc& d = disc();
  const float s = scale_of_size(kp.size);
  const int w = haar_side(4.f * s);
  const float corner = 0.5f * static_cast<float>(w - 1);  // from a wavelet's centre to its top-left
  const float cx = kp.pt.x - corner, cy = kp.pt.y - corner;
  const int max_x = ii.width - w, max_y = ii.height - w;
  alignas(16) float gx[kMaxSamples], gy[kMaxSamples];
  alignas(16) int bins[kMaxSamples];
  auto one_sample = [&](int k) {
    const float px = cx + d.i[k] * s, py = cy + d.j[k] * s;
    const int x0 = cvFloor(px), y0 = cvFloor(py);
    // Wavelets that leave the image would respond to the border, not to the content: they count
    // nothing (a zero vector adds nothing to any window).
    if (CheckBounds && (x0 < 0 || y0 < 0 || x0 >= max_x || y0 >= max_y)) {
      gx[k] = gy[k] = 0.f;
      return;
    }
    float dx, dy;
    haar_pair_subpixel(ii, shift_of(px, py, x0, y0), w, dx, dy);
    gx[k] = d.weight[k] * dx;
    gy[k] = d.weight[k] * dy;
  };
  int k = 0;
#if defined(__SSE2__)
  // Four samples at a time; near the border, a group with a wavelet outside the image takes the
  // checked scalar path (same arithmetic, so the same result for the samples inside).
  const __m128 vs = _mm_set1_ps(s), vcx = _mm_set1_ps(cx), vcy = _mm_set1_ps(cy);
  const __m128 limit_x = _mm_set1_ps(static_cast<float>(max_x)), limit_y = _mm_set1_ps(static_cast<float>(max_y));
  for (; k + 4 <= d.count; k += 4) {
    const __m128 px = _mm_add_ps(vcx, _mm_mul_ps(_mm_load_ps(d.i + k), vs));
    const __m128 py = _mm_add_ps(vcy, _mm_mul_ps(_mm_load_ps(d.j + k), vs));
    if (CheckBounds) {
      const __m128 zero = _mm_setzero_ps();
      const __m128 inside = _mm_and_ps(_mm_and_ps(_mm_cmpge_ps(px, zero), _mm_cmpge_ps(py, zero)),
                                       _mm_and_ps(_mm_cmplt_ps(px, limit_x), _mm_cmplt_ps(py, limit_y)));
      if (_mm_movemask_ps(inside) != 0xF) {
        for (int j = k; j < k + 4; ++j) one_sample(j);
        _mm_store_si128(reinterpret_cast<__m128i*>(bins + k), direction_bins4(_mm_load_ps(gy + k), _mm_load_ps(gx + k)));
        continue;
      }
    }
    const Shift4 s4 = shift4_of(px, py);
    __m128 qx[4], qy[4];
    for (int j = 0; j < 4; ++j) haar_quads(ii, s4.x0[j], s4.y0[j], w, qx[j], qy[j]);
    const __m128 weight = _mm_load_ps(d.weight + k);
    const __m128 vx = _mm_mul_ps(weight, blend4(s4, qx[0], qx[1], qx[2], qx[3]));
    const __m128 vy = _mm_mul_ps(weight, blend4(s4, qy[0], qy[1], qy[2], qy[3]));
    _mm_store_ps(gx + k, vx);
    _mm_store_ps(gy + k, vy);
    _mm_store_si128(reinterpret_cast<__m128i*>(bins + k), direction_bins4(vy, vx));
  }
#endif
  for (; k < d.count; ++k) {
    one_sample(k);
    bins[k] = direction_bin(gy[k], gx[k]);
  }
  // The histogram is padded with a copy of its first window so that the running window below
  // needs no wrap-around index.
  std::array<float, kBins + kWindowBins> sum_x{}, sum_y{};
  for (int k = 0; k < d.count; ++k) {
    sum_x[bins[k]] += gx[k];
    sum_y[bins[k]] += gy[k];
  }
  for (int b = 0; b < kWindowBins; ++b) {
    sum_x[kBins + b] = sum_x[b];
    sum_y[kBins + b] = sum_y[b];
  }
  // Sliding window as a running sum over the circular histogram.
  float wx = 0.f, wy = 0.f;
  for (int b = 0; b < kWindowBins; ++b) {
    wx += sum_x[b];
    wy += sum_y[b];
  }
  float best = 0.f, best_x = 0.f, best_y = 0.f;
  for (int start = 0; start < kBins; ++start) {
    const float norm = wx * wx + wy * wy;
    if (norm > best) {
      best = norm;
      best_x = wx;
      best_y = wy;
    }
    wx += sum_x[start + kWindowBins] - sum_x[start];
    wy += sum_y[start + kWindowBins] - sum_y[start];
  }
  if (!(best > 0.f)) return 0.f;
  float angle = static_cast<float>(std::atan2(best_y, best_x) * (180.0 / CV_PI));
  if (angle < 0.f) angle += 360.f;
  if (angle >= 360.f) angle -= 360.f;
  return angle;
}

}  // namespace

GRIDLIGHT_SURF_CLONES_FLATTEN
void assign_orientations(const IntegralImage& ii, std::vector<cv::KeyPoint>& keypoints, std::size_t begin,
                         std::size_t end) {
  for (std::size_t k = begin; k < end; ++k) {
    cv::KeyPoint& kp = keypoints[k];
    const float s = scale_of_size(kp.size);
    // Farthest pixel a wavelet can touch: the disc radius, half a wavelet (side <= 4s + 1) and the
    // bilinear neighbour.
    const float reach = static_cast<float>(kRadius) * s + 2.f * s + 3.f;
    const bool inside = kp.pt.x - reach >= 0.f && kp.pt.y - reach >= 0.f &&
                        kp.pt.x + reach <= static_cast<float>(ii.width - 1) &&
                        kp.pt.y + reach <= static_cast<float>(ii.height - 1);
    kp.angle = inside ? orientation_of<false>(ii, kp) : orientation_of<true>(ii, kp);
  }
}

}  // namespace gridlight::surf_detail

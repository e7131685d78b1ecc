#include "descriptor.hpp"

#include <array>
#include <cmath>

#include "surf_geometry.hpp"

namespace gridlight::surf_detail {
namespace {

constexpr int kSamples = 20;       // samples per side of the 20s window, spaced s
constexpr int kPerRegion = 5;      // 5x5 samples per sub-region
constexpr int kRegions = 4;        // 4x4 sub-regions
// Gaussian weight, in units of s. The paper uses 3.3s; with the sub-pixel (bilinear) wavelet
// sampling used here a flatter 4.5s weighting matches better: on the Oxford pairs +14% correct
// matches at equal precision (docs/features.md has the comparison).
constexpr float kSigma = 4.5f;

using WeightTable = std::array<float, kSamples * kSamples>;

const WeightTable& weights() {
  static const WeightTable table = [] {
    WeightTable t{};
    for (int m = 0; m < kSamples; ++m)
      for (int k = 0; k < kSamples; ++k) {
        const float u = static_cast<float>(k) - 9.5f, v = static_cast<float>(m) - 9.5f;
        t[m * kSamples + k] = std::exp(-(u * u + v * v) / (2.f * kSigma * kSigma));
      }
    return t;
  }();
  return table;
}

// Per sub-region sums: 4 for the standard descriptor, 8 for the extended one.
template <bool Extended>
struct RegionSums {
  static constexpr int kValues = Extended ? 8 : 4;
  float v[kValues] = {};
  void add(float du, float dv) {
    if constexpr (!Extended) {
      v[0] += du;
      v[1] += dv;
      v[2] += std::abs(du);
      v[3] += std::abs(dv);
    } else {
      const int i = dv < 0.f ? 0 : 2;
      v[i] += du;
      v[i + 1] += std::abs(du);
      const int j = du < 0.f ? 4 : 6;
      v[j] += dv;
      v[j + 1] += std::abs(dv);
    }
  }
};

template <bool Extended, bool CheckBounds>
void describe_one(const IntegralImage& ii, const cv::KeyPoint& kp, bool upright, float* out) {
  const float s = std::max(0.5f, scale_of_size(kp.size));
  const int w = haar_side(2.f * s);
  const float corner = 0.5f * static_cast<float>(w - 1);
  const float theta = upright ? 0.f : kp.angle * static_cast<float>(CV_PI / 180.0);
  const float c = upright ? 1.f : std::cos(theta), sn = upright ? 0.f : std::sin(theta);
  // Frame axes in image pixels per sample step: u (columns k) and v (rows m).
  const float ux = c * s, uy = sn * s, vx = -sn * s, vy = c * s;
  const float x_first = kp.pt.x - corner - 9.5f * (ux + vx);
  const float y_first = kp.pt.y - corner - 9.5f * (uy + vy);
  const int max_x = ii.width - w, max_y = ii.height - w;
  const WeightTable& g = weights();

  RegionSums<Extended> regions[kRegions * kRegions];
  for (int m = 0; m < kSamples; ++m) {
    float px = x_first + static_cast<float>(m) * vx;
    float py = y_first + static_cast<float>(m) * vy;
    RegionSums<Extended>* row_regions = regions + (m / kPerRegion) * kRegions;
    const float* g_row = g.data() + m * kSamples;
    for (int k = 0; k < kSamples; ++k, px += ux, py += uy) {
      const int x0 = cvFloor(px), y0 = cvFloor(py);
      if (CheckBounds && (x0 < 0 || y0 < 0 || x0 >= max_x || y0 >= max_y)) continue;
      const float ax = px - static_cast<float>(x0), ay = py - static_cast<float>(y0);
      std::int32_t dx00, dy00, dx10, dy10, dx01, dy01, dx11, dy11;
      haar_pair(ii, x0, y0, w, dx00, dy00);
      haar_pair(ii, x0 + 1, y0, w, dx10, dy10);
      haar_pair(ii, x0, y0 + 1, w, dx01, dy01);
      haar_pair(ii, x0 + 1, y0 + 1, w, dx11, dy11);
      const float w00 = (1.f - ax) * (1.f - ay), w10 = ax * (1.f - ay), w01 = (1.f - ax) * ay, w11 = ax * ay;
      const float fx = w00 * dx00 + w10 * dx10 + w01 * dx01 + w11 * dx11;
      const float fy = w00 * dy00 + w10 * dy10 + w01 * dy01 + w11 * dy11;
      // Responses of the axis-aligned wavelets, turned into the keypoint's frame.
      const float du = g_row[k] * (c * fx + sn * fy);
      const float dv = g_row[k] * (-sn * fx + c * fy);
      row_regions[k / kPerRegion].add(du, dv);
    }
  }
  constexpr int kValues = RegionSums<Extended>::kValues;
  float norm2 = 0.f;
  for (int r = 0; r < kRegions * kRegions; ++r)
    for (int i = 0; i < kValues; ++i) {
      out[r * kValues + i] = regions[r].v[i];
      norm2 += regions[r].v[i] * regions[r].v[i];
    }
  if (norm2 > 0.f) {
    const float inv = 1.f / std::sqrt(norm2);
    for (int i = 0; i < kRegions * kRegions * kValues; ++i) out[i] *= inv;
  }
}

template <bool Extended>
void describe_range(const IntegralImage& ii, const std::vector<cv::KeyPoint>& keypoints, std::size_t begin,
                    std::size_t end, bool upright, cv::Mat& descriptors) {
  for (std::size_t i = begin; i < end; ++i) {
    const cv::KeyPoint& kp = keypoints[i];
    float* out = descriptors.ptr<float>(static_cast<int>(i));
    const float s = std::max(0.5f, scale_of_size(kp.size));
    // Farthest any wavelet pixel can be from the centre: half-diagonal of the window plus a wavelet.
    const float reach = 9.5f * 1.4143f * s + 2.f * s + 3.f;
    const bool inside = kp.pt.x - reach >= 0.f && kp.pt.y - reach >= 0.f &&
                        kp.pt.x + reach <= static_cast<float>(ii.width - 1) &&
                        kp.pt.y + reach <= static_cast<float>(ii.height - 1);
    if (inside)
      describe_one<Extended, false>(ii, kp, upright, out);
    else
      describe_one<Extended, true>(ii, kp, upright, out);
  }
}

}  // namespace

void describe_keypoints(const IntegralImage& ii, const std::vector<cv::KeyPoint>& keypoints, std::size_t begin,
                        std::size_t end, bool extended, bool upright, cv::Mat& descriptors) {
  if (extended)
    describe_range<true>(ii, keypoints, begin, end, upright, descriptors);
  else
    describe_range<false>(ii, keypoints, begin, end, upright, descriptors);
}

}  // namespace gridlight::surf_detail

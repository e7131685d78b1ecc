#include "orientation.hpp"

#include <array>
#include <cmath>

#include "surf_geometry.hpp"

namespace gridlight::surf_detail {
namespace {

constexpr int kRadius = 6;           // disc radius, in units of s
// Gaussian weight, in units of s. The paper's text says 2s; 2.5s (what the original implementation
// is known to use) gives steadier angles: on the Oxford pairs +3% correct matches (docs/features.md).
constexpr float kSigma = 2.5f;
constexpr int kBinDegrees = 5;       // the 60-degree window slides in 5-degree steps
constexpr int kBins = 360 / kBinDegrees;
constexpr int kWindowBins = 60 / kBinDegrees;

struct Sample {
  int i, j;      // offset in units of s
  float weight;  // Gaussian weight
};

// The disc's sample offsets and weights do not depend on the keypoint: computed once.
const std::vector<Sample>& disc() {
  static const std::vector<Sample> samples = [] {
    std::vector<Sample> out;
    for (int j = -kRadius; j <= kRadius; ++j)
      for (int i = -kRadius; i <= kRadius; ++i)
        if (i * i + j * j <= kRadius * kRadius)
          out.push_back({i, j, std::exp(-static_cast<float>(i * i + j * j) / (2.f * kSigma * kSigma))});
    return out;
  }();
  return samples;
}

float orientation_of(const IntegralImage& ii, const cv::KeyPoint& kp) {
  const float s = scale_of_size(kp.size);
  const int w = haar_side(4.f * s);
  const float corner = 0.5f * static_cast<float>(w - 1);  // from a wavelet's centre to its top-left
  std::array<float, kBins> sum_x{}, sum_y{};
  const float cx = kp.pt.x - corner, cy = kp.pt.y - corner;
  const int max_x = ii.width - w, max_y = ii.height - w;
  for (const Sample& sample : disc()) {
    const float px = cx + static_cast<float>(sample.i) * s, py = cy + static_cast<float>(sample.j) * s;
    const int x0 = cvFloor(px), y0 = cvFloor(py);
    // Wavelets that leave the image would respond to the border, not to the content: skipped.
    if (x0 < 0 || y0 < 0 || x0 >= max_x || y0 >= max_y) continue;
    const float ax = px - static_cast<float>(x0), ay = py - static_cast<float>(y0);
    std::int32_t dx00, dy00, dx10, dy10, dx01, dy01, dx11, dy11;
    haar_pair(ii, x0, y0, w, dx00, dy00);
    haar_pair(ii, x0 + 1, y0, w, dx10, dy10);
    haar_pair(ii, x0, y0 + 1, w, dx01, dy01);
    haar_pair(ii, x0 + 1, y0 + 1, w, dx11, dy11);
    const float w00 = (1.f - ax) * (1.f - ay), w10 = ax * (1.f - ay), w01 = (1.f - ax) * ay, w11 = ax * ay;
    const float gx = sample.weight * (w00 * dx00 + w10 * dx10 + w01 * dx01 + w11 * dx11);
    const float gy = sample.weight * (w00 * dy00 + w10 * dy10 + w01 * dy01 + w11 * dy11);
    if (gx == 0.f && gy == 0.f) continue;
    const int bin = std::min(kBins - 1, static_cast<int>(fast_atan2_degrees(gy, gx) * (1.f / kBinDegrees)));
    sum_x[bin] += gx;
    sum_y[bin] += gy;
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
    const int leaving = start, entering = (start + kWindowBins) % kBins;
    wx += sum_x[entering] - sum_x[leaving];
    wy += sum_y[entering] - sum_y[leaving];
  }
  if (!(best > 0.f)) return 0.f;
  float angle = static_cast<float>(std::atan2(best_y, best_x) * (180.0 / CV_PI));
  if (angle < 0.f) angle += 360.f;
  if (angle >= 360.f) angle -= 360.f;
  return angle;
}

}  // namespace

float fast_atan2_degrees(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float hi = std::max(ax, ay), lo = std::min(ax, ay);
  if (hi == 0.f) return 0.f;
  const float a = lo / hi;
  const float a2 = a * a;
  // Minimax polynomial for atan on [0, 1], max error about 1e-5 rad.
  float r = ((-0.0464964749f * a2 + 0.15931422f) * a2 - 0.327622764f) * a2 * a + a;
  if (ay > ax) r = 1.57079637f - r;
  if (x < 0.f) r = 3.14159274f - r;
  if (y < 0.f) r = 6.28318548f - r;
  float degrees = r * 57.2957795f;
  if (degrees >= 360.f) degrees = 0.f;
  return degrees;
}

void assign_orientations(const IntegralImage& ii, std::vector<cv::KeyPoint>& keypoints, std::size_t begin,
                         std::size_t end) {
  for (std::size_t k = begin; k < end; ++k) keypoints[k].angle = orientation_of(ii, keypoints[k]);
}

}  // namespace gridlight::surf_detail

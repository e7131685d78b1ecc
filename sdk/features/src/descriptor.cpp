#include "descriptor.hpp"

#include <array>
#include <algorithm>
#include <cmath>
#include <limits>

#include "cpu_dispatch.hpp"
#include "subpixel_sums.hpp"
#include "surf_geometry.hpp"

namespace gridlight::surf_detail {
namespace {

constexpr int kSamples = 20;       // samples per side of the 20s window, spaced s
constexpr int kPerRegion = 5;      // 5x5 samples per sub-region
constexpr int kRegions = 4;        // 4x4 sub-regions
// Gaussian weight, in units of s. The paper uses 3.3s; with the sub-pixel (bilinear) wavelet
// sampling used here a flatter 4.5s weighting gives more correct matches at equal or better
// precision on the Oxford pairs (docs/features.md has the comparison).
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

// The window is first resampled into a (20 + 1) x (20 + 1) patch on the keypoint's frame: cell
// (k, m) is the sum of the image over a box of side ~s centred at frame point ((k - 10) s,
// (m - 10) s), taken at sub-pixel position (bilinear in the integral image, i.e. the exact area
// sum of the pixel grid shifted by the fraction). The Haar responses of side 2s at the 20 x 20
// samples ((k - 9.5) s, (m - 9.5) s) are then 2x2 differences of the patch, already in the
// keypoint's frame: a rotated wavelet rather than an axis-aligned one turned afterwards, and 441
// box sums instead of 400 wavelet pairs.
constexpr int kPatch = kSamples + 1;

// Cells outside the image are NaN, so that every wavelet touching one is NaN and is dropped.
struct Patch {
  float value[kPatch * kPatch];
};

// FromBoxes: read the cells from the prepared box image of side b (box_image), otherwise from the
// integral image; a template parameter so that the inner loops carry no choice.
template <bool CheckBounds, bool FromBoxes>
void sample_patch_from(const IntegralImage& ii, const float* box_image, std::ptrdiff_t box_stride, int b,
                       const cv::KeyPoint& kp, float s, float c, float sn, Patch& patch) {
  const float corner = 0.5f * static_cast<float>(b - 1);
  const float ux = c * s, uy = sn * s, vx = -sn * s, vy = c * s;
  const float x_first = kp.pt.x - corner - 10.f * (ux + vx);
  const float y_first = kp.pt.y - corner - 10.f * (uy + vy);
  const int max_x = ii.width - b - 1, max_y = ii.height - b - 1;
  auto one_cell = [&](float px, float py) {
    const int x0 = cvFloor(px), y0 = cvFloor(py);
    if (CheckBounds && (x0 < 0 || y0 < 0 || x0 > max_x || y0 > max_y)) return std::numeric_limits<float>::quiet_NaN();
    const Shift shift = shift_of(px, py, x0, y0);
    if constexpr (FromBoxes)
      return box_sum_subpixel(box_image, box_stride, shift);
    else
      return box_sum_subpixel(ii, shift, b);
  };
  for (int m = 0; m < kPatch; ++m) {
    const float row_x = x_first + static_cast<float>(m) * vx;
    const float row_y = y_first + static_cast<float>(m) * vy;
    float* out = patch.value + m * kPatch;
    int k = 0;
#if defined(__SSE2__)
    // Four cells at a time; near the border, a group with a cell outside the image takes the
    // checked scalar path (same arithmetic, so the same values for the cells inside).
    const __m128 lanes = _mm_setr_ps(0.f, 1.f, 2.f, 3.f);
    const __m128 limit_x = _mm_set1_ps(static_cast<float>(max_x + 1)), limit_y = _mm_set1_ps(static_cast<float>(max_y + 1));
    for (; k + 4 <= kPatch; k += 4) {
      const __m128 kk = _mm_add_ps(_mm_set1_ps(static_cast<float>(k)), lanes);
      const __m128 px = _mm_add_ps(_mm_set1_ps(row_x), _mm_mul_ps(kk, _mm_set1_ps(ux)));
      const __m128 py = _mm_add_ps(_mm_set1_ps(row_y), _mm_mul_ps(kk, _mm_set1_ps(uy)));
      if (CheckBounds) {
        const __m128 zero = _mm_setzero_ps();
        const __m128 inside = _mm_and_ps(_mm_and_ps(_mm_cmpge_ps(px, zero), _mm_cmpge_ps(py, zero)),
                                         _mm_and_ps(_mm_cmplt_ps(px, limit_x), _mm_cmplt_ps(py, limit_y)));
        if (_mm_movemask_ps(inside) != 0xF) {
          for (int j = k; j < k + 4; ++j)
            out[j] = one_cell(row_x + static_cast<float>(j) * ux, row_y + static_cast<float>(j) * uy);
          continue;
        }
      }
      const Shift4 s4 = shift4_of(px, py);
      __m128 q[4];
      for (int j = 0; j < 4; ++j) {
        if constexpr (FromBoxes)
          q[j] = box_quad(box_image, box_stride, s4.x0[j], s4.y0[j]);
        else
          q[j] = box_quad(ii, s4.x0[j], s4.y0[j], b);
      }
      _mm_storeu_ps(out + k, blend4(s4, q[0], q[1], q[2], q[3]));
    }
#endif
    for (; k < kPatch; ++k) out[k] = one_cell(row_x + static_cast<float>(k) * ux, row_y + static_cast<float>(k) * uy);
  }
}

template <bool CheckBounds>
void sample_patch(const IntegralImage& ii, const BoxImages& boxes, const cv::KeyPoint& kp, float s, float c, float sn,
                  Patch& patch) {
  const int b = patch_box_side(s);
  if (b <= BoxImages::kMaxSide && !boxes.image[b].empty())
    sample_patch_from<CheckBounds, true>(ii, boxes.image[b].data(), boxes.width, b, kp, s, c, sn, patch);
  else
    sample_patch_from<CheckBounds, false>(ii, nullptr, 0, b, kp, s, c, sn, patch);
}

template <bool Extended, bool CheckBounds>
void describe_one(const IntegralImage& ii, const BoxImages& boxes, const cv::KeyPoint& kp, bool upright, float* out) {
  const float s = std::max(0.5f, scale_of_size(kp.size));
  const float theta = upright ? 0.f : kp.angle * static_cast<float>(CV_PI / 180.0);
  const float c = upright ? 1.f : std::cos(theta), sn = upright ? 0.f : std::sin(theta);
  Patch patch;
  sample_patch<CheckBounds>(ii, boxes, kp, s, c, sn, patch);
  const WeightTable& g = weights();

  // Sums per sub-region: (sum du, sum dv, sum |du|, sum |dv|), or for the extended descriptor the
  // sums of du and |du| split by the sign of dv and those of dv and |dv| split by the sign of du.
  // Each band of 5 sample rows is first summed per column (contiguous loops of 20 that vectorise),
  // then the columns of each sub-region are added up.
  constexpr int kValues = Extended ? 8 : 4;
  constexpr int kLength = kRegions * kRegions * kValues;
  for (int band = 0; band < kRegions; ++band) {
    alignas(16) float column[kValues][kSamples] = {};
    for (int m = band * kPerRegion; m < (band + 1) * kPerRegion; ++m) {
      const float* p0 = patch.value + m * kPatch;
      const float* p1 = p0 + kPatch;
      const float* g_row = g.data() + m * kSamples;
      for (int k = 0; k < kSamples; ++k) {
        float u = g_row[k] * ((p0[k + 1] + p1[k + 1]) - (p0[k] + p1[k]));
        float v = g_row[k] * ((p1[k] + p1[k + 1]) - (p0[k] + p0[k + 1]));
        if (CheckBounds) {
          // Samples whose wavelet leaves the image would respond to the border: they count nothing.
          u = u == u ? u : 0.f;
          v = v == v ? v : 0.f;
        }
        const float au = std::abs(u), av = std::abs(v);
        if constexpr (!Extended) {
          column[0][k] += u;
          column[1][k] += v;
          column[2][k] += au;
          column[3][k] += av;
        } else {
          const bool v_negative = v < 0.f, u_negative = u < 0.f;
          column[0][k] += v_negative ? u : 0.f;
          column[1][k] += v_negative ? au : 0.f;
          column[2][k] += v_negative ? 0.f : u;
          column[3][k] += v_negative ? 0.f : au;
          column[4][k] += u_negative ? v : 0.f;
          column[5][k] += u_negative ? av : 0.f;
          column[6][k] += u_negative ? 0.f : v;
          column[7][k] += u_negative ? 0.f : av;
        }
      }
    }
    float* sums = out + band * kRegions * kValues;
    for (int r = 0; r < kRegions; ++r)
      for (int i = 0; i < kValues; ++i) {
        const float* c = column[i] + r * kPerRegion;
        sums[r * kValues + i] = ((c[0] + c[1]) + (c[2] + c[3])) + c[4];
      }
  }
  float norm2 = 0.f;
  for (int i = 0; i < kLength; ++i) norm2 += out[i] * out[i];
  if (norm2 > 0.f) {
    const float inv = 1.f / std::sqrt(norm2);
    for (int i = 0; i < kLength; ++i) out[i] *= inv;
  }
}

template <bool Extended>
void describe_range(const IntegralImage& ii, const std::vector<cv::KeyPoint>& keypoints, std::size_t begin,
                    std::size_t end, bool upright, const BoxImages& boxes, cv::Mat& descriptors) {
  for (std::size_t i = begin; i < end; ++i) {
    const cv::KeyPoint& kp = keypoints[i];
    float* out = descriptors.ptr<float>(static_cast<int>(i));
    const float s = std::max(0.5f, scale_of_size(kp.size));
    // Farthest a patch box can reach from the centre along x or y: the rotated half-window,
    // 10s (|cos| + |sin|), plus a box and the bilinear neighbour.
    const float theta = upright ? 0.f : kp.angle * static_cast<float>(CV_PI / 180.0);
    const float spread = upright ? 1.f : std::abs(std::cos(theta)) + std::abs(std::sin(theta));
    const float reach = 10.f * spread * s + s + 3.f;
    const bool inside = kp.pt.x - reach >= 0.f && kp.pt.y - reach >= 0.f &&
                        kp.pt.x + reach <= static_cast<float>(ii.width - 1) &&
                        kp.pt.y + reach <= static_cast<float>(ii.height - 1);
    if (inside)
      describe_one<Extended, false>(ii, boxes, kp, upright, out);
    else
      describe_one<Extended, true>(ii, boxes, kp, upright, out);
  }
}

}  // namespace

GRIDLIGHT_SURF_CLONES_FLATTEN
void describe_keypoints(const IntegralImage& ii, const std::vector<cv::KeyPoint>& keypoints, std::size_t begin,
                        std::size_t end, bool extended, bool upright, const BoxImages& boxes, cv::Mat& descriptors) {
  if (extended)
    describe_range<true>(ii, keypoints, begin, end, upright, boxes, descriptors);
  else
    describe_range<false>(ii, keypoints, begin, end, upright, boxes, descriptors);
}

GRIDLIGHT_SURF_CLONES
void prepare_box_images(const IntegralImage& ii, const std::vector<cv::KeyPoint>& keypoints, BoxImages& out) {
  // An image costs about as much as describing this many keypoints with the integral image.
  constexpr int kWorthwhile = 128;
  int uses[BoxImages::kMaxSide + 1] = {};
  for (const cv::KeyPoint& kp : keypoints) {
    const int b = patch_box_side(std::max(0.5f, scale_of_size(kp.size)));
    if (b <= BoxImages::kMaxSide) ++uses[b];
  }
  out.width = ii.width;
  for (int b = 1; b <= BoxImages::kMaxSide; ++b) {
    std::vector<float>& image = out.image[b];
    if (uses[b] < kWorthwhile || ii.width < b || ii.height < b) {
      image.clear();
      continue;
    }
    const int rows = ii.height - b + 1, cols = ii.width - b + 1;
    image.resize(static_cast<std::size_t>(rows) * ii.width);
    for (int y = 0; y < rows; ++y) {
      const std::uint32_t* top = ii.row(y);
      const std::uint32_t* bottom = ii.row(y + b);
      float* dst = image.data() + static_cast<std::ptrdiff_t>(y) * ii.width;
      for (int x = 0; x < cols; ++x)
        dst[x] = static_cast<float>(static_cast<std::int32_t>(bottom[x + b] - bottom[x] - top[x + b] + top[x]));
    }
  }
}

}  // namespace gridlight::surf_detail

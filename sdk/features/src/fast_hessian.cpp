#include "fast_hessian.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "cpu_dispatch.hpp"
#include "parallel.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace gridlight::surf_detail {
namespace {

// Every octave runs the octave-0 filters on an integral image subsampled by 2^o, so one shape
// description serves all octaves: side S = 9 + 6 * layer (odd), lobe S / 3, half-side S / 2.
// Dyy: a (2*lobe - 1)-wide column of three lobes weighted +1 -2 +1 (written as the whole column
// minus 3x the middle lobe); Dxx is its transpose; Dxy: four lobe x lobe squares around a one-pixel
// cross, +1 top-left and bottom-right, -1 elsewhere.
// Responses are normalised by the area of one lobe (in original pixels), so each lobe contributes
// its mean intensity. That makes the determinant comparable across scales and gives
// hessian_threshold the meaning it has in xfeatures2d::SURF (400: about 2000 keypoints on a
// textured 640x480 frame).
struct FilterShape {
  int side;
  int lobe;
  int half;
  float inv_area;     // Dxx, Dyy: 1 / (lobe x (2 lobe - 1))
  float inv_area_xy;  // Dxy: 1 / (lobe x lobe)
};

FilterShape shape_of(int octave, int layer) {
  FilterShape f;
  f.side = 9 + 6 * layer;
  f.lobe = f.side / 3;
  f.half = f.side / 2;
  const float scale2 = static_cast<float>(1 << (2 * octave));
  f.inv_area = 1.f / (static_cast<float>(f.lobe * (2 * f.lobe - 1)) * scale2);
  f.inv_area_xy = 1.f / (static_cast<float>(f.lobe * f.lobe) * scale2);
  return f;
}

constexpr float kDxyWeightSquared = 0.81f;  // the 0.9 weight of the paper, squared

// Determinant at centre (x, y) of the (subsampled) integral image; the filter must fit. Also gives
// the trace, whose sign is the keypoint's class.
float hessian_at(const IntegralImage& ii, const FilterShape& f, int x, int y, float* trace = nullptr) {
  const int l = f.lobe, h = f.half, m = (f.lobe - 1) / 2;
  const std::int32_t dyy =
      box_sum(ii, x - l + 1, y - h, x + l, y + h + 1) - 3 * box_sum(ii, x - l + 1, y - m, x + l, y + m + 1);
  const std::int32_t dxx =
      box_sum(ii, x - h, y - l + 1, x + h + 1, y + l) - 3 * box_sum(ii, x - m, y - l + 1, x + m + 1, y + l);
  const std::int32_t dxy = box_sum(ii, x - l, y - l, x, y) + box_sum(ii, x + 1, y + 1, x + l + 1, y + l + 1) -
                           box_sum(ii, x + 1, y - l, x + l + 1, y) - box_sum(ii, x - l, y + 1, x, y + l + 1);
  const float fxx = static_cast<float>(dxx) * f.inv_area;
  const float fyy = static_cast<float>(dyy) * f.inv_area;
  const float fxy = static_cast<float>(dxy) * f.inv_area_xy;
  if (trace) *trace = fxx + fyy;
  return fxx * fyy - kDxyWeightSquared * fxy * fxy;
}

// Fills rows [y_begin, y_end) of a response map as wide as the integral image, where the filter
// fits; other cells are left untouched (find_maxima's margins never read them). The inner loop reads 32 integral entries at fixed offsets from the
// centre column and is written so that GCC vectorises it (independent iterations, no branches).
// Most of the detector's time is here: on x86-64 with GCC an AVX2 clone (8 lanes instead of SSE2's
// 4) is chosen at run time where the CPU has it; the build itself stays baseline x86-64.
GRIDLIGHT_SURF_CLONES
void hessian_rows(const IntegralImage& ii, const FilterShape& f, int y_begin, int y_end, float* map) {
  const int width = ii.width;
  const int l = f.lobe, h = f.half, m = (f.lobe - 1) / 2;
  const int x_begin = h, x_end = width - h;  // centres whose filter fits
  for (int y = y_begin; y < y_end; ++y) {
    float* out = map + static_cast<std::ptrdiff_t>(y) * width;
    if (y < h || y >= ii.height - h || x_end <= x_begin) continue;
    // Dyy rows: whole column and middle lobe; columns x - l + 1 .. x + l.
    const std::uint32_t* yw0 = ii.row(y - h);
    const std::uint32_t* yw1 = ii.row(y + h + 1);
    const std::uint32_t* ym0 = ii.row(y - m);
    const std::uint32_t* ym1 = ii.row(y + m + 1);
    // Dxx rows y - l + 1 .. y + l.
    const std::uint32_t* xr0 = ii.row(y - l + 1);
    const std::uint32_t* xr1 = ii.row(y + l);
    // Dxy rows.
    const std::uint32_t* q0 = ii.row(y - l);
    const std::uint32_t* q1 = ii.row(y);
    const std::uint32_t* q2 = ii.row(y + 1);
    const std::uint32_t* q3 = ii.row(y + l + 1);
    const int a = -l + 1, b = l;                // Dyy columns
    const int c0 = -h, c1 = h + 1;              // Dxx whole band
    const int d0 = -m, d1 = m + 1;              // Dxx middle lobe
    const int e0 = -l, e1 = 0, e2 = 1, e3 = l + 1;  // Dxy columns
    const float inv_area = f.inv_area, inv_area_xy = f.inv_area_xy;
    for (int x = x_begin; x < x_end; ++x) {
      const std::uint32_t yy_whole = yw1[x + b] - yw1[x + a] - yw0[x + b] + yw0[x + a];
      const std::uint32_t yy_mid = ym1[x + b] - ym1[x + a] - ym0[x + b] + ym0[x + a];
      const std::uint32_t xx_whole = xr1[x + c1] - xr1[x + c0] - xr0[x + c1] + xr0[x + c0];
      const std::uint32_t xx_mid = xr1[x + d1] - xr1[x + d0] - xr0[x + d1] + xr0[x + d0];
      const std::uint32_t tl = q1[x + e1] - q1[x + e0] - q0[x + e1] + q0[x + e0];
      const std::uint32_t tr = q1[x + e3] - q1[x + e2] - q0[x + e3] + q0[x + e2];
      const std::uint32_t bl = q3[x + e1] - q3[x + e0] - q2[x + e1] + q2[x + e0];
      const std::uint32_t br = q3[x + e3] - q3[x + e2] - q2[x + e3] + q2[x + e2];
      const float fyy = static_cast<float>(static_cast<std::int32_t>(yy_whole - 3u * yy_mid)) * inv_area;
      const float fxx = static_cast<float>(static_cast<std::int32_t>(xx_whole - 3u * xx_mid)) * inv_area;
      const float fxy = static_cast<float>(static_cast<std::int32_t>(tl + br - tr - bl)) * inv_area_xy;
      out[x] = fxx * fyy - kDxyWeightSquared * fxy * fxy;
    }
  }
}

// Fits a quadratic to the 3x3x3 cube (scale, y, x; centre at [1][1][1]) and returns the offset of
// its extremum in (x, y, layer) units. False when the fit is degenerate.
bool refine(const float cube[3][3][3], double offset[3]) {
  const double v = cube[1][1][1];
  const double gx = 0.5 * (cube[1][1][2] - cube[1][1][0]);
  const double gy = 0.5 * (cube[1][2][1] - cube[1][0][1]);
  const double gs = 0.5 * (cube[2][1][1] - cube[0][1][1]);
  const double hxx = cube[1][1][2] + cube[1][1][0] - 2 * v;
  const double hyy = cube[1][2][1] + cube[1][0][1] - 2 * v;
  const double hss = cube[2][1][1] + cube[0][1][1] - 2 * v;
  const double hxy = 0.25 * (cube[1][2][2] - cube[1][2][0] - cube[1][0][2] + cube[1][0][0]);
  const double hxs = 0.25 * (cube[2][1][2] - cube[2][1][0] - cube[0][1][2] + cube[0][1][0]);
  const double hys = 0.25 * (cube[2][2][1] - cube[2][0][1] - cube[0][2][1] + cube[0][0][1]);
  // Solve H * offset = -g by Cramer's rule (H symmetric).
  const double det = hxx * (hyy * hss - hys * hys) - hxy * (hxy * hss - hys * hxs) + hxs * (hxy * hys - hyy * hxs);
  if (!(std::abs(det) > 1e-12)) return false;
  const double i00 = hyy * hss - hys * hys, i01 = hxs * hys - hxy * hss, i02 = hxy * hys - hxs * hyy;
  const double i11 = hxx * hss - hxs * hxs, i12 = hxy * hxs - hxx * hys, i22 = hxx * hyy - hxy * hxy;
  offset[0] = -(i00 * gx + i01 * gy + i02 * gs) / det;
  offset[1] = -(i01 * gx + i11 * gy + i12 * gs) / det;
  offset[2] = -(i02 * gx + i12 * gy + i22 * gs) / det;
  return true;
}

// Extrema whose fitted offset moves further than this are poorly localised and dropped. 0.5 would
// keep only fits inside the sampled cell but loses a sixth of the good keypoints. From octave 1 on a
// sample spans 2^o pixels, so the same fraction is a larger error in pixels, where the protocol
// (and a tracker) measures it: the limit is tighter there. Both were set on the Oxford pairs
// (docs/features.md).
constexpr double kMaxOffsetOctave0 = 0.9;     // x, y in samples, and the scale in layers
constexpr double kMaxOffsetHigherOctaves = 0.6;  // x, y in samples

struct OctaveContext {
  const IntegralImage* ii;
  int octave;
  int n_layers;  // inner layers
  float threshold;
  const float* maps;  // inner layer k (1-based) at maps + (k - 1) * plane
  std::ptrdiff_t plane;
};

// The 3x3 neighbourhood of (x, y) in inner `layer`, from its map.
void neighbourhood(const OctaveContext& ctx, int layer, int x, int y, float out[3][3]) {
  const int width = ctx.ii->width;
  const float* map = ctx.maps + (layer - 1) * ctx.plane;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) out[dy + 1][dx + 1] = map[(y + dy) * static_cast<std::ptrdiff_t>(width) + x + dx];
}

// Fills `out` with the 3x3 neighbourhood of (x, y) in `layer` and returns true when v exceeds all
// nine; stops at the first that it does not exceed (`out` is then incomplete). The two outer layers
// have no maps: they are only ever needed around candidates, so their values are computed here.
bool beats_layer(const OctaveContext& ctx, int layer, int x, int y, float v, float out[3][3]) {
  if (layer >= 1 && layer <= ctx.n_layers) {
    neighbourhood(ctx, layer, x, y, out);
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i)
        if (!(v > out[j][i])) return false;
    return true;
  }
  const FilterShape f = shape_of(ctx.octave, layer);
  constexpr int kOrder[9][2] = {{0, 0}, {-1, -1}, {0, -1}, {1, -1}, {-1, 0}, {1, 0}, {-1, 1}, {0, 1}, {1, 1}};
  for (const auto& d : kOrder) {
    float& value = out[d[1] + 1][d[0] + 1];
    value = hessian_at(*ctx.ii, f, x + d[0], y + d[1]);
    if (!(v > value)) return false;
  }
  return true;
}

// True when one of the 8 values at p exceeds the threshold.
inline bool any_above(const float* p, float threshold) {
#if defined(__SSE2__)
  const __m128 t = _mm_set1_ps(threshold);
  return _mm_movemask_ps(_mm_or_ps(_mm_cmpgt_ps(_mm_loadu_ps(p), t), _mm_cmpgt_ps(_mm_loadu_ps(p + 4), t))) != 0;
#else
  bool any = false;
  for (int k = 0; k < 8; ++k) any |= p[k] > threshold;
  return any;
#endif
}

// True when row[x] exceeds the threshold and its 8 neighbours in the layer.
inline bool is_layer_maximum(const float* above, const float* row, const float* below, int x, float threshold) {
  const float v = row[x];
  return v > threshold && v > row[x - 1] && v > row[x + 1] && v > above[x - 1] && v > above[x] &&
         v > above[x + 1] && v > below[x - 1] && v > below[x] && v > below[x + 1];
}

// is_layer_maximum for x .. x + 7 as the bits of the result; the same comparisons, four per
// instruction with SSE2. Reads columns x - 1 .. x + 8.
inline unsigned layer_maxima8(const float* above, const float* row, const float* below, int x, float threshold) {
#if defined(__SSE2__)
  const __m128 t = _mm_set1_ps(threshold);
  unsigned mask = 0;
  for (int half = 0; half < 2; ++half) {
    const int c = x + 4 * half;
    const __m128 v = _mm_loadu_ps(row + c);
    __m128 m = _mm_and_ps(_mm_cmpgt_ps(v, t), _mm_cmpgt_ps(v, _mm_loadu_ps(row + c - 1)));
    m = _mm_and_ps(m, _mm_cmpgt_ps(v, _mm_loadu_ps(row + c + 1)));
    m = _mm_and_ps(m, _mm_and_ps(_mm_cmpgt_ps(v, _mm_loadu_ps(above + c - 1)), _mm_cmpgt_ps(v, _mm_loadu_ps(above + c))));
    m = _mm_and_ps(m, _mm_cmpgt_ps(v, _mm_loadu_ps(above + c + 1)));
    m = _mm_and_ps(m, _mm_and_ps(_mm_cmpgt_ps(v, _mm_loadu_ps(below + c - 1)), _mm_cmpgt_ps(v, _mm_loadu_ps(below + c))));
    m = _mm_and_ps(m, _mm_cmpgt_ps(v, _mm_loadu_ps(below + c + 1)));
    mask |= static_cast<unsigned>(_mm_movemask_ps(m)) << (4 * half);
  }
  return mask;
#else
  unsigned mask = 0;
  for (int i = 0; i < 8; ++i)
    if (is_layer_maximum(above, row, below, x + i, threshold)) mask |= 1u << i;
  return mask;
#endif
}

inline int count_trailing_zeros(unsigned mask) {  // mask != 0
#if defined(__GNUC__)
  return __builtin_ctz(mask);
#else
  int n = 0;
  for (; !(mask & 1u); mask >>= 1) ++n;
  return n;
#endif
}

// Maxima of inner `layer` in rows [y_begin, y_end), appended in row-major order.
GRIDLIGHT_SURF_CLONES_FLATTEN
void find_maxima(const OctaveContext& ctx, int layer, int y_begin, int y_end, std::vector<cv::KeyPoint>& out) {
  const IntegralImage& ii = *ctx.ii;
  const int width = ii.width;
  // The largest filter of the 3x3x3 neighbourhood (layer + 1) must fit around every neighbour.
  const int margin = shape_of(ctx.octave, layer + 1).half + 1;
  const int x_begin = margin, x_end = width - margin;
  y_begin = std::max(y_begin, margin);
  y_end = std::min(y_end, ii.height - margin);
  const float* map = ctx.maps + (layer - 1) * ctx.plane;
  const float threshold = ctx.threshold;
  const int scale = 1 << ctx.octave;
  for (int y = y_begin; y < y_end; ++y) {
    const float* above = map + static_cast<std::ptrdiff_t>(y - 1) * width;
    const float* row = above + width;
    const float* below = row + width;
    // Candidate (x, y): above the threshold and above its 8 neighbours in the layer.
    auto scan_candidate = [&](int x) {
      const float v = row[x];
      float cube[3][3][3];
      // An inner neighbour layer is read from its map; the outer layers cost a filter evaluation
      // per value, so the inner one is compared first and an outer one only up to its first
      // value that is not below v (the centre first: the most likely to be).
      const bool lower_is_outer = layer - 1 < 1;
      if (!beats_layer(ctx, lower_is_outer ? layer + 1 : layer - 1, x, y, v, cube[lower_is_outer ? 2 : 0]) ||
          !beats_layer(ctx, lower_is_outer ? layer - 1 : layer + 1, x, y, v, cube[lower_is_outer ? 0 : 2]))
        return;
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i) cube[1][j][i] = map[(y + j - 1) * static_cast<std::ptrdiff_t>(width) + x + i - 1];
      double offset[3];
      if (!refine(cube, offset)) return;
      const double max_shift = ctx.octave == 0 ? kMaxOffsetOctave0 : kMaxOffsetHigherOctaves;
      if (std::abs(offset[0]) > max_shift || std::abs(offset[1]) > max_shift ||
          std::abs(offset[2]) > kMaxOffsetOctave0)
        return;
      float trace = 0.f;
      hessian_at(ii, shape_of(ctx.octave, layer), x, y, &trace);
      // Subsampled pixel x covers original pixels [x * scale, (x + 1) * scale); its centre is at
      // x * scale + (scale - 1) / 2 with pixel centres on integers.
      const float centre = 0.5f * static_cast<float>(scale - 1);
      cv::KeyPoint kp;
      kp.pt.x = static_cast<float>((x + offset[0]) * scale) + centre;
      kp.pt.y = static_cast<float>((y + offset[1]) * scale) + centre;
      kp.size = static_cast<float>((9.0 + 6.0 * (layer + offset[2])) * scale);
      kp.angle = -1.f;
      kp.response = v;
      kp.octave = ctx.octave;
      kp.class_id = trace > 0.f ? 1 : (trace < 0.f ? -1 : 0);
      out.push_back(kp);
    };
    for (int x = x_begin; x < x_end; x += 8) {
      unsigned mask = 0;  // bit i: row[x + i] is a candidate
      if (x + 8 <= x_end) {
        // Almost every response is below the threshold: skip blocks of 8 that hold none above it.
        if (!any_above(row + x, threshold)) continue;
        mask = layer_maxima8(above, row, below, x, threshold);
      } else {
        for (int i = 0; x + i < x_end; ++i)
          if (is_layer_maximum(above, row, below, x + i, threshold)) mask |= 1u << i;
      }
      for (; mask != 0; mask &= mask - 1) scan_candidate(x + count_trailing_zeros(mask));
    }
  }
}

constexpr int kRowsPerChunk = 32;

}  // namespace

void detect_fast_hessian(const IntegralImage& ii, const DetectorParams& params, DetectorWorkspace& workspace,
                         std::vector<cv::KeyPoint>& keypoints) {
  const int n_layers = params.n_octave_layers;
  for (int octave = 0; octave < params.n_octaves; ++octave) {
    const IntegralImage* octave_ii = &ii;
    if (octave > 0) {
      subsample_integral(ii, 1 << octave, workspace.octave_integral);
      octave_ii = &workspace.octave_integral;
    }
    // Nothing fits once the largest filter (plus the neighbourhood) exceeds the image.
    const int needed = shape_of(octave, n_layers + 1).side + 2;
    if (octave_ii->width < needed || octave_ii->height < needed) break;

    const int width = octave_ii->width, height = octave_ii->height;
    const std::ptrdiff_t plane = static_cast<std::ptrdiff_t>(width) * height;
    workspace.maps.resize(static_cast<std::size_t>(plane) * n_layers);
    const int n_chunks = (height + kRowsPerChunk - 1) / kRowsPerChunk;
    parallel_chunks(n_chunks * n_layers, params.threads, [&](int job) {
      const int layer = 1 + job / n_chunks, chunk = job % n_chunks;
      const int y0 = chunk * kRowsPerChunk, y1 = std::min(height, y0 + kRowsPerChunk);
      hessian_rows(*octave_ii, shape_of(octave, layer), y0, y1, workspace.maps.data() + (layer - 1) * plane);
    });

    const OctaveContext ctx{octave_ii, octave, n_layers, params.threshold, workspace.maps.data(), plane};
    std::vector<std::vector<cv::KeyPoint>> found(static_cast<std::size_t>(n_chunks) * n_layers);
    parallel_chunks(n_chunks * n_layers, params.threads, [&](int job) {
      const int layer = 1 + job / n_chunks, chunk = job % n_chunks;
      find_maxima(ctx, layer, chunk * kRowsPerChunk, (chunk + 1) * kRowsPerChunk, found[job]);
    });
    for (const auto& part : found) keypoints.insert(keypoints.end(), part.begin(), part.end());
  }
}

}  // namespace gridlight::surf_detail

#pragma once
// Box sums and Haar wavelets at sub-pixel positions. The integral image is bilinear inside each
// cell, so blending the four integer-shifted results with bilinear weights gives the exact area
// sum of the image over the shifted box. Each integer result is computed exactly in wrapping
// 32-bit arithmetic and only then turned into float. On x86-64 the four shifts run in the four
// lanes of one SSE2 register (adjacent columns are adjacent in memory); elsewhere a scalar loop.

#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "integral_image.hpp"

namespace gridlight::surf_detail {

// Bilinear weights of the four shifts (x0, y0), (x0 + 1, y0), (x0, y0 + 1), (x0 + 1, y0 + 1).
struct Shift {
  int x0, y0;
  float w[4];
};

inline Shift shift_of(float x, float y, int x0, int y0) {
  const float ax = x - static_cast<float>(x0), ay = y - static_cast<float>(y0);
  return {x0, y0, {(1.f - ax) * (1.f - ay), ax * (1.f - ay), (1.f - ax) * ay, ax * ay}};
}

// Same sum read from a precomputed image of b x b box sums (entry (y, x) = the box whose top-left
// pixel is (x, y)), which replaces sixteen integral reads by four. Bit-identical to the above.
inline float box_sum_subpixel(const float* box_image, std::ptrdiff_t stride, const Shift& s);

#if defined(__SSE2__)
// Entries (y, x), (y, x + 1), (y + 1, x), (y + 1, x + 1) as four lanes.
inline __m128i quad(const std::uint32_t* row, std::ptrdiff_t stride, int x) {
  const __m128i top = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(row + x));
  const __m128i bottom = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(row + stride + x));
  return _mm_unpacklo_epi64(top, bottom);
}

inline float blend(__m128 values, const float w[4]) {
  const __m128 v = _mm_mul_ps(values, _mm_loadu_ps(w));
  const __m128 pair = _mm_add_ps(v, _mm_shuffle_ps(v, v, _MM_SHUFFLE(1, 0, 3, 2)));
  return _mm_cvtss_f32(_mm_add_ss(pair, _mm_shuffle_ps(pair, pair, _MM_SHUFFLE(2, 3, 0, 1))));
}
#endif

// Sum over the b x b box whose top-left pixel is at the shift's sub-pixel position. Caller keeps
// x0 >= 0, x0 + b + 1 <= width and the same for y.
inline float box_sum_subpixel(const IntegralImage& ii, const Shift& s, int b) {
  const std::uint32_t* r0 = ii.row(s.y0);
  const std::uint32_t* r1 = r0 + b * ii.stride;
#if defined(__SSE2__)
  const std::ptrdiff_t stride = ii.stride;
  const __m128i sum = _mm_add_epi32(_mm_sub_epi32(quad(r1, stride, s.x0 + b), quad(r1, stride, s.x0)),
                                    _mm_sub_epi32(quad(r0, stride, s.x0), quad(r0, stride, s.x0 + b)));
  return blend(_mm_cvtepi32_ps(sum), s.w);
#else
  float out = 0.f;
  for (int k = 0; k < 4; ++k) {
    const int x = s.x0 + (k & 1);
    const std::ptrdiff_t d = (k >> 1) * ii.stride;
    out += s.w[k] * static_cast<float>(static_cast<std::int32_t>(r1[d + x + b] - r1[d + x] - r0[d + x + b] + r0[d + x]));
  }
  return out;
#endif
}

// Haar pair of side w (even) with top-left at the shift's sub-pixel position: dx = right half minus
// left half, dy = bottom half minus top half. Caller keeps x0 >= 0, x0 + w + 1 <= width, same for y.
inline void haar_pair_subpixel(const IntegralImage& ii, const Shift& s, int w, float& dx, float& dy) {
  const int h = w / 2;
  const std::uint32_t* r0 = ii.row(s.y0);
  const std::uint32_t* r1 = r0 + h * ii.stride;
  const std::uint32_t* r2 = r0 + w * ii.stride;
#if defined(__SSE2__)
  const std::ptrdiff_t stride = ii.stride;
  const int x0 = s.x0;
  const __m128i i00 = quad(r0, stride, x0), i01 = quad(r0, stride, x0 + h), i02 = quad(r0, stride, x0 + w);
  const __m128i i10 = quad(r1, stride, x0), i12 = quad(r1, stride, x0 + w);
  const __m128i i20 = quad(r2, stride, x0), i21 = quad(r2, stride, x0 + h), i22 = quad(r2, stride, x0 + w);
  // dx = i22 - i02 - 2 i21 + 2 i01 + i20 - i00; dy = i22 - 2 i12 - i20 + 2 i10 + i02 - i00.
  const __m128i common = _mm_sub_epi32(i22, i00);
  const __m128i twice_x = _mm_slli_epi32(_mm_sub_epi32(i01, i21), 1);
  const __m128i twice_y = _mm_slli_epi32(_mm_sub_epi32(i10, i12), 1);
  const __m128i vdx = _mm_add_epi32(_mm_add_epi32(common, twice_x), _mm_sub_epi32(i20, i02));
  const __m128i vdy = _mm_add_epi32(_mm_add_epi32(common, twice_y), _mm_sub_epi32(i02, i20));
  dx = blend(_mm_cvtepi32_ps(vdx), s.w);
  dy = blend(_mm_cvtepi32_ps(vdy), s.w);
#else
  dx = 0.f;
  dy = 0.f;
  for (int k = 0; k < 4; ++k) {
    std::int32_t kx, ky;
    haar_pair(ii, s.x0 + (k & 1), s.y0 + (k >> 1), w, kx, ky);
    dx += s.w[k] * static_cast<float>(kx);
    dy += s.w[k] * static_cast<float>(ky);
  }
  (void)r1;
  (void)r2;
#endif
}

#if defined(__SSE2__)
// The four shifted box sums of side b at (x0, y0), as floats in the lane order of Shift::w.
inline __m128 box_quad(const IntegralImage& ii, int x0, int y0, int b) {
  const std::uint32_t* r0 = ii.row(y0);
  const std::uint32_t* r1 = r0 + b * ii.stride;
  const std::ptrdiff_t stride = ii.stride;
  return _mm_cvtepi32_ps(_mm_add_epi32(_mm_sub_epi32(quad(r1, stride, x0 + b), quad(r1, stride, x0)),
                                       _mm_sub_epi32(quad(r0, stride, x0), quad(r0, stride, x0 + b))));
}

inline __m128 box_quad(const float* box_image, std::ptrdiff_t stride, int x0, int y0) {
  const float* top = box_image + y0 * stride + x0;
  const __m128 low = _mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(top));
  return _mm_loadh_pi(low, reinterpret_cast<const __m64*>(top + stride));
}

// Integer and fractional parts of four non-negative positions, and the bilinear weights in the
// order of Shift::w; identical arithmetic to shift_of lane by lane.
struct Shift4 {
  alignas(16) int x0[4];
  alignas(16) int y0[4];
  __m128 w00, w10, w01, w11;
};

inline Shift4 shift4_of(__m128 px, __m128 py) {
  Shift4 s;
  const __m128i ix = _mm_cvttps_epi32(px), iy = _mm_cvttps_epi32(py);  // floor, as px, py >= 0
  _mm_store_si128(reinterpret_cast<__m128i*>(s.x0), ix);
  _mm_store_si128(reinterpret_cast<__m128i*>(s.y0), iy);
  const __m128 ax = _mm_sub_ps(px, _mm_cvtepi32_ps(ix)), ay = _mm_sub_ps(py, _mm_cvtepi32_ps(iy));
  const __m128 one = _mm_set1_ps(1.f);
  const __m128 bx = _mm_sub_ps(one, ax), by = _mm_sub_ps(one, ay);
  s.w00 = _mm_mul_ps(bx, by);
  s.w10 = _mm_mul_ps(ax, by);
  s.w01 = _mm_mul_ps(bx, ay);
  s.w11 = _mm_mul_ps(ax, ay);
  return s;
}

// Blends the quads of four positions (lane order of Shift::w each) with their weights, summing in
// the same order as blend() so that results match the one-at-a-time path bit for bit.
inline __m128 blend4(const Shift4& s, __m128 q0, __m128 q1, __m128 q2, __m128 q3) {
  _MM_TRANSPOSE4_PS(q0, q1, q2, q3);  // q0: shift (0, 0) of the four, q1: (1, 0), q2: (0, 1), q3: (1, 1)
  return _mm_add_ps(_mm_add_ps(_mm_mul_ps(q0, s.w00), _mm_mul_ps(q2, s.w01)),
                    _mm_add_ps(_mm_mul_ps(q1, s.w10), _mm_mul_ps(q3, s.w11)));
}

// The Haar pair quads (dx and dy at the four shifts) of side w at (x0, y0).
inline void haar_quads(const IntegralImage& ii, int x0, int y0, int w, __m128& qdx, __m128& qdy) {
  const int h = w / 2;
  const std::uint32_t* r0 = ii.row(y0);
  const std::uint32_t* r1 = r0 + h * ii.stride;
  const std::uint32_t* r2 = r0 + w * ii.stride;
  const std::ptrdiff_t stride = ii.stride;
  const __m128i i00 = quad(r0, stride, x0), i01 = quad(r0, stride, x0 + h), i02 = quad(r0, stride, x0 + w);
  const __m128i i10 = quad(r1, stride, x0), i12 = quad(r1, stride, x0 + w);
  const __m128i i20 = quad(r2, stride, x0), i21 = quad(r2, stride, x0 + h), i22 = quad(r2, stride, x0 + w);
  const __m128i common = _mm_sub_epi32(i22, i00);
  const __m128i twice_x = _mm_slli_epi32(_mm_sub_epi32(i01, i21), 1);
  const __m128i twice_y = _mm_slli_epi32(_mm_sub_epi32(i10, i12), 1);
  qdx = _mm_cvtepi32_ps(_mm_add_epi32(_mm_add_epi32(common, twice_x), _mm_sub_epi32(i20, i02)));
  qdy = _mm_cvtepi32_ps(_mm_add_epi32(_mm_add_epi32(common, twice_y), _mm_sub_epi32(i02, i20)));
}
#endif

inline float box_sum_subpixel(const float* box_image, std::ptrdiff_t stride, const Shift& s) {
  const float* top = box_image + s.y0 * stride + s.x0;
#if defined(__SSE2__)
  const __m128 low = _mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(top));
  return blend(_mm_loadh_pi(low, reinterpret_cast<const __m64*>(top + stride)), s.w);
#else
  const float v[4] = {top[0], top[1], top[stride], top[stride + 1]};
  float out = 0.f;
  for (int k = 0; k < 4; ++k) out += s.w[k] * v[k];
  return out;
#endif
}

}  // namespace gridlight::surf_detail

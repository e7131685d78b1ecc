#pragma once
// Integral image in unsigned 32-bit arithmetic. Entries wrap around for images with more than
// 2^32 / 255 pixels, but every box sum is a difference of four entries and is smaller than 2^32,
// so modular arithmetic keeps box sums exact for any image size (and keeps the loops integer-only,
// which the vectoriser likes).

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace gridlight::surf_detail {

struct IntegralImage {
  // Pixels covered: width x height. Entry (y, x), 0 <= y <= height, 0 <= x <= width, is the sum of
  // the pixels in rows < y and columns < x.
  int width = 0;
  int height = 0;
  std::ptrdiff_t stride = 0;  // entries per row, >= width + 1
  std::vector<std::uint32_t> data;

  const std::uint32_t* row(int y) const { return data.data() + y * stride; }
  std::uint32_t at(int y, int x) const { return data[y * stride + x]; }
};

// grey: CV_8UC1, non-empty.
void compute_integral(const cv::Mat& grey, IntegralImage& out);

// out = in sampled every `factor` entries in both directions: the integral image of the image
// downsampled by summing factor x factor blocks (sums, not means). Box sums on it are exact sums of
// the original pixels, which is how octave o runs the octave-0 filters at step 2^o.
void subsample_integral(const IntegralImage& in, int factor, IntegralImage& out);

// Sum of the pixels in columns [x0, x1) and rows [y0, y1).
inline std::int32_t box_sum(const IntegralImage& ii, int x0, int y0, int x1, int y1) {
  const std::uint32_t* r0 = ii.row(y0);
  const std::uint32_t* r1 = ii.row(y1);
  return static_cast<std::int32_t>(r1[x1] - r1[x0] - r0[x1] + r0[x0]);
}

// Haar wavelet pair of side w (even) whose top-left pixel is (x0, y0): dx = right half minus left
// half, dy = bottom half minus top half. The two share eight of the nine corners of a 3x3 grid.
// Caller guarantees 0 <= x0, x0 + w <= width, and the same for y.
inline void haar_pair(const IntegralImage& ii, int x0, int y0, int w, std::int32_t& dx, std::int32_t& dy) {
  const int h = w / 2;
  const std::uint32_t* r0 = ii.row(y0);
  const std::uint32_t* r1 = r0 + h * ii.stride;
  const std::uint32_t* r2 = r0 + w * ii.stride;
  const std::uint32_t i00 = r0[x0], i01 = r0[x0 + h], i02 = r0[x0 + w];
  const std::uint32_t i10 = r1[x0], i12 = r1[x0 + w];
  const std::uint32_t i20 = r2[x0], i21 = r2[x0 + h], i22 = r2[x0 + w];
  dx = static_cast<std::int32_t>(i22 - i02 - 2u * i21 + 2u * i01 + i20 - i00);
  dy = static_cast<std::int32_t>(i22 - 2u * i12 - i20 + 2u * i10 + i02 - i00);
}

}  // namespace gridlight::surf_detail

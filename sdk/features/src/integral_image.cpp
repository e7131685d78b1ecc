#include "integral_image.hpp"

#include <algorithm>

namespace gridlight::surf_detail {

void compute_integral(const cv::Mat& grey, IntegralImage& out) {
  CV_Assert(grey.type() == CV_8UC1 && !grey.empty());
  out.width = grey.cols;
  out.height = grey.rows;
  out.stride = grey.cols + 1;
  out.data.resize(static_cast<std::size_t>(out.stride) * (grey.rows + 1));
  std::fill(out.data.begin(), out.data.begin() + out.stride, 0u);
  for (int y = 0; y < grey.rows; ++y) {
    const std::uint8_t* src = grey.ptr<std::uint8_t>(y);
    const std::uint32_t* above = out.data.data() + y * out.stride;
    std::uint32_t* dst = out.data.data() + (y + 1) * out.stride;
    std::uint32_t running = 0;
    dst[0] = 0;
    for (int x = 0; x < grey.cols; ++x) {
      running += src[x];
      dst[x + 1] = above[x + 1] + running;
    }
  }
}

void subsample_integral(const IntegralImage& in, int factor, IntegralImage& out) {
  out.width = in.width / factor;
  out.height = in.height / factor;
  out.stride = out.width + 1;
  out.data.resize(static_cast<std::size_t>(out.stride) * (out.height + 1));
  for (int y = 0; y <= out.height; ++y) {
    const std::uint32_t* src = in.row(y * factor);
    std::uint32_t* dst = out.data.data() + y * out.stride;
    for (int x = 0; x <= out.width; ++x) dst[x] = src[x * factor];
  }
}

}  // namespace gridlight::surf_detail

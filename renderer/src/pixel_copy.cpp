#include "pixel_copy.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace gridlight::detail {

void copy_gl_rgba(const cv::Mat& gl_rgba, void* destination, PixelFormat format, std::size_t row_stride) {
  const int cols = gl_rgba.cols, rows = gl_rgba.rows;
  const int channels = bytes_per_pixel(format);
  // A header over the caller's buffer, read from the last GL row upwards: flip and convert in
  // one pass each row, without a temporary image.
  for (int y = 0; y < rows; ++y) {
    const cv::Mat src = gl_rgba.row(rows - 1 - y);
    cv::Mat dst(1, cols, CV_8UC(channels), static_cast<unsigned char*>(destination) + y * row_stride);
    switch (format) {
      case PixelFormat::kRgba8: src.copyTo(dst); break;
      case PixelFormat::kRgb8: cv::cvtColor(src, dst, cv::COLOR_RGBA2RGB); break;
      case PixelFormat::kBgr8: cv::cvtColor(src, dst, cv::COLOR_RGBA2BGR); break;
    }
  }
}

}  // namespace gridlight::detail

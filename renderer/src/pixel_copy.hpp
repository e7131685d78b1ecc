#pragma once
// From what glReadPixels gives (RGBA8, rows bottom-up, tight) to what the caller asked for (rows
// top-down, any of the PixelFormats, any stride).

#include <cstddef>

#include <opencv2/core.hpp>

#include "gridlight/renderer/renderer.hpp"

namespace gridlight::detail {

void copy_gl_rgba(const cv::Mat& gl_rgba_bottom_up, void* destination, PixelFormat format, std::size_t row_stride);

}  // namespace gridlight::detail

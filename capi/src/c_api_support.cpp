#include "c_api_support.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <mutex>

namespace gridlight::capi {
namespace {

thread_local std::string g_last_error;

struct LogSink {
  std::mutex mutex;
  gridlight_log_callback callback = nullptr;
  void* user_data = nullptr;
  int32_t min_level = GRIDLIGHT_LOG_INFO;
};

LogSink& sink() {
  static LogSink s;
  return s;
}

int bytes_per_pixel(int32_t format) {
  switch (format) {
    case GRIDLIGHT_PIXEL_GRAY8: return 1;
    case GRIDLIGHT_PIXEL_BGR8:
    case GRIDLIGHT_PIXEL_RGB8: return 3;
    case GRIDLIGHT_PIXEL_RGBA8: return 4;
    case GRIDLIGHT_PIXEL_YUYV: return 2;
    default: return 0;
  }
}

}  // namespace

int32_t fail(int32_t status, const std::string& message) {
  g_last_error = message;
  log(GRIDLIGHT_LOG_ERROR, message);
  return status;
}

void clear_error() { g_last_error.clear(); }

const std::string& last_error() { return g_last_error; }

void set_log_callback(gridlight_log_callback callback, void* user_data, int32_t min_level) {
  LogSink& s = sink();
  std::lock_guard<std::mutex> lock(s.mutex);
  s.callback = callback;
  s.user_data = user_data;
  s.min_level = min_level;
}

void log(int32_t level, const std::string& message) {
  LogSink& s = sink();
  gridlight_log_callback cb;
  void* user;
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    if (s.callback == nullptr || level < s.min_level) return;
    cb = s.callback;
    user = s.user_data;
  }
  cb(level, message.c_str(), user);
}

cv::Mat wrap_image(const gridlight_image_view* view, const char* what) {
  const std::string w(what);
  if (view == nullptr) throw InvalidArgument(w + " is NULL");
  if (view->data == nullptr) throw InvalidArgument(w + ".data is NULL");
  const int bpp = bytes_per_pixel(view->pixel_format);
  if (bpp == 0) throw InvalidArgument(w + ".pixel_format " + std::to_string(view->pixel_format) + " is not a GRIDLIGHT_PIXEL_* value");
  if (view->width <= 0 || view->height <= 0 || view->width > 16384 || view->height > 16384) {
    throw InvalidArgument(w + ": size " + std::to_string(view->width) + "x" + std::to_string(view->height) +
                          " is outside 1..16384");
  }
  if (view->pixel_format == GRIDLIGHT_PIXEL_YUYV && view->width % 2 != 0) throw InvalidArgument(w + ": YUYV needs an even width");
  if (static_cast<int64_t>(view->stride_bytes) < static_cast<int64_t>(view->width) * bpp) {
    throw InvalidArgument(w + ".stride_bytes " + std::to_string(view->stride_bytes) + " is shorter than a row (" +
                          std::to_string(view->width * bpp) + " bytes)");
  }
  if (!std::isfinite(view->timestamp)) throw InvalidArgument(w + ".timestamp is not finite");
  const int type = CV_8UC(bpp);
  return cv::Mat(view->height, view->width, type, const_cast<void*>(view->data), static_cast<size_t>(view->stride_bytes));
}

cv::Mat to_bgr(const gridlight_image_view* view, const char* what) {
  const cv::Mat m = wrap_image(view, what);
  cv::Mat out;
  switch (view->pixel_format) {
    case GRIDLIGHT_PIXEL_BGR8: return m;
    case GRIDLIGHT_PIXEL_GRAY8: cv::cvtColor(m, out, cv::COLOR_GRAY2BGR); break;
    case GRIDLIGHT_PIXEL_RGB8: cv::cvtColor(m, out, cv::COLOR_RGB2BGR); break;
    case GRIDLIGHT_PIXEL_RGBA8: cv::cvtColor(m, out, cv::COLOR_RGBA2BGR); break;
    case GRIDLIGHT_PIXEL_YUYV: cv::cvtColor(m, out, cv::COLOR_YUV2BGR_YUYV); break;
  }
  return out;
}

}  // namespace gridlight::capi

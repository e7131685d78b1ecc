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

CameraIntrinsics intrinsics_from_c(const gridlight_intrinsics* in, const char* what) {
  if (in == nullptr) throw InvalidArgument(std::string(what) + " is NULL");
  if (in->reserved != 0) throw InvalidArgument(std::string(what) + ".reserved must be 0");
  const int n = in->distortion_count;
  if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12) {
    throw InvalidArgument(std::string(what) + ".distortion_count must be 0, 4, 5, 8 or 12, got " + std::to_string(n));
  }
  CameraIntrinsics c;
  c.image_size = {in->width, in->height};
  c.fx = in->fx;
  c.fy = in->fy;
  c.cx = in->cx;
  c.cy = in->cy;
  c.distortion.assign(in->distortion, in->distortion + n);
  c.check(what);
  return c;
}

void intrinsics_to_c(const CameraIntrinsics& c, gridlight_intrinsics* out) {
  *out = gridlight_intrinsics{};
  out->width = c.image_size.width;
  out->height = c.image_size.height;
  out->fx = c.fx;
  out->fy = c.fy;
  out->cx = c.cx;
  out->cy = c.cy;
  out->distortion_count = static_cast<int32_t>(c.distortion.size());
  for (size_t i = 0; i < c.distortion.size() && i < 12; ++i) out->distortion[i] = c.distortion[i];
}

RigidTransform pose_from_c(const gridlight_pose* p, const char* what) {
  const std::string w(what);
  if (p == nullptr) throw InvalidArgument(w + " is NULL");
  RigidTransform T;
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(p->rotation[i])) throw InvalidArgument(w + ".rotation has a non-finite value");
    T.R.val[i] = p->rotation[i];
  }
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(p->translation[i])) throw InvalidArgument(w + ".translation has a non-finite value");
    T.t[i] = p->translation[i];
  }
  if (!is_rotation(T.R, 1e-5)) throw InvalidArgument(w + ".rotation is not a rotation matrix");
  return T;
}

void pose_to_c(const RigidTransform& T, gridlight_pose* out) {
  for (int i = 0; i < 9; ++i) out->rotation[i] = T.R.val[i];
  for (int i = 0; i < 3; ++i) out->translation[i] = T.t[i];
}

cv::Matx44d matrix_from_c(const double* m, const char* what) {
  if (m == nullptr) return cv::Matx44d::eye();
  cv::Matx44d M;
  for (int i = 0; i < 16; ++i) {
    if (!std::isfinite(m[i])) throw InvalidArgument(std::string(what) + " has a non-finite value");
    M.val[i] = m[i];
  }
  if (M(3, 0) != 0 || M(3, 1) != 0 || M(3, 2) != 0 || M(3, 3) != 1) {
    throw InvalidArgument(std::string(what) + " is not affine (last row must be 0 0 0 1)");
  }
  return M;
}

}  // namespace gridlight::capi

#include "camera_maps.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace gridlight::detail {

CameraIntrinsics scale_intrinsics(const CameraIntrinsics& in, cv::Size size) {
  if (in.image_size == size) return in;
  CameraIntrinsics out = in;
  const double sx = static_cast<double>(size.width) / in.image_size.width;
  const double sy = static_cast<double>(size.height) / in.image_size.height;
  out.image_size = size;
  out.fx = in.fx * sx;
  out.fy = in.fy * sy;
  out.cx = (in.cx + 0.5) * sx - 0.5;
  out.cy = (in.cy + 0.5) * sy - 0.5;
  return out;
}

UndistortionMap undistortion_map(const CameraIntrinsics& camera, const CameraIntrinsics& output) {
  UndistortionMap map;
  cv::initUndistortRectifyMap(camera.K(), camera.distortion_mat(), cv::noArray(), output.K(), output.image_size,
                              CV_16SC2, map.xy, map.frac);
  return map;
}

DistortedContentWarp distorted_content_warp(const CameraIntrinsics& output, int max_canvas_side) {
  const int W = output.image_size.width, H = output.image_size.height;
  // Ideal (undistorted) pixel positions of every output pixel, in the output's pinhole K.
  cv::Mat ideal(H, W, CV_32FC2);
  double min_x = 0, min_y = 0, max_x = W - 1, max_y = H - 1;
  for (int v = 0; v < H; ++v) {
    auto* row = ideal.ptr<cv::Vec2f>(v);
    for (int u = 0; u < W; ++u) {
      const cv::Point2d n = pixel_to_normalized(output, cv::Point2d(u, v));
      const double x = output.fx * n.x + output.cx, y = output.fy * n.y + output.cy;
      row[u] = cv::Vec2f(static_cast<float>(x), static_cast<float>(y));
      if (std::isfinite(x) && std::isfinite(y)) {
        min_x = std::min(min_x, x);
        max_x = std::max(max_x, x);
        min_y = std::min(min_y, y);
        max_y = std::max(max_y, y);
      }
    }
  }
  // One pixel of margin so bilinear sampling at the edge still reads rendered texels.
  const double limit = max_canvas_side;
  const double left = std::min(std::floor(-min_x) + 1.0, (limit - W) / 2.0);
  const double top = std::min(std::floor(-min_y) + 1.0, (limit - H) / 2.0);
  const double right = std::min(std::ceil(max_x - (W - 1)) + 1.0, (limit - W) / 2.0);
  const double bottom = std::min(std::ceil(max_y - (H - 1)) + 1.0, (limit - H) / 2.0);
  DistortedContentWarp warp;
  warp.canvas = output;
  warp.canvas.distortion.clear();
  const int offset_x = static_cast<int>(std::max(0.0, left)), offset_y = static_cast<int>(std::max(0.0, top));
  warp.canvas.image_size = cv::Size(W + offset_x + static_cast<int>(std::max(0.0, right)),
                                    H + offset_y + static_cast<int>(std::max(0.0, bottom)));
  warp.canvas.cx = output.cx + offset_x;
  warp.canvas.cy = output.cy + offset_y;
  warp.map = ideal + cv::Scalar(offset_x, offset_y);
  return warp;
}

bool same_camera(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  return a.image_size == b.image_size && a.fx == b.fx && a.fy == b.fy && a.cx == b.cx && a.cy == b.cy &&
         a.distortion == b.distortion;
}

}  // namespace gridlight::detail

#include "rotated_view.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <vector>

#include "gridlight/geometry/rigid_transform.hpp"

namespace gridlight::tracking_testing {

cv::Matx33d rotation_from_yaw_pitch_roll(double yaw, double pitch, double roll) {
  return rotation_from_rodrigues({0, 0, roll}) * rotation_from_rodrigues({pitch, 0, 0}) *
         rotation_from_rodrigues({0, yaw, 0});
}

WarpRotation EvaluationRotations::next() {
  constexpr double deg = CV_PI / 180.0;
  WarpRotation w;
  w.yaw_deg = rng_.uniform(-12.0, 12.0);
  w.pitch_deg = rng_.uniform(-12.0, 12.0);
  w.roll_deg = rng_.uniform(-180.0, 180.0);
  w.new_from_old = rotation_from_yaw_pitch_roll(w.yaw_deg * deg, w.pitch_deg * deg, w.roll_deg * deg);
  return w;
}

cv::Mat rotate_view(const cv::Mat& image, const CameraIntrinsics& camera, const cv::Matx33d& new_from_old,
                    double* in_view) {
  const int w = image.cols, h = image.rows;
  std::vector<cv::Point2f> pixels;
  pixels.reserve(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) pixels.emplace_back(static_cast<float>(x), static_cast<float>(y));
  std::vector<cv::Point2f> normalized;
  const cv::Mat K(camera.K());
  // Iterative undistortion; the default 5 iterations are too loose near the corners.
  cv::undistortPoints(pixels, normalized, K, camera.distortion_mat(), cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-10));
  std::vector<cv::Point3f> rays(normalized.size());
  const cv::Matx33d old_from_new = new_from_old.t();
  std::vector<uchar> front(normalized.size());
  for (std::size_t i = 0; i < normalized.size(); ++i) {
    const cv::Vec3d r = old_from_new * cv::Vec3d(normalized[i].x, normalized[i].y, 1.0);
    front[i] = r[2] > 0.1;
    rays[i] = front[i] ? cv::Point3f(r[0] / r[2], r[1] / r[2], 1.0f) : cv::Point3f(0, 0, 1);
  }
  std::vector<cv::Point2f> source;
  cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, camera.distortion_mat(), source);
  cv::Mat map(h, w, CV_32FC2);
  int inside = 0;
  for (int i = 0; i < w * h; ++i) {
    cv::Point2f s = front[i] ? source[i] : cv::Point2f(-1e4f, -1e4f);
    if (s.x >= 0 && s.y >= 0 && s.x <= w - 1 && s.y <= h - 1) ++inside;
    else s = cv::Point2f(-1e4f, -1e4f);
    map.at<cv::Vec2f>(i / w, i % w) = cv::Vec2f(s.x, s.y);
  }
  if (in_view) *in_view = static_cast<double>(inside) / (w * h);
  cv::Mat out;
  cv::remap(image, out, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

}  // namespace gridlight::tracking_testing

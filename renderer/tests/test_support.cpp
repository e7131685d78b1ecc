#include "test_support.hpp"

#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <limits>
#include <unistd.h>

namespace gridlight::test {

CameraIntrinsics pinhole(cv::Size size, double fx, double fy, double cx, double cy, std::vector<double> distortion) {
  CameraIntrinsics in;
  in.image_size = size;
  in.fx = fx;
  in.fy = fy;
  in.cx = cx;
  in.cy = cy;
  in.distortion = std::move(distortion);
  return in;
}

RigidTransform look_at(const cv::Vec3d& eye, const cv::Vec3d& target, const cv::Vec3d& down) {
  const cv::Vec3d z = cv::normalize(target - eye);
  const cv::Vec3d x = cv::normalize(down.cross(z));
  const cv::Vec3d y = z.cross(x);
  RigidTransform T;
  T.R = cv::Matx33d(x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]);
  T.t = -(T.R * eye);
  return T;
}

cv::Matx44d facing_camera(const RigidTransform& cam_from_world, const cv::Point3d& point_in_world) {
  const cv::Point3d in_camera = cam_from_world.apply(point_in_world);
  RigidTransform cam_from_marker;
  cam_from_marker.t = cv::Vec3d(in_camera.x, in_camera.y, in_camera.z);
  return (cam_from_world.inverse() * cam_from_marker).matrix();
}

cv::Matx44d scale_and_translate(double scale, const cv::Vec3d& t) {
  cv::Matx44d m = cv::Matx44d::eye();
  for (int i = 0; i < 3; ++i) {
    m(i, i) = scale;
    m(i, 3) = t[i];
  }
  return m;
}

std::vector<cv::Point2d> blob_centroids(const cv::Mat& image, int threshold, int min_area) {
  cv::Mat grey;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else grey = image;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(grey > threshold, labels, stats, centroids, 8, CV_32S);
  std::vector<double> sx(n, 0.0), sy(n, 0.0), sw(n, 0.0);
  for (int y = 0; y < grey.rows; ++y) {
    for (int x = 0; x < grey.cols; ++x) {
      const int label = labels.at<int>(y, x);
      if (label == 0) continue;
      const double w = grey.at<uchar>(y, x);
      sx[label] += w * x;
      sy[label] += w * y;
      sw[label] += w;
    }
  }
  std::vector<cv::Point2d> out;
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) >= min_area && sw[i] > 0) out.emplace_back(sx[i] / sw[i], sy[i] / sw[i]);
  }
  return out;
}

double nearest_distance(const cv::Point2d& p, const std::vector<cv::Point2d>& candidates) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& c : candidates) best = std::min(best, cv::norm(p - c));
  return best;
}

double mean_abs_diff(const cv::Mat& a, const cv::Mat& b) {
  CV_Assert(a.size() == b.size() && a.type() == b.type());
  cv::Mat d;
  cv::absdiff(a, b, d);
  const cv::Scalar m = cv::mean(d);
  double sum = 0;
  for (int c = 0; c < a.channels(); ++c) sum += m[c];
  return sum / a.channels();
}

double fraction_differing(const cv::Mat& a, const cv::Mat& b, int level) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  cv::Mat per_pixel = d.reshape(1, static_cast<int>(d.total()));
  cv::Mat max_channel;
  cv::reduce(per_pixel, max_channel, 1, cv::REDUCE_MAX);
  return static_cast<double>(cv::countNonZero(max_channel > level)) / static_cast<double>(d.total());
}

long resident_bytes() {
  long pages_total = 0, pages_resident = 0;
  FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return -1;
  const int n = std::fscanf(f, "%ld %ld", &pages_total, &pages_resident);
  std::fclose(f);
  return n == 2 ? pages_resident * sysconf(_SC_PAGESIZE) : -1;
}

std::string data_path(const std::string& relative) { return std::string(GRIDLIGHT_DATA_DIR) + "/" + relative; }

}  // namespace gridlight::test

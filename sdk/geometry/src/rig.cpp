#include "gridlight/geometry/rig.hpp"

#include <cmath>

#include "gridlight/core/error.hpp"

namespace gridlight {

void RigCalibration::check() const {
  camera.check("camera");
  projector.check("projector");
  if (!is_rotation(prj_from_cam.R, 1e-5)) {
    throw InvalidArgument("prj_from_cam: R is not a rotation (R^T R != I or det != 1)");
  }
  const double baseline = cv::norm(prj_from_cam.t);
  if (!std::isfinite(baseline) || baseline <= 0) {
    throw InvalidArgument("prj_from_cam: translation must be finite and non-zero (a rig needs a baseline)");
  }
}

cv::Matx33d RigCalibration::fundamental() const {
  const cv::Vec3d& t = prj_from_cam.t;
  const cv::Matx33d tx(0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0);
  const cv::Matx33d E = tx * prj_from_cam.R;
  return projector.K().inv().t() * E * camera.K().inv();
}

double epipolar_distance(const cv::Matx33d& F, const cv::Point2d& cam_px, const cv::Point2d& prj_px) {
  const cv::Vec3d line = F * cv::Vec3d(cam_px.x, cam_px.y, 1.0);
  const double n = std::hypot(line[0], line[1]);
  if (n <= 0) return std::numeric_limits<double>::infinity();
  return std::abs(line[0] * prj_px.x + line[1] * prj_px.y + line[2]) / n;
}

std::optional<RayApproach> closest_approach(const cv::Vec3d& origin_a, const cv::Vec3d& dir_a, const cv::Vec3d& origin_b,
                                            const cv::Vec3d& dir_b) {
  const cv::Vec3d w0 = origin_a - origin_b;
  const double b = dir_a.dot(dir_b), d = dir_a.dot(w0), e = dir_b.dot(w0);
  const double denom = 1.0 - b * b;
  if (denom < 1e-12) return std::nullopt;
  RayApproach r;
  r.s = (b * e - d) / denom;
  r.u = (e - b * d) / denom;
  const cv::Vec3d p1 = origin_a + r.s * dir_a, p2 = origin_b + r.u * dir_b;
  r.gap = cv::norm(p1 - p2);
  r.midpoint = 0.5 * (p1 + p2);
  return r;
}

cv::Point3d triangulate(const RigCalibration& rig, const cv::Point2d& cam_px, const cv::Point2d& prj_px,
                        double* ray_gap) {
  // Both rays in the camera frame: camera ray from the origin, projector ray from its centre.
  const cv::Point2d nc = pixel_to_normalized(rig.camera, cam_px);
  const cv::Point2d np = pixel_to_normalized(rig.projector, prj_px);
  const cv::Vec3d d1 = cv::normalize(cv::Vec3d(nc.x, nc.y, 1.0));
  const cv::Matx33d Rt = rig.prj_from_cam.R.t();
  const cv::Vec3d c2 = -(Rt * rig.prj_from_cam.t);
  const cv::Vec3d d2 = cv::normalize(Rt * cv::Vec3d(np.x, np.y, 1.0));
  const std::optional<RayApproach> r = closest_approach(cv::Vec3d(0, 0, 0), d1, c2, d2);
  if (!r) {
    if (ray_gap) *ray_gap = std::numeric_limits<double>::infinity();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan};
  }
  if (ray_gap) *ray_gap = r->gap;
  return {r->midpoint[0], r->midpoint[1], r->midpoint[2]};
}

}  // namespace gridlight

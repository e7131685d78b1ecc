#include "gridlight/calibration/surface_fit.hpp"

#include <cmath>

#include "gridlight/core/error.hpp"
#include "robust_stats.hpp"

namespace gridlight {
namespace {

PlaneFit plane_least_squares(const std::vector<cv::Point3d>& pts) {
  cv::Point3d c(0, 0, 0);
  for (const auto& p : pts) c += p;
  c *= 1.0 / static_cast<double>(pts.size());
  cv::Matx33d M = cv::Matx33d::zeros();
  for (const auto& p : pts) {
    const cv::Vec3d d = p - c;
    M += d * d.t();
  }
  cv::Mat evals, evecs;
  cv::eigen(cv::Mat(M), evals, evecs);  // descending: the last is the normal
  PlaneFit f;
  f.normal = cv::Vec3d(evecs.at<double>(2, 0), evecs.at<double>(2, 1), evecs.at<double>(2, 2));
  f.offset = f.normal.dot(cv::Vec3d(c));
  return f;
}

// Circle through 2D points: algebraic (Kasa) start, then (when `refine`) Gauss-Newton on the
// geometric distance. Both solve 3x3 normal equations: this runs thousands of times per fit.
bool fit_circle(const std::vector<cv::Point2d>& q, bool refine, cv::Point2d& centre, double& radius, double& rms) {
  cv::Matx33d AtA = cv::Matx33d::zeros();
  cv::Vec3d Atb(0, 0, 0);
  for (const auto& p : q) {
    const cv::Vec3d a(2 * p.x, 2 * p.y, 1);
    AtA += a * a.t();
    Atb += a * p.dot(p);
  }
  cv::Vec3d s;
  if (!cv::solve(AtA, Atb, s, cv::DECOMP_CHOLESKY)) return false;
  centre = {s[0], s[1]};
  radius = std::sqrt(std::max(1e-12, s[2] + centre.dot(centre)));
  for (int it = 0; refine && it < 10; ++it) {
    cv::Matx33d JtJ = cv::Matx33d::zeros();
    cv::Vec3d Jtr(0, 0, 0);
    for (const auto& p : q) {
      const cv::Point2d d = p - centre;
      const double n = std::max(1e-12, std::hypot(d.x, d.y));
      const cv::Vec3d j(-d.x / n, -d.y / n, -1);
      JtJ += j * j.t();
      Jtr += j * (n - radius);
    }
    cv::Vec3d step;
    if (!cv::solve(JtJ, -Jtr, step, cv::DECOMP_CHOLESKY)) break;
    centre += cv::Point2d(step[0], step[1]);
    radius += step[2];
    if (cv::norm(step) < 1e-9) break;
  }
  double s2 = 0;
  for (const auto& p : q) s2 += std::pow(cv::norm(p - centre) - radius, 2);
  rms = std::sqrt(s2 / static_cast<double>(q.size()));
  return std::isfinite(rms);
}

cv::Vec3d direction(double theta, double phi) {
  return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}

// Cylinder with axis along `dir`: points projected onto the plane across it lie on a circle.
bool cylinder_for_axis(const std::vector<cv::Point3d>& pts, const cv::Vec3d& dir, bool refine, CylinderFit& f) {
  cv::Vec3d u = std::abs(dir[0]) < 0.9 ? cv::Vec3d(1, 0, 0) : cv::Vec3d(0, 1, 0);
  u = cv::normalize(u - dir * dir.dot(u));
  const cv::Vec3d v = dir.cross(u);
  std::vector<cv::Point2d> q;
  q.reserve(pts.size());
  for (const auto& p : pts) q.emplace_back(u.dot(cv::Vec3d(p)), v.dot(cv::Vec3d(p)));
  cv::Point2d c;
  if (!fit_circle(q, refine, c, f.radius, f.rms)) return false;
  f.axis = dir;
  f.axis_point = u * c.x + v * c.y;
  return true;
}

CylinderFit cylinder_least_squares(const std::vector<cv::Point3d>& pts) {
  // Coarse search over axis directions on the hemisphere (algebraic circles), then a shrinking
  // local search with geometric circles: the circle is solved per direction, so only two angles
  // are searched.
  CylinderFit best;
  best.rms = 1e300;
  double bt = 0, bp = 0;
  for (int i = 0; i <= 30; ++i) {
    for (int j = 0; j < 60; ++j) {
      const double t = CV_PI / 2 * i / 30.0, p = 2 * CV_PI * j / 60.0;
      CylinderFit f;
      if (cylinder_for_axis(pts, direction(t, p), false, f) && f.rms < best.rms) best = f, bt = t, bp = p;
      if (i == 0) break;
    }
  }
  cylinder_for_axis(pts, direction(bt, bp), true, best);
  for (double step = CV_PI / 60; step > 1e-6; step *= 0.5) {
    bool moved = true;
    while (moved) {
      moved = false;
      for (const auto& d : {cv::Vec2d(1, 0), cv::Vec2d(-1, 0), cv::Vec2d(0, 1), cv::Vec2d(0, -1)}) {
        CylinderFit f;
        const double t = bt + step * d[0], p = bp + step * d[1];
        if (cylinder_for_axis(pts, direction(t, p), true, f) && f.rms < best.rms - 1e-12) {
          best = f, bt = t, bp = p, moved = true;
        }
      }
    }
  }
  return best;
}

template <class Fit, class FitFn, class DistFn>
Fit trimmed(const std::vector<cv::Point3d>& points, const SurfaceFitOptions& options, FitFn fit, DistFn dist) {
  std::vector<cv::Point3d> inliers = points;
  Fit f = fit(inliers);
  for (int round = 0; round < options.trim_rounds; ++round) {
    std::vector<double> d;
    for (const auto& p : points) d.push_back(std::abs(dist(f, p)));
    const double m = procam::median(d);
    std::vector<double> dev;
    for (double x : d) dev.push_back(std::abs(x - m));
    const double limit = m + options.trim_factor * 1.4826 * procam::median(dev);
    std::vector<cv::Point3d> kept;
    for (size_t i = 0; i < points.size(); ++i)
      if (d[i] <= limit) kept.push_back(points[i]);
    if (kept.size() == inliers.size() || kept.size() < 6) break;
    inliers = std::move(kept);
    f = fit(inliers);
  }
  double s2 = 0;
  for (const auto& p : inliers) s2 += dist(f, p) * dist(f, p);
  f.rms = std::sqrt(s2 / static_cast<double>(inliers.size()));
  f.inliers = static_cast<int>(inliers.size());
  return f;
}

}  // namespace

PlaneFit fit_plane(const std::vector<cv::Point3d>& points, const SurfaceFitOptions& options) {
  if (points.size() < 3) throw InvalidArgument("fit_plane: need at least 3 points");
  return trimmed<PlaneFit>(points, options, plane_least_squares,
                           [](const PlaneFit& f, const cv::Point3d& p) { return f.normal.dot(cv::Vec3d(p)) - f.offset; });
}

CylinderFit fit_cylinder(const std::vector<cv::Point3d>& points, const SurfaceFitOptions& options) {
  if (points.size() < 6) throw InvalidArgument("fit_cylinder: need at least 6 points");
  return trimmed<CylinderFit>(points, options, cylinder_least_squares, [](const CylinderFit& f, const cv::Point3d& p) {
    const cv::Vec3d d = cv::Vec3d(p) - f.axis_point;
    return cv::norm(d - f.axis * f.axis.dot(d)) - f.radius;
  });
}

}  // namespace gridlight

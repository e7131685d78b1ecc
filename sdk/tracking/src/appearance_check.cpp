#include "gridlight/tracking/appearance_check.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "gridlight/core/error.hpp"
#include "plane_fit.hpp"

namespace gridlight {

namespace {

constexpr int kSide = 2 * kAppearancePatchRadius + 1;
constexpr int kSamples = kSide * kSide;
// A patch with scanned surface this much nearer (fraction of its depth) around it is hidden.
constexpr float kOccluderGap = 0.03f;

// Zero-mean samples scaled to unit norm; false when they are flat (std below `min_std`).
bool normalise(float* v, double min_std) {
  double mean = 0;
  for (int k = 0; k < kSamples; ++k) mean += v[k];
  mean /= kSamples;
  double ss = 0;
  for (int k = 0; k < kSamples; ++k) {
    v[k] = static_cast<float>(v[k] - mean);
    ss += static_cast<double>(v[k]) * v[k];
  }
  if (!(std::sqrt(ss / kSamples) >= min_std)) return false;
  const float s = static_cast<float>(1.0 / std::sqrt(ss));
  for (int k = 0; k < kSamples; ++k) v[k] *= s;
  return true;
}

float bilinear(const cv::Mat& img, float x, float y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float fx = x - x0, fy = y - y0;
  const float* r0 = img.ptr<float>(y0);
  const float* r1 = img.ptr<float>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

// Where the ray through a reference pixel meets the plane (point, normal); false when it runs
// along it.
bool on_plane(const CameraIntrinsics& camera, const cv::Point2d& px, const cv::Vec3d& point, const cv::Vec3d& normal,
              cv::Vec3d* out) {
  const cv::Vec3d ray = unproject(camera, px);
  const double along = normal.dot(ray);
  if (std::abs(along) < 1e-6) return false;
  const double s = normal.dot(point) / along;
  if (!(s > 0)) return false;
  *out = s * ray;
  return true;
}

}  // namespace

void AppearancePatchOptions::check() const {
  if (stride < 1 || stride > 64) throw InvalidArgument("appearance: stride must be in [1, 64]");
  if (!(min_contrast > 0)) throw InvalidArgument("appearance: min_contrast must be > 0");
  if (!(max_relative_depth_step > 0 && max_relative_depth_step < 1)) {
    throw InvalidArgument("appearance: max_relative_depth_step must be in (0, 1)");
  }
  if (!(max_plane_rms > 0 && max_plane_rms < 0.1)) throw InvalidArgument("appearance: max_plane_rms must be in (0, 0.1)");
  if (max_patches < 0) throw InvalidArgument("appearance: max_patches must be >= 0");
}

std::vector<AppearancePatch> appearance_patches(const cv::Mat& reference, const cv::Mat& depth,
                                                const CameraIntrinsics& camera, const AppearancePatchOptions& options) {
  options.check();
  if (reference.type() != CV_8UC1 || reference.size() != camera.image_size) {
    throw InvalidArgument("appearance: the reference must be a camera-sized CV_8UC1 image");
  }
  if (depth.type() != CV_32FC1 || depth.size() != camera.image_size) {
    throw InvalidArgument("appearance: the depth must be a camera-sized CV_32F map");
  }
  const cv::Mat half = AppearanceModel::half_resolution(reference);
  std::vector<AppearancePatch> candidates;
  const int r = kAppearancePatchRadius;
  float v[kSamples];
  std::vector<cv::Point3f> xyz(kSamples);
  for (int hy = r; hy + r < half.rows; hy += options.stride) {
    for (int hx = r; hx + r < half.cols; hx += options.stride) {
      // Samples at full-resolution pixels 2 x (half-resolution pixel): where cv::pyrDown centres them.
      double lo = 1e300, hi = -1e300;
      bool on_surface = true;
      int k = 0;
      for (int j = -r; j <= r && on_surface; ++j) {
        for (int i = -r; i <= r; ++i, ++k) {
          const int x = 2 * (hx + i), y = 2 * (hy + j);
          const float z = x < depth.cols && y < depth.rows ? depth.at<float>(y, x) : 0.f;
          if (!(z > 0) || !std::isfinite(z)) {
            on_surface = false;
            break;
          }
          lo = std::min(lo, static_cast<double>(z));
          hi = std::max(hi, static_cast<double>(z));
          xyz[k] = unproject(camera, cv::Point2d(x, y), z);
          v[k] = half.at<float>(hy + j, hx + i);
        }
      }
      if (!on_surface || hi - lo > options.max_relative_depth_step * lo) continue;
      if (!normalise(v, options.min_contrast)) continue;  // too flat to tell anything
      const detail::PlaneFit plane = detail::fit_plane(xyz);
      if (std::sqrt(std::max(0.0, plane.variance[2])) > options.max_plane_rms * plane.centroid[2]) continue;
      const cv::Vec3d m = plane.centroid;
      cv::Vec3d n = cv::normalize(plane.axis(2));
      if (n.dot(m) > 0) n = -n;  // towards the reference camera, at the origin
      cv::Vec3d centre;
      if (!on_plane(camera, cv::Point2d(2 * hx, 2 * hy), m, n, &centre)) continue;
      AppearancePatch patch;
      patch.reference_px = cv::Point2f(static_cast<float>(2 * hx), static_cast<float>(2 * hy));
      patch.point = cv::Point3f(static_cast<float>(centre[0]), static_cast<float>(centre[1]),
                                static_cast<float>(centre[2]));
      patch.normal = cv::Vec3f(static_cast<float>(n[0]), static_cast<float>(n[1]), static_cast<float>(n[2]));
      candidates.push_back(patch);
    }
  }
  // Evenly thinned in raster order, not the most contrasted kept: what tells a pose from its alias
  // on a repetitive pattern is often faint (a sheet's edge on a white board), while the pattern's
  // own strong corners repeat.
  if (static_cast<int>(candidates.size()) <= options.max_patches) return candidates;
  std::vector<AppearancePatch> kept;
  const double step = static_cast<double>(candidates.size()) / options.max_patches;
  for (int i = 0; i < options.max_patches; ++i) kept.push_back(candidates[static_cast<std::size_t>(i * step)]);
  return kept;
}

cv::Mat AppearanceModel::half_resolution(const cv::Mat& grey) {
  cv::Mat half, out;
  cv::pyrDown(grey, half);
  half.convertTo(out, CV_32F);
  // A right pose is a pixel or two off on a moving camera; fine texture (the synthetic head's)
  // decorrelates at that shift unless both sides are smoothed a little more.
  cv::GaussianBlur(out, out, cv::Size(5, 5), 1.0);
  return out;
}

AppearanceModel::AppearanceModel(const std::vector<AppearancePatch>& patches, const cv::Mat& reference,
                                 const CameraIntrinsics& camera)
    : camera_(camera) {
  if (patches.empty() || reference.empty()) return;
  if (reference.type() != CV_8UC1 || reference.size() != camera.image_size) {
    throw InvalidArgument("appearance: the reference must be a camera-sized CV_8UC1 image");
  }
  const cv::Mat half = half_resolution(reference);
  const int r = kAppearancePatchRadius;
  float v[kSamples];
  for (const AppearancePatch& p : patches) {
    const int hx = cvRound(p.reference_px.x / 2), hy = cvRound(p.reference_px.y / 2);
    if (hx - r < 0 || hy - r < 0 || hx + r >= half.cols || hy + r >= half.rows) continue;
    const cv::Vec3d point(p.point.x, p.point.y, p.point.z), normal(p.normal[0], p.normal[1], p.normal[2]);
    cv::Vec3d x_end, y_end;
    if (!on_plane(camera, cv::Point2d(2 * (hx + r), 2 * hy), point, normal, &x_end) ||
        !on_plane(camera, cv::Point2d(2 * hx, 2 * (hy + r)), point, normal, &y_end)) {
      continue;
    }
    int k = 0;
    for (int j = -r; j <= r; ++j) {
      for (int i = -r; i <= r; ++i, ++k) v[k] = half.at<float>(hy + j, hx + i);
    }
    // A patch loaded from a file whose reference has no texture there any more is left out.
    if (!normalise(v, 1e-3)) continue;
    centres_.push_back(p.point);
    normals_.push_back(p.normal);
    x_ends_.emplace_back(static_cast<float>(x_end[0]), static_cast<float>(x_end[1]), static_cast<float>(x_end[2]));
    y_ends_.emplace_back(static_cast<float>(y_end[0]), static_cast<float>(y_end[1]), static_cast<float>(y_end[2]));
    reference_.insert(reference_.end(), v, v + kSamples);
    ++patch_count_;
  }
}

std::vector<AppearanceModel::Placed> AppearanceModel::place(const cv::Mat& frame_half, const RigidTransform& cam_from_world,
                                                            double max_view_angle_deg, int margin) const {
  std::vector<Placed> out;
  if (empty() || frame_half.empty()) return out;
  if (frame_half.type() != CV_32FC1) throw InvalidArgument("appearance: the frame must be half_resolution()'s CV_32F image");
  const double cos_limit = std::cos(max_view_angle_deg * CV_PI / 180.0);
  const cv::Matx33d& R = cam_from_world.R;
  const cv::Vec3d& t = cam_from_world.t;
  const float max_x = static_cast<float>(frame_half.cols - 1) - 1e-3f;
  const float max_y = static_cast<float>(frame_half.rows - 1) - 1e-3f;
  const bool distorted = camera_.has_distortion();
  const auto in_camera = [&](const cv::Point3f& w) { return cv::Vec3d(R * cv::Vec3d(w.x, w.y, w.z) + t); };
  // Half-resolution frame position of a camera-frame point; false behind the camera.
  const auto half_px = [&](const cv::Vec3d& q, cv::Point2f* out_px) {
    if (!(q[2] > 0)) return false;
    cv::Point2d xy(q[0] / q[2], q[1] / q[2]);
    if (distorted) xy = distort_normalized(camera_, xy);
    // Full-resolution pixel u is half-resolution pixel u / 2 (cv::pyrDown's centres).
    *out_px = cv::Point2f(static_cast<float>(0.5 * (camera_.fx * xy.x + camera_.cx)),
                          static_cast<float>(0.5 * (camera_.fy * xy.y + camera_.cy)));
    return true;
  };
  const int r = kAppearancePatchRadius;
  // Pass 1: where each patch lands, and the nearest depth per cell, so that a patch hidden behind
  // nearer scanned surface (the backdrop behind the head, seen from the side) is not counted.
  std::vector<Placed> placed;
  placed.reserve(static_cast<std::size_t>(patch_count_));
  const int cell = 2 * r + 1;
  const int cells_x = frame_half.cols / cell + 1, cells_y = frame_half.rows / cell + 1;
  std::vector<float> nearest(static_cast<std::size_t>(cells_x) * cells_y, std::numeric_limits<float>::infinity());
  for (int p = 0; p < patch_count_; ++p) {
    const cv::Vec3d c = in_camera(centres_[p]);
    cv::Point2f o, xe, ye;
    if (!half_px(c, &o) || !half_px(in_camera(x_ends_[p]), &xe) || !half_px(in_camera(y_ends_[p]), &ye)) continue;
    if (!(o.x >= 0 && o.y >= 0 && o.x < max_x && o.y < max_y)) continue;
    float& z = nearest[static_cast<std::size_t>(static_cast<int>(o.y) / cell) * cells_x + static_cast<int>(o.x) / cell];
    z = std::min(z, static_cast<float>(c[2]));
    const cv::Vec3d n = R * cv::Vec3d(normals_[p][0], normals_[p][1], normals_[p][2]);
    if (-n.dot(c) < cos_limit * cv::norm(c)) continue;  // seen edge-on or from behind
    placed.push_back({p, o, (xe - o) * (1.0f / r), (ye - o) * (1.0f / r), static_cast<float>(c[2])});
  }
  // Pass 2: not hidden, and wholly inside the frame with `margin` samples more on every side.
  const int reach = r + margin;
  for (const Placed& pl : placed) {
    const int cx = static_cast<int>(pl.o.x) / cell, cy = static_cast<int>(pl.o.y) / cell;
    bool hidden = false;
    for (int dy = -1; dy <= 1 && !hidden; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = cx + dx, y = cy + dy;
        if (x < 0 || y < 0 || x >= cells_x || y >= cells_y) continue;
        if (nearest[static_cast<std::size_t>(y) * cells_x + x] < (1.0f - kOccluderGap) * pl.depth) hidden = true;
      }
    }
    if (hidden) continue;
    // The patch is a parallelogram: inside when its four corners are.
    bool inside = true;
    for (int sx : {-reach, reach}) {
      for (int sy : {-reach, reach}) {
        const cv::Point2f q = pl.o + pl.ax * static_cast<float>(sx) + pl.ay * static_cast<float>(sy);
        if (!(q.x >= 0 && q.y >= 0 && q.x < max_x && q.y < max_y)) inside = false;
      }
    }
    if (inside) out.push_back(pl);
  }
  return out;
}

AppearanceScore AppearanceModel::score(const cv::Mat& frame_half, const RigidTransform& cam_from_world,
                                       double min_correlation, double max_view_angle_deg) const {
  AppearanceScore out;
  const int r = kAppearancePatchRadius;
  float f[kSamples];
  for (const Placed& pl : place(frame_half, cam_from_world, max_view_angle_deg, 0)) {
    int k = 0;
    for (int j = -r; j <= r; ++j) {
      for (int i = -r; i <= r; ++i, ++k) {
        const cv::Point2f q = pl.o + pl.ax * static_cast<float>(i) + pl.ay * static_cast<float>(j);
        f[k] = bilinear(frame_half, q.x, q.y);
      }
    }
    const int p = pl.patch;
    ++out.visible;
    if (!normalise(f, 1.0)) continue;
    const float* ref = &reference_[static_cast<std::size_t>(p) * kSamples];
    double corr = 0;
    for (int s = 0; s < kSamples; ++s) corr += static_cast<double>(ref[s]) * f[s];
    if (corr >= min_correlation) ++out.agreeing;
  }
  return out;
}

void AppearanceLocateOptions::check() const {
  if (search_radius < 1 || search_radius > 16) throw InvalidArgument("appearance: search_radius must be in [1, 16]");
  if (!(min_correlation > 0 && min_correlation < 1)) throw InvalidArgument("appearance: min_correlation must be in (0, 1)");
  if (!(min_curvature > 0)) throw InvalidArgument("appearance: min_curvature must be > 0");
  if (!(min_peak_margin >= 0 && min_peak_margin < 1)) throw InvalidArgument("appearance: min_peak_margin must be in [0, 1)");
  if (!(max_view_angle_deg > 0 && max_view_angle_deg < 90)) {
    throw InvalidArgument("appearance: max_view_angle_deg must be in (0, 90)");
  }
}

AppearanceLocation AppearanceModel::locate(const cv::Mat& frame_half, const RigidTransform& cam_from_world,
                                           const AppearanceLocateOptions& options) const {
  options.check();
  AppearanceLocation out;
  const int r = kAppearancePatchRadius, s = options.search_radius;
  const int reach = r + s, side = 2 * reach + 1, shifts = 2 * s + 1;
  std::vector<float> grid(static_cast<std::size_t>(side) * side);
  std::vector<double> corr(static_cast<std::size_t>(shifts) * shifts);
  const auto c_at = [&](int di, int dj) { return corr[static_cast<std::size_t>(dj + s) * shifts + (di + s)]; };
  const std::vector<Placed> placed = place(frame_half, cam_from_world, options.max_view_angle_deg, s);
  out.visible = static_cast<int>(placed.size());
  for (const Placed& pl : placed) {
    // The frame sampled on the patch's own grid, widened by the search radius: sliding the patch
    // by whole samples is then a window over this grid.
    for (int j = -reach, k = 0; j <= reach; ++j) {
      for (int i = -reach; i <= reach; ++i, ++k) {
        const cv::Point2f q = pl.o + pl.ax * static_cast<float>(i) + pl.ay * static_cast<float>(j);
        grid[static_cast<std::size_t>(k)] = bilinear(frame_half, q.x, q.y);
      }
    }
    const float* ref = &reference_[static_cast<std::size_t>(pl.patch) * kSamples];
    int best_i = 0, best_j = 0;
    double best = -2;
    for (int dj = -s; dj <= s; ++dj) {
      for (int di = -s; di <= s; ++di) {
        // The reference samples are zero-mean, so the frame window's mean drops out of the product.
        double dot = 0, sum = 0, sq = 0;
        for (int j = -r, k = 0; j <= r; ++j) {
          const float* row = &grid[static_cast<std::size_t>(j + dj + reach) * side + (di + reach)];
          for (int i = -r; i <= r; ++i, ++k) {
            const double f = row[i];
            dot += ref[k] * f;
            sum += f;
            sq += f * f;
          }
        }
        const double var = sq - sum * sum / kSamples;
        // A flat window (std below one grey level, as score() asks) correlates with nothing.
        const double c = var >= kSamples ? dot / std::sqrt(var) : -1.0;
        corr[static_cast<std::size_t>(dj + s) * shifts + (di + s)] = c;
        if (c > best) best = c, best_i = di, best_j = dj;
      }
    }
    // The peak must be inside the window (not the slope towards one farther off), high, alone
    // (a repeated pattern or an edge gives a second peak or a ridge), and sharp in every direction.
    if (std::abs(best_i) == s || std::abs(best_j) == s || best < options.min_correlation) continue;
    double second = -2;
    for (int dj = -s; dj <= s; ++dj) {
      for (int di = -s; di <= s; ++di) {
        if (std::max(std::abs(di - best_i), std::abs(dj - best_j)) >= 2) second = std::max(second, c_at(di, dj));
      }
    }
    if (best - second < options.min_peak_margin) continue;
    const double c0 = best;
    const double gx = 0.5 * (c_at(best_i + 1, best_j) - c_at(best_i - 1, best_j));
    const double gy = 0.5 * (c_at(best_i, best_j + 1) - c_at(best_i, best_j - 1));
    const double hxx = c_at(best_i + 1, best_j) + c_at(best_i - 1, best_j) - 2 * c0;
    const double hyy = c_at(best_i, best_j + 1) + c_at(best_i, best_j - 1) - 2 * c0;
    const double hxy = 0.25 * (c_at(best_i + 1, best_j + 1) - c_at(best_i + 1, best_j - 1) -
                               c_at(best_i - 1, best_j + 1) + c_at(best_i - 1, best_j - 1));
    const double largest = 0.5 * (hxx + hyy) + std::sqrt(0.25 * (hxx - hyy) * (hxx - hyy) + hxy * hxy);
    if (!(largest <= -options.min_curvature)) continue;
    // The quadratic's peak: -H^-1 g.
    const double det = hxx * hyy - hxy * hxy;
    const double ox = -(hyy * gx - hxy * gy) / det, oy = -(hxx * gy - hxy * gx) / det;
    if (!(std::abs(ox) <= 1 && std::abs(oy) <= 1)) continue;
    const cv::Point2f at = pl.o + pl.ax * static_cast<float>(best_i + ox) + pl.ay * static_cast<float>(best_j + oy);
    out.matches.push_back({pl.patch, centres_[static_cast<std::size_t>(pl.patch)], at * 2.0f, static_cast<float>(best)});
  }
  return out;
}
}  // namespace gridlight

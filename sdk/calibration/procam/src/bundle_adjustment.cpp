#include "bundle_adjustment.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace gridlight::procam {
namespace {

// Parameters that every residual may depend on: both devices' intrinsics and prj_from_cam.
// Layout: [camera fx fy cx cy d...][projector fx fy cx cy d...][rvec t], then per view its pose
// (6) and its board shape's coefficients.
struct Layout {
  int distortion = 4;
  int views = 0;
  int shape_terms = 0;
  int intrinsics() const { return 4 + distortion; }
  int shared() const { return 2 * intrinsics() + 6; }
  int per_view() const { return 6 + shape_terms; }
  int view_offset(int v) const { return shared() + per_view() * v; }
  int globals() const { return shared() + per_view() * views; }
  // Columns of the global parameters a residual of view v depends on, compact order.
  int compact() const { return shared() + per_view(); }
  int compact_to_global(int v, int c) const { return c < shared() ? c : view_offset(v) + (c - shared()); }
};

void put_intrinsics(const CameraIntrinsics& d, int nd, double* x) {
  x[0] = d.fx, x[1] = d.fy, x[2] = d.cx, x[3] = d.cy;
  for (int k = 0; k < nd; ++k) x[4 + k] = k < static_cast<int>(d.distortion.size()) ? d.distortion[static_cast<size_t>(k)] : 0.0;
}

void get_intrinsics(const double* x, int nd, bool tie_fy, CameraIntrinsics& d) {
  d.fx = x[0], d.fy = tie_fy ? x[0] : x[1], d.cx = x[2], d.cy = x[3];
  if (static_cast<int>(d.distortion.size()) < nd) d.distortion.resize(static_cast<size_t>(nd), 0.0);
  for (int k = 0; k < nd; ++k) d.distortion[static_cast<size_t>(k)] = x[4 + k];
}

RigidTransform pose_at(const double* x) {
  return RigidTransform::from_rodrigues(cv::Vec3d(x[0], x[1], x[2]), cv::Vec3d(x[3], x[4], x[5]));
}

void put_pose(const RigidTransform& T, double* x) {
  const cv::Vec3d r = T.rodrigues();
  for (int k = 0; k < 3; ++k) x[k] = r[k], x[3 + k] = T.t[k];
}

// The board's height above its plane in one view: a polynomial in the board coordinates with
// the terms of total degree 2 to `degree` (constant and linear terms would only tilt and shift
// the plane, which the view's pose already does). Coordinates are centred on the checkerboard
// and scaled by its half diagonal, so the coefficients are millimetres of height at its corners.
struct BoardShape {
  int degree = 0;
  cv::Point2d centre;
  double scale = 1.0;
  int terms() const { return degree < 2 ? 0 : (degree + 1) * (degree + 2) / 2 - 3; }
  void basis(const cv::Vec3d& p, double* out) const {
    const double u = (p[0] - centre.x) / scale, v = (p[1] - centre.y) / scale;
    int k = 0;
    for (int d = 2; d <= degree; ++d)
      for (int a = d; a >= 0; --a) out[k++] = std::pow(u, a) * std::pow(v, d - a);
  }
};

// Step sizes of the numerical derivatives, per kind of parameter.
double step_for(const Layout& L, int global_index) {
  auto in_block = [&](int base, int i) {
    const int k = i - base;
    if (k < 2) return 1e-3;                 // focal lengths, pixels
    if (k < 4) return 1e-3;                 // principal point, pixels
    return 1e-7;                            // distortion coefficients
  };
  if (global_index < L.intrinsics()) return in_block(0, global_index);
  if (global_index < 2 * L.intrinsics()) return in_block(L.intrinsics(), global_index);
  const int k = (global_index - 2 * L.intrinsics()) % 6;
  return k < 3 ? 1e-8 : 1e-6;  // rotation (radians), translation (rig units)
}

class Problem {
 public:
  Problem(const RigCalibration& rig, const std::vector<BundleView>& views, const BundleOptions& options)
      : rig_(rig), options_(options) {
    L_.distortion = options.distortion_coefficients;
    L_.views = static_cast<int>(views.size());
    shape_.degree = options.board_shape_degree;
    L_.shape_terms = shape_.terms();
    for (const BundleView& v : views) {
      for (size_t i = 0; i < v.board.size(); ++i) {
        view_of_.push_back(static_cast<int>(&v - views.data()));
        base_.emplace_back(v.board[i].x, v.board[i].y, v.board[i].z);
        cam_obs_.emplace_back(v.cam[i].x, v.cam[i].y);
        prj_obs_.emplace_back(v.prj[i].x, v.prj[i].y);
      }
      for (size_t i = 0; i < v.corners.size(); ++i) {
        view_of_corner_.push_back(static_cast<int>(&v - views.data()));
        corner_base_.emplace_back(v.corner_board[i].x, v.corner_board[i].y, v.corner_board[i].z);
        corner_obs_.emplace_back(v.corners[i].x, v.corners[i].y);
      }
    }
    if (L_.shape_terms > 0) {
      cv::Point2d lo(1e300, 1e300), hi(-1e300, -1e300);
      for (const cv::Vec3d& c : corner_base_.empty() ? base_ : corner_base_) {
        lo.x = std::min(lo.x, c[0]), lo.y = std::min(lo.y, c[1]), hi.x = std::max(hi.x, c[0]), hi.y = std::max(hi.y, c[1]);
      }
      shape_.centre = 0.5 * (lo + hi);
      shape_.scale = std::max(1e-6, 0.5 * cv::norm(hi - lo));
      const auto fill = [&](const std::vector<cv::Vec3d>& points, std::vector<double>& basis) {
        basis.resize(points.size() * static_cast<size_t>(L_.shape_terms));
        for (size_t i = 0; i < points.size(); ++i) shape_.basis(points[i], &basis[i * static_cast<size_t>(L_.shape_terms)]);
      };
      fill(base_, basis_);
      fill(corner_base_, corner_basis_);
    }
    x_.assign(static_cast<size_t>(L_.globals()), 0.0);
    put_intrinsics(rig.camera, L_.distortion, &x_[0]);
    put_intrinsics(rig.projector, L_.distortion, &x_[static_cast<size_t>(L_.intrinsics())]);
    put_pose(rig.prj_from_cam, &x_[static_cast<size_t>(2 * L_.intrinsics())]);
    for (int v = 0; v < L_.views; ++v) put_pose(views[static_cast<size_t>(v)].cam_from_board, &x_[static_cast<size_t>(L_.view_offset(v))]);
    offsets_.assign(base_.size(), cv::Vec3d(0, 0, 0));
    NoiseLevels unit;
    unit.point = options.point_sigma;
    set_noise(unit);
    free_.assign(static_cast<size_t>(L_.shared()), true);
    const BundleLens* lenses[2] = {&options.camera, &options.projector};
    for (int d = 0; d < 2; ++d) {
      const int base = d * L_.intrinsics();
      if (lenses[d]->tie_fy_to_fx) free_[static_cast<size_t>(base + 1)] = false;
      if (lenses[d]->fix_principal_point) free_[static_cast<size_t>(base + 2)] = free_[static_cast<size_t>(base + 3)] = false;
      if (!lenses[d]->tangential) free_[static_cast<size_t>(base + 6)] = free_[static_cast<size_t>(base + 7)] = false;
    }
  }

  int points() const { return static_cast<int>(base_.size()); }

  // Height of the board shape of `view` where the basis values `basis` were taken.
  double height(const std::vector<double>& x, int view, const double* basis) const {
    double h = 0.0;
    const double* c = &x[static_cast<size_t>(L_.view_offset(view) + 6)];
    for (int k = 0; k < L_.shape_terms; ++k) h += c[k] * basis[k];
    return h;
  }

  // Node i's board point: where it was lifted, raised onto its view's shape, plus its own move.
  cv::Vec3d board_point(const std::vector<double>& x, size_t i, const cv::Vec3d& offset) const {
    cv::Vec3d p = base_[i] + offset;
    if (L_.shape_terms > 0) p[2] += height(x, view_of_[i], &basis_[i * static_cast<size_t>(L_.shape_terms)]);
    return p;
  }

  // Checkerboard corner i: its printed place, on its view's shape.
  cv::Vec3d corner_point(const std::vector<double>& x, size_t i) const {
    cv::Vec3d p = corner_base_[i];
    if (L_.shape_terms > 0) p[2] += height(x, view_of_corner_[i], &corner_basis_[i * static_cast<size_t>(L_.shape_terms)]);
    return p;
  }

  // Weighs each residual group by 1 / its noise level (the projector's also by projector_weight).
  void set_noise(const NoiseLevels& noise) {
    noise_ = noise;
    camera_scale_ = 1.0 / noise.node_px;
    projector_scale_ = std::sqrt(options_.projector_weight) / noise.node_px;
    corner_scale_ = 1.0 / noise.corner_px;
    if (options_.refine_points) {
      const double w = 1.0 / (noise.point * noise.point);
      prior_ = options_.points_slide ? cv::Vec3d(0.0, 0.0, w) : cv::Vec3d(w, w, w);
    }
  }

  // Variance component estimation: each group's noise level is its sum of squares (unweighted)
  // over its redundancy, the number of its observations less its share of the unknowns. A
  // point's three unknowns are shared between its own camera, projector and prior residuals
  // by how much each group's information contributes to it (tr(D_k (D + P)^-1)); the coupling
  // to the global parameters is left out of that, and those ~70 unknowns are charged to the
  // reprojection groups by their number of observations.
  NoiseLevels estimate_noise() const {
    std::vector<double> r;
    residuals(x_, offsets_, r);
    std::vector<Eigen::Matrix<double, 4, 3>> Jp;
    if (options_.refine_points) point_jacobians(r, Jp);
    const int n = points(), m = corners();
    double red_cam = 2.0 * n, red_prj = 2.0 * n, red_corner = 2.0 * m, red_prior = 0.0;
    double ss_cam = 0.0, ss_prj = 0.0, ss_corner = 0.0, ss_prior = 0.0;
    const Eigen::Vector3d prior_w(prior_[0], prior_[1], prior_[2]);
    for (int i = 0; i < n; ++i) {
      const size_t k = 4 * static_cast<size_t>(i);
      ss_cam += (r[k] * r[k] + r[k + 1] * r[k + 1]) / (camera_scale_ * camera_scale_);
      ss_prj += (r[k + 2] * r[k + 2] + r[k + 3] * r[k + 3]) / (projector_scale_ * projector_scale_);
      if (!options_.refine_points) continue;
      const auto& J = Jp[static_cast<size_t>(i)];
      const Eigen::Matrix3d Dc = J.topRows<2>().transpose() * J.topRows<2>();
      const Eigen::Matrix3d Dp = J.bottomRows<2>().transpose() * J.bottomRows<2>();
      const Eigen::Matrix3d M_inv = (Dc + Dp + Eigen::Matrix3d(prior_w.asDiagonal())).inverse();
      red_cam -= (Dc * M_inv).trace();
      red_prj -= (Dp * M_inv).trace();
      for (int a = 0; a < 3; ++a) {
        if (prior_w(a) <= 0.0) continue;
        const double o = offsets_[static_cast<size_t>(i)][a];
        ss_prior += o * o;
        red_prior += 1.0 - prior_w(a) * M_inv(a, a);
      }
    }
    for (int i = 0; i < m; ++i) {
      const size_t k = 4 * static_cast<size_t>(n) + 2 * static_cast<size_t>(i);
      ss_corner += (r[k] * r[k] + r[k + 1] * r[k + 1]) / (corner_scale_ * corner_scale_);
    }
    int unknowns = L_.per_view() * L_.views;
    for (bool f : free_) unknowns += f ? 1 : 0;
    const double observations = 4.0 * n + 2.0 * m;
    red_cam -= unknowns * 2.0 * n / observations;
    red_prj -= unknowns * 2.0 * n / observations;
    red_corner -= unknowns * 2.0 * m / observations;
    NoiseLevels level = noise_;
    // Levels are held at a thousandth of a pixel (or rig unit) at least: on exact synthetic data
    // they would otherwise fall towards 0 and the weights grow without bound.
    const auto estimate = [](double ss, double redundancy, double& sigma) {
      if (redundancy > 1.0) sigma = std::max(1e-3, std::sqrt(ss / redundancy));
    };
    // One level for both devices' node pixels: what errs is where the node is, which shows in
    // both; with a level each, a point's three unknowns could absorb the camera's two
    // residuals entirely and that level would collapse to 0.
    estimate(ss_cam + ss_prj, red_cam + red_prj, level.node_px);
    estimate(ss_corner, red_corner, level.corner_px);
    if (options_.refine_points) estimate(ss_prior, red_prior, level.point);
    return level;
  }

  const NoiseLevels& noise() const { return noise_; }

  // d(residuals)/d(offset) of each point, numerically: each residual depends on its own point
  // only, so one evaluation per axis gives every point's column.
  void point_jacobians(const std::vector<double>& r, std::vector<Eigen::Matrix<double, 4, 3>>& Jp) const {
    Jp.resize(base_.size());
    std::vector<double> rk;
    for (int c = 0; c < 3; ++c) {
      std::vector<cv::Vec3d> o = offsets_;
      const double h = 1e-6;
      for (cv::Vec3d& d : o) d[c] += h;
      residuals(x_, o, rk);
      for (size_t i = 0; i < base_.size(); ++i)
        for (int q = 0; q < 4; ++q) Jp[i](q, c) = (rk[4 * i + q] - r[4 * i + q]) / h;
    }
  }

  int corners() const { return static_cast<int>(corner_base_.size()); }

  // 4 reprojection residuals per point (camera x y, projector x y) for parameters x, offsets o,
  // then 2 per checkerboard corner (camera x y).
  void residuals(const std::vector<double>& x, const std::vector<cv::Vec3d>& o, std::vector<double>& r) const {
    CameraIntrinsics cam = rig_.camera, prj = rig_.projector;
    get_intrinsics(&x[0], L_.distortion, options_.camera.tie_fy_to_fx, cam);
    get_intrinsics(&x[static_cast<size_t>(L_.intrinsics())], L_.distortion, options_.projector.tie_fy_to_fx, prj);
    const RigidTransform prj_from_cam = pose_at(&x[static_cast<size_t>(2 * L_.intrinsics())]);
    std::vector<RigidTransform> poses;
    for (int v = 0; v < L_.views; ++v) poses.push_back(pose_at(&x[static_cast<size_t>(L_.view_offset(v))]));
    r.resize(4 * base_.size() + 2 * corner_base_.size());
    for (size_t i = 0; i < base_.size(); ++i) {
      const cv::Vec3d pc = poses[static_cast<size_t>(view_of_[i])].apply(board_point(x, i, o[i]));
      const cv::Point2d c = project_point(cam, pc);
      const cv::Point2d p = project_point(prj, prj_from_cam.apply(pc));
      r[4 * i + 0] = camera_scale_ * (c.x - cam_obs_[i].x);
      r[4 * i + 1] = camera_scale_ * (c.y - cam_obs_[i].y);
      r[4 * i + 2] = projector_scale_ * (p.x - prj_obs_[i].x);
      r[4 * i + 3] = projector_scale_ * (p.y - prj_obs_[i].y);
    }
    const size_t at = 4 * base_.size();
    for (size_t i = 0; i < corner_base_.size(); ++i) {
      const cv::Point2d c = project_point(cam, poses[static_cast<size_t>(view_of_corner_[i])].apply(corner_point(x, i)));
      r[at + 2 * i + 0] = corner_scale_ * (c.x - corner_obs_[i].x);
      r[at + 2 * i + 1] = corner_scale_ * (c.y - corner_obs_[i].y);
    }
  }

  // Huber's loss of one node's residual in one device (the pair r[0], r[1]) and the weight
  // iteratively reweighted least squares gives it; plain squares when huber_px is 0.
  double block_cost(const double* r, double* weight = nullptr) const {
    const double s2 = r[0] * r[0] + r[1] * r[1];
    const double d = options_.huber_px;
    if (d <= 0.0 || s2 <= d * d) {
      if (weight) *weight = 1.0;
      return s2;
    }
    const double s = std::sqrt(s2);
    if (weight) *weight = d / s;
    return 2.0 * d * s - d * d;
  }

  double cost(const std::vector<double>& r, const std::vector<cv::Vec3d>& o) const {
    double c = 0.0;
    const size_t nodes = 4 * base_.size();
    for (size_t i = 0; i < nodes; i += 2) c += block_cost(&r[i]);
    for (size_t i = nodes; i < r.size(); ++i) c += r[i] * r[i];
    if (options_.refine_points) {
      for (const cv::Vec3d& d : o) c += prior_[0] * d[0] * d[0] + prior_[1] * d[1] * d[1] + prior_[2] * d[2] * d[2];
    }
    return c;
  }

  // The Levenberg-Marquardt iterations at the current weights; returns how many ran.
  int run() {
    const int n = points(), nc = L_.compact();
    std::vector<double> r, rk;
    residuals(x_, offsets_, r);
    double current = cost(r, offsets_);
    double lambda = 1e-4;
    const Eigen::Vector3d prior_w(prior_[0], prior_[1], prior_[2]);
    int iterations = 0;
    std::vector<Eigen::Matrix<double, 4, Eigen::Dynamic>> Jg(static_cast<size_t>(n));
    std::vector<Eigen::Matrix<double, 4, 3>> Jp(static_cast<size_t>(n));
    const int m = corners();
    const size_t at = 4 * static_cast<size_t>(n);
    std::vector<Eigen::Matrix<double, 2, Eigen::Dynamic>> Jk(static_cast<size_t>(m));
    for (int iter = 0; iter < options_.max_iterations; ++iter) {
      iterations = iter + 1;
      for (auto& J : Jg) J.setZero(4, nc);
      for (auto& J : Jk) J.setZero(2, nc);
      // Shared parameters: one full evaluation per parameter.
      for (int k = 0; k < L_.shared(); ++k) {
        if (!free_[static_cast<size_t>(k)]) continue;  // its column stays zero
        std::vector<double> x = x_;
        const double h = step_for(L_, k);
        x[static_cast<size_t>(k)] += h;
        residuals(x, offsets_, rk);
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < 4; ++j) Jg[static_cast<size_t>(i)](j, k) = (rk[4 * i + j] - r[4 * i + j]) / h;
        for (int i = 0; i < m; ++i)
          for (int j = 0; j < 2; ++j) Jk[static_cast<size_t>(i)](j, k) = (rk[at + 2 * i + j] - r[at + 2 * i + j]) / h;
      }
      // View poses: a residual depends on its own view's pose only, so perturbing parameter j of
      // every view at once gives all views' columns j in one evaluation.
      for (int j = 0; j < L_.per_view(); ++j) {
        std::vector<double> x = x_;
        const double h = j < 3 ? 1e-8 : 1e-6;  // rotation (radians); translation, shape (rig units)
        for (int v = 0; v < L_.views; ++v) x[static_cast<size_t>(L_.view_offset(v) + j)] += h;
        residuals(x, offsets_, rk);
        for (int i = 0; i < n; ++i)
          for (int q = 0; q < 4; ++q) Jg[static_cast<size_t>(i)](q, L_.shared() + j) = (rk[4 * i + q] - r[4 * i + q]) / h;
        for (int i = 0; i < m; ++i)
          for (int q = 0; q < 2; ++q)
            Jk[static_cast<size_t>(i)](q, L_.shared() + j) = (rk[at + 2 * i + q] - r[at + 2 * i + q]) / h;
      }
      // Points likewise.
      if (options_.refine_points) point_jacobians(r, Jp);
      // Normal equations: A (globals), B_i (globals x point i), C_i (point i), gradients.
      const int g = L_.globals();
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(g, g);
      Eigen::VectorXd eg = Eigen::VectorXd::Zero(g);
      std::vector<Eigen::Matrix<double, Eigen::Dynamic, 3>> B(static_cast<size_t>(n));
      std::vector<Eigen::Matrix3d> C(static_cast<size_t>(n));
      std::vector<Eigen::Vector3d> ep(static_cast<size_t>(n));
      std::vector<int> index(static_cast<size_t>(nc));
      for (int i = 0; i < n; ++i) {
        const int v = view_of_[static_cast<size_t>(i)];
        for (int c = 0; c < nc; ++c) index[static_cast<size_t>(c)] = L_.compact_to_global(v, c);
        // IRLS: each device's pair of rows scaled by the square root of its Huber weight.
        double wc = 1.0, wp = 1.0;
        block_cost(&r[4 * static_cast<size_t>(i)], &wc);
        block_cost(&r[4 * static_cast<size_t>(i) + 2], &wp);
        const Eigen::Vector4d sw(std::sqrt(wc), std::sqrt(wc), std::sqrt(wp), std::sqrt(wp));
        const Eigen::MatrixXd J = sw.asDiagonal() * Jg[static_cast<size_t>(i)];
        const Eigen::Vector4d ri = sw.cwiseProduct(Eigen::Map<const Eigen::Vector4d>(&r[4 * static_cast<size_t>(i)]));
        const Eigen::MatrixXd JtJ = J.transpose() * J;
        const Eigen::VectorXd Jtr = J.transpose() * ri;
        for (int a = 0; a < nc; ++a) {
          eg(index[static_cast<size_t>(a)]) += Jtr(a);
          for (int b = 0; b < nc; ++b) A(index[static_cast<size_t>(a)], index[static_cast<size_t>(b)]) += JtJ(a, b);
        }
        if (options_.refine_points) {
          const Eigen::Matrix<double, 4, 3> Jpi = sw.asDiagonal() * Jp[static_cast<size_t>(i)];
          const Eigen::Vector3d o(offsets_[static_cast<size_t>(i)][0], offsets_[static_cast<size_t>(i)][1], offsets_[static_cast<size_t>(i)][2]);
          B[static_cast<size_t>(i)] = J.transpose() * Jpi;
          C[static_cast<size_t>(i)] = Jpi.transpose() * Jpi;
          C[static_cast<size_t>(i)].diagonal() += prior_w;
          ep[static_cast<size_t>(i)] = Jpi.transpose() * ri + prior_w.cwiseProduct(o);
        }
      }
      for (int i = 0; i < m; ++i) {
        const int v = view_of_corner_[static_cast<size_t>(i)];
        for (int c = 0; c < nc; ++c) index[static_cast<size_t>(c)] = L_.compact_to_global(v, c);
        const auto& J = Jk[static_cast<size_t>(i)];
        const Eigen::Map<const Eigen::Vector2d> ri(&r[at + 2 * static_cast<size_t>(i)]);
        const Eigen::MatrixXd JtJ = J.transpose() * J;
        const Eigen::VectorXd Jtr = J.transpose() * ri;
        for (int a = 0; a < nc; ++a) {
          eg(index[static_cast<size_t>(a)]) += Jtr(a);
          for (int b = 0; b < nc; ++b) A(index[static_cast<size_t>(a)], index[static_cast<size_t>(b)]) += JtJ(a, b);
        }
      }
      // Held parameters: a unit diagonal and no gradient keep their step at zero.
      for (int k = 0; k < L_.shared(); ++k) {
        if (!free_[static_cast<size_t>(k)]) A(k, k) = 1.0, eg(k) = 0.0;
      }
      bool improved = false;
      for (int attempt = 0; attempt < 10 && !improved; ++attempt) {
        Eigen::MatrixXd S = A;
        S.diagonal() += lambda * A.diagonal();
        Eigen::VectorXd rhs = -eg;
        std::vector<Eigen::Matrix3d> Cinv(static_cast<size_t>(n));
        if (options_.refine_points) {
          for (int i = 0; i < n; ++i) {
            Eigen::Matrix3d Ci = C[static_cast<size_t>(i)];
            Ci.diagonal() += lambda * Ci.diagonal();
            Cinv[static_cast<size_t>(i)] = Ci.inverse();
            const int v = view_of_[static_cast<size_t>(i)];
            for (int c = 0; c < nc; ++c) index[static_cast<size_t>(c)] = L_.compact_to_global(v, c);
            const Eigen::MatrixXd BC = B[static_cast<size_t>(i)] * Cinv[static_cast<size_t>(i)];
            const Eigen::MatrixXd BCB = BC * B[static_cast<size_t>(i)].transpose();
            const Eigen::VectorXd BCe = BC * ep[static_cast<size_t>(i)];
            for (int a = 0; a < nc; ++a) {
              rhs(index[static_cast<size_t>(a)]) += BCe(a);
              for (int b = 0; b < nc; ++b) S(index[static_cast<size_t>(a)], index[static_cast<size_t>(b)]) -= BCB(a, b);
            }
          }
        }
        const Eigen::VectorXd dg = S.ldlt().solve(rhs);
        if (!dg.allFinite()) {
          lambda *= 10.0;
          continue;
        }
        std::vector<double> x = x_;
        for (int k = 0; k < g; ++k) x[static_cast<size_t>(k)] += dg(k);
        std::vector<cv::Vec3d> o = offsets_;
        if (options_.refine_points) {
          for (int i = 0; i < n; ++i) {
            const int v = view_of_[static_cast<size_t>(i)];
            Eigen::VectorXd dgi(nc);
            for (int c = 0; c < nc; ++c) dgi(c) = dg(L_.compact_to_global(v, c));
            const Eigen::Vector3d dp = Cinv[static_cast<size_t>(i)] * (-ep[static_cast<size_t>(i)] - B[static_cast<size_t>(i)].transpose() * dgi);
            o[static_cast<size_t>(i)] += cv::Vec3d(dp(0), dp(1), dp(2));
          }
        }
        residuals(x, o, rk);
        const double c = cost(rk, o);
        if (c < current) {
          const bool converged = current - c < 1e-10 * current;
          x_ = std::move(x), offsets_ = std::move(o), r = rk, current = c;
          lambda = std::max(1e-12, lambda * 0.1);
          improved = true;
          if (converged) iter = options_.max_iterations;
        } else {
          lambda *= 10.0;
        }
      }
      if (!improved) break;
    }
    return iterations;
  }

  // Writes the solution back and measures it (unweighted pixels).
  BundleResult finish(RigCalibration& rig, std::vector<BundleView>& views) const {
    std::vector<double> r;
    residuals(x_, offsets_, r);
    BundleResult result;
    result.noise = noise_;
    get_intrinsics(&x_[0], L_.distortion, options_.camera.tie_fy_to_fx, rig.camera);
    get_intrinsics(&x_[static_cast<size_t>(L_.intrinsics())], L_.distortion, options_.projector.tie_fy_to_fx, rig.projector);
    rig.prj_from_cam = pose_at(&x_[static_cast<size_t>(2 * L_.intrinsics())]);
    size_t i = 0;
    double sc = 0.0, sp = 0.0, ss = 0.0;
    for (int v = 0; v < L_.views; ++v) {
      BundleView& view = views[static_cast<size_t>(v)];
      view.cam_from_board = pose_at(&x_[static_cast<size_t>(L_.view_offset(v))]);
      for (cv::Point3f& p : view.board) {
        const cv::Vec3d q = board_point(x_, i, offsets_[i]);
        p = cv::Point3f(static_cast<float>(q[0]), static_cast<float>(q[1]), static_cast<float>(q[2]));
        ss += (q - base_[i]).dot(q - base_[i]);
        sc += (r[4 * i] * r[4 * i] + r[4 * i + 1] * r[4 * i + 1]) / (camera_scale_ * camera_scale_);
        sp += (r[4 * i + 2] * r[4 * i + 2] + r[4 * i + 3] * r[4 * i + 3]) / (projector_scale_ * projector_scale_);
        ++i;
      }
    }
    double sk = 0.0;
    for (size_t k = 0; k < corner_base_.size(); ++k) {
      sk += r[4 * base_.size() + 2 * k] * r[4 * base_.size() + 2 * k] +
            r[4 * base_.size() + 2 * k + 1] * r[4 * base_.size() + 2 * k + 1];
    }
    sk /= corner_scale_ * corner_scale_;
    result.corner_rms_px = corner_base_.empty() ? 0.0 : std::sqrt(sk / static_cast<double>(corner_base_.size()));
    const double count = std::max<size_t>(1, base_.size());
    result.camera_rms_px = std::sqrt(sc / count);
    result.projector_rms_px = std::sqrt(sp / count);
    result.stereo_rms_px = std::sqrt((sc + sp) / (2.0 * count));
    result.point_shift_rms = std::sqrt(ss / count);
    return result;
  }

 private:
  const RigCalibration& rig_;
  BundleOptions options_;
  Layout L_;
  std::vector<int> view_of_;
  std::vector<cv::Vec3d> base_;
  std::vector<cv::Point2d> cam_obs_, prj_obs_;
  std::vector<int> view_of_corner_;
  std::vector<cv::Vec3d> corner_base_;
  std::vector<cv::Point2d> corner_obs_;
  BoardShape shape_;
  std::vector<double> basis_, corner_basis_;  // shape basis values per node, per corner
  std::vector<double> x_;
  std::vector<cv::Vec3d> offsets_;
  cv::Vec3d prior_{0.0, 0.0, 0.0};  // weight of each board-frame axis of a point's move
  NoiseLevels noise_;               // what the residuals are weighed with
  double camera_scale_ = 1.0;       // 1 / noise_.node_px, applied to the residuals
  double projector_scale_ = 1.0;    // sqrt(projector_weight) / noise_.node_px
  double corner_scale_ = 1.0;       // 1 / noise_.corner_px
  std::vector<bool> free_;          // per shared parameter
};

}  // namespace

cv::Point2d project_point(const CameraIntrinsics& d, const cv::Vec3d& p) {
  const double x = p[0] / p[2], y = p[1] / p[2];
  const double r2 = x * x + y * y;
  const auto k = [&](size_t i) { return i < d.distortion.size() ? d.distortion[i] : 0.0; };
  const double radial = 1.0 + r2 * (k(0) + r2 * (k(1) + r2 * k(4)));
  const double xd = x * radial + 2.0 * k(2) * x * y + k(3) * (r2 + 2.0 * x * x);
  const double yd = y * radial + k(2) * (r2 + 2.0 * y * y) + 2.0 * k(3) * x * y;
  return {d.fx * xd + d.cx, d.fy * yd + d.cy};
}

BundleResult bundle_adjust(RigCalibration& rig, std::vector<BundleView>& views, const BundleOptions& options) {
  Problem problem(rig, views, options);
  int iterations = problem.run();
  if (options.estimate_noise) {
    for (int round = 1; round < options.max_noise_rounds; ++round) {
      const NoiseLevels before = problem.noise(), after = problem.estimate_noise();
      const auto settled = [](double a, double b) { return std::abs(a - b) <= 0.01 * a; };
      if (settled(before.node_px, after.node_px) && settled(before.corner_px, after.corner_px) &&
          settled(before.point, after.point)) {
        break;
      }
      problem.set_noise(after);
      iterations += problem.run();
    }
  }
  BundleResult result = problem.finish(rig, views);
  result.iterations = iterations;
  return result;
}

}  // namespace gridlight::procam

#pragma once
// What a bent board does to a calibration, where the truth is known: rig-a's own layout (its
// views' checkerboard corners and decoded nodes, by projector pixel), a known rig and known board
// poses (rig-a's calibration with the default options), and per view a board bent by a smooth
// height field (a shape every view shares plus one of its own, ~1 mm RMS together, as rig-a's
// board measures). The corners and nodes are generated on that bent board with pixel noise;
// each option set calibrates them and is compared with the truth, and so is its prediction of
// each view's projector pixels when calibrated on the other views (the held-out test of
// procam_evaluate, here with a truth to compare it with).
#include <opencv2/calib3d.hpp>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "gridlight/calibration/procam_calibration.hpp"
#include "held_out_prediction.hpp"

namespace gridlight::bent_board {

// A smooth random height field on the board: cosine products of wavelengths from ~0.3 to 1.4
// board sizes, scaled to `rms_mm` over the board's area.
class HeightField {
 public:
  HeightField(std::mt19937& rng, double rms_mm, int max_order) {
    std::normal_distribution<double> amplitude(0.0, 1.0);
    std::uniform_real_distribution<double> phase(0.0, 2.0 * CV_PI);
    for (int a = 1; a <= max_order; ++a) {
      for (int b = 1; a + b <= max_order + 1; ++b) {
        const double c = amplitude(rng), pu = phase(rng), pv = phase(rng);
        terms_.push_back({a, b, c, pu, pv});
      }
    }
    double s = 0.0;
    int n = 0;
    for (double u = -60; u <= 230; u += 10) {
      for (double v = -60; v <= 300; v += 10) s += raw(u, v) * raw(u, v), ++n;
    }
    scale_ = rms_mm / std::max(1e-12, std::sqrt(s / n));
  }
  double operator()(double u, double v) const { return scale_ * raw(u, v); }

 private:
  struct Term {
    int a, b;
    double c, pu, pv;
  };
  double raw(double u, double v) const {
    double h = 0.0;
    for (const Term& t : terms_) {
      h += t.c * std::cos(CV_PI * t.a * u / 350.0 + t.pu) * std::cos(CV_PI * t.b * v / 420.0 + t.pv) / (t.a * t.b);
    }
    return h;
  }
  std::vector<Term> terms_;
  double scale_ = 1.0;
};

struct Errors {
  double camera_c_px = 0, projector_c_px = 0, camera_f_pct = 0, projector_f_pct = 0, r_deg = 0, t_pct = 0;
  double depth_permille = 0;  // 3D error of triangulated test points, per mille of their depth
};
// Every figure of Errors, for sums and RMS over the draws.
constexpr double Errors::*kErrorFields[] = {&Errors::camera_c_px,  &Errors::projector_c_px, &Errors::camera_f_pct,
                                            &Errors::projector_f_pct, &Errors::r_deg, &Errors::t_pct,
                                            &Errors::depth_permille};

inline Errors compare(const RigCalibration& got, const RigCalibration& truth, const std::vector<cv::Point3d>& test) {
  Errors e;
  e.camera_c_px = std::hypot(got.camera.cx - truth.camera.cx, got.camera.cy - truth.camera.cy);
  e.projector_c_px = std::hypot(got.projector.cx - truth.projector.cx, got.projector.cy - truth.projector.cy);
  e.camera_f_pct = 100.0 * std::abs(got.camera.fx / truth.camera.fx - 1.0);
  e.projector_f_pct = 100.0 * std::max(std::abs(got.projector.fx / truth.projector.fx - 1.0),
                                       std::abs(got.projector.fy / truth.projector.fy - 1.0));
  e.r_deg = rotation_angle_between(got.prj_from_cam.R, truth.prj_from_cam.R) * 180.0 / CV_PI;
  e.t_pct = 100.0 * std::abs(cv::norm(got.prj_from_cam.t) / cv::norm(truth.prj_from_cam.t) - 1.0);
  double s = 0.0;
  for (const cv::Point3d& X : test) {
    const cv::Vec3d Xp = truth.prj_from_cam.apply(cv::Vec3d(X.x, X.y, X.z));
    const cv::Point3d Y =
        triangulate(got, project(truth.camera, X), project(truth.projector, cv::Point3d(Xp[0], Xp[1], Xp[2])));
    s += std::pow(1000.0 * cv::norm(Y - X) / X.z, 2);
  }
  e.depth_permille = std::sqrt(s / static_cast<double>(std::max<size_t>(1, test.size())));
  return e;
}

// The held-out test on one view (held_out_prediction.hpp): adds the squared errors up to 5 px to
// `sum` and counts them in `n`, the rest in `far`.
inline void predict_view(const RigCalibration& rig, const ProcamViewObservations& test, const BoardSpec& board,
                         double& sum, int& n, int& far) {
  for (double e : held_out::predict_view(rig, test, board).errors) {
    if (e <= 5.0) sum += e * e, ++n;
    else ++far;
  }
}

// Runs the study for `seeds` draws and prints, per draw and as RMS over the draws, the errors of
// the calibration with `options` against the truth, and the held-out prediction of the truth
// and of the calibration (holdout: one calibration per view left out; slow).
// motion_mm > 0: the board also moves between the two captures of a view (sigma motion_mm along
// its normal and 0.2 deg of turn): the grid is seen at that pose, the corners at the first.
inline void run(const std::vector<ProcamViewObservations>& real, const ProcamCalibrationOptions& options,
                int seeds, bool holdout, double motion_mm = 0.0, double node_px = 0.09, double corner_px = 0.136) {
  // The truth: rig-a's calibration with the default model (a plausible rig and board poses).
  ProcamCalibrationOptions truth_options;
  truth_options.board = options.board, truth_options.projector_size = options.projector_size;
  truth_options.canvas_size = options.canvas_size, truth_options.decoder = options.decoder;
  const ProcamCalibration truth_cal = calibrate_procam(real, {640, 480}, truth_options);
  const RigCalibration& truth = truth_cal.rig;
  // Test points for depth: a camera pixel grid at depths 450-1000 mm that the projector sees.
  std::mt19937 test_rng(99);
  std::uniform_real_distribution<double> depth(450.0, 1000.0);
  std::vector<cv::Point3d> test;
  for (int y = 20; y < 480; y += 40) {
    for (int x = 20; x < 640; x += 40) {
      const cv::Point3d X = unproject(truth.camera, cv::Point2d(x, y), depth(test_rng));
      const cv::Vec3d Xp = truth.prj_from_cam.apply(cv::Vec3d(X.x, X.y, X.z));
      const cv::Point2d p = project(truth.projector, cv::Point3d(Xp[0], Xp[1], Xp[2]));
      if (p.x > 0 && p.y > 0 && p.x < truth.projector.image_size.width && p.y < truth.projector.image_size.height) {
        test.push_back(X);
      }
    }
  }
  Errors total;  // sums of squares over the draws
  const auto print = [](const char* what, const Errors& e) {
    std::printf("%s: camera c %.1f px, projector c %.1f px, camera f %.2f%%, projector f %.2f%%, R %.3f deg, "
                "|T| %.2f%%, depth %.2f per mille\n",
                what, e.camera_c_px, e.projector_c_px, e.camera_f_pct, e.projector_f_pct, e.r_deg, e.t_pct,
                e.depth_permille);
  };
  for (int seed = 1; seed <= seeds; ++seed) {
    std::mt19937 rng(static_cast<unsigned>(seed));
    std::normal_distribution<double> node_noise(0.0, node_px), corner_noise(0.0, corner_px);
    const HeightField shared(rng, 0.8, 3);
    std::vector<ProcamViewObservations> bent;
    for (size_t k = 0; k < real.size(); ++k) {
      const HeightField own(rng, 0.6, 3);
      const auto height = [&](double u, double v) { return shared(u, v) + own(u, v); };
      const RigidTransform& cam_from_board = truth_cal.cam_from_board[k];
      RigidTransform grid_from_board = cam_from_board;  // the board's pose at the grid capture
      if (motion_mm > 0.0) {
        std::normal_distribution<double> unit(0.0, 1.0);
        const double turn_x = unit(rng), turn_y = unit(rng), turn_z = unit(rng), along = unit(rng);
        const cv::Vec3d normal(cam_from_board.R(0, 2), cam_from_board.R(1, 2), cam_from_board.R(2, 2));
        const RigidTransform turn =
            RigidTransform::from_rodrigues(cv::Vec3d(turn_x, turn_y, turn_z) * (0.2 * CV_PI / 180.0), cv::Vec3d(0, 0, 0));
        grid_from_board = {turn.R * cam_from_board.R, cam_from_board.t + normal * (motion_mm * along)};
      }
      const RigidTransform board_from_cam = grid_from_board.inverse();
      ProcamViewObservations o = real[k];
      o.corners.clear();
      for (const cv::Point3f& p : options.board.corner_points()) {
        const cv::Vec3d in_cam = cam_from_board.apply(cv::Vec3d(p.x, p.y, height(p.x, p.y)));
        const cv::Point2d px = project(truth.camera, cv::Point3d(in_cam[0], in_cam[1], in_cam[2]));
        const double ex = corner_noise(rng), ey = corner_noise(rng);
        o.corners.emplace_back(static_cast<float>(px.x + ex), static_cast<float>(px.y + ey));
      }
      // Each node: its projector ray meets the bent board (a few fixed-point steps of the height).
      const RigidTransform cam_from_prj = truth.prj_from_cam.inverse();
      const cv::Vec3d origin = board_from_cam.apply(cam_from_prj.t);
      o.nodes.clear();
      for (const ProcamNode& n : real[k].nodes) {
        const cv::Vec3d ray = board_from_cam.R * (cam_from_prj.R * unproject(truth.projector, n.prj_px));
        cv::Vec3d X;
        double h = 0.0;
        for (int it = 0; it < 10; ++it) X = origin + ((h - origin[2]) / ray[2]) * ray, h = height(X[0], X[1]);
        const cv::Vec3d in_cam = grid_from_board.apply(X);
        const cv::Point2d c = project(truth.camera, cv::Point3d(in_cam[0], in_cam[1], in_cam[2]));
        const double ex = node_noise(rng), ey = node_noise(rng);
        o.nodes.push_back({{c.x + ex, c.y + ey}, n.prj_px, n.white_fraction});
      }
      bent.push_back(o);
    }
    const ProcamCalibration cal = calibrate_procam(bent, {640, 480}, options);
    const Errors e = compare(cal.rig, truth, test);
    for (double Errors::*f : kErrorFields) total.*f += (e.*f) * (e.*f);
    char what[64];
    std::snprintf(what, sizeof(what), "draw %d", seed);
    print(what, e);
    if (holdout) {
      double sum_truth = 0.0, sum_cal = 0.0;
      int n_truth = 0, n_cal = 0, far_truth = 0, far_cal = 0;
      for (size_t k = 0; k < bent.size(); ++k) {
        std::vector<ProcamViewObservations> others = bent;
        others.erase(others.begin() + static_cast<std::ptrdiff_t>(k));
        predict_view(truth, bent[k], options.board, sum_truth, n_truth, far_truth);
        predict_view(calibrate_procam(others, {640, 480}, options).rig, bent[k], options.board, sum_cal, n_cal, far_cal);
      }
      std::printf("  held-out prediction: truth %.3f px (%d > 5 px), these options %.3f px (%d > 5 px)\n",
                  std::sqrt(sum_truth / std::max(1, n_truth)), far_truth, std::sqrt(sum_cal / std::max(1, n_cal)), far_cal);
    }
  }
  Errors rms;
  for (double Errors::*f : kErrorFields) rms.*f = std::sqrt(total.*f / seeds);
  print("bent-board study, RMS over the draws", rms);
}

}  // namespace gridlight::bent_board

// Stages 2, 4, 5 and 6 of the calibration: numbers in, rig out (no images).
#include <opencv2/calib3d.hpp>

#include <cstdio>
#include <string>

#include "board_plane.hpp"
#include "bundle_adjustment.hpp"
#include "gridlight/calibration/procam_calibration.hpp"
#include "gridlight/core/error.hpp"
#include "robust_stats.hpp"

namespace gridlight {
namespace {

using procam::median;
using procam::rms;

std::string fmt(const char* format, double a, double b = 0.0) {
  char text[160];
  std::snprintf(text, sizeof(text), format, a, b);
  return text;
}

CameraIntrinsics to_intrinsics(cv::Size size, const cv::Mat& K, const cv::Mat& D) {
  CameraIntrinsics c;
  c.image_size = size;
  c.fx = K.at<double>(0, 0), c.fy = K.at<double>(1, 1);
  c.cx = K.at<double>(0, 2), c.cy = K.at<double>(1, 2);
  c.distortion.assign(D.begin<double>(), D.end<double>());
  return c;
}

int distortion_flags(const ProcamCalibrationOptions& options) {
  return options.distortion_coefficients == 4 ? cv::CALIB_FIX_K3 : 0;
}

int lens_flags(const ProcamCalibrationOptions::LensModel& lens) {
  return (lens.tangential ? 0 : cv::CALIB_ZERO_TANGENT_DIST) | (lens.fix_aspect_ratio ? cv::CALIB_FIX_ASPECT_RATIO : 0) |
         (lens.fix_principal_point ? cv::CALIB_FIX_PRINCIPAL_POINT : 0);
}

// cv::stereoCalibrate takes one set of flags for both devices: only what both hold.
int shared_lens_flags(const ProcamCalibrationOptions& options) {
  return lens_flags(options.camera_lens) & lens_flags(options.projector_lens);
}

// What calibrateCamera assumes with a fixed aspect ratio or principal point and no guess:
// fx = fy, c at the image centre.
cv::Mat initial_matrix(cv::Size size) {
  return (cv::Mat_<double>(3, 3) << 1, 0, 0.5 * (size.width - 1), 0, 1, 0.5 * (size.height - 1), 0, 0, 1);
}

// Puts back what a device's model holds after a solve that could not hold it (stereoCalibrate
// with the other device's flags): fy = fx, c at the centre, no tangential distortion.
void impose_lens(const ProcamCalibrationOptions::LensModel& lens, CameraIntrinsics& d) {
  if (lens.fix_aspect_ratio) d.fx = d.fy = 0.5 * (d.fx + d.fy);
  if (lens.fix_principal_point) d.cx = 0.5 * (d.image_size.width - 1), d.cy = 0.5 * (d.image_size.height - 1);
  if (!lens.tangential && d.distortion.size() >= 4) d.distortion[2] = d.distortion[3] = 0.0;
}

// A view on its way through the stages.
struct WorkingView {
  const ProcamViewObservations* obs = nullptr;
  ProcamViewErrors errors;
  RigidTransform cam_from_board;
  std::vector<cv::Point3f> board;  // lifted nodes
  std::vector<cv::Point2f> cam, prj;
};

[[noreturn]] void too_few_views(size_t usable, const ProcamCalibrationOptions& options,
                                const std::vector<SkippedView>& skipped, const char* stage) {
  std::string message = "calibration needs at least " + std::to_string(options.min_views) + " usable views, " +
                        std::to_string(usable) + " left after " + stage;
  if (!skipped.empty()) {
    message += "; skipped:";
    for (const SkippedView& s : skipped) message += " view " + std::to_string(s.id) + " (" + s.reason + ");";
    message.pop_back();
  }
  throw InvalidState(message);
}

// Stage 2. Returns the camera; fills board poses and board RMS; drops views that reproject badly.
CameraIntrinsics calibrate_camera(std::vector<WorkingView>& views, cv::Size camera_size,
                                  const ProcamCalibrationOptions& options, std::vector<SkippedView>& skipped) {
  const std::vector<cv::Point3f> model = options.board.corner_points();
  for (int round = 0;; ++round) {
    if (static_cast<int>(views.size()) < options.min_views) too_few_views(views.size(), options, skipped, "board detection");
    std::vector<std::vector<cv::Point3f>> object(views.size(), model);
    std::vector<std::vector<cv::Point2f>> image;
    for (const WorkingView& v : views) image.push_back(v.obs->corners);
    cv::Mat K = initial_matrix(camera_size), D, std_in, std_ex, per_view;
    std::vector<cv::Mat> rvecs, tvecs;
    cv::calibrateCamera(object, image, camera_size, K, D, rvecs, tvecs, std_in, std_ex, per_view,
                        distortion_flags(options) | lens_flags(options.camera_lens));
    std::vector<double> view_rms;
    for (size_t k = 0; k < views.size(); ++k) {
      views[k].errors.board_rms_px = per_view.at<double>(static_cast<int>(k));
      views[k].errors.corners = static_cast<int>(model.size());
      views[k].cam_from_board = RigidTransform::from_rodrigues(cv::Vec3d(rvecs[k]), cv::Vec3d(tvecs[k]));
      view_rms.push_back(views[k].errors.board_rms_px);
    }
    const double limit = std::max(options.max_board_rms_px, options.camera_outlier_factor * median(view_rms));
    std::vector<WorkingView> kept;
    for (WorkingView& v : views) {
      if (v.errors.board_rms_px <= limit || round > 0) {
        kept.push_back(std::move(v));
      } else {
        skipped.push_back({v.obs->id, fmt("checkerboard reprojects at %.2f px RMS (limit %.2f px)", v.errors.board_rms_px, limit)});
      }
    }
    const bool dropped = kept.size() != views.size();
    views = std::move(kept);
    if (!dropped) return to_intrinsics(camera_size, K, D);
  }
}

// Stage 4 for one view: lifts the bright nodes and keeps those consistent with one plane-to-
// projector homography. Returns the reason the view cannot go on (empty when it can).
std::string lift_view(WorkingView& v, const CameraIntrinsics& camera, const ProcamCalibrationOptions& options) {
  std::vector<cv::Point3f> board;
  std::vector<cv::Point2f> cam, prj;
  for (const ProcamNode& n : v.obs->nodes) {
    if (n.white_fraction < options.min_white_fraction) continue;
    ++v.errors.nodes_bright;
    cv::Point3f p;
    if (!procam::lift_to_board(camera, v.cam_from_board, n.cam_px, p)) continue;
    board.push_back(p);
    cam.emplace_back(n.cam_px);
    prj.emplace_back(n.prj_px);
  }
  v.errors.nodes_decoded = v.obs->decoded_nodes;
  const std::string counts = " (" + std::to_string(v.errors.nodes_decoded) + " decoded, " +
                             std::to_string(v.errors.nodes_bright) + " on bright board)";
  if (static_cast<int>(board.size()) < options.min_nodes_per_view) {
    return "too few grid nodes on the board: " + std::to_string(board.size()) + counts;
  }
  std::vector<cv::Point2f> plane;
  for (const cv::Point3f& p : board) plane.emplace_back(p.x, p.y);
  std::vector<uchar> inlier;
  const cv::Mat H = cv::findHomography(plane, prj, cv::RANSAC, options.homography_threshold_px, inlier, 2000, 0.999);
  if (H.empty()) return "grid nodes do not map to the projector by one homography" + counts;
  for (size_t i = 0; i < board.size(); ++i) {
    if (!inlier[i]) continue;
    v.board.push_back(board[i]);
    v.cam.push_back(cam[i]);
    v.prj.push_back(prj[i]);
  }
  if (static_cast<int>(v.board.size()) < options.min_nodes_per_view) {
    return "too few grid nodes consistent with the board plane: " + std::to_string(v.board.size()) + counts;
  }
  return {};
}

// Stage 5.
CameraIntrinsics calibrate_projector(const std::vector<WorkingView>& views, const ProcamCalibrationOptions& options) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (const WorkingView& v : views) object.push_back(v.board), image.push_back(v.prj);
  cv::Mat K = initial_matrix(options.projector_size), D;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::calibrateCamera(object, image, options.projector_size, K, D, rvecs, tvecs,
                      distortion_flags(options) | lens_flags(options.projector_lens));
  return to_intrinsics(options.projector_size, K, D);
}

// One cv::stereoCalibrate over the views' current nodes; returns the combined RMS.
double stereo_refine(std::vector<WorkingView>& views, RigCalibration& rig, const ProcamCalibrationOptions& options,
                     cv::Mat& per_view) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> cam, prj;
  for (const WorkingView& v : views) object.push_back(v.board), cam.push_back(v.cam), prj.push_back(v.prj);
  cv::Mat Kc(rig.camera.K()), Dc = rig.camera.distortion_mat().clone();
  cv::Mat Kp(rig.projector.K()), Dp = rig.projector.distortion_mat().clone();
  cv::Mat R, T, E, F;
  const double rms_px = cv::stereoCalibrate(
      object, cam, prj, Kc, Dc, Kp, Dp, rig.camera.image_size, R, T, E, F, per_view,
      cv::CALIB_USE_INTRINSIC_GUESS | distortion_flags(options) | shared_lens_flags(options),
      // The bundle adjustment polishes the result; this solve only needs to get close.
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 1e-7));
  rig.camera = to_intrinsics(rig.camera.image_size, Kc, Dc);
  rig.projector = to_intrinsics(rig.projector.image_size, Kp, Dp);
  impose_lens(options.camera_lens, rig.camera);
  impose_lens(options.projector_lens, rig.projector);
  rig.prj_from_cam.R = cv::Matx33d(R);
  rig.prj_from_cam.t = cv::Vec3d(T);
  return rms_px;
}

}  // namespace

ProcamCalibration calibrate_procam(const std::vector<ProcamViewObservations>& observations, cv::Size camera_size,
                                   const ProcamCalibrationOptions& options, std::vector<SkippedView> skipped) {
  options.check();
  if (camera_size.width <= 0 || camera_size.height <= 0) throw InvalidArgument("camera_size: must be positive");
  ProcamCalibration result;
  StageTimer timer;
  const size_t corner_count = static_cast<size_t>(options.board.inner_corners().area());
  std::vector<WorkingView> views;
  for (const ProcamViewObservations& obs : observations) {
    if (obs.corners.size() != corner_count) {
      skipped.push_back({obs.id, "expected " + std::to_string(corner_count) + " checkerboard corners, got " +
                                     std::to_string(obs.corners.size())});
      continue;
    }
    WorkingView v;
    v.obs = &obs;
    v.errors.id = obs.id;
    views.push_back(std::move(v));
  }

  RigCalibration& rig = result.rig;
  rig.camera = calibrate_camera(views, camera_size, options, skipped);
  timer.lap(result.timings, "camera");

  std::vector<WorkingView> lifted;
  for (WorkingView& v : views) {
    const std::string reason = lift_view(v, rig.camera, options);
    if (reason.empty()) lifted.push_back(std::move(v));
    else skipped.push_back({v.obs->id, reason});
  }
  views = std::move(lifted);
  if (static_cast<int>(views.size()) < options.min_views) too_few_views(views.size(), options, skipped, "lifting the grid nodes");
  timer.lap(result.timings, "lift");

  rig.projector = calibrate_projector(views, options);
  timer.lap(result.timings, "projector");

  cv::Mat per_view;
  result.stereo_rms_px = stereo_refine(views, rig, options, per_view);
  for (int round = 0; round < options.outlier_rounds; ++round) {
    // Per-node errors at the pose the refinement holds for each view.
    std::vector<procam::DeviceErrors> errors;
    std::vector<double> all_cam, all_prj;
    for (WorkingView& v : views) {
      const RigidTransform pose = procam::refine_board_pose(rig, v.cam_from_board, v.board, v.cam, v.prj);
      v.cam_from_board = pose;
      errors.push_back(procam::reprojection_errors(rig, pose, v.board, v.cam, v.prj));
      all_cam.insert(all_cam.end(), errors.back().camera.begin(), errors.back().camera.end());
      all_prj.insert(all_prj.end(), errors.back().projector.begin(), errors.back().projector.end());
    }
    const double cam_limit = procam::outlier_threshold(all_cam, options.outlier_mad_factor, options.min_outlier_px);
    const double prj_limit = procam::outlier_threshold(all_prj, options.outlier_mad_factor, options.min_outlier_px);
    int removed = 0;
    for (size_t k = 0; k < views.size(); ++k) {
      WorkingView& v = views[k];
      size_t out = 0;
      for (size_t i = 0; i < v.board.size(); ++i) {
        if (errors[k].camera[i] > cam_limit || errors[k].projector[i] > prj_limit) continue;
        v.board[out] = v.board[i], v.cam[out] = v.cam[i], v.prj[out] = v.prj[i], ++out;
      }
      removed += static_cast<int>(v.board.size() - out);
      v.board.resize(out), v.cam.resize(out), v.prj.resize(out);
    }
    if (removed == 0) break;
    result.outliers_removed += removed;
    // The thresholds are global, so a view whose nodes are mostly wrong (a bad decode, a board
    // pose that does not fit) can lose nearly all of them: it leaves rather than reaching the
    // solver with too few points to fix its pose.
    std::vector<WorkingView> kept;
    for (WorkingView& v : views) {
      if (static_cast<int>(v.board.size()) >= options.min_nodes_per_view) {
        kept.push_back(std::move(v));
      } else {
        skipped.push_back({v.obs->id, "too few grid nodes left after outlier removal: " + std::to_string(v.board.size())});
      }
    }
    views = std::move(kept);
    if (static_cast<int>(views.size()) < options.min_views) too_few_views(views.size(), options, skipped, "outlier removal");
    result.stereo_rms_px = stereo_refine(views, rig, options, per_view);
  }
  result.planar_stereo_rms_px = result.stereo_rms_px;
  timer.lap(result.timings, "stereo");

  // Final joint refinement: the same model, plus (optionally) board points free to leave the
  // ideal plane under a prior, as a bent board needs.
  std::vector<procam::BundleView> bundle;
  for (WorkingView& v : views) {
    v.cam_from_board = procam::refine_board_pose(rig, v.cam_from_board, v.board, v.cam, v.prj);
    procam::BundleView b{v.cam_from_board, v.board, v.cam, v.prj, {}, {}};
    if (options.refine_with_corners) b.corner_board = options.board.corner_points(), b.corners = v.obs->corners;
    bundle.push_back(std::move(b));
  }
  procam::BundleOptions bundle_options;
  bundle_options.refine_points = options.refine_board_points;
  bundle_options.point_sigma = options.board_point_sigma;
  bundle_options.distortion_coefficients = options.distortion_coefficients;
  bundle_options.points_slide = options.board_points_slide;
  bundle_options.projector_weight = options.projector_weight;
  bundle_options.huber_px = options.huber_px;
  bundle_options.estimate_noise = options.estimate_noise_levels;
  bundle_options.board_shape_degree = options.board_shape_degree;
  const auto to_bundle = [](const ProcamCalibrationOptions::LensModel& lens) {
    return procam::BundleLens{lens.tangential, lens.fix_aspect_ratio, lens.fix_principal_point};
  };
  bundle_options.camera = to_bundle(options.camera_lens);
  bundle_options.projector = to_bundle(options.projector_lens);
  const procam::BundleResult adjusted = procam::bundle_adjust(rig, bundle, bundle_options);
  // calibrateCamera reports k3 even when it is fixed at 0: keep only the model's coefficients.
  rig.camera.distortion.resize(static_cast<size_t>(options.distortion_coefficients));
  rig.projector.distortion.resize(static_cast<size_t>(options.distortion_coefficients));
  result.stereo_rms_px = adjusted.stereo_rms_px;
  result.board_point_shift_rms = adjusted.point_shift_rms;
  result.noise = {adjusted.noise.node_px, adjusted.noise.corner_px, adjusted.noise.point};
  timer.lap(result.timings, "bundle adjustment");

  std::vector<double> all_cam, all_prj, all_board;
  for (size_t k = 0; k < views.size(); ++k) {
    WorkingView& v = views[k];
    v.cam_from_board = bundle[k].cam_from_board;
    v.board = bundle[k].board;
    const procam::DeviceErrors e = procam::reprojection_errors(rig, v.cam_from_board, v.board, v.cam, v.prj);
    v.errors.camera_rms_px = rms(e.camera);
    v.errors.projector_rms_px = rms(e.projector);
    v.errors.stereo_rms_px = std::sqrt(0.5 * (v.errors.camera_rms_px * v.errors.camera_rms_px +
                                              v.errors.projector_rms_px * v.errors.projector_rms_px));
    v.errors.nodes_used = static_cast<int>(v.board.size());
    all_cam.insert(all_cam.end(), e.camera.begin(), e.camera.end());
    all_prj.insert(all_prj.end(), e.projector.begin(), e.projector.end());
    for (int c = 0; c < v.errors.corners; ++c) all_board.push_back(v.errors.board_rms_px);
    result.nodes_used += v.errors.nodes_used;
    result.views.push_back(v.errors);
    result.cam_from_board.push_back(v.cam_from_board);
  }
  result.camera_rms_px = rms(all_cam);
  result.projector_rms_px = rms(all_prj);
  result.board_rms_px = rms(all_board);
  result.skipped = std::move(skipped);
  rig.check();
  return result;
}

std::string ProcamCalibration::summary() const {
  char text[256];
  std::snprintf(text, sizeof(text),
                "%zu views (%zu skipped), %d nodes (%d outliers removed), RMS board %.3f px, camera %.3f px, "
                "projector %.3f px, stereo %.3f px (planar board %.3f px)",
                views.size(), skipped.size(), nodes_used, outliers_removed, board_rms_px, camera_rms_px,
                projector_rms_px, stereo_rms_px, planar_stereo_rms_px);
  return text;
}

}  // namespace gridlight

// gridlight_procam_evaluate: calibrates rig-a from its board views and compares with the
// reference calibration.yml, printing every figure of issue 9's bars.
//
//   gridlight_procam_evaluate [DATA_DIR] [VIEWS] [name=value ...]
//
// name=value overrides options (sigma, points, white, window, mad, rounds, k, square, corners,
// homography, tangcam, tangprj, aspectcam, aspectprj, ppcam, ppprj, sb, subpix, pw, huber, slide,
// shape (board_shape_degree), noise (estimate_noise_levels));
// holdout=1 calibrates on all views but one and tests the rig on that one, in turn (see
// held_out_check); loo=1 also calibrates once per left-out view, to show how well these views
// fix each parameter; refnodes=1 replaces our decoded nodes by the reference's own correspondences
// (camImgPts, prjImgPts, with our checkerboard corners), which tells the solver's part of a
// difference from the node detection's; refsubset=1 keeps only those of our decoded nodes that
// the reference kept too (our positions, its selection); bent=N runs the bent-board study
// instead (bent_board_study.hpp: N synthetic draws of rig-a's layout on bent boards, each
// calibrated with the options given and compared with the truth; bentholdout=1 adds the
// held-out prediction of the truth and of the calibration; bentmotion=MM also moves each board
// between its two captures, MM sigma along its normal).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "gridlight/calibration/procam_calibration.hpp"
#include "gridlight/calibration/procam_folder.hpp"
#include "gridlight/calibration/rig_file.hpp"
#include "bent_board_study.hpp"
#include "held_out_prediction.hpp"
#include "rig_a_scan_check.hpp"

using namespace gridlight;

namespace {

// Calibrates on all views but one and tests the rig on that one, for each view in turn: the
// test depends on no reference and cannot be lowered by fitting more freely. The prediction is
// held_out_prediction.hpp's; the same nodes triangulated with the rig must also lie on a plane.
// The test nodes are the same for every variant (white-light level >= 0.6, nothing else);
// mislabelled ones land stripes (>= 20 px) off, so errors above 5 px are counted, not averaged.
void held_out_check(const std::string& dir, const std::vector<int>& ids, const ProcamCalibrationOptions& options) {
  const GridDecoder decoder(make_pattern(options.projector_size, options.canvas_size), options.decoder);
  std::vector<ProcamViewObservations> all;
  for (const ProcamViewImages& images : load_procam_views(dir, ids)) {
    ProcamViewObservations o;
    if (observe_procam_view(images, decoder, options, o).empty()) all.push_back(o);
  }
  std::vector<double> prediction, plane_rms, corner_rms, ray_gap, covered_prediction;
  int far = 0, total = 0, covered_far = 0, covered_total = 0;
  std::printf("held out | corners px | projector prediction px (RMS of <= 5 px, median, > 5 px) | plane mm\n");
  for (size_t k = 0; k < all.size(); ++k) {
    std::vector<ProcamViewObservations> subset = all;
    subset.erase(subset.begin() + static_cast<std::ptrdiff_t>(k));
    const RigCalibration rig = calibrate_procam(subset, {640, 480}, options).rig;
    const ProcamViewObservations& test = all[k];
    // Where the other views' nodes fall in each device: a held-out node is "covered" when the
    // rig was fitted to nodes near it in both (a stripe spacing in the projector, 20 px in the
    // camera); the rest tests how a model extrapolates past its data.
    std::vector<cv::Point2d> trained_cam, trained_prj;
    for (const ProcamViewObservations& o : subset) {
      for (const ProcamNode& n : o.nodes) {
        if (n.white_fraction >= 0.6) trained_cam.push_back(n.cam_px), trained_prj.push_back(n.prj_px);
      }
    }
    const auto near_any = [](const std::vector<cv::Point2d>& set, const cv::Point2d& p, double r) {
      for (const cv::Point2d& q : set) {
        if (std::abs(q.x - p.x) <= r && std::abs(q.y - p.y) <= r) return true;
      }
      return false;
    };
    const held_out::ViewPrediction predicted = held_out::predict_view(rig, test, options.board);
    corner_rms.push_back(predicted.corner_rms_px);
    const std::vector<double>& errors = predicted.errors;
    std::vector<double> inliers;
    std::vector<cv::Point3d> points;
    for (size_t i = 0; i < errors.size(); ++i) {
      const ProcamNode& n = *predicted.nodes[i];
      if (errors[i] <= 5.0) inliers.push_back(errors[i] * errors[i]);
      if (near_any(trained_prj, n.prj_px, 29.0) && near_any(trained_cam, n.cam_px, 20.0)) {
        ++covered_total;
        if (errors[i] <= 5.0) covered_prediction.push_back(errors[i] * errors[i]);
        else ++covered_far;
      }
      points.push_back(triangulate(rig, n.cam_px, n.prj_px));
      // How far the two rays miss each other, as pixels in both devices: the epipolar
      // consistency, which no board shape or pose enters.
      const cv::Point3d& X = points.back();
      const cv::Vec3d Xp = rig.prj_from_cam.apply(cv::Vec3d(X.x, X.y, X.z));
      const double ec = cv::norm(project(rig.camera, X) - n.cam_px);
      const double ep = cv::norm(project(rig.projector, cv::Point3d(Xp[0], Xp[1], Xp[2])) - n.prj_px);
      if (errors[i] <= 5.0) ray_gap.push_back(0.5 * (ec * ec + ep * ep));
    }
    const int off = static_cast<int>(errors.size() - inliers.size());
    far += off, total += static_cast<int>(errors.size());
    std::vector<double> sorted = errors;
    std::sort(sorted.begin(), sorted.end());
    double sum = 0.0;
    for (double e : inliers) sum += e;
    prediction.insert(prediction.end(), inliers.begin(), inliers.end());
    plane_rms.push_back(fit_plane(points).rms);
    std::printf("view %02d | %.3f | %.3f, %.3f, %d of %zu | %.3f\n", test.id, corner_rms.back(),
                std::sqrt(sum / std::max<size_t>(1, inliers.size())), sorted.empty() ? 0.0 : sorted[sorted.size() / 2],
                off, errors.size(), plane_rms.back());
  }
  auto root_mean_square = [](const std::vector<double>& v, bool squared) {
    double s = 0.0;
    for (double x : v) s += squared ? x : x * x;
    return v.empty() ? 0.0 : std::sqrt(s / static_cast<double>(v.size()));
  };
  std::printf("held-out summary: corners %.3f px, projector prediction %.3f px (%d of %d nodes > 5 px), "
              "triangulation %.3f px, plane %.3f mm\n",
              root_mean_square(corner_rms, false), root_mean_square(prediction, true), far, total,
              root_mean_square(ray_gap, true), root_mean_square(plane_rms, false));
  std::printf("held-out nodes the other views cover in both devices: projector prediction %.3f px (%d of %d nodes > 5 px)\n",
              root_mean_square(covered_prediction, true), covered_far, covered_total);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string data = argc > 1 ? argv[1] : GRIDLIGHT_DATA_DIR;
  const std::string dir = data + "/procam/rig-a";
  const std::vector<int> ids = parse_view_list(argc > 2 ? argv[2] : "1-8");
  const ProcamFolderInfo info = read_procam_folder_info(dir);
  ProcamCalibrationOptions options;
  options.board = info.board;
  options.projector_size = info.projector_size;
  options.canvas_size = cropped_canvas_size(info.projector_size);
  bool leave_one_out = false, reference_nodes = false, reference_subset = false, hold_out = false;
  int bent_draws = 0;
  double bent_motion = 0.0;
  bool bent_holdout = false;
  // Option overrides for studying the method: name=value after the data folder and view list.
  for (int a = 3; a < argc; ++a) {
    const std::string arg = argv[a];
    const size_t eq = arg.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = arg.substr(0, eq);
    const double value = std::stod(arg.substr(eq + 1));
    if (key == "sigma") options.board_point_sigma = value;
    else if (key == "points") options.refine_board_points = value != 0.0;
    else if (key == "white") options.min_white_fraction = value;
    else if (key == "window") options.white_window_px = static_cast<int>(value);
    else if (key == "mad") options.outlier_mad_factor = value;
    else if (key == "rounds") options.outlier_rounds = static_cast<int>(value);
    else if (key == "k") options.distortion_coefficients = static_cast<int>(value);
    else if (key == "square") options.board.square_size = value;
    else if (key == "loo") leave_one_out = value != 0.0;
    else if (key == "corners") options.refine_with_corners = value != 0.0;
    else if (key == "homography") options.homography_threshold_px = value;
    else if (key == "refnodes") reference_nodes = value != 0.0;
    else if (key == "refsubset") reference_subset = value != 0.0;
    else if (key == "holdout") hold_out = value != 0.0;
    else if (key == "bent") bent_draws = static_cast<int>(value);
    else if (key == "bentholdout") bent_holdout = value != 0.0;
    else if (key == "bentmotion") bent_motion = value;
    else if (key == "tangcam") options.camera_lens.tangential = value != 0.0;
    else if (key == "tangprj") options.projector_lens.tangential = value != 0.0;
    else if (key == "aspectcam") options.camera_lens.fix_aspect_ratio = value != 0.0;
    else if (key == "aspectprj") options.projector_lens.fix_aspect_ratio = value != 0.0;
    else if (key == "ppcam") options.camera_lens.fix_principal_point = value != 0.0;
    else if (key == "ppprj") options.projector_lens.fix_principal_point = value != 0.0;
    else if (key == "sb") options.sector_corner_detector = value != 0.0;
    else if (key == "subpix") options.corner_subpix_window = static_cast<int>(value);
    else if (key == "pw") options.projector_weight = value;
    else if (key == "huber") options.huber_px = value;
    else if (key == "shape") options.board_shape_degree = static_cast<int>(value);
    else if (key == "noise") options.estimate_noise_levels = value != 0.0;
    else if (key == "slide") options.board_points_slide = value != 0.0;
    else std::fprintf(stderr, "unknown option %s\n", key.c_str());
  }
  auto progress = [](const ProcamViewObservations& o, const std::string& reason) {
    std::printf("view %02d: %zu corners, %d nodes decoded %s\n", o.id, o.corners.size(), o.decoded_nodes,
                reason.c_str());
  };
  if (bent_draws > 0) {
    // The bent-board study alone (bent_board_study.hpp): synthetic, rig-a's layout.
    const GridDecoder decoder(make_pattern(options.projector_size, options.canvas_size), options.decoder);
    std::vector<ProcamViewObservations> observations;
    for (const ProcamViewImages& images : load_procam_views(dir, ids)) {
      ProcamViewObservations o;
      if (observe_procam_view(images, decoder, options, o).empty()) observations.push_back(std::move(o));
    }
    bent_board::run(observations, options, bent_draws, bent_holdout, bent_motion);
    return 0;
  }
  // The reference's own correspondences per view of its `sets` (views 1-8 of rig-a).
  const std::vector<std::vector<ProcamNode>> ref_nodes = rig_a_check::reference_nodes(dir);
  std::vector<std::vector<cv::Point2f>> ref_corners;  // our corners in the reference's views
  for (int k = 0; k < static_cast<int>(ref_nodes.size()); ++k) {
    ref_corners.push_back(find_board_corners(load_procam_views(dir, {k + 1})[0].white, options));
  }
  ProcamCalibration cal;
  if (reference_nodes) {
    std::vector<ProcamViewObservations> observations;
    for (size_t k = 0; k < ref_nodes.size(); ++k) {
      ProcamViewObservations o;
      o.id = static_cast<int>(k) + 1;
      o.corners = ref_corners[k];
      o.nodes = ref_nodes[k];
      o.decoded_nodes = static_cast<int>(o.nodes.size());
      progress(o, o.corners.empty() ? "no checkerboard" : "");
      if (!o.corners.empty()) observations.push_back(std::move(o));
    }
    cal = calibrate_procam(observations, info.camera_size, options);
  } else if (reference_subset) {
    // Our decoded nodes, but only those the reference kept (same projector pixel, views 1-8):
    // our node positions with the reference's node selection.
    const GridDecoder decoder(make_pattern(options.projector_size, options.canvas_size), options.decoder);
    std::vector<ProcamViewObservations> observations;
    for (const ProcamViewImages& images : load_procam_views(dir, ids)) {
      ProcamViewObservations o;
      const std::string reason = observe_procam_view(images, decoder, options, o);
      const size_t k = static_cast<size_t>(images.id - 1);
      std::vector<ProcamNode> kept;
      for (const ProcamNode& n : o.nodes) {
        if (k >= ref_nodes.size()) break;
        for (const ProcamNode& r : ref_nodes[k]) {
          if (cv::norm(r.prj_px - n.prj_px) < 0.5) {
            kept.push_back(n);
            break;
          }
        }
      }
      o.nodes = std::move(kept);
      progress(o, reason);
      if (reason.empty()) observations.push_back(std::move(o));
    }
    cal = calibrate_procam(observations, info.camera_size, options);
  } else {
    cal = calibrate_procam(load_procam_views(dir, ids), options, progress);
  }
  std::printf("%s\n%s\n", cal.summary().c_str(), cal.timings.summary().c_str());
  std::printf("noise levels weighed with: nodes %.3f px, corners %.3f px, board points %.3f mm; "
              "points moved %.3f mm RMS\n",
              cal.noise.node_px, cal.noise.corner_px, cal.noise.board_point, cal.board_point_shift_rms);
  for (const ProcamViewErrors& v : cal.views) {
    std::printf("view %02d board %.3f cam %.3f prj %.3f stereo %.3f nodes %d/%d/%d\n", v.id, v.board_rms_px,
                v.camera_rms_px, v.projector_rms_px, v.stereo_rms_px, v.nodes_used, v.nodes_bright, v.nodes_decoded);
  }
  for (const SkippedView& s : cal.skipped) std::printf("skipped %02d: %s\n", s.id, s.reason.c_str());
  const RigCalibration ref = load_rig(dir + "/calibration.yml").rig;
  const RigCalibration& ours = cal.rig;
  auto pct = [](double a, double b) { return 100.0 * (a - b) / b; };
  std::printf("camera    fx %.1f (ref %.1f, %+.2f%%) fy %.1f (ref %.1f, %+.2f%%) c (%.1f, %.1f) ref (%.1f, %.1f) |dc| %.1f px\n",
              ours.camera.fx, ref.camera.fx, pct(ours.camera.fx, ref.camera.fx), ours.camera.fy, ref.camera.fy,
              pct(ours.camera.fy, ref.camera.fy), ours.camera.cx, ours.camera.cy, ref.camera.cx, ref.camera.cy,
              std::hypot(ours.camera.cx - ref.camera.cx, ours.camera.cy - ref.camera.cy));
  std::printf("projector fx %.1f (ref %.1f, %+.2f%%) fy %.1f (ref %.1f, %+.2f%%) c (%.1f, %.1f) ref (%.1f, %.1f) |dc| %.1f px\n",
              ours.projector.fx, ref.projector.fx, pct(ours.projector.fx, ref.projector.fx), ours.projector.fy,
              ref.projector.fy, pct(ours.projector.fy, ref.projector.fy), ours.projector.cx, ours.projector.cy,
              ref.projector.cx, ref.projector.cy,
              std::hypot(ours.projector.cx - ref.projector.cx, ours.projector.cy - ref.projector.cy));
  const cv::Vec3d t = ours.prj_from_cam.t, tr = ref.prj_from_cam.t;
  const double angle = std::acos(std::min(1.0, t.dot(tr) / (cv::norm(t) * cv::norm(tr)))) * 180.0 / CV_PI;
  std::printf("T (%.1f, %.1f, %.1f) ref (%.1f, %.1f, %.1f): length %+.2f%%, direction %.2f deg\n", t[0], t[1], t[2],
              tr[0], tr[1], tr[2], pct(cv::norm(t), cv::norm(tr)), angle);
  std::printf("R differs by %.3f deg\n",
              rotation_angle_between(ours.prj_from_cam.R, ref.prj_from_cam.R) * 180.0 / CV_PI);
  // Scanning with each calibration: same nodes, triangulated by each rig, fitted.
  const PatternDescriptor pattern = make_pattern(options.projector_size, options.canvas_size);
  const auto sheet = rig_a_check::object_nodes(dir, 9, pattern);
  const auto cylinder = rig_a_check::object_nodes(dir, 10, pattern);
  PlaneFit planes[2];
  CylinderFit cylinders[2];
  for (int k = 0; k < 2; ++k) {
    const RigCalibration& rig = k == 0 ? ours : ref;
    planes[k] = fit_plane(rig_a_check::triangulate_nodes(rig, sheet));
    cylinders[k] = fit_cylinder(rig_a_check::triangulate_nodes(rig, cylinder));
    std::printf("%-9s view 09 plane RMS %.3f mm (%d of %zu nodes) | view 10 cylinder RMS %.3f mm, radius %.1f mm (%d of %zu nodes)\n",
                k == 0 ? "ours" : "reference", planes[k].rms, planes[k].inliers, sheet.size(), cylinders[k].rms,
                cylinders[k].radius, cylinders[k].inliers, cylinder.size());
    const rig_a_check::SheetFlatness flat = rig_a_check::sheet_flatness(rig_a_check::triangulate_nodes(rig, sheet));
    std::printf("%-9s view 09 over all nodes within 2 mm: RMS %.3f mm (%d nodes), of which a bowl %.3f mm\n",
                k == 0 ? "ours" : "reference", flat.rms_mm, flat.points, flat.bowl_mm);
  }
  const double scale = rig_a_check::scale_to_reference(dir, ours);
  std::printf("scale: our reconstruction / the reference's = %.4f\n", scale);
  // Where the reference's scale comes from: its final camera and board poses put the printed
  // checkerboard on the detected corners only with squares of this size.
  std::printf("checkerboard square the reference's own model implies (board %.1f mm):", options.board.square_size);
  std::vector<double> implied;
  for (size_t k = 0; k < ref_corners.size(); ++k) {
    if (ref_corners[k].empty()) continue;
    double rms_px = 0.0;
    const rig_a_check::ReferencePose pose = rig_a_check::reference_pose(dir, static_cast<int>(k));
    implied.push_back(rig_a_check::reference_square_size(pose, info.board, ref_corners[k], &rms_px));
    const double stated_px = rig_a_check::reference_corner_rms(pose, info.board, ref_corners[k], info.board.square_size);
    std::printf(" %.2f (%.2f px; %.2f px at %.0f)", implied.back(), rms_px, stated_px, info.board.square_size);
  }
  std::sort(implied.begin(), implied.end());
  const double implied_square = implied.empty() ? 0.0 : implied[implied.size() / 2];
  std::printf("; median %.2f mm\n", implied_square);

  // Issue 9's bars, one line each.
  // Two-sided bars compare |value| with the limit; one-sided ones (errors, "as good as") value.
  auto bar = [](const char* name, double value, double limit, const char* unit, bool two_sided = true) {
    const bool met = (two_sided ? std::abs(value) : value) <= limit;
    std::printf("  %-46s %8.3f %-4s (bar %s%.2f) %s\n", name, value, unit, two_sided ? "+-" : "<=", limit, met ? "met" : "MISSED");
  };
  auto worst = [](double a, double b) { return std::abs(a) > std::abs(b) ? a : b; };
  std::printf("bars:\n");
  bar("stereo RMS", cal.stereo_rms_px, 0.30, "px", false);
  bar("camera focal (worst of fx, fy)", worst(pct(ours.camera.fx, ref.camera.fx), pct(ours.camera.fy, ref.camera.fy)), 2.0, "%");
  bar("projector focal (worst of fx, fy)", worst(pct(ours.projector.fx, ref.projector.fx), pct(ours.projector.fy, ref.projector.fy)), 2.0, "%");
  bar("camera principal point", std::hypot(ours.camera.cx - ref.camera.cx, ours.camera.cy - ref.camera.cy), 10.0, "px");
  bar("projector principal point", std::hypot(ours.projector.cx - ref.projector.cx, ours.projector.cy - ref.projector.cy), 30.0, "px");
  bar("T length", pct(cv::norm(t), cv::norm(tr)), 3.0, "%");
  bar("T length at the reference's scale", pct(cv::norm(t) / scale, cv::norm(tr)), 3.0, "%");
  bar("T direction", angle, 2.0, "deg");
  bar("R", rotation_angle_between(ours.prj_from_cam.R, ref.prj_from_cam.R) * 180.0 / CV_PI, 1.0, "deg");
  bar("view 09 plane RMS vs reference", pct(planes[0].rms, planes[1].rms), 10.0, "%", false);
  bar("view 10 cylinder RMS vs reference", pct(cylinders[0].rms, cylinders[1].rms), 10.0, "%", false);
  bar("view 10 cylinder RMS vs reference, same scale", pct(cylinders[0].rms / scale, cylinders[1].rms), 10.0, "%", false);
  if (hold_out) held_out_check(dir, ids, options);
  if (leave_one_out) {
    // The observations are made once; each run leaves one view out.
    const GridDecoder decoder(make_pattern(options.projector_size, options.canvas_size), options.decoder);
    std::vector<ProcamViewObservations> all;
    for (const ProcamViewImages& images : load_procam_views(dir, ids)) {
      ProcamViewObservations o;
      if (observe_procam_view(images, decoder, options, o).empty()) all.push_back(o);
    }
    std::printf("leave one out | cam f, c | prj f, c | |T| | stereo px\n");
    for (size_t k = 0; k < all.size(); ++k) {
      std::vector<ProcamViewObservations> subset = all;
      subset.erase(subset.begin() + static_cast<std::ptrdiff_t>(k));
      const ProcamCalibration c = calibrate_procam(subset, {640, 480}, options);
      const RigCalibration& r = c.rig;
      std::printf("without %02d | %.1f %.1f, %.1f %.1f | %.1f %.1f, %.1f %.1f | %.1f | %.3f\n", all[k].id, r.camera.fx,
                  r.camera.fy, r.camera.cx, r.camera.cy, r.projector.fx, r.projector.fy, r.projector.cx, r.projector.cy,
                  cv::norm(r.prj_from_cam.t), c.stereo_rms_px);
    }
  }
  return 0;
}

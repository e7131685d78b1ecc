// gridlight_sl_evaluate: measures the decoder and the reconstruction on the real rig-a captures
// against the calibration's reference correspondences and prints one table row per view, then
// whether the boards' departure from a plane is the board's shape or the scan's error.
//
//   gridlight_sl_evaluate [DATA_DIR]

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/structured_light/grid_decoder.hpp"
#include "gridlight/structured_light/scanner.hpp"
#include "board_shape.hpp"
#include "shape_fit.hpp"
#include "rig_a_reference.hpp"

using namespace gridlight;

namespace {

// Prints board_shape's evidence for the rig-a board views: both correlations over the view pairs,
// then each view's plane RMS once the shape the other views show is subtracted.
void print_board_shape(const board_shape::Views& views) {
  using board_shape::Place;
  int pairs = 0;
  const double by_board = board_shape::median_correlation(views, Place::kBoard, 8.0, &pairs);
  std::printf("board shape: heights above each view's plane correlate between two views at the same place on the board "
              "(nodes within 8 mm) with median %.2f over %d view pairs, at the same camera pixel (within 6 px) with "
              "median %.2f, at the same projector pixel (within 10 px) with median %.2f\n",
              by_board, pairs, board_shape::median_correlation(views, Place::kImage, 6.0),
              board_shape::median_correlation(views, Place::kProjector, 10.0));
  for (const auto& [view, nodes] : views) {
    const board_shape::ShapeSubtracted s = board_shape::shape_subtracted(views, view, 10.0);
    std::printf("   view %02d: %d of %zu board nodes where the other views show the board: plane RMS %.3f mm, %.3f mm "
                "with their shape subtracted\n",
                view, s.nodes, nodes.size(), s.before_rms, s.after_rms);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::string data = argc > 1 ? argv[1] : GRIDLIGHT_DATA_DIR;
  const std::string debug_dir = argc > 2 ? argv[2] : "";  // writes decoded/missed overlays there
  const PatternDescriptor pattern = make_pattern({800, 600}, cropped_canvas_size({800, 600}));
  const LoadedRig loaded = load_rig(rig_a::dir(data) + "/calibration.yml");
  const std::vector<rig_a::ReferenceView> views = rig_a::load_reference(data, pattern);
  // Option overrides for tuning: name=value arguments after the data and debug folders.
  GridDecoderOptions options;
  for (int a = 3; a < argc; ++a) {
    const std::string arg = argv[a];
    const size_t eq = arg.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = arg.substr(0, eq);
    const double value = std::stod(arg.substr(eq + 1));
    if (key == "sigma") options.ridge_sigma_px = value;
    else if (key == "min_strength") options.min_ridge_strength = value;
    else if (key == "relative") options.relative_ridge_strength = value;
    else if (key == "anisotropy") options.ridge_anisotropy = value;
    else if (key == "gap") options.max_gap_px = static_cast<int>(value);
    else if (key == "tol") options.link_tolerance_px = value;
    else if (key == "min_samples") options.min_stripe_samples = static_cast<int>(value);
    else if (key == "fit") options.fit_radius_px = value;
    else if (key == "ratio") options.max_spacing_ratio = value;
    else if (key == "matches") options.min_code_matches = static_cast<int>(value);
    else if (key == "agreement") options.min_code_agreement = value;
    else if (key == "epi") options.max_epipolar_px = value;
    else if (key == "four_arms") options.require_four_arms = value != 0;
    else std::fprintf(stderr, "unknown option %s\n", key.c_str());
  }
  GridDecoder plain(pattern, options);
  GridDecoder with_rig(pattern, options);
  with_rig.set_rig(loaded.rig);
  const cv::Matx33d F = loaded.rig.fundamental();

  board_shape::Views board_heights;
  std::printf("view | ref | found<=1.5px | correct | cand | decoded(no rig) | epi<=1.5 (no rig) | decoded(rig) | amended | ms\n");
  for (const rig_a::ReferenceView& view : views) {
    const cv::Mat frame = cv::imread(rig_a::frame_path(data, view.view), cv::IMREAD_COLOR);
    const ScanResult raw = plain.decode(frame);
    const ScanResult res = with_rig.decode(frame);
    // Epipolar agreement of the decoder without the rig's help.
    std::vector<cv::Point2d> cam, prj;
    for (const GridNode& n : raw.nodes) cam.push_back(n.cam_px), prj.push_back(n.prj_px);
    const auto cu = undistort_pixels(loaded.rig.camera, cam);
    const auto pu = undistort_pixels(loaded.rig.projector, prj);
    int within = 0;
    std::vector<double> dist;
    for (size_t k = 0; k < cu.size(); ++k) {
      dist.push_back(epipolar_distance(F, cu[k], pu[k]));
      within += dist.back() <= 1.5;
    }
    std::sort(dist.begin(), dist.end());
    // Mean offset decoded - reference (a bias would show here).
    cv::Point2d bias(0, 0);
    int nb = 0;
    for (const rig_a::ReferenceNode& r : view.nodes)
      for (const GridNode& n : raw.nodes)
        if (n.col == r.col && n.row == r.row) bias += n.cam_px - r.cam_px, ++nb;
    if (nb) bias *= 1.0 / nb;
    int rig_within = 0;
    for (const GridNode& n : res.nodes) rig_within += n.epipolar_px <= 1.5;
    std::printf("   view %02d: with the rig %d of %d decoded nodes (%.1f%%) within 1.5 px of their epipolar line\n", view.view,
                rig_within, res.counts.decoded, 100.0 * rig_within / std::max(1, res.counts.decoded));
    std::printf("   view %02d: epipolar median %.2f px; offset to reference (%.2f, %.2f) px over %d\n", view.view,
                dist.empty() ? 0.0 : dist[dist.size() / 2], bias.x, bias.y, nb);
    const rig_a::ReferenceScore s = rig_a::score_against_reference(res, view);
    const rig_a::ReferenceScore s_raw = rig_a::score_against_reference(raw, view);
    if (!debug_dir.empty()) {
      cv::Mat out;
      cv::resize(frame, out, frame.size() * 2, 0, 0, cv::INTER_NEAREST);
      for (const GridNode& n : res.nodes) cv::circle(out, n.cam_px * 2, 3, cv::Scalar(255, 255, 255), 1);
      for (size_t k = 0; k < cu.size(); ++k)
        if (epipolar_distance(F, cu[k], pu[k]) > 1.5) {
          cv::circle(out, raw.nodes[k].cam_px * 2, 5, cv::Scalar(255, 0, 255), 2);
          char txt[32];
          std::snprintf(txt, sizeof(txt), "%d,%d", raw.nodes[k].col, raw.nodes[k].row);
          cv::putText(out, txt, raw.nodes[k].cam_px * 2 + cv::Point2d(4, -4), cv::FONT_HERSHEY_PLAIN, 0.8, cv::Scalar(255, 0, 255));
        }
      for (const rig_a::ReferenceNode& r : view.nodes) {
        bool hit = false;
        for (const GridNode& n : res.nodes) hit |= cv::norm(n.cam_px - r.cam_px) <= 1.5;
        if (!hit) cv::circle(out, r.cam_px * 2, 6, cv::Scalar(0, 0, 255), 2);
      }
      char name[64];
      std::snprintf(name, sizeof(name), "/eval_%02d.png", view.view);
      cv::imwrite(debug_dir + name, out);
    }
    // Reconstruction: board nodes = within 20 mm of the checkerboard plane (from the
    // white-light checkerboard pose, independent of the colour grid).
    ScanResult scanned = res;
    reconstruct(loaded.rig, ReconstructionOptions{}, scanned);
    const RigidTransform board = RigidTransform::from_rodrigues(view.board_rvec, view.board_tvec);
    const cv::Vec3d bn = board.R * cv::Vec3d(0, 0, 1);
    std::vector<cv::Point3d> on_board;
    double board_sum = 0.0;
    for (const GridNode& n : scanned.nodes) {
      if (!n.has_point()) continue;
      const double d = (cv::Vec3d(n.point) - board.t).dot(bn);
      if (std::abs(d) > 20.0) continue;
      on_board.push_back(n.point);
      board_sum += d * d;
    }
    const shape_fit::PlaneFit plane = shape_fit::fit_plane(on_board);
    board_heights[view.view] = board_shape::board_heights(scanned.nodes, board, 20.0);
    // The same triangulation applied to the reference nodes: how planar the calibration lets a
    // board be, whatever the decoder.
    ScanResult reference;
    for (const rig_a::ReferenceNode& r : view.nodes) {
      GridNode g;
      g.cam_px = r.cam_px;
      g.prj_px = r.prj_px;
      g.col = r.col;
      g.row = r.row;
      reference.nodes.push_back(g);
    }
    ReconstructionOptions ref_options;
    ref_options.depth_map = false;
    reconstruct(loaded.rig, ref_options, reference);
    std::vector<cv::Point3d> ref_points;
    for (const GridNode& g : reference.nodes)
      if (g.has_point()) ref_points.push_back(g.point);
    // Our nodes restricted to the reference's (col,row) set, for a like-for-like comparison.
    std::vector<cv::Point3d> ours_on_ref;
    for (const GridNode& n : scanned.nodes)
      for (const rig_a::ReferenceNode& r : view.nodes)
        if (n.has_point() && n.col == r.col && n.row == r.row) ours_on_ref.push_back(n.point);
    std::printf("   view %02d: reference nodes triangulated: plane RMS %.3f mm (%zu); ours at the same nodes %.3f mm (%zu)\n",
                view.view, shape_fit::fit_plane(ref_points).rms, ref_points.size(), shape_fit::fit_plane(ours_on_ref).rms,
                ours_on_ref.size());
    {
      // Residual structure: interior nodes (all four grid neighbours on the board) vs the rest,
      // and the share beyond 3 mm.
      std::map<std::pair<int, int>, cv::Point3d> by_label;
      for (const GridNode& n : scanned.nodes)
        if (n.has_point() && std::abs((cv::Vec3d(n.point) - board.t).dot(bn)) <= 20.0) by_label[{n.col, n.row}] = n.point;
      double si = 0, se = 0;
      int ni = 0, ne = 0, far = 0;
      for (const auto& [key, p] : by_label) {
        const double d = (cv::Vec3d(p) - plane.centroid).dot(plane.normal);
        const bool interior = by_label.count({key.first - 1, key.second}) && by_label.count({key.first + 1, key.second}) &&
                              by_label.count({key.first, key.second - 1}) && by_label.count({key.first, key.second + 1});
        if (interior) si += d * d, ++ni;
        else se += d * d, ++ne;
        far += std::abs(d) > 3.0;
      }
      // Per-node noise: distance (along the normal) of each interior node from the mean of its
      // four neighbours, scaled by 1/sqrt(1 + 1/4) for the neighbours' own noise.
      double sl = 0;
      int nl = 0;
      for (const auto& [key, p] : by_label) {
        auto a = by_label.find({key.first - 1, key.second}), b = by_label.find({key.first + 1, key.second});
        auto c = by_label.find({key.first, key.second - 1}), d = by_label.find({key.first, key.second + 1});
        if (a == by_label.end() || b == by_label.end() || c == by_label.end() || d == by_label.end()) continue;
        const cv::Vec3d mean = (cv::Vec3d(a->second) + cv::Vec3d(b->second) + cv::Vec3d(c->second) + cv::Vec3d(d->second)) * 0.25;
        const double r = (cv::Vec3d(p) - mean).dot(plane.normal);
        sl += r * r, ++nl;
      }
      std::printf("   view %02d: interior RMS %.3f mm (%d), edge RMS %.3f mm (%d), beyond 3 mm: %d, per-node noise %.3f mm\n", view.view,
                  std::sqrt(si / std::max(1, ni)), ni, std::sqrt(se / std::max(1, ne)), ne, far, std::sqrt(sl / std::max(1, nl) / 1.25));
    }
    std::printf("   view %02d: %zu board points, plane-fit RMS %.3f mm, RMS to checkerboard plane %.3f mm, %d triangles, %s\n",
                view.view, on_board.size(), plane.rms, std::sqrt(board_sum / std::max<size_t>(1, on_board.size())),
                scanned.counts.triangles, scanned.timings.summary().c_str());
    std::printf("%02d | %3d | %3d (%.1f%%) [raw %3d] | %3d (%.1f%%) [raw %3d] | %4d | %4d | %.1f%% | %4d | %3d | %.1f\n", view.view,
                s.reference, s.found, 100.0 * s.found / std::max(1, s.reference), s_raw.found, s.correct,
                100.0 * s.correct / std::max(1, s.found), s_raw.correct, res.counts.candidates, raw.counts.decoded,
                100.0 * within / std::max<size_t>(1, cu.size()), res.counts.decoded, res.counts.amended,
                res.timings.total());
  }
  print_board_shape(board_heights);
  for (int view : {9, 10, 11}) {
    const cv::Mat frame = cv::imread(rig_a::frame_path(data, view), cv::IMREAD_COLOR);
    const ScanResult raw = plain.decode(frame);
    if (!debug_dir.empty()) {
      cv::Mat out;
      cv::resize(frame, out, frame.size() * 2, 0, 0, cv::INTER_NEAREST);
      std::vector<cv::Point2d> c, p;
      for (const GridNode& n : raw.nodes) c.push_back(n.cam_px), p.push_back(n.prj_px);
      const auto cu2 = undistort_pixels(loaded.rig.camera, c);
      const auto pu2 = undistort_pixels(loaded.rig.projector, p);
      for (size_t k = 0; k < c.size(); ++k) {
        const double d = epipolar_distance(F, cu2[k], pu2[k]);
        cv::circle(out, c[k] * 2, 3, d <= 1.5 ? cv::Scalar(255, 255, 255) : cv::Scalar(0, 0, 255), d <= 1.5 ? 1 : 2);
        char txt[32];
        std::snprintf(txt, sizeof(txt), "%d,%d", raw.nodes[k].col, raw.nodes[k].row);
        if (raw.nodes[k].col % 3 == 0 && raw.nodes[k].row % 2 == 0)
          cv::putText(out, txt, c[k] * 2 + cv::Point2d(3, -3), cv::FONT_HERSHEY_PLAIN, 0.6, cv::Scalar(255, 255, 0));
      }
      {
        std::vector<double> d;
        for (size_t k = 0; k < c.size(); ++k) d.push_back(epipolar_distance(F, cu2[k], pu2[k]));
        std::sort(d.begin(), d.end());
        if (!d.empty())
          std::printf("view %d epipolar distance (no rig): median %.2f px, 90%% %.2f px, max %.2f px\n", view, d[d.size() / 2],
                      d[d.size() * 9 / 10], d.back());
      }
      for (int dc = -2; dc <= 2; ++dc)
        for (int dr = -3; dr <= 3; ++dr) {
          std::vector<cv::Point2d> ps;
          for (const GridNode& n : raw.nodes) ps.push_back(pattern.projector_pixel(std::clamp(n.col + dc, 0, 65), std::clamp(n.row + dr, 0, 65)));
          const auto pu3 = undistort_pixels(loaded.rig.projector, ps);
          int in = 0;
          for (size_t k = 0; k < c.size(); ++k) in += epipolar_distance(F, cu2[k], pu3[k]) <= 1.5;
          std::printf("view %d shift col %d row %d: %d of %zu within 1.5 px\n", view, dc, dr, in, c.size());
        }
      char name[64];
      std::snprintf(name, sizeof(name), "/eval_%02d.png", view);
      cv::imwrite(debug_dir + name, out);
    }
    const ScanResult res = view == 11 ? raw : with_rig.decode(frame);
    if (view == 9 || view == 10) {
      const cv::Mat roi = rig_a::load_mask(data, view);
      // View 10 sits ~2 px off the calibration's epipolar geometry (see docs), so it is scanned
      // with the epipolar test loosened to 4 px; view 9 with the defaults.
      GridDecoderOptions loose = options;
      if (view == 10) loose.max_epipolar_px = 4.0;
      ReconstructionOptions ro;
      if (view == 10) ro.max_reprojection_px = 4.0;
      ScanOptions so{loose, ro};
      Scanner scanner(pattern, loaded.rig, so);
      const ScanResult scan = scanner.scan(frame);
      std::vector<cv::Point3d> inside;
      for (const GridNode& n : scan.nodes) {
        const cv::Point p(cvRound(n.cam_px.x), cvRound(n.cam_px.y));
        if (n.has_point() && roi.at<uchar>(p) > 0) inside.push_back(n.point);
      }
      if (view == 9) {
        const shape_fit::PlaneFit plane = shape_fit::fit_plane(inside);
        std::printf("   view 09: %zu points inside objectROI09, plane-fit RMS %.3f mm (decoded %d, triangles %d)\n", inside.size(),
                    plane.rms, scan.counts.decoded, scan.counts.triangles);
      } else {
        const shape_fit::CylinderFit cyl = shape_fit::fit_cylinder(inside);
        std::printf("   view 10: %zu points inside objectROI10, cylinder radius %.1f mm, fit RMS %.3f mm (decoded %d, triangles %d)\n",
                    inside.size(), cyl.radius, cyl.rms, scan.counts.decoded, scan.counts.triangles);
      }
    }
    std::printf("%02d | cand %d | decoded %d (no rig %d) | amended %d | %s\n", view, res.counts.candidates,
                res.counts.decoded, raw.counts.decoded, res.counts.amended, res.timings.summary().c_str());
  }
  return 0;
}

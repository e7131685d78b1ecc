// gridlight_sl_evaluate: measures the decoder and the reconstruction on the real rig-a captures
// against the calibration's reference correspondences and prints one table row per view.
//
//   gridlight_sl_evaluate [DATA_DIR]

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <string>

#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/structured_light/grid_decoder.hpp"
#include "rig_a_reference.hpp"

using namespace gridlight;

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
    else std::fprintf(stderr, "unknown option %s\n", key.c_str());
  }
  GridDecoder plain(pattern, options);
  GridDecoder with_rig(pattern, options);
  with_rig.set_rig(loaded.rig);
  const cv::Matx33d F = loaded.rig.fundamental();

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
    for (size_t k = 0; k < cu.size(); ++k) within += epipolar_distance(F, cu[k], pu[k]) <= 1.5;
    const rig_a::ReferenceScore s = rig_a::score_against_reference(res, view);
    const rig_a::ReferenceScore s_raw = rig_a::score_against_reference(raw, view);
    if (!debug_dir.empty()) {
      cv::Mat out;
      cv::resize(frame, out, frame.size() * 2, 0, 0, cv::INTER_NEAREST);
      for (const GridNode& n : res.nodes) cv::circle(out, n.cam_px * 2, 3, cv::Scalar(255, 255, 255), 1);
      for (const rig_a::ReferenceNode& r : view.nodes) {
        bool hit = false;
        for (const GridNode& n : res.nodes) hit |= cv::norm(n.cam_px - r.cam_px) <= 1.5;
        if (!hit) cv::circle(out, r.cam_px * 2, 6, cv::Scalar(0, 0, 255), 2);
      }
      char name[64];
      std::snprintf(name, sizeof(name), "/eval_%02d.png", view.view);
      cv::imwrite(debug_dir + name, out);
    }
    std::printf("%02d | %3d | %3d (%.1f%%) [raw %3d] | %3d (%.1f%%) [raw %3d] | %4d | %4d | %.1f%% | %4d | %3d | %.1f\n", view.view,
                s.reference, s.found, 100.0 * s.found / std::max(1, s.reference), s_raw.found, s.correct,
                100.0 * s.correct / std::max(1, s.found), s_raw.correct, res.counts.candidates, raw.counts.decoded,
                100.0 * within / std::max<size_t>(1, cu.size()), res.counts.decoded, res.counts.amended,
                res.timings.total());
  }
  for (int view : {9, 10, 11}) {
    const cv::Mat frame = cv::imread(rig_a::frame_path(data, view), cv::IMREAD_COLOR);
    const ScanResult raw = plain.decode(frame);
    const ScanResult res = view == 11 ? raw : with_rig.decode(frame);
    std::printf("%02d | cand %d | decoded %d (no rig %d) | amended %d | %s\n", view, res.counts.candidates,
                res.counts.decoded, raw.counts.decoded, res.counts.amended, res.timings.summary().c_str());
  }
  return 0;
}

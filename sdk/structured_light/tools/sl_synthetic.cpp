// gridlight_sl_synthetic: the scan on virtual-rig frames against ground truth: the default thesis
// rig and scene (bunny before a backdrop, ~1 m), then a sweep of random scenes over pose, albedo,
// ambient light and noise.
//
//   gridlight_sl_synthetic [SWEEP_SCENES (default 20)] [DATA_DIR]

#include <cmath>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>

#include "gridlight/sim/scene_file.hpp"
#include "gridlight/structured_light/debug_image.hpp"
#include "gridlight/structured_light/scanner.hpp"
#include "synthetic_scenes.hpp"
#include "synthetic_truth.hpp"

using namespace gridlight;

namespace {

void report(const char* name, const synthetic::TruthScore& s, const ScanResult& r) {
  std::printf("%-28s visible %4d | decoded %4d | visible found %5.1f%% | correct %6.2f%% | median 3D error %.3f mm at %.0f mm | %s\n",
              name, s.visible, s.decoded, 100.0 * s.visible_decoded / std::max(1, s.visible),
              100.0 * s.correct / std::max(1, s.decoded), s.median_error_mm, s.median_depth_mm, r.timings.summary().c_str());
  for (const std::string& w : s.wrong) std::printf("    wrong: %s\n", w.c_str());
  for (const std::string& u : s.unlit) std::printf("    unlit: %s\n", u.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  const int sweep = argc > 1 ? std::atoi(argv[1]) : 20;
  const std::string data = argc > 2 ? argv[2] : GRIDLIGHT_DATA_DIR;
  const std::string debug_dir = argc > 3 ? argv[3] : "";  // frames and debug pictures go there
  const LoadedRig rig = sim::default_rig();
  const PatternDescriptor pattern = make_pattern(rig.rig.projector.image_size);
  const cv::Mat image = render_pattern(pattern);
  const Scanner scanner(pattern, rig.rig);

  const sim::LoadedScene scene = sim::parse_scene(sim::default_scene_text(), "default scene", data);
  {
    const sim::VirtualRig vr(rig.rig, scene.scene, synthetic::realistic(1));
    const sim::RenderedFrame frame = vr.render(image);
    const ScanResult r = scanner.scan(frame.image);
    report("default scene", synthetic::score(r, frame, pattern), r);
    if (!debug_dir.empty()) {
      cv::imwrite(debug_dir + "/synthetic_default.png", frame.image);
      cv::imwrite(debug_dir + "/synthetic_default_debug.png", draw_scan_debug(frame.image, r, pattern));
    }
  }

  {
    // The tracking issue's textured head scene (sdk/tracking's SyntheticWorld, same settings).
    const synthetic::SweepScene head = synthetic::head_scene(data);
    const sim::VirtualRig vr(rig.rig, head.scene, head.options);
    const sim::RenderedFrame frame = vr.render(image, {}, 2000000);
    const ScanResult r = scanner.scan(frame.image);
    report("textured head", synthetic::score(r, frame, pattern), r);
    // Peer: the decoder without the coarse ridge scale and the epipolar set decoding.
    ScanOptions fine;
    fine.decoder.wide_ridge_sigma_px = 0.0;
    fine.decoder.epipolar_decoding = false;
    const ScanResult rf = Scanner(pattern, rig.rig, fine).scan(frame.image);
    report("textured head (fine only)", synthetic::score(rf, frame, pattern), rf);
    auto on_head = [&](const ScanResult& res) {
      int n = 0;
      for (const GridNode& node : res.nodes) {
        const cv::Point p(static_cast<int>(std::lround(node.cam_px.x)), static_cast<int>(std::lround(node.cam_px.y)));
        if (cv::Rect(0, 0, frame.truth.surface_id.cols, frame.truth.surface_id.rows).contains(p))
          n += frame.truth.surface_id.at<int>(p) == 1;
      }
      return n;
    };
    std::printf("textured head: %d nodes on the head itself (fine only: %d)\n", on_head(r), on_head(rf));
    if (!debug_dir.empty()) {
      cv::imwrite(debug_dir + "/synthetic_head.png", frame.image);
      cv::imwrite(debug_dir + "/synthetic_head_debug.png", draw_scan_debug(frame.image, r, pattern));
    }
  }

  int total_visible = 0, total_found = 0, total_decoded = 0, total_correct = 0;
  std::vector<double> medians;
  const std::vector<synthetic::SweepScene> scenes = synthetic::sweep_scenes(sweep);
  for (int k = 0; k < sweep; ++k) {
    const synthetic::SweepScene& sw = scenes[k];
    const sim::VirtualRig vr(rig.rig, sw.scene, sw.options);
    const sim::RenderedFrame frame = vr.render(image, {}, k);
    const ScanResult r = scanner.scan(frame.image);
    const synthetic::TruthScore sc = synthetic::score(r, frame, pattern);
    report(sw.name.c_str(), sc, r);
    if (!debug_dir.empty()) {
      cv::imwrite(debug_dir + "/synthetic_sweep" + std::to_string(k) + ".png", frame.image);
      cv::imwrite(debug_dir + "/synthetic_sweep" + std::to_string(k) + "_debug.png", draw_scan_debug(frame.image, r, pattern));
    }
    total_visible += sc.visible, total_found += sc.visible_decoded, total_decoded += sc.decoded, total_correct += sc.correct;
    medians.push_back(sc.median_error_mm);
  }
  if (sweep > 0) {
    std::sort(medians.begin(), medians.end());
    std::printf("sweep of %d: visible found %.1f%% (%d of %d), correct %.2f%% (%d of %d), median of per-scene median 3D "
                "errors %.3f mm\n",
                sweep, 100.0 * total_found / std::max(1, total_visible), total_found, total_visible,
                100.0 * total_correct / std::max(1, total_decoded), total_correct, total_decoded, medians[medians.size() / 2]);
  }
  return 0;
}

// gridlight_sl_synthetic: the scan on virtual-rig frames against ground truth: the default thesis
// rig and scene (bunny before a backdrop, ~1 m), then a sweep of random scenes over pose, albedo,
// ambient light and noise.
//
//   gridlight_sl_synthetic [SWEEP_SCENES (default 20)] [DATA_DIR]

#include <cstdio>
#include <random>

#include <opencv2/imgcodecs.hpp>

#include "gridlight/sim/scene_file.hpp"
#include "gridlight/structured_light/debug_image.hpp"
#include "gridlight/structured_light/scanner.hpp"
#include "synthetic_truth.hpp"

using namespace gridlight;

namespace {

sim::VirtualRigOptions realistic(std::uint64_t seed) {
  sim::VirtualRigOptions o;
  o.camera.supersampling = 2;
  o.camera.defocus_sigma_px = 0.6f;
  o.camera.read_noise = 1.5f;
  o.camera.shot_noise = 3.0f;
  o.projector.defocus_sigma_px = 0.7f;
  o.ambient = 0.06f;
  o.seed = seed;
  return o;
}

void report(const char* name, const synthetic::TruthScore& s, const ScanResult& r) {
  std::printf("%-28s visible %4d | decoded %4d | visible found %5.1f%% | correct %6.2f%% | median 3D error %.3f mm at %.0f mm | %s\n",
              name, s.visible, s.decoded, 100.0 * s.visible_decoded / std::max(1, s.visible),
              100.0 * s.correct / std::max(1, s.decoded), s.median_error_mm, s.median_depth_mm, r.timings.summary().c_str());
  for (const std::string& w : s.wrong) std::printf("    wrong: %s\n", w.c_str());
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
    const sim::VirtualRig vr(rig.rig, scene.scene, realistic(1));
    const sim::RenderedFrame frame = vr.render(image);
    const ScanResult r = scanner.scan(frame.image);
    report("default scene", synthetic::score(r, frame, pattern), r);
    if (!debug_dir.empty()) {
      cv::imwrite(debug_dir + "/synthetic_default.png", frame.image);
      cv::imwrite(debug_dir + "/synthetic_default_debug.png", draw_scan_debug(frame.image, r, pattern));
    }
  }

  // Sweep: a plane, a sphere and a box at random poses, albedos, ambient light and noise.
  std::mt19937_64 rng(2026);
  auto uni = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  int total_visible = 0, total_found = 0, total_decoded = 0, total_correct = 0;
  std::vector<double> medians;
  for (int k = 0; k < sweep; ++k) {
    sim::Scene s;
    sim::SceneObject back;
    back.name = "backdrop";
    back.mesh = sim::make_plane(900, 700, 8, 8);
    back.world_from_object = RigidTransform::from_rodrigues({uni(-0.3, 0.3), uni(-0.3, 0.3), 0}, {0, 0, uni(1050, 1300)});
    const float a = static_cast<float>(uni(0.3, 0.95));
    back.albedo = {a * static_cast<float>(uni(0.8, 1.0)), a * static_cast<float>(uni(0.8, 1.0)), a};
    s.objects.push_back(back);
    sim::SceneObject obj;
    obj.name = "object";
    const int shape = k % 3;
    obj.mesh = shape == 0 ? sim::make_sphere(static_cast<float>(uni(60, 120)))
               : shape == 1 ? sim::make_box(static_cast<float>(uni(80, 180)), static_cast<float>(uni(80, 180)), static_cast<float>(uni(80, 180)))
                            : sim::make_cylinder(static_cast<float>(uni(50, 100)), static_cast<float>(uni(150, 250)));
    obj.world_from_object = RigidTransform::from_rodrigues({uni(-0.6, 0.6), uni(-0.6, 0.6), uni(-0.6, 0.6)},
                                                           {uni(-60, 60), uni(40, 160), uni(850, 1050)});
    const float b = static_cast<float>(uni(0.4, 0.95));
    obj.albedo = {b, b * static_cast<float>(uni(0.85, 1.0)), b * static_cast<float>(uni(0.85, 1.0))};
    s.objects.push_back(obj);
    sim::VirtualRigOptions o = realistic(100 + k);
    o.ambient = static_cast<float>(uni(0.0, 0.15));
    o.camera.read_noise = static_cast<float>(uni(0.5, 3.0));
    o.camera.shot_noise = static_cast<float>(uni(1.0, 5.0));
    o.camera.defocus_sigma_px = static_cast<float>(uni(0.3, 0.9));
    o.projector.brightness = static_cast<float>(uni(0.7, 1.0));
    const sim::VirtualRig vr(rig.rig, s, o);
    const sim::RenderedFrame frame = vr.render(image, {}, k);
    const ScanResult r = scanner.scan(frame.image);
    const synthetic::TruthScore sc = synthetic::score(r, frame, pattern);
    char name[64];
    std::snprintf(name, sizeof(name), "sweep %02d (%s)", k, shape == 0 ? "sphere" : shape == 1 ? "box" : "cylinder");
    report(name, sc, r);
    if (!debug_dir.empty()) {
      cv::imwrite(debug_dir + "/synthetic_sweep" + std::to_string(k) + ".png", frame.image);
      cv::imwrite(debug_dir + "/synthetic_sweep" + std::to_string(k) + "_debug.png", draw_scan_debug(frame.image, r, pattern));
    }
    total_visible += sc.visible, total_found += sc.visible_decoded, total_decoded += sc.decoded, total_correct += sc.correct;
    medians.push_back(sc.median_error_mm);
  }
  if (sweep > 0) {
    std::sort(medians.begin(), medians.end());
    std::printf("sweep of %d: visible found %.1f%%, correct %.2f%%, median of per-scene median 3D errors %.3f mm\n", sweep,
                100.0 * total_found / std::max(1, total_visible), 100.0 * total_correct / std::max(1, total_decoded),
                medians[medians.size() / 2]);
  }
  return 0;
}

// Scan speed: decode + triangulate (+ mesh and depth map) of one 640x480 frame, on one core.
//
// Frames: a virtual-rig frame of the rig-a calibration (640x480 camera, 800x600 projector) with a
// 1200x900-canvas pattern (18 x 13 px spacing, 44 x 46 stripes on the projector) on a board at
// ~1 m, which shows ~2000 nodes; and the densest real capture, rig-a view 07.

#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/sim/virtual_rig.hpp"
#include "gridlight/structured_light/scanner.hpp"

namespace gridlight {
namespace {

struct Setup {
  RigCalibration rig;
  PatternDescriptor pattern;
  cv::Mat frame;
};

const Setup& synthetic_setup() {
  static const Setup setup = [] {
    Setup s;
    s.rig = load_rig(std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/calibration.yml").rig;
    s.pattern = make_pattern(s.rig.projector.image_size, {1200, 900});
    sim::Scene scene;
    sim::SceneObject board;
    board.name = "board";
    board.mesh = sim::make_plane(900, 700, 4, 4);
    board.world_from_object = RigidTransform::from_rodrigues({0.15, -0.25, 0.0}, {-60, 0, 1000});
    board.albedo = {0.8f, 0.8f, 0.8f};
    scene.objects.push_back(board);
    sim::VirtualRigOptions o;
    o.camera.defocus_sigma_px = 0.6f;
    o.camera.read_noise = 1.5f;
    o.camera.shot_noise = 3.0f;
    o.projector.defocus_sigma_px = 0.7f;
    o.ambient = 0.06f;
    const sim::VirtualRig vr(s.rig, scene, o);
    s.frame = vr.render(render_pattern(s.pattern)).image;
    return s;
  }();
  return setup;
}

void scan_loop(benchmark::State& state, const Setup& s, const ScanOptions& options = {}) {
  cv::setNumThreads(1);
  const Scanner scanner(s.pattern, s.rig, options);
  ScanResult result;
  for (auto _ : state) {
    result = scanner.scan(s.frame);
    benchmark::DoNotOptimize(result.nodes.data());
  }
  state.counters["nodes"] = result.counts.decoded;
  state.counters["points"] = result.counts.triangulated;
  state.counters["candidates"] = result.counts.candidates;
}

void BM_ScanSynthetic640x480(benchmark::State& state) { scan_loop(state, synthetic_setup()); }
BENCHMARK(BM_ScanSynthetic640x480)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
// Peers measured in the same run, so the cost of the rig-only stages reads as a ratio on a
// loaded machine: without the coarse ridge scale, the epipolar set decoding and the node
// propagation (the decoder before they were added), and without the node propagation only.
void BM_ScanSynthetic640x480_FineScaleOnly(benchmark::State& state) {
  ScanOptions o;
  o.decoder.wide_ridge_sigma_px = 0.0;
  o.decoder.epipolar_decoding = false;
  o.decoder.node_propagation = false;
  scan_loop(state, synthetic_setup(), o);
}
BENCHMARK(BM_ScanSynthetic640x480_FineScaleOnly)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
void BM_ScanSynthetic640x480_NoPropagation(benchmark::State& state) {
  ScanOptions o;
  o.decoder.node_propagation = false;
  scan_loop(state, synthetic_setup(), o);
}
BENCHMARK(BM_ScanSynthetic640x480_NoPropagation)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_ScanRigAView07(benchmark::State& state) {
  static const Setup setup = [] {
    Setup s;
    s.rig = load_rig(std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/calibration.yml").rig;
    s.pattern = make_pattern({800, 600}, cropped_canvas_size({800, 600}));
    s.frame = cv::imread(std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/colorGrid07.png", cv::IMREAD_COLOR);
    return s;
  }();
  scan_loop(state, setup);
}
BENCHMARK(BM_ScanRigAView07)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace
}  // namespace gridlight

BENCHMARK_MAIN();

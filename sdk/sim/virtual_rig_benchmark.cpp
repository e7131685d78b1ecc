// Virtual rig speed: a 640x480 frame of the 70k-triangle bunny with 4x supersampling (2x2) on one
// core, the bar being < 1 s. Build caches (ray tables) are made once, outside the timed loop.
#include <benchmark/benchmark.h>

#include "gridlight/sim/scene_file.hpp"

namespace {

using namespace gridlight::sim;

void BM_RenderBunnyFrame(benchmark::State& state) {
  const auto rig = default_rig().rig;
  const LoadedScene scene = parse_scene(default_scene_text(), "default", GRIDLIGHT_DATA_DIR);
  size_t triangles = 0;
  for (const auto& o : scene.scene.objects) triangles += o.mesh.triangles.size();
  VirtualRigOptions options;
  options.camera.supersampling = static_cast<int>(state.range(0));
  options.camera.read_noise = 1.0f;
  options.camera.shot_noise = 2.0f;
  const VirtualRig vr(rig, scene.scene, options);
  const cv::Mat white(rig.projector.image_size, CV_8UC3, cv::Scalar::all(255));
  for (auto _ : state) {
    auto frame = vr.render(white);
    benchmark::DoNotOptimize(frame.image.data);
  }
  state.counters["triangles"] = static_cast<double>(triangles);
  state.counters["samples_per_pixel"] = static_cast<double>(options.camera.supersampling * options.camera.supersampling);
}
BENCHMARK(BM_RenderBunnyFrame)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();

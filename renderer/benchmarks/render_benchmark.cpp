// The speed bar: 640x480 camera background + a 20,000-triangle model + readback into a caller
// buffer, per frame, on whatever GL the machine has (llvmpipe on CI). Prints GL_RENDERER.
//
//   build-gl/benchmarks/renderer_benchmark [--benchmark_filter=...]

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>

#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "gridlight/mesh/triangle_mesh.hpp"
#include "gridlight/renderer/renderer.hpp"

namespace {

using namespace gridlight;

CameraFrame make_frame() {
  CameraFrame frame;
  frame.intrinsics.image_size = {640, 480};
  frame.intrinsics.fx = 520.0;
  frame.intrinsics.fy = 518.0;
  frame.intrinsics.cx = 319.97;
  frame.intrinsics.cy = 241.3;
  frame.image = cv::imread(GRIDLIGHT_DATA_DIR "/images/opencv_samples/left01.jpg", cv::IMREAD_COLOR);
  if (frame.image.empty()) frame.image = cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 120, 150));
  return frame;
}

// CPU time of the whole process, llvmpipe's rasteriser threads included (Google Benchmark's CPU
// column is the calling thread only). Unlike wall time it does not depend on what else the
// machine runs.
double process_cpu_ms() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return (u.ru_utime.tv_sec + u.ru_stime.tv_sec) * 1e3 + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e3;
}

// args: backend (0 egl, 1 osmesa), msaa samples, model (0: 20k-triangle sphere, 1: bunny 69k)
void BM_Frame(benchmark::State& state) {
  RendererOptions options;
  options.backend = state.range(0) == 0 ? GlBackend::kEgl : GlBackend::kOsMesa;
  options.msaa_samples = static_cast<int>(state.range(1));
  Renderer renderer(options);
  TriangleMesh mesh;
  cv::Matx44d world_from_model = cv::Matx44d::eye();
  if (state.range(2) == 0) {
    mesh = make_sphere(20000, cv::Scalar(60, 160, 230));
    for (int i = 0; i < 3; ++i) world_from_model(i, i) = 0.25;
  } else {
    mesh = load_mesh(GRIDLIGHT_DATA_DIR "/meshes/stanford_bunny/bun_zipper.ply");
    for (int i = 0; i < 3; ++i) world_from_model(i, i) = 3.0;
    world_from_model(1, 1) = -3.0;  // the bunny is y-up; OpenCV world here is y-down
    world_from_model(1, 3) = 0.3;
  }
  renderer.add_object(mesh, Material::phong(cv::Scalar(60, 160, 230)), world_from_model);
  CameraFrame frame = make_frame();
  frame.cam_from_world = RigidTransform::from_rodrigues({0.2, 0.3, 0.0}, {0.0, 0.0, 1.2});
  std::vector<unsigned char> buffer(640 * 480 * 3);
  static std::string printed;
  const std::string label = renderer.backend_name() + ", " + renderer.gl_renderer();
  if (printed != label) {
    // llvmpipe rasterises on LP_NUM_THREADS threads, by default one per CPU.
    const char* lp_threads = std::getenv("LP_NUM_THREADS");
    std::printf("GL_RENDERER: %s (%s, GL %s); LP_NUM_THREADS %s, %u CPUs\n", renderer.gl_renderer().c_str(),
                renderer.backend_name().c_str(), renderer.gl_version().c_str(), lp_threads ? lp_threads : "unset",
                std::thread::hardware_concurrency());
    printed = label;
  }
  for (int i = 0; i < 5; ++i) {  // shader variants compile on first use
    renderer.render(frame);
    renderer.read_pixels(buffer.data(), PixelFormat::kBgr8);
  }
  const double cpu_start = process_cpu_ms();
  for (auto _ : state) {
    renderer.render(frame);
    renderer.read_pixels(buffer.data(), PixelFormat::kBgr8);
    benchmark::DoNotOptimize(buffer.data());
  }
  state.counters["process_cpu_ms"] = (process_cpu_ms() - cpu_start) / static_cast<double>(state.iterations());
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["triangles"] = static_cast<double>(mesh.triangles.size());
  state.SetLabel(label + ", msaa " + std::to_string(renderer.msaa_samples()));
}

}  // namespace

BENCHMARK(BM_Frame)
    ->ArgNames({"osmesa", "msaa", "bunny"})
    ->Args({0, 4, 0})
    ->Args({0, 0, 0})
    ->Args({1, 4, 0})
    ->Args({1, 0, 0})
    ->Args({0, 4, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK_MAIN();

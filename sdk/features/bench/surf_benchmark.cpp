// surf_benchmark: detect + describe time of gridlight::Surf (hessian 400, one thread) against
// cv::SIFT(1000) and cv::ORB(1000) measured in the same run, on the issue-4 speed frames:
//   graf      oxford/graf/img1 resized to 640x480 (INTER_AREA), textured, ~2000 keypoints
//   lightgrid procam/rig-a/lightGrid11.png, 640x480, weakly textured
//   box_scene images/opencv_samples/box_in_scene.png, 512x384
// Report medians (the machine is shared and noisy):
//   build/benchmarks/surf_benchmark --benchmark_repetitions=10 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "gridlight/features/surf.hpp"

namespace {

cv::Mat load(const std::string& relative, bool to_640x480) {
  const std::string path = std::string(GRIDLIGHT_DATA_DIR) + "/" + relative;
  cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (image.empty()) {
    std::fprintf(stderr, "surf_benchmark: cannot read %s\n", path.c_str());
    std::exit(2);
  }
  if (to_640x480) cv::resize(image, image, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
  return image;
}

const cv::Mat& frame(int which) {
  static const cv::Mat graf = load("oxford/graf/img1.ppm", true);
  static const cv::Mat lightgrid = load("procam/rig-a/lightGrid11.png", false);
  static const cv::Mat box_scene = load("images/opencv_samples/box_in_scene.png", false);
  return which == 0 ? graf : which == 1 ? lightgrid : box_scene;
}

void run(benchmark::State& state, cv::Feature2D& detector) {
  const cv::Mat& image = frame(static_cast<int>(state.range(0)));
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  detector.detectAndCompute(image, cv::noArray(), keypoints, descriptors);  // warm-up
  for (auto _ : state) {
    detector.detectAndCompute(image, cv::noArray(), keypoints, descriptors);
    benchmark::DoNotOptimize(descriptors.data);
  }
  state.counters["keypoints"] = static_cast<double>(keypoints.size());
}

void BM_GridlightSurf(benchmark::State& state) {
  gridlight::SurfOptions options;
  options.hessian_threshold = 400;
  cv::Ptr<gridlight::Surf> surf = gridlight::Surf::create(options);
  run(state, *surf);
  // Where the time goes, from the last iteration.
  for (const auto& stage : surf->last_stats().timings.stages) state.counters[stage.stage + "_ms"] = stage.milliseconds;
}

void BM_OpenCvSift(benchmark::State& state) {
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(1000);
  run(state, *sift);
}

void BM_OpenCvOrb(benchmark::State& state) {
  cv::Ptr<cv::ORB> orb = cv::ORB::create(1000);
  run(state, *orb);
}

// Arguments: 0 = graf 640x480, 1 = lightGrid11, 2 = box_in_scene.
BENCHMARK(BM_GridlightSurf)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenCvSift)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenCvOrb)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  // One core for everybody: OpenCV would otherwise spread SIFT and ORB over all cores.
  cv::setNumThreads(1);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

// Tracking speed on one core, 640x480 (the thesis camera on the virtual rig, the head scene):
//  - FullTrack: every frame detected, matched and posed (SURF + 2-NN ratio + P3P RANSAC + LM);
//               FullTrackWithoutQuarterTurns: the same with the map descriptors at one turn only.
//  - KltTrack:  the same sequence in order with KLT between detections (a detection at least every
//               8 frames and whenever the inliers drop).
//  - KltGrowthTrack: KltTrack with map growth (keyframes triangulated into the map).
//  - LostFrames: frames of pure noise (nothing to match), each a full detection as from LOST, with
//               the seeds from clustered candidates (the default) and without: what a frame that
//               finds no pose costs.
//  - OrbBaseline: the OpenCV peer, cv::ORB(1000) + BFMatcher Hamming 2-NN ratio + solvePnPRansac,
//               against an ORB map anchored on the same depth.
// Frames are rendered before timing. Each benchmark reports the median per-frame time
// ("median_cpu_ms": this thread's CPU time; "median_wall_ms" too, meaningful on an idle machine); the ratios to the baseline are printed at the end of the run.
#include <benchmark/benchmark.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/features2d.hpp>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "gridlight/tracking/session.hpp"
#include "synthetic_sequences.hpp"

namespace {

using namespace gridlight;
using namespace gridlight::tracking_testing;
using Clock = std::chrono::steady_clock;

// This thread's CPU time: with OpenCV and SURF on one thread it is the one-core cost, and unlike
// wall time it does not grow when the machine is shared with other jobs.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

struct Fixture {
  std::unique_ptr<SyntheticWorld> world;
  sim::RenderedFrame reference;
  std::vector<cv::Mat> frames;  // 60 consecutive frames of the 300-frame orbit (~0.3 deg per frame)
  std::vector<cv::Mat> noise;   // 30 frames of the noise sequence
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    x.world = std::make_unique<SyntheticWorld>(GRIDLIGHT_DATA_DIR, 1);
    x.reference = x.world->reference();
    const auto plan = x.world->plan(SequenceKind::kOrbit, 300);
    for (int i = 0; i < 60; ++i) x.frames.push_back(x.world->render(plan, SequenceKind::kOrbit, i).image);
    const auto noise = x.world->plan(SequenceKind::kNoise, 30);
    for (int i = 0; i < 30; ++i) x.noise.push_back(x.world->render(noise, SequenceKind::kNoise, i).image);
    return x;
  }();
  return f;
}

std::map<std::string, double>& medians() {
  static std::map<std::string, double> m;
  return m;
}

// Per benchmark, the wall-clock time of each timing stage over the frames posed by KLT and over
// those posed by a detection: where a frame's time goes.
using StageSamples = std::map<std::string, std::vector<double>>;
std::map<std::string, std::map<std::string, StageSamples>>& stage_samples() {
  static std::map<std::string, std::map<std::string, StageSamples>> s;
  return s;
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

void report(benchmark::State& state, const std::string& name, const std::vector<double>& ms,
            const std::vector<double>& wall, int posed) {
  const double m = median(ms);
  medians()[name] = m;
  state.counters["median_cpu_ms"] = m;
  state.counters["median_wall_ms"] = median(wall);
  state.counters["posed_fraction"] = static_cast<double>(posed) / ms.size();
}

void track_sequence(benchmark::State& state, bool klt, const std::string& name, bool previous = false,
                    bool growth = false, bool noise = false, bool cluster = true, bool quarter_turns = true,
                    bool appearance = true) {
  const Fixture& f = fixture();
  SessionOptions o;
  o.tracker.klt.enabled = klt;
  o.tracker.growth.enabled = growth;
  o.tracker.independent = !klt;
  if (previous) {
    // The pipeline before guided matching from a weak seed: one guided round, OpenCV's 20 LM
    // iterations; measured beside the current one to give the new stages' cost.
    o.tracker.pose.weak_seed_guided = false;
    o.tracker.pose.guided_rounds = 1;
    o.tracker.pose.lm_iterations = 20;
    o.tracker.pose.cluster_seed = false;
  }
  o.tracker.pose.cluster_seed = o.tracker.pose.cluster_seed && cluster;
  o.tracker.pose.quarter_turns = quarter_turns;
  o.tracker.pose.appearance_check = appearance;
  Session session(f.world->rig(), o, [&](const cv::Mat&) { return f.world->ground_truth_scan(); });
  session.scan(f.reference.image, f.reference.image);
  std::vector<double> ms, wall;
  int posed = 0;
  for (auto _ : state) {
    session.reset();
    for (const cv::Mat& frame : noise ? f.noise : f.frames) {
      const double c0 = thread_cpu_ms();
      const auto t0 = Clock::now();
      const FrameResult r = session.track(frame);
      wall.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      ms.push_back(thread_cpu_ms() - c0);
      posed += r.has_pose();
      if (r.has_pose()) {
        StageSamples& samples = stage_samples()[name][to_string(r.source)];
        for (const auto& stage : r.timings.stages) samples[stage.stage].push_back(stage.milliseconds);
      }
      benchmark::DoNotOptimize(r.inliers);
    }
  }
  report(state, name, ms, wall, posed);
}

void BM_FullTrack(benchmark::State& state) { track_sequence(state, false, "full"); }
void BM_KltTrack(benchmark::State& state) { track_sequence(state, true, "klt"); }
void BM_KltGrowthTrack(benchmark::State& state) { track_sequence(state, true, "klt_growth", false, true); }
void BM_FullTrackPrevious(benchmark::State& state) { track_sequence(state, false, "full_previous", true); }
void BM_LostFrames(benchmark::State& state) { track_sequence(state, false, "lost", false, false, true); }
void BM_FullTrackWithoutQuarterTurns(benchmark::State& state) {
  track_sequence(state, false, "full_no_quarter_turns", false, false, false, true, false);
}
// The appearance check's cost (step 3e): the same track without it.
void BM_FullTrackWithoutAppearance(benchmark::State& state) {
  track_sequence(state, false, "full_no_appearance", false, false, false, true, true, false);
}
void BM_LostFramesWithoutClusters(benchmark::State& state) {
  track_sequence(state, false, "lost_no_cluster", false, false, true, false);
}

void BM_OrbBaseline(benchmark::State& state) {
  const Fixture& f = fixture();
  auto orb = cv::ORB::create(1000);
  const SurfaceMap map = build_surface_map(f.reference.image, f.world->ground_truth_scan(), f.world->rig().camera, *orb);
  const cv::Mat K(map.camera.K()), dist = map.camera.distortion_mat();
  cv::BFMatcher matcher(cv::NORM_HAMMING);
  std::vector<double> ms, wall;
  int posed = 0;
  for (auto _ : state) {
    for (const cv::Mat& frame : f.frames) {
      const double c0 = thread_cpu_ms();
      const auto t0 = Clock::now();
      cv::Mat grey;
      cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
      std::vector<cv::KeyPoint> kps;
      cv::Mat desc;
      orb->detectAndCompute(grey, cv::noArray(), kps, desc);
      std::vector<std::vector<cv::DMatch>> knn;
      matcher.knnMatch(desc, map.descriptors, knn, 2);
      std::vector<cv::Point3f> obj;
      std::vector<cv::Point2f> img;
      for (const auto& m : knn) {
        if (m.size() == 2 && m[0].distance < 0.7f * m[1].distance) {
          obj.push_back(map.points[m[0].trainIdx]);
          img.push_back(kps[m[0].queryIdx].pt);
        }
      }
      cv::Mat rvec, tvec, inliers;
      bool ok = obj.size() >= 6 && cv::solvePnPRansac(obj, img, K, dist, rvec, tvec, false, 300, 3.0f, 0.999, inliers,
                                                      cv::SOLVEPNP_AP3P);
      wall.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      ms.push_back(thread_cpu_ms() - c0);
      posed += ok && inliers.rows >= 15;
    }
  }
  report(state, "orb", ms, wall, posed);
}

BENCHMARK(BM_FullTrack)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_KltTrack)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_KltGrowthTrack)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_OrbBaseline)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_FullTrackPrevious)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_FullTrackWithoutQuarterTurns)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_FullTrackWithoutAppearance)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_LostFrames)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_LostFramesWithoutClusters)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // one core: no OpenCV worker threads either
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  const auto& m = medians();
  if (m.count("full") && m.count("klt") && m.count("orb")) {
    std::printf("median CPU time per frame: full %.2f ms (bar 12), KLT %.2f ms (bar 3), ORB baseline %.2f ms\n", m.at("full"),
                m.at("klt"), m.at("orb"));
    std::printf("ratio to the ORB baseline: full %.2fx, KLT %.2fx\n", m.at("full") / m.at("orb"), m.at("klt") / m.at("orb"));
  }
  if (m.count("klt_growth") && m.count("klt") && m.count("orb")) {
    std::printf("KLT with map growth: %.2f ms, %.2fx the ORB baseline (%.2fx KLT without growth)\n", m.at("klt_growth"),
                m.at("klt_growth") / m.at("orb"), m.at("klt_growth") / m.at("klt"));
  }
  if (m.count("full") && m.count("full_previous") && m.count("orb")) {
    std::printf("without the weak-seed and cluster stages, one guided round and 20 LM iterations: full %.2f ms, %.2fx the ORB "
                "baseline (current / previous %.2fx)\n", m.at("full_previous"), m.at("full_previous") / m.at("orb"),
                m.at("full") / m.at("full_previous"));
  }
  if (m.count("full") && m.count("full_no_quarter_turns") && m.count("orb")) {
    std::printf("map descriptors at one turn only: full %.2f ms, %.2fx the ORB baseline (with / without quarter turns "
                "%.2fx)\n", m.at("full_no_quarter_turns"), m.at("full_no_quarter_turns") / m.at("orb"),
                m.at("full") / m.at("full_no_quarter_turns"));
  }
  if (m.count("full") && m.count("full_no_appearance") && m.count("orb")) {
    std::printf("without the appearance check: full %.2f ms, %.2fx the ORB baseline (with / without %.2fx)\n",
                m.at("full_no_appearance"), m.at("full_no_appearance") / m.at("orb"),
                m.at("full") / m.at("full_no_appearance"));
  }
  if (m.count("lost") && m.count("lost_no_cluster") && m.count("orb")) {
    std::printf("a frame with nothing to match (noise, as from LOST): %.2f ms, %.2fx the ORB baseline; without the "
                "cluster stage %.2f ms (%.2fx with / without)\n", m.at("lost"), m.at("lost") / m.at("orb"),
                m.at("lost_no_cluster"), m.at("lost") / m.at("lost_no_cluster"));
  }
  for (const char* name : {"full", "klt"}) {
    for (const auto& [source, samples] : stage_samples()[name]) {
      std::printf("%s, frames posed by %s: median ms per stage (wall clock):", name, source.c_str());
      for (const auto& [stage, ms] : samples) std::printf(" %s %.3f (%zu)", stage.c_str(), median(ms), ms.size());
      std::printf("\n");
    }
  }
  return 0;
}

// What the C ABI adds to a tracked frame: the same pre-rendered frames (the virtual rig's default
// scene, 640x480 BGR8, a 60-frame orbit) go through a gridlight::Session (C++) and a
// gridlight_session (C ABI), built from the same rig, options and scan. Each frame is tracked by
// both, one right after the other, and which goes first alternates per frame so that neither
// always finds the frame warm in the cache. The two sessions see the same sequence, so their
// trackers do the same work frame by frame.
//
// Reported ("median_*" are this thread's CPU time per tracked frame; OpenCV is kept on the
// calling thread so that the thread CPU time is the whole cost):
//   median_cpp_ms, median_c_ms      the medians over all frames of each path;
//   overhead_pct                    100 * (median_c / median_cpp - 1);
//   paired_overhead_pct             the median over frames of 100 * (c / cpp - 1), the same frame
//                                   in the same tracking state on both sides;
//   total_overhead_pct              100 * (sum of c / sum of cpp - 1): the cost over the whole
//                                   sequence (the frame medians alone are fragile: the per-frame
//                                   times are bimodal, KLT frames against detection frames);
//   rejected_call_us                the median CPU time of a C call refused by the session (a
//                                   frame one pixel too narrow): validation, exception, message;
//                                   more than the boundary costs a successful call.
// The bar: overhead < 1%. Run on one core: taskset -c 1 build/benchmarks/capi_overhead_benchmark
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "gridlight/gridlight.h"
#include "gridlight/sim/scene_file.hpp"
#include "gridlight/sim/trajectory.hpp"
#include "gridlight/structured_light/pattern.hpp"
#include "gridlight/tracking/session.hpp"

namespace {

using namespace gridlight;

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

void check(int32_t status, const char* what) {
  if (status != GRIDLIGHT_OK) throw std::runtime_error(std::string(what) + ": " + gridlight_last_error_message());
}

gridlight_image_view view_of(const cv::Mat& bgr) {
  return {bgr.data, bgr.cols, bgr.rows, static_cast<int32_t>(bgr.step[0]), GRIDLIGHT_PIXEL_BGR8, 0.0};
}

// Frames rendered once, through the C ABI's virtual rig (the frames the C sample tracks).
struct Frames {
  RigCalibration rig;
  cv::Mat pattern, reference;
  std::vector<cv::Mat> sequence;
};

cv::Mat render(gridlight_virtual_rig* vr, int32_t what, const RigidTransform* pose, uint64_t index) {
  cv::Mat img(480, 640, CV_8UC3);
  gridlight_pose p;
  if (pose) {
    for (int i = 0; i < 9; ++i) p.rotation[i] = pose->R.val[i];
    for (int i = 0; i < 3; ++i) p.translation[i] = pose->t[i];
  }
  check(gridlight_virtual_rig_render(vr, what, pose ? &p : nullptr, index, img.data, img.total() * 3,
                                     static_cast<int32_t>(img.step[0])),
        "gridlight_virtual_rig_render");
  return img;
}

const Frames& frames() {
  static const Frames f = [] {
    Frames out;
    out.rig = sim::default_rig().rig;
    gridlight_rig* rig = nullptr;
    gridlight_virtual_rig* vr = nullptr;
    check(gridlight_rig_create_default(&rig), "gridlight_rig_create_default");
    check(gridlight_virtual_rig_create(rig, nullptr, &vr), "gridlight_virtual_rig_create");
    out.pattern = render(vr, GRIDLIGHT_PROJECT_PATTERN, nullptr, 0);
    out.reference = render(vr, GRIDLIGHT_PROJECT_WHITE, nullptr, 1);
    sim::OrbitOptions orbit;
    orbit.frames = 60;
    orbit.yaw_amplitude_rad = 0.05;
    orbit.pitch_amplitude_rad = 0.03;
    for (const auto& p : sim::orbit_trajectory({0, 0, 1050}, orbit)) {
      out.sequence.push_back(render(vr, GRIDLIGHT_PROJECT_WHITE, &p.cam_from_world, 10 + out.sequence.size()));
    }
    gridlight_virtual_rig_destroy(vr);
    gridlight_rig_destroy(rig);
    return out;
  }();
  return f;
}

struct Figures {
  double cpp_ms = 0, c_ms = 0, paired_pct = 0, total_pct = 0, rejected_us = 0;
  int frames = 0, posed = 0, mismatched = 0;
};
Figures g_figures;

void BM_TrackCppAndC(benchmark::State& state) {
  const Frames& f = frames();
  Session cpp(f.rig, make_pattern(f.rig.projector.image_size), SessionOptions{});
  cpp.scan(f.pattern, f.reference);
  gridlight_rig* rig = nullptr;
  gridlight_session* c = nullptr;
  check(gridlight_rig_create_default(&rig), "gridlight_rig_create_default");
  check(gridlight_session_create(rig, nullptr, &c), "gridlight_session_create");
  const gridlight_image_view p = view_of(f.pattern), ref = view_of(f.reference);
  check(gridlight_session_scan(c, &p, &ref, nullptr, nullptr), "gridlight_session_scan");

  std::vector<double> cpp_ms, c_ms, paired;
  int posed = 0, mismatched = 0;
  for (auto _ : state) {
    cpp.reset();
    check(gridlight_session_reset(c), "gridlight_session_reset");
    for (size_t i = 0; i < f.sequence.size(); ++i) {
      const cv::Mat& frame = f.sequence[i];
      const gridlight_image_view v = view_of(frame);
      FrameResult a;
      gridlight_frame_result b = GRIDLIGHT_FRAME_RESULT_INIT;
      double ta = 0, tb = 0;
      auto run_cpp = [&] {
        const double t0 = thread_cpu_ms();
        a = cpp.track(frame);
        ta = thread_cpu_ms() - t0;
      };
      auto run_c = [&] {
        const double t0 = thread_cpu_ms();
        const int32_t s = gridlight_session_track(c, &v, &b);
        tb = thread_cpu_ms() - t0;
        if (s != GRIDLIGHT_OK) throw std::runtime_error(gridlight_last_error_message());
      };
      if (i % 2 == 0) {
        run_cpp();
        run_c();
      } else {
        run_c();
        run_cpp();
      }
      cpp_ms.push_back(ta);
      c_ms.push_back(tb);
      paired.push_back(100.0 * (tb / ta - 1.0));
      posed += a.has_pose();
      // Same work on both sides is what makes the comparison fair: count the frames where not.
      mismatched += a.inliers != b.inliers || a.has_pose() != (b.has_pose != 0);
      benchmark::DoNotOptimize(b.inliers);
    }
  }

  // A refused call: the view validated and wrapped, the session's size check throwing, the message.
  cv::Mat narrow(480, 639, CV_8UC3, cv::Scalar::all(0));
  const gridlight_image_view nv = view_of(narrow);
  std::vector<double> rejected;
  for (int k = 0; k < 2000; ++k) {
    gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
    const double t0 = thread_cpu_ms();
    const int32_t s = gridlight_session_track(c, &nv, &r);
    rejected.push_back((thread_cpu_ms() - t0) * 1e3);
    benchmark::DoNotOptimize(s);
  }
  gridlight_session_destroy(c);
  gridlight_rig_destroy(rig);

  g_figures.cpp_ms = median(cpp_ms);
  g_figures.c_ms = median(c_ms);
  g_figures.paired_pct = median(paired);
  double sum_cpp = 0, sum_c = 0;
  for (size_t k = 0; k < cpp_ms.size(); ++k) {
    sum_cpp += cpp_ms[k];
    sum_c += c_ms[k];
  }
  g_figures.total_pct = sum_cpp > 0 ? 100.0 * (sum_c / sum_cpp - 1.0) : 0.0;
  g_figures.rejected_us = median(rejected);
  g_figures.frames = static_cast<int>(cpp_ms.size());
  g_figures.posed = posed;
  g_figures.mismatched = mismatched;
  state.counters["median_cpp_ms"] = g_figures.cpp_ms;
  state.counters["median_c_ms"] = g_figures.c_ms;
  state.counters["overhead_pct"] = 100.0 * (g_figures.c_ms / g_figures.cpp_ms - 1.0);
  state.counters["paired_overhead_pct"] = g_figures.paired_pct;
  state.counters["total_overhead_pct"] = g_figures.total_pct;
  state.counters["rejected_call_us"] = g_figures.rejected_us;
  state.counters["posed_fraction"] = static_cast<double>(posed) / cpp_ms.size();
  state.counters["mismatched_frames"] = mismatched;
}
BENCHMARK(BM_TrackCppAndC)->Iterations(5)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  // OpenCV on the calling thread: thread CPU time is then the whole cost of a frame.
  cv::setNumThreads(0);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  try {
    benchmark::RunSpecifiedBenchmarks();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "capi_overhead_benchmark: %s\n", e.what());
    return 1;
  }
  benchmark::Shutdown();
  const Figures& g = g_figures;
  if (g.frames > 0) {
    std::printf("%d tracked frames (%d posed, %d with different results): median CPU per frame C++ %.3f ms, C %.3f ms\n",
                g.frames, g.posed, g.mismatched, g.cpp_ms, g.c_ms);
    std::printf("C ABI overhead (bar: < 1%%): %+.2f%% paired median, %+.2f%% over the whole sequence, %+.2f%% of the "
                "frame medians; a refused call %.2f us\n",
                g.paired_pct, g.total_pct, 100.0 * (g.c_ms / g.cpp_ms - 1.0), g.rejected_us);
  }
  return 0;
}

// Bars: two renderers on two threads; a renderer destroyed and re-created 1,000 times.

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "gridlight/renderer/renderer.hpp"
#include "test_support.hpp"

namespace gridlight {
namespace {

const CameraIntrinsics kCamera = test::pinhole({80, 60}, 80, 80, 39.5, 29.5);

cv::Mat render_pose(Renderer& renderer, int step) {
  const RigidTransform pose = test::look_at({std::sin(step * 0.05), -0.6, -2.0}, {0, 0, 0});
  cv::Mat frame(kCamera.image_size, CV_8UC3, cv::Scalar(20, 40, 60));
  renderer.render({kCamera, pose, frame});
  return renderer.read_image();
}

RendererOptions small(GlBackend backend) {
  RendererOptions options;
  options.size = kCamera.image_size;
  options.backend = backend;
  return options;
}

void add_scene(Renderer& renderer) {
  renderer.add_object(make_cube(0.5), Material::lambert());
  renderer.add_object(make_sphere(500, cv::Scalar(0, 180, 255)), Material::phong(cv::Scalar(0, 180, 255)),
                      test::scale_and_translate(0.2, {0.5, 0, 0}));
}

// Each thread owns its renderer and renders a moving scene; every frame must equal what a
// single-threaded renderer gives for the same pose.
TEST(Lifecycle, TwoRenderersOnTwoThreads) {
  const int kFrames = 150;
  std::vector<cv::Mat> reference;
  {
    Renderer single(small(GlBackend::kAuto));
    add_scene(single);
    for (int i = 0; i < kFrames; ++i) reference.push_back(render_pose(single, i));
  }
  std::atomic<int> mismatches{0}, failures{0};
  auto worker = [&](GlBackend backend) {
    try {
      Renderer renderer(small(backend));
      add_scene(renderer);
      for (int i = 0; i < kFrames; ++i) {
        if (test::mean_abs_diff(render_pose(renderer, i), reference[i]) > 0.0) ++mismatches;
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "thread failed: %s\n", e.what());
      ++failures;
    }
  };
  // Same backend on both threads (shared EGL display), then EGL beside OSMesa.
  for (auto backends : {std::pair{GlBackend::kEgl, GlBackend::kEgl}, std::pair{GlBackend::kEgl, GlBackend::kOsMesa}}) {
    std::thread a(worker, backends.first), b(worker, backends.second);
    a.join();
    b.join();
  }
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(mismatches.load(), 0);
}

// A renderer handed from one thread to another (one at a time) keeps working: every call makes
// its context current on the calling thread and releases it.
TEST(Lifecycle, RendererMovesBetweenThreads) {
  Renderer renderer(small(GlBackend::kAuto));
  add_scene(renderer);
  const cv::Mat here = render_pose(renderer, 3);
  cv::Mat there;
  std::thread([&] { there = render_pose(renderer, 3); }).join();
  EXPECT_EQ(test::mean_abs_diff(here, there), 0.0);
}

// 1,000 create/render/destroy cycles. Most cycles render an empty scene (clear + readback), so
// the test does not spend its time compiling shaders; every 100th adds content and checks the
// image against the first one. Leaks of contexts, framebuffers or threads would exhaust the
// driver (or RSS) long before 1,000.
TEST(Lifecycle, DestroyAndRecreateAThousandTimes) {
  RendererOptions options = small(GlBackend::kAuto);
  options.size = {32, 24};
  options.msaa_samples = 0;
  const CameraIntrinsics camera = test::pinhole(options.size, 30, 30, 15.5, 11.5);
  cv::Mat first_content;
  long rss_at_100 = 0;
  // ASan makes each cycle ~15x slower; 300 cycles there keep the sanitizer run bounded.
  const int cycles = test::kUnderAddressSanitizer ? 300 : 1000;
  for (int i = 0; i < cycles; ++i) {
    Renderer renderer(options);
    const bool with_content = i % 100 == 0;
    if (with_content) renderer.add_object(make_cube(0.8), Material::lambert());
    renderer.render({camera, test::look_at({0.5, -0.5, -2}, {0, 0, 0}), cv::Mat()});
    const cv::Mat image = renderer.read_image();
    if (with_content) {
      if (first_content.empty()) first_content = image;
      ASSERT_EQ(test::mean_abs_diff(image, first_content), 0.0) << "cycle " << i;
    } else {
      ASSERT_EQ(cv::countNonZero(image.reshape(1)), 0) << "cycle " << i << ": stale content in a new renderer";
    }
    if (i == 100) rss_at_100 = test::resident_bytes();
  }
  const double growth_mb = (test::resident_bytes() - rss_at_100) / 1048576.0;
  std::printf("[ lifecycle ] RSS growth over cycles 100..%d: %.2f MB\n", cycles, growth_mb);
  if (!test::kUnderAddressSanitizer) {
    EXPECT_LT(growth_mb, 5.0);
  }
}

}  // namespace
}  // namespace gridlight

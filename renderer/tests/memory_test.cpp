// Bar: 10,000 frames in one renderer with flat memory (RSS within 5 MB).
//
// Small frames (96x72) keep the test short; every frame still uploads a new camera image, moves
// the content, renders with the occluder and reads back, so anything allocated per frame would
// show. RSS is taken after a warm-up (shader variants compiled, pools filled) and at the end.

#include <gtest/gtest.h>

#include "gridlight/renderer/renderer.hpp"
#include "test_support.hpp"

namespace gridlight {
namespace {

TEST(Memory, TenThousandFramesKeepResidentMemoryFlat) {
  RendererOptions options;
  options.size = {96, 72};
  Renderer renderer(options);
  const ObjectId sphere = renderer.add_object(make_sphere(2000), Material::phong());
  renderer.add_object(make_axes(0.5), Material::unlit());
  TriangleMesh floor;
  floor.vertices = {{-2, 0.3f, -2}, {2, 0.3f, -2}, {2, 0.3f, 2}, {-2, 0.3f, 2}};
  floor.triangles = {{0, 2, 1}, {0, 3, 2}};
  renderer.set_occluder(floor);
  const CameraIntrinsics camera = test::pinhole(options.size, 90, 90, 47.5, 35.5);
  cv::Mat image(options.size, CV_8UC3);
  std::vector<unsigned char> out(96 * 72 * 4);

  auto frame = [&](int i) {
    image.setTo(cv::Scalar(i % 255, (3 * i) % 255, 100));
    renderer.set_transform(sphere, test::scale_and_translate(0.3, {0.2 * std::sin(i * 0.01), 0, 0}));
    RenderResult r = renderer.render({camera, test::look_at({0, -0.5, -2.0 - 0.0001 * i}, {0, 0, 0}), image});
    renderer.read_pixels(out.data(), PixelFormat::kRgba8, 0, &r.timings);
  };
  // Under ASan the frames still run (LeakSanitizer checks them at exit), fewer of them, and RSS
  // says nothing: freed blocks wait in ASan's quarantine.
  const int kWarmup = 500, kFrames = test::kUnderAddressSanitizer ? 2000 : 10000;
  for (int i = 0; i < kWarmup; ++i) frame(i);
  const long before = test::resident_bytes();
  for (int i = 0; i < kFrames; ++i) frame(kWarmup + i);
  const long after = test::resident_bytes();
  ASSERT_GT(before, 0);
  const double growth_mb = (after - before) / (1024.0 * 1024.0);
  std::printf("[ memory ] RSS after %d warm-up frames %.1f MB, after %d more %.1f MB: growth %.2f MB\n", kWarmup,
              before / 1048576.0, kFrames, after / 1048576.0, growth_mb);
  if (!test::kUnderAddressSanitizer) {
    EXPECT_LT(growth_mb, 5.0);
  }
  // The last frame is still a real frame: the sphere is drawn in the middle.
  EXPECT_GT(out[(36 * 96 + 48) * 4 + 0] + out[(36 * 96 + 48) * 4 + 1], 0);
}

}  // namespace
}  // namespace gridlight

// Golden images: a handful of scenes, rendered by both backends, against committed references in
// renderer/testdata (160x120 PNGs). Tolerances, per scene and backend:
//   - against the reference: mean absolute difference <= 1.0 grey level, and at most 0.5% of
//     pixels differ by more than 16 in any channel (room for a different Mesa/LLVM version's
//     rounding, not for a moved or missing object);
//   - EGL against OSMesa: mean absolute difference <= 1.0 grey level (the bar).
// GRIDLIGHT_UPDATE_GOLDEN=1 rewrites the references from the EGL rendering (then review them).

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdlib>
#include <functional>

#include "gridlight/renderer/image_output.hpp"
#include "gridlight/renderer/renderer.hpp"
#include "test_support.hpp"

namespace gridlight {
namespace {

const cv::Size kSize(160, 120);

cv::Mat camera_image() {
  cv::Mat full = cv::imread(test::data_path("images/opencv_samples/left01.jpg"), cv::IMREAD_COLOR);
  cv::Mat small;
  cv::resize(full, small, kSize, 0, 0, cv::INTER_AREA);
  return small;
}

struct GoldenScene {
  const char* name;
  std::function<cv::Mat(GlBackend)> render;
};

RendererOptions options_for(GlBackend backend) {
  RendererOptions options;
  options.size = kSize;
  options.backend = backend;
  return options;
}

cv::Mat cube_and_axes(GlBackend backend) {
  Renderer r(options_for(backend));
  r.add_object(make_cube(0.5), Material::lambert());
  r.add_object(make_axes(0.6), Material::unlit());
  r.add_object(make_grid(2.0, 8, 0.01, cv::Scalar(255, 255, 0)), Material::unlit(),
               test::scale_and_translate(1.0, {0, 0, 0.25}));
  r.render({test::pinhole(kSize, 150, 150, 77.3, 61.8), test::look_at({1.2, -1.0, -1.6}, {0, 0, 0}), camera_image()});
  return r.read_image();
}

cv::Mat bunny_phong(GlBackend backend) {
  RendererOptions options = options_for(backend);
  options.clear_color = cv::Scalar(60, 50, 40);
  Renderer r(options);
  // The bunny is y-up in metres; flip y into the OpenCV world (y down), 4x larger.
  cv::Matx44d world_from_bunny = test::scale_and_translate(4.0, {0.1, 0.4, 0});
  world_from_bunny(1, 1) = -4.0;
  world_from_bunny(2, 2) = -4.0;
  r.add_model(test::data_path("meshes/stanford_bunny/bun_zipper_res2.ply"), Material::phong(cv::Scalar(120, 200, 240)),
              world_from_bunny);
  r.render({test::pinhole(kSize, 170, 168, 80.4, 58.9), test::look_at({0, -0.1, -1.1}, {0, 0.0, 0}), cv::Mat()});
  return r.read_image();
}

cv::Mat textured_head(GlBackend backend) {
  RendererOptions options = options_for(backend);
  options.clear_color = cv::Scalar(30, 30, 30);
  Renderer r(options);
  cv::Matx44d world_from_head = test::scale_and_translate(1.0, {0, 0, 0});
  world_from_head(1, 1) = -1.0;  // y-up model into the y-down world
  world_from_head(2, 2) = -1.0;
  r.add_model(test::data_path("meshes/lee_perry_smith_head/LeePerrySmith.obj"), Material::lambert(), world_from_head);
  r.render({test::pinhole(kSize, 160, 160, 79.5, 59.5), test::look_at({3.0, -2.0, -17.0}, {0, 0, 0}), cv::Mat()});
  return r.read_image();
}

cv::Mat occlusion_depth_view(GlBackend backend) {
  Renderer r(options_for(backend));
  TriangleMesh floor;
  floor.vertices = {{-2, 0, -2}, {2, 0, -2}, {2, 0, 2}, {-2, 0, 2}};
  floor.triangles = {{0, 2, 1}, {0, 3, 2}};
  r.set_occluder(floor);
  r.set_occluder_view(OccluderView::kDepth);
  r.add_object(make_cube(0.4), Material::lambert(cv::Scalar(255, 120, 0)));
  r.add_object(make_sphere(400, cv::Scalar(0, 200, 255)), Material::phong(cv::Scalar(0, 200, 255)),
               test::scale_and_translate(0.25, {0.5, 0.0, 0.3}));
  r.render({test::pinhole(kSize, 150, 150, 79.5, 59.5), test::look_at({0.3, -1.0, -2.0}, {0, 0, 0}), camera_image()});
  return r.read_image();
}

cv::Mat distorted_grid(GlBackend backend) {
  RendererOptions options = options_for(backend);
  options.distortion = DistortionMode::kDistortContent;
  Renderer r(options);
  r.add_object(make_grid(3.0, 12, 0.02, cv::Scalar(0, 255, 255)), Material::unlit());
  const CameraIntrinsics camera = test::pinhole(kSize, 90, 90, 78.2, 61.1, {-0.3, 0.1, 0.0, 0.0});
  r.render({camera, test::look_at({0, 0, -1.2}, {0, 0, 0}), camera_image()});
  return r.read_image();
}

const GoldenScene kScenes[] = {{"cube_axes_grid", cube_and_axes},
                               {"bunny_phong", bunny_phong},
                               {"textured_head", textured_head},
                               {"occlusion_depth_view", occlusion_depth_view},
                               {"distorted_grid", distorted_grid}};

class Golden : public ::testing::TestWithParam<GoldenScene> {};

TEST_P(Golden, BothBackendsMatchTheReference) {
  const GoldenScene& scene = GetParam();
  const std::string reference_path =
      std::string(GRIDLIGHT_SOURCE_DIR) + "/renderer/testdata/golden_" + scene.name + ".png";
  const cv::Mat egl = scene.render(GlBackend::kEgl);
  const cv::Mat osmesa = scene.render(GlBackend::kOsMesa);
  if (const char* update = std::getenv("GRIDLIGHT_UPDATE_GOLDEN"); update != nullptr && *update == '1') {
    write_image_file(reference_path, egl);
  }
  const cv::Mat reference = cv::imread(reference_path, cv::IMREAD_COLOR);
  ASSERT_FALSE(reference.empty()) << "missing reference " << reference_path;
  ASSERT_EQ(reference.size(), kSize);
  // The scene must actually contain something: a blank render would be a useless reference.
  cv::Mat grey;
  cv::cvtColor(reference, grey, cv::COLOR_BGR2GRAY);
  cv::Scalar mean, stddev;
  cv::meanStdDev(grey, mean, stddev);
  EXPECT_GT(stddev[0], 10.0);

  const double egl_vs_osmesa = test::mean_abs_diff(egl, osmesa);
  EXPECT_LE(egl_vs_osmesa, 1.0);
  for (const auto& [backend, image] : {std::pair<const char*, cv::Mat>{"egl", egl}, {"osmesa", osmesa}}) {
    const double mean_diff = test::mean_abs_diff(image, reference);
    const double differing = test::fraction_differing(image, reference, 16);
    EXPECT_LE(mean_diff, 1.0) << backend;
    EXPECT_LE(differing, 0.005) << backend;
    std::printf("[ golden ] %-22s %-7s vs reference: mean %.3f, >16: %.3f%%\n", scene.name, backend, mean_diff,
                100.0 * differing);
  }
  std::printf("[ golden ] %-22s egl vs osmesa: mean %.3f grey levels\n", scene.name, egl_vs_osmesa);
}

INSTANTIATE_TEST_SUITE_P(Scenes, Golden, ::testing::ValuesIn(kScenes),
                         [](const ::testing::TestParamInfo<GoldenScene>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace gridlight

// Backends by name and automatically, the error when none works, the host-context platform, and
// the environment override.

#include <gtest/gtest.h>

#include <cstdlib>
#include <stdexcept>

#include "gridlight/core/error.hpp"
#include "gridlight/renderer/renderer.hpp"
#include "platform_backends.hpp"
#include "test_support.hpp"

namespace gridlight {
namespace {

cv::Mat render_cube(Renderer& renderer) {
  const CameraIntrinsics camera = test::pinhole({96, 72}, 90, 90, 47.5, 35.5);
  if (renderer.object_count() == 0) {
    renderer.add_object(make_cube(0.6), Material::lambert(), test::scale_and_translate(1.0, {0.1, 0.0, 2.0}));
  }
  cv::Mat frame(camera.image_size, CV_8UC3, cv::Scalar(40, 80, 120));
  renderer.render({camera, RigidTransform::from_rodrigues({0.3, 0.5, 0.0}, {0, 0, 0}), frame});
  return renderer.read_image();
}

RendererOptions small_options(GlBackend backend) {
  RendererOptions options;
  options.size = {96, 72};
  options.backend = backend;
  return options;
}

TEST(Platform, EachNamedBackendOpensAndRenders) {
  const struct {
    GlBackend backend;
    const char* expected_name;
  } cases[] = {{GlBackend::kEglSurfaceless, "egl-surfaceless"},
               {GlBackend::kEglDevice, "egl-device"},
               {GlBackend::kOsMesa, "osmesa"}};
  cv::Mat first;
  for (const auto& c : cases) {
    Renderer renderer(small_options(c.backend));
    EXPECT_EQ(renderer.backend_name(), c.expected_name);
    EXPECT_FALSE(renderer.gl_renderer().empty());
    EXPECT_NE(renderer.gl_version().find("Core"), std::string::npos) << renderer.gl_version();
    const cv::Mat image = render_cube(renderer);
    if (first.empty()) first = image;
    // Same scene, same rasteriser underneath: at most rounding differences.
    EXPECT_LE(test::mean_abs_diff(image, first), 1.0) << c.expected_name;
  }
}

TEST(Platform, AutoPrefersEglAndEglMeansSurfacelessFirst) {
  Renderer automatic(small_options(GlBackend::kAuto));
  EXPECT_EQ(automatic.backend_name(), "egl-surfaceless");
  Renderer egl(small_options(GlBackend::kEgl));
  EXPECT_EQ(egl.backend_name(), "egl-surfaceless");
}

TEST(Platform, NamesParseAndUnknownNamesAreRejected) {
  EXPECT_EQ(parse_gl_backend("osmesa"), GlBackend::kOsMesa);
  EXPECT_EQ(parse_gl_backend("egl-device"), GlBackend::kEglDevice);
  for (GlBackend b : {GlBackend::kAuto, GlBackend::kEgl, GlBackend::kEglSurfaceless, GlBackend::kEglDevice,
                      GlBackend::kOsMesa}) {
    EXPECT_EQ(parse_gl_backend(to_string(b)), b);
  }
  try {
    parse_gl_backend("vulkan");
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("vulkan"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("osmesa"), std::string::npos);
  }
}

TEST(Platform, WhenNothingWorksTheErrorNamesEveryBackendTried) {
  std::vector<detail::PlatformCandidate> candidates = {
      {"egl-surfaceless", [] () -> std::unique_ptr<GlPlatform> {
         throw InvalidState("egl-surfaceless: eglInitialize failed (EGL_NOT_INITIALIZED)");
       }},
      {"osmesa", [] () -> std::unique_ptr<GlPlatform> { throw InvalidState("no 3.3 core"); }}};
  try {
    detail::open_first_working(candidates, "auto");
    FAIL() << "no exception";
  } catch (const InvalidState& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("backend 'auto'"), std::string::npos) << message;
    EXPECT_NE(message.find("egl-surfaceless: eglInitialize failed (EGL_NOT_INITIALIZED)"), std::string::npos)
        << message;
    EXPECT_NE(message.find("osmesa: no 3.3 core"), std::string::npos) << message;
  }
}

TEST(Platform, FallsBackToTheNextCandidate) {
  std::vector<detail::PlatformCandidate> candidates = {
      {"broken", [] () -> std::unique_ptr<GlPlatform> { throw InvalidState("broken: nope"); }},
      {"osmesa", detail::open_osmesa}};
  auto platform = detail::open_first_working(candidates, "auto");
  EXPECT_EQ(platform->name(), "osmesa");
}

TEST(Platform, EnvironmentPinsTheAutomaticChoice) {
  ASSERT_EQ(setenv("GRIDLIGHT_GL_BACKEND", "osmesa", 1), 0);
  {
    Renderer renderer(small_options(GlBackend::kAuto));
    EXPECT_EQ(renderer.backend_name(), "osmesa");
    // An explicit choice in code wins over the environment.
    Renderer explicit_egl(small_options(GlBackend::kEglSurfaceless));
    EXPECT_EQ(explicit_egl.backend_name(), "egl-surfaceless");
  }
  ASSERT_EQ(setenv("GRIDLIGHT_GL_BACKEND", "glide", 1), 0);
  EXPECT_THROW(Renderer(small_options(GlBackend::kAuto)), InvalidArgument);
  unsetenv("GRIDLIGHT_GL_BACKEND");
}

// A host application that owns its context: the renderer only looks functions up through it and
// never makes anything current.
TEST(Platform, HostContextRendersLikeAnOwnedOne) {
  Renderer owned(small_options(GlBackend::kEglSurfaceless));
  const cv::Mat expected = render_cube(owned);

  std::unique_ptr<GlPlatform> app_context = create_gl_platform(GlBackend::kEglSurfaceless);
  app_context->make_current();
  GlPlatform* raw = app_context.get();
  int lookups = 0;
  {
    Renderer hosted(small_options(GlBackend::kAuto), make_host_gl_platform(
                                                         [raw, &lookups](const char* name) {
                                                           ++lookups;
                                                           return raw->get_proc_address(name);
                                                         },
                                                         "my-app"));
    EXPECT_EQ(hosted.backend_name(), "my-app");
    const cv::Mat image = render_cube(hosted);
    EXPECT_LE(test::mean_abs_diff(image, expected), 0.0);
  }
  EXPECT_GT(lookups, 50);
  app_context->release_current();
  EXPECT_THROW(make_host_gl_platform(nullptr), InvalidArgument);
  EXPECT_THROW(Renderer(small_options(GlBackend::kAuto), nullptr), InvalidArgument);
}

// Two renderers on different backends interleaved on one thread: each call makes its own
// context current, so neither draws into the other.
TEST(Platform, RenderersOnDifferentBackendsShareAThread) {
  Renderer egl(small_options(GlBackend::kEglSurfaceless));
  Renderer osmesa(small_options(GlBackend::kOsMesa));
  const cv::Mat a1 = render_cube(egl);
  const cv::Mat b1 = render_cube(osmesa);
  const cv::Mat a2 = render_cube(egl);
  const cv::Mat b2 = render_cube(osmesa);
  EXPECT_EQ(test::mean_abs_diff(a1, a2), 0.0);
  EXPECT_EQ(test::mean_abs_diff(b1, b2), 0.0);
}

}  // namespace
}  // namespace gridlight

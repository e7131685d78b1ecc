// Content and output: colour sources, lighting models, several objects with their own transforms,
// visibility, MSAA, pixel formats with strides, PNG and video output.

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <filesystem>

#include "gridlight/core/error.hpp"
#include "gridlight/renderer/image_output.hpp"
#include "gridlight/renderer/renderer.hpp"
#include "test_support.hpp"

namespace gridlight {
namespace {

const CameraIntrinsics kCamera = test::pinhole({120, 90}, 110, 110, 59.5, 44.5);

RendererOptions small() {
  RendererOptions options;
  options.size = kCamera.image_size;
  return options;
}

cv::Mat render(Renderer& r, const RigidTransform& pose = RigidTransform::identity(), cv::Mat frame = cv::Mat()) {
  r.render({kCamera, pose, frame});
  return r.read_image();
}

cv::Vec3b centre(const cv::Mat& image) { return image.at<cv::Vec3b>(image.rows / 2, image.cols / 2); }

// A textured quad facing the camera with a 2x2 texture: each quadrant must show its texel, with
// OBJ's convention (v = 0 at the bottom of the image).
TEST(Content, TextureFollowsObjUvConvention) {
  TriangleMesh quad = make_square(1.0, cv::Scalar(255, 255, 255));
  // make_square's corners: (-h,-h), (-h,h), (h,h), (h,-h) in x right, y down (OpenCV world).
  quad.uvs = {{0, 1}, {0, 0}, {1, 0}, {1, 1}};  // top of the world square = v 1 = image row 0
  cv::Mat texture(2, 2, CV_8UC3);
  texture.at<cv::Vec3b>(0, 0) = {0, 0, 255};    // top-left red
  texture.at<cv::Vec3b>(0, 1) = {0, 255, 0};    // top-right green
  texture.at<cv::Vec3b>(1, 0) = {255, 0, 0};    // bottom-left blue
  texture.at<cv::Vec3b>(1, 1) = {255, 255, 255};
  Material m = Material::unlit();
  m.texture = texture;
  m.color_source = ColorSource::kTexture;
  Renderer r(small());
  r.add_object(quad, m, test::scale_and_translate(1.0, {0, 0, 1.5}));
  const cv::Mat image = render(r);
  // Quadrant centres: the square spans about +-36 px around the centre.
  auto at = [&](int dx, int dy) { return image.at<cv::Vec3b>(44 + dy, 60 + dx); };
  // Bilinear filtering blends towards neighbours near the middle; sample near the quad corners.
  EXPECT_GT(at(-30, -30)[2], 200);
  EXPECT_LT(at(-30, -30)[1], 60);
  EXPECT_GT(at(30, -30)[1], 200);
  EXPECT_LT(at(30, -30)[2], 60);
  EXPECT_GT(at(-30, 30)[0], 200);
  EXPECT_LT(at(-30, 30)[2], 60);
  EXPECT_GT(at(30, 30)[0] + at(30, 30)[1] + at(30, 30)[2], 700);
}

TEST(Content, TexturedObjLoadsItsMaterialTexture) {
  Renderer r(small());
  cv::Matx44d world_from_head = test::scale_and_translate(1.0, {0, 0, 0});
  world_from_head(1, 1) = -1.0;
  world_from_head(2, 2) = -1.0;
  r.add_model(test::data_path("meshes/lee_perry_smith_head/LeePerrySmith.obj"), Material::unlit(), world_from_head);
  const cv::Mat textured = render(r, test::look_at({0, 0, -12}, {0, 0, 0}));
  Material plain = Material::unlit(cv::Scalar(255, 255, 255));
  plain.color_source = ColorSource::kUniform;
  Renderer r2(small());
  r2.add_model(test::data_path("meshes/lee_perry_smith_head/LeePerrySmith.obj"), plain, world_from_head);
  const cv::Mat white = render(r2, test::look_at({0, 0, -12}, {0, 0, 0}));
  // Skin-coloured (red above blue) where the uniform material is white.
  const cv::Vec3b skin = centre(textured);
  EXPECT_EQ(centre(white), cv::Vec3b(255, 255, 255));
  EXPECT_GT(skin[2], skin[0] + 20) << skin;
}

TEST(Content, VertexColoursAndUniformColour) {
  Renderer r(small());
  // The cube's -z face (yellow) faces a camera on the -z side.
  r.add_object(make_cube(0.5), Material::unlit(), test::scale_and_translate(1.0, {0, 0, 2}));
  EXPECT_EQ(centre(render(r)), cv::Vec3b(0, 255, 255));
  Renderer r2(small());
  Material uniform = Material::unlit(cv::Scalar(10, 20, 30));
  uniform.color_source = ColorSource::kUniform;
  r2.add_object(make_cube(0.5), uniform, test::scale_and_translate(1.0, {0, 0, 2}));
  EXPECT_EQ(centre(render(r2)), cv::Vec3b(10, 20, 30));
}

TEST(Content, LambertDarkensObliqueFacesAndPhongAddsAHighlight) {
  auto brightness = [](Shading shading, const cv::Vec3d& light) {
    RendererOptions options = small();
    options.lighting.direction_in_camera = light;
    Renderer r(options);
    Material m = Material::unlit(cv::Scalar(128, 128, 128));
    m.shading = shading;
    m.color_source = ColorSource::kUniform;
    r.add_object(make_sphere(4000), m, test::scale_and_translate(0.5, {0, 0, 2}));
    cv::Mat grey;
    cv::cvtColor(render(r), grey, cv::COLOR_BGR2GRAY);
    // Inside the silhouette only: anti-aliased edge pixels are partly background.
    cv::Mat inside;
    cv::erode(grey > 0, inside, cv::Mat(), cv::Point(-1, -1), 2);
    double lo, hi;
    cv::minMaxLoc(grey, &lo, &hi, nullptr, nullptr, inside);
    return std::pair{cv::mean(grey, inside)[0], hi};
  };
  const auto unlit = brightness(Shading::kUnlit, {0, 0, 1});
  const auto lambert = brightness(Shading::kLambert, {0, 0, 1});
  const auto phong = brightness(Shading::kPhong, {0, 0, 1});
  EXPECT_NEAR(unlit.first, 128, 1.0);
  EXPECT_LT(lambert.first, 128);  // ambient 0.3 + 0.7 cos: darker away from the centre
  EXPECT_NEAR(lambert.second, 128, 2.0);  // head-on: ambient + diffuse = 1
  EXPECT_GT(phong.second, lambert.second + 50);  // specular highlight
  // The light direction matters: from the left (+x in the camera travels right), the left half is lit.
  RendererOptions options = small();
  options.lighting.direction_in_camera = {1, 0, 0.2};
  Renderer r(options);
  r.add_object(make_sphere(4000), Material::lambert(cv::Scalar(200, 200, 200)), test::scale_and_translate(0.5, {0, 0, 2}));
  const cv::Mat image = render(r);
  EXPECT_GT(image.at<cv::Vec3b>(44, 45)[0], image.at<cv::Vec3b>(44, 75)[0] + 40);
}

TEST(Content, SeveralObjectsWithTheirOwnTransformsVisibilityAndRemoval) {
  Renderer r(small());
  const std::vector<cv::Point3d> places = {{-0.4, -0.25, 2.0}, {0.35, 0.2, 2.5}, {0.1, -0.3, 3.0}};
  std::vector<ObjectId> ids;
  for (const auto& p : places) {
    ids.push_back(r.add_object(make_square(0.08, cv::Scalar(255, 255, 255)), Material::unlit(),
                               test::facing_camera(RigidTransform::identity(), p)));
  }
  EXPECT_EQ(r.object_count(), 3);
  auto blobs = test::blob_centroids(render(r));
  ASSERT_EQ(blobs.size(), 3u);
  for (const auto& p : places) {
    const cv::Point2d expected(kCamera.fx * p.x / p.z + kCamera.cx, kCamera.fy * p.y / p.z + kCamera.cy);
    EXPECT_LT(test::nearest_distance(expected, blobs), 0.5);
  }
  r.set_visible(ids[0], false);
  EXPECT_EQ(test::blob_centroids(render(r)).size(), 2u);
  r.set_visible(ids[0], true);
  r.remove_object(ids[1]);
  EXPECT_EQ(r.object_count(), 2);
  EXPECT_EQ(test::blob_centroids(render(r)).size(), 2u);
  r.set_transform(ids[2], test::facing_camera(RigidTransform::identity(), {0.0, 0.0, 2.0}));
  blobs = test::blob_centroids(render(r));
  ASSERT_EQ(blobs.size(), 2u);
  EXPECT_LT(test::nearest_distance({59.5, 44.5}, blobs), 0.5);
}

TEST(Content, MsaaSmoothsEdges) {
  auto edge_levels = [](int samples) {
    RendererOptions options = small();
    options.msaa_samples = samples;
    Renderer r(options);
    TriangleMesh quad = make_square(1.0, cv::Scalar(255, 255, 255));
    cv::Matx44d tilted = RigidTransform::from_rodrigues({0, 0, 0.3}, {0, 0, 2.0}).matrix();
    r.add_object(quad, Material::unlit(), tilted);
    EXPECT_EQ(r.msaa_samples(), samples > 1 ? samples : 0);
    cv::Mat grey;
    cv::cvtColor(render(r), grey, cv::COLOR_BGR2GRAY);
    return cv::countNonZero((grey > 10) & (grey < 245));  // partly covered pixels
  };
  EXPECT_EQ(edge_levels(0), 0);
  EXPECT_GT(edge_levels(4), 50);
}

// With MSAA the content is drawn only inside its projected bounds and blended over the
// background. Anything the bounds got wrong would show as content missing or background replaced;
// MSAA off draws everything, so away from edges the two must agree. The scenes stress the bounds:
// a floor reaching behind the camera (unbounded projection); a cube cut by the image border with
// a small one far from it (bounded, clamped to the image); a cube behind the camera and one off to
// the side (nothing on screen).
TEST(Content, MsaaContentMatchesSingleSampleAwayFromEdges) {
  cv::Mat frame(kCamera.image_size, CV_8UC3);
  cv::randu(frame, 0, 255);
  auto draw = [&](int samples, int scene) {
    RendererOptions options = small();
    options.msaa_samples = samples;
    Renderer r(options);
    if (scene == 0) {
      Material floor_material = Material::lambert(cv::Scalar(40, 200, 90));
      floor_material.cull_back_faces = false;
      // The square's plane is z = 0; rotated about x it lies at y = 0.4 from z = -4 to z = 6.
      const cv::Matx44d floor = RigidTransform::from_rodrigues({CV_PI / 2, 0, 0}, {0, 0.4, 1.0}).matrix();
      r.add_object(make_square(10.0, cv::Scalar(40, 200, 90)), floor_material, floor);
    } else if (scene == 1) {
      r.add_object(make_cube(0.6), Material::lambert(), test::scale_and_translate(1.0, {-0.75, -0.1, 2.0}));
      r.add_object(make_cube(0.1), Material::phong(), test::scale_and_translate(1.0, {0.6, 0.3, 2.5}));
    } else {
      r.add_object(make_cube(0.5), Material::lambert(), test::scale_and_translate(1.0, {0, 0, -2.0}));
      r.add_object(make_cube(0.5), Material::lambert(), test::scale_and_translate(1.0, {5.0, 0, 2.0}));
    }
    r.render({kCamera, RigidTransform::identity(), frame});
    return r.read_image();
  };
  // Pixels well inside content (the floor's lower part, the cut cube at the left border, the
  // small cube) and the background must come out the same with and without MSAA.
  const std::vector<std::vector<cv::Point>> inside = {{{60, 80}, {5, 85}}, {{1, 40}, {86, 58}}};
  for (int scene = 0; scene < 2; ++scene) {
    const cv::Mat single = draw(0, scene), multi = draw(4, scene);
    const double differing = test::fraction_differing(single, multi, 40);
    std::printf("[ msaa ] scene %d: %.2f%% of pixels differ by more than 40 between MSAA 4 and off\n", scene,
                differing * 100.0);
    EXPECT_LT(differing, 0.03) << "scene " << scene;  // edge pixels only
    // Content clearly there without MSAA but not a trace of it with: what clipping by too tight
    // bounds gives. A pixel whose centre is covered but none of its 4 samples is rare (slivers).
    int missing = 0;
    for (int y = 0; y < frame.rows; ++y) {
      for (int x = 0; x < frame.cols; ++x) {
        const cv::Vec3b f = frame.at<cv::Vec3b>(y, x);
        if (cv::norm(single.at<cv::Vec3b>(y, x), f, cv::NORM_INF) > 40 && multi.at<cv::Vec3b>(y, x) == f) ++missing;
      }
    }
    std::printf("[ msaa ] scene %d: %d content pixels missing with MSAA\n", scene, missing);
    EXPECT_LE(missing, 2) << "scene " << scene;
    for (const cv::Point& p : inside[scene]) {
      EXPECT_NE(single.at<cv::Vec3b>(p), frame.at<cv::Vec3b>(p)) << "scene " << scene << " at " << p;
      EXPECT_EQ(multi.at<cv::Vec3b>(p), single.at<cv::Vec3b>(p)) << "scene " << scene << " at " << p;
    }
  }
  // Nothing on screen: both are the background, bit for bit.
  EXPECT_EQ(cv::norm(draw(4, 2), frame, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(draw(0, 2), frame, cv::NORM_INF), 0.0);
}

TEST(Content, PixelFormatsAndStridesAgree) {
  Renderer r(small());
  r.add_object(make_cube(0.5), Material::lambert(), test::scale_and_translate(1.0, {0.1, 0, 2}));
  cv::Mat frame(kCamera.image_size, CV_8UC3);
  cv::randu(frame, 0, 255);
  r.render({kCamera, RigidTransform::from_rodrigues({0.2, 0.4, 0}, {0, 0, 0}), frame});
  const cv::Mat bgr = r.read_image();
  const int w = kCamera.image_size.width, h = kCamera.image_size.height;
  const size_t stride = w * 4 + 13;  // odd padding on purpose
  std::vector<unsigned char> rgba(stride * h, 0xAB), rgb(stride * h, 0xAB), bgr2(stride * h, 0xAB);
  r.read_pixels(rgba.data(), PixelFormat::kRgba8, stride);
  r.read_pixels(rgb.data(), PixelFormat::kRgb8, stride);
  r.read_pixels(bgr2.data(), PixelFormat::kBgr8, stride);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const cv::Vec3b e = bgr.at<cv::Vec3b>(y, x);
      const unsigned char* a = &rgba[y * stride + x * 4];
      const unsigned char* b = &rgb[y * stride + x * 3];
      const unsigned char* c = &bgr2[y * stride + x * 3];
      ASSERT_TRUE(a[0] == e[2] && a[1] == e[1] && a[2] == e[0] && a[3] == 255) << x << "," << y;
      ASSERT_TRUE(b[0] == e[2] && b[1] == e[1] && b[2] == e[0]) << x << "," << y;
      ASSERT_TRUE(c[0] == e[0] && c[1] == e[1] && c[2] == e[2]) << x << "," << y;
    }
    // Padding is left alone.
    ASSERT_EQ(rgb[y * stride + w * 3], 0xAB);
    ASSERT_EQ(rgba[y * stride + w * 4 + 12], 0xAB);
  }
  // Rows are top-down: the background's top-left pixel is output pixel (0,0).
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 0), frame.at<cv::Vec3b>(0, 0));
  EXPECT_EQ(bgr.at<cv::Vec3b>(h - 1, 0), frame.at<cv::Vec3b>(h - 1, 0));
}

TEST(Content, GreyAndBgraBackgrounds) {
  Renderer r(small());
  cv::Mat grey(kCamera.image_size, CV_8UC1);
  cv::randu(grey, 0, 255);
  r.render({kCamera, RigidTransform::identity(), grey});
  cv::Mat expected;
  cv::cvtColor(grey, expected, cv::COLOR_GRAY2BGR);
  EXPECT_EQ(test::mean_abs_diff(r.read_image(), expected), 0.0);
  cv::Mat bgra(kCamera.image_size, CV_8UC4);
  cv::randu(bgra, 0, 255);
  r.render({kCamera, RigidTransform::identity(), bgra});
  cv::cvtColor(bgra, expected, cv::COLOR_BGRA2BGR);
  EXPECT_EQ(test::mean_abs_diff(r.read_image(), expected), 0.0);
}

TEST(Content, PngAndVideoOutput) {
  Renderer r(small());
  const ObjectId cube = r.add_object(make_cube(0.5), Material::lambert());
  const auto dir = std::filesystem::temp_directory_path();
  const std::string png = (dir / "gridlight_render_test.png").string();
  const std::string avi = (dir / "gridlight_render_test.avi").string();
  VideoSink video(avi, kCamera.image_size, 10.0);
  cv::Mat last;
  for (int i = 0; i < 12; ++i) {
    r.set_transform(cube, RigidTransform::from_rodrigues({0, 0.2 * i, 0}, {0, 0, 2}).matrix());
    last = render(r);
    video.write(last);
  }
  video.close();
  EXPECT_EQ(video.frames_written(), 12);
  write_image_file(png, last);
  EXPECT_EQ(test::mean_abs_diff(cv::imread(png), last), 0.0);
  cv::VideoCapture capture(avi);
  ASSERT_TRUE(capture.isOpened());
  int frames = 0;
  cv::Mat decoded, frame;
  while (capture.read(frame)) {
    frame.copyTo(decoded);
    ++frames;
  }
  EXPECT_EQ(frames, 12);
  EXPECT_EQ(decoded.size(), kCamera.image_size);
  EXPECT_LT(test::mean_abs_diff(decoded, last), 8.0);  // MJPG is lossy
  EXPECT_THROW(video.write(last), InvalidState);
}

}  // namespace
}  // namespace gridlight

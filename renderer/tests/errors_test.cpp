// Bad input gives a typed exception whose message says what is wrong; nothing crashes.

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "gridlight/core/error.hpp"
#include "gridlight/renderer/image_output.hpp"
#include "gridlight/renderer/renderer.hpp"
#include "test_support.hpp"

namespace gridlight {
namespace {

template <typename E, typename F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
    return {};
  }
  ADD_FAILURE() << "no exception";
  return {};
}

#define EXPECT_CONTAINS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << (text)

RendererOptions small() {
  RendererOptions options;
  options.size = {64, 48};
  return options;
}

std::string temp_file(const std::string& name, const std::string& content) {
  const auto path = std::filesystem::temp_directory_path() / ("gridlight_renderer_" + name);
  std::ofstream(path, std::ios::binary) << content;
  return path.string();
}

TEST(Errors, AbsurdSizesAreRejectedBeforeAnyContextIsOpened) {
  for (cv::Size size : {cv::Size(0, 0), cv::Size(0, 480), cv::Size(640, -1)}) {
    RendererOptions options;
    options.size = size;
    EXPECT_CONTAINS(message_of<InvalidArgument>([&] { Renderer r(options); }), "at least 1");
  }
  RendererOptions huge;
  huge.size = {100000, 100000};
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { Renderer r(huge); }), "100000x100000 is too large");
}

TEST(Errors, OtherOptionsNameTheirField) {
  RendererOptions o = small();
  o.msaa_samples = 3;
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { o.check(); }), "msaa_samples");
  o = small();
  o.near_plane = 0.0;
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { o.check(); }), "near_plane");
  o = small();
  o.far_plane = 0.001;
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { o.check(); }), "far_plane");
  o = small();
  o.lighting.ambient = 2.0;
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { o.check(); }), "ambient");
  o = small();
  o.clear_color = cv::Scalar(0, 300, 0);
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { o.check(); }), "clear_color");
  EXPECT_CONTAINS(message_of<InvalidArgument>([] { parse_distortion_mode("fisheye"); }), "fisheye");
}

TEST(Errors, MissingAndMalformedModelFiles) {
  Renderer renderer(small());
  const std::string missing = "/nonexistent/folder/model.obj";
  const std::string m1 = message_of<FileError>([&] { renderer.add_model(missing); });
  EXPECT_CONTAINS(m1, missing);
  EXPECT_CONTAINS(m1, "not found");

  const std::string garbage_obj = temp_file("garbage.obj", "this is not\x01\x02 an obj\nf 1 2 x\n");
  EXPECT_CONTAINS(message_of<FileError>([&] { renderer.add_model(garbage_obj); }), garbage_obj);
  const std::string bad_index = temp_file("bad_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
  EXPECT_CONTAINS(message_of<FileError>([&] { renderer.add_model(bad_index); }), "out of range");
  // A real binary scan cut short (a failed copy): the first 20 kB of the Igea PLY.
  std::string igea_head(20000, '\0');
  std::ifstream(test::data_path("meshes/igea/igea_tri.ply"), std::ios::binary).read(&igea_head[0], 20000);
  const std::string truncated_ply = temp_file("truncated.ply", igea_head);
  EXPECT_CONTAINS(message_of<FileError>([&] { renderer.add_model(truncated_ply); }), truncated_ply);
  const std::string empty = temp_file("empty.ply", "");
  EXPECT_CONTAINS(message_of<FileError>([&] { renderer.add_model(empty); }), empty);
  EXPECT_CONTAINS(message_of<FileError>([&] { renderer.add_model(std::filesystem::temp_directory_path().string()); }),
                  "folder");
  EXPECT_EQ(renderer.object_count(), 0);
}

TEST(Errors, InvalidMeshesAndMaterials) {
  Renderer renderer(small());
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.add_object(TriangleMesh{}); }), "no triangles");
  TriangleMesh bad = make_cube(1.0);
  bad.triangles.push_back({0, 1, 9999});
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.add_object(bad); }), "9999");
  TriangleMesh plain = make_cube(1.0);
  plain.colors.clear();
  Material wants_colours;
  wants_colours.color_source = ColorSource::kVertex;
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.add_object(plain, wants_colours); }), "vertex colours");
  Material wants_texture;
  wants_texture.color_source = ColorSource::kTexture;
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.add_object(plain, wants_texture); }), "UVs");
  TriangleMesh textured = make_square(1.0, cv::Scalar(255, 255, 255));
  textured.uvs.assign(textured.vertices.size(), cv::Vec2f(0.5f, 0.5f));
  textured.texture_path = "/nonexistent/texture.png";
  EXPECT_CONTAINS(message_of<FileError>([&] { renderer.add_object(textured, wants_texture); }),
                  "/nonexistent/texture.png");
  Material shiny;
  shiny.shininess = -1;
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.add_object(plain, shiny); }), "shininess");
  cv::Matx44d singular = cv::Matx44d::zeros();
  singular(3, 3) = 1;
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.add_object(plain, Material{}, singular); }), "singular");
  cv::Matx44d projective = cv::Matx44d::eye();
  projective(3, 0) = 0.5;
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.add_object(plain, Material{}, projective); }), "affine");
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.set_transform(42, cv::Matx44d::eye()); }), "42");
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.remove_object(42); }), "42");
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.set_occluder(TriangleMesh{}); }), "no triangles");
  EXPECT_EQ(renderer.object_count(), 0);
}

TEST(Errors, BadFramesAndReadback) {
  Renderer renderer(small());
  std::vector<unsigned char> buffer(64 * 48 * 4);
  EXPECT_CONTAINS(message_of<InvalidState>([&] { renderer.read_pixels(buffer.data(), PixelFormat::kRgba8); }),
                  "nothing rendered");
  CameraFrame frame{test::pinhole({64, 48}, 60, 60, 31.5, 23.5), RigidTransform::identity(), cv::Mat()};
  frame.image = cv::Mat(47, 64, CV_8UC3);
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.render(frame); }), "64x47");
  frame.image = cv::Mat(48, 64, CV_32FC3);
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.render(frame); }), "CV_8UC3");
  // A camera image larger than any texture the driver can hold.
  // (20000 px: within what a camera model accepts, beyond llvmpipe's 16384 and most GPUs' limit.)
  CameraFrame huge{test::pinhole({20000, 8}, 100, 100, 10000, 4), RigidTransform::identity(), cv::Mat(8, 20000, CV_8UC1)};
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.render(huge); }), "20000x8 exceeds");
  // Larger than any camera: refused by the camera model before the renderer looks at it.
  CameraFrame absurd{test::pinhole({40000, 8}, 100, 100, 20000, 4), RigidTransform::identity(), cv::Mat(8, 40000, CV_8UC1)};
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.render(absurd); }), "40000x8 is larger than 32768");
  frame.image = cv::Mat();
  frame.intrinsics.fx = 0;
  EXPECT_THROW(renderer.render(frame), InvalidArgument);
  frame.intrinsics.fx = 60;
  renderer.render(frame);
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.read_pixels(nullptr, PixelFormat::kRgba8); }), "null");
  EXPECT_CONTAINS(message_of<InvalidArgument>([&] { renderer.read_pixels(buffer.data(), PixelFormat::kRgba8, 100); }),
                  "row_stride 100");
}

TEST(Errors, OutputFiles) {
  const cv::Mat image(8, 8, CV_8UC3, cv::Scalar(1, 2, 3));
  EXPECT_CONTAINS(message_of<FileError>([&] { write_image_file("/nonexistent/dir/out.png", image); }),
                  "/nonexistent/dir/out.png");
  EXPECT_THROW(write_image_file("/tmp/x.png", cv::Mat()), InvalidArgument);
  EXPECT_CONTAINS(message_of<FileError>([&] { VideoSink sink("/nonexistent/dir/out.avi", {64, 48}); }),
                  "/nonexistent/dir/out.avi");
  EXPECT_THROW(VideoSink("/tmp/x.avi", {0, 48}), InvalidArgument);
  EXPECT_THROW(VideoSink("/tmp/x.avi", {64, 48}, 30.0, "MJPEG"), InvalidArgument);
}

}  // namespace
}  // namespace gridlight

// Bar: a rendered marker lands where cv::projectPoints puts its 3D point, within 0.5 px.
//
// Markers are small white squares parallel to the image plane, so the centroid of each rendered
// square is the projection of its centre (for the distorted mode the square bends slightly; at
// 10 px that moves the centroid by far less than the tolerance). Each case renders all markers in
// one frame on black and matches every blob to its expected pixel.

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "gridlight/renderer/renderer.hpp"
#include "test_support.hpp"

namespace gridlight {
namespace {

using test::pinhole;

constexpr double kTolerancePx = 0.5;

struct GeometryCase {
  const char* name;
  CameraIntrinsics camera;
  cv::Size output;
  DistortionMode mode;
};

std::vector<cv::Point3d> marker_points(const RigidTransform& cam_from_world, const CameraIntrinsics& camera) {
  // A 4x3 grid of points spread over most of the image at 1.6..2.4 m, built in the camera frame
  // from normalized image positions so that every case covers its corners.
  std::vector<cv::Point3d> points;
  const RigidTransform world_from_cam = cam_from_world.inverse();
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 4; ++i) {
      const double u = camera.image_size.width * (0.12 + 0.76 * i / 3.0);
      const double v = camera.image_size.height * (0.14 + 0.72 * j / 2.0);
      const double depth = 1.6 + 0.1 * (i + 3 * j) * 0.8 / 1.1;
      const cv::Point2d n((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy);
      points.push_back(world_from_cam.apply(cv::Point3d(n.x * depth, n.y * depth, depth)));
    }
  }
  return points;
}

std::vector<cv::Point2d> project(const std::vector<cv::Point3d>& points, const RigidTransform& cam_from_world,
                                 const CameraIntrinsics& camera, bool with_distortion) {
  std::vector<cv::Point2d> pixels;
  const cv::Mat dist = with_distortion ? camera.distortion_mat() : cv::Mat();
  cv::projectPoints(points, cv::Mat(cam_from_world.rodrigues()), cv::Mat(cam_from_world.t), cv::Mat(camera.K()), dist,
                    pixels);
  return pixels;
}

// Expected pixel in the output image (which may be a scaled version of the camera image).
cv::Point2d to_output(const cv::Point2d& camera_pixel, cv::Size camera_size, cv::Size output) {
  const double sx = static_cast<double>(output.width) / camera_size.width;
  const double sy = static_cast<double>(output.height) / camera_size.height;
  return {(camera_pixel.x + 0.5) * sx - 0.5, (camera_pixel.y + 0.5) * sy - 0.5};
}

class Geometry : public ::testing::TestWithParam<GeometryCase> {};

TEST_P(Geometry, MarkerCentroidsMatchProjectPoints) {
  const GeometryCase& c = GetParam();
  RendererOptions options;
  options.size = c.output;
  options.distortion = c.mode;
  Renderer renderer(options);
  const RigidTransform cam_from_world = RigidTransform::from_rodrigues({0.12, -0.25, 0.08}, {0.3, -0.2, 0.5});
  const std::vector<cv::Point3d> points = marker_points(cam_from_world, c.camera);
  // Marker side: about 12 output pixels at the marker's depth.
  for (const auto& p : points) {
    const double depth = cam_from_world.apply(p).z;
    const double side = 12.0 * depth / (c.camera.fx * c.output.width / c.camera.image_size.width);
    renderer.add_object(make_square(side, cv::Scalar(255, 255, 255)), Material::unlit(),
                        test::facing_camera(cam_from_world, p));
  }
  renderer.render({c.camera, cam_from_world, cv::Mat()});
  const cv::Mat image = renderer.read_image();
  const std::vector<cv::Point2d> found = test::blob_centroids(image);
  ASSERT_EQ(found.size(), points.size()) << c.name;

  const bool content_distorted = c.mode == DistortionMode::kDistortContent && c.camera.has_distortion();
  const std::vector<cv::Point2d> expected = project(points, cam_from_world, c.camera, content_distorted);
  double worst = 0;
  for (const auto& e : expected) {
    const double d = test::nearest_distance(to_output(e, c.camera.image_size, c.output), found);
    worst = std::max(worst, d);
    EXPECT_LT(d, kTolerancePx) << c.name << ": marker expected at " << e;
  }
  RecordProperty("worst_px", std::to_string(worst));
  std::printf("[ geometry ] %-28s worst marker error %.3f px\n", c.name, worst);
}

const std::vector<double> kDistortion = {-0.28, 0.09, 0.0012, -0.0015, -0.01};

INSTANTIATE_TEST_SUITE_P(
    Cameras, Geometry,
    ::testing::Values(
        GeometryCase{"centred", pinhole({640, 480}, 600, 600, 319.5, 239.5), {640, 480}, DistortionMode::kIgnore},
        // The thesis rig's camera: principal point 60 px left of centre.
        GeometryCase{"off_centre_cx_259.97", pinhole({640, 480}, 520.3, 519.1, 259.97, 241.3), {640, 480},
                     DistortionMode::kIgnore},
        GeometryCase{"non_square_pixels", pinhole({640, 480}, 700.0, 560.0, 330.2, 228.7), {640, 480},
                     DistortionMode::kIgnore},
        GeometryCase{"camera_1280_output_640", pinhole({1280, 960}, 1040.6, 1038.2, 519.94, 482.6), {640, 480},
                     DistortionMode::kIgnore},
        GeometryCase{"odd_size_off_centre", pinhole({321, 239}, 300.0, 310.0, 140.3, 130.8), {321, 239},
                     DistortionMode::kIgnore},
        // Distortion, raw-frame output: content is distorted to match cv::projectPoints with the
        // coefficients.
        GeometryCase{"distort_content", pinhole({640, 480}, 540.0, 538.0, 310.4, 250.2, kDistortion), {640, 480},
                     DistortionMode::kDistortContent},
        // Distortion, undistorted output: content is pinhole, matching cv::projectPoints without
        // coefficients (the background test below checks the image side).
        GeometryCase{"undistort_background", pinhole({640, 480}, 540.0, 538.0, 310.4, 250.2, kDistortion), {640, 480},
                     DistortionMode::kUndistortBackground}),
    [](const ::testing::TestParamInfo<GeometryCase>& info) {
      std::string name = info.param.name;
      for (char& ch : name) {
        if (!isalnum(static_cast<unsigned char>(ch))) ch = '_';
      }
      return name;
    });

// The other half of kUndistortBackground: real points seen in the raw (distorted) frame end up,
// after the renderer undistorts the background, where the pinhole content for the same 3D points
// is drawn, i.e. at cv::projectPoints without coefficients.
TEST(GeometryBackground, UndistortedBackgroundMatchesPinholeProjection) {
  const CameraIntrinsics camera = pinhole({640, 480}, 540.0, 538.0, 310.4, 250.2, kDistortion);
  const RigidTransform cam_from_world = RigidTransform::from_rodrigues({0.05, 0.1, 0.0}, {0.0, 0.1, 0.2});
  const std::vector<cv::Point3d> points = marker_points(cam_from_world, camera);
  const std::vector<cv::Point2d> raw = project(points, cam_from_world, camera, true);
  // The "captured" frame: an anti-aliased dot at each raw pixel (sub-pixel centres, 4 bits).
  cv::Mat frame(camera.image_size, CV_8UC3, cv::Scalar(0, 0, 0));
  for (const auto& p : raw) {
    cv::circle(frame, cv::Point(cvRound(p.x * 16), cvRound(p.y * 16)), 5 * 16, cv::Scalar(255, 255, 255), cv::FILLED,
               cv::LINE_AA, 4);
  }
  RendererOptions options;
  options.distortion = DistortionMode::kUndistortBackground;
  Renderer renderer(options);
  renderer.render({camera, cam_from_world, frame});
  const std::vector<cv::Point2d> found = test::blob_centroids(renderer.read_image());
  ASSERT_EQ(found.size(), points.size());
  double worst = 0;
  for (const auto& e : project(points, cam_from_world, camera, false)) {
    const double d = test::nearest_distance(e, found);
    worst = std::max(worst, d);
    EXPECT_LT(d, kTolerancePx) << "background dot expected at " << e;
  }
  std::printf("[ geometry ] undistorted background dots: worst error %.3f px\n", worst);
}

// Without distortion both modes must give the same image as kIgnore: the map path is only taken
// when there are coefficients.
TEST(GeometryBackground, ModesAgreeWithoutDistortion) {
  const CameraIntrinsics camera = pinhole({160, 120}, 150, 150, 70.2, 61.3);
  cv::Mat frame(camera.image_size, CV_8UC3);
  cv::randu(frame, 0, 255);
  std::vector<cv::Mat> images;
  for (DistortionMode mode :
       {DistortionMode::kIgnore, DistortionMode::kUndistortBackground, DistortionMode::kDistortContent}) {
    RendererOptions options;
    options.size = camera.image_size;
    options.distortion = mode;
    Renderer renderer(options);
    renderer.add_object(make_cube(0.5), Material::lambert(), test::scale_and_translate(1.0, {0, 0, 2.0}));
    renderer.render({camera, RigidTransform::identity(), frame});
    images.push_back(renderer.read_image());
  }
  EXPECT_EQ(test::mean_abs_diff(images[0], images[1]), 0.0);
  EXPECT_EQ(test::mean_abs_diff(images[0], images[2]), 0.0);
  // The background itself comes through unchanged where no content covers it.
  EXPECT_EQ(images[0].at<cv::Vec3b>(3, 3), frame.at<cv::Vec3b>(3, 3));
}

}  // namespace
}  // namespace gridlight

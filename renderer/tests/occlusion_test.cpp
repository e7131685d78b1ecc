// Bar: a virtual cube sunk halfway into a scanned floor shows only the part above the floor.
//
// The camera looks down at the floor at about 27 degrees. The cube (side 0.4, centred on the floor
// plane y = 0; OpenCV world, y down) has its top face and the upper half of its front face above
// the floor, the lower half of the front face below it. With the floor as occluder, sample points
// on the visible faces above the floor must show the cube's colour and points below it the camera
// image; without the occluder (control) both show the cube.

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>

#include "gridlight/renderer/renderer.hpp"
#include "test_support.hpp"

namespace gridlight {
namespace {

const cv::Scalar kBackground(90, 90, 90);
const cv::Scalar kCubeColour(0, 0, 255);  // BGR red

struct Scene {
  CameraIntrinsics camera = test::pinhole({320, 240}, 300, 300, 159.5, 119.5);
  RigidTransform cam_from_world = test::look_at({0.0, -1.0, -2.0}, {0.0, 0.0, 0.0});
  cv::Mat frame = cv::Mat(240, 320, CV_8UC3, kBackground);
};

// The scan: a 4 m x 4 m floor, through a PLY file as a real scan would come.
TriangleMesh scanned_floor() {
  TriangleMesh floor;
  floor.vertices = {{-2, 0, -2}, {2, 0, -2}, {2, 0, 2}, {-2, 0, 2}};
  floor.triangles = {{0, 2, 1}, {0, 3, 2}};
  const std::string path = (std::filesystem::temp_directory_path() / "gridlight_occlusion_floor.ply").string();
  save_ply(path, floor);
  return load_mesh(path);
}

cv::Mat render(const Scene& s, bool with_occluder, OccluderView view = OccluderView::kHidden) {
  RendererOptions options;
  options.size = s.camera.image_size;
  Renderer renderer(options);
  Material red = Material::unlit(kCubeColour);
  red.color_source = ColorSource::kUniform;
  renderer.add_object(make_cube(0.4), red);
  if (with_occluder) renderer.set_occluder(scanned_floor());
  renderer.set_occluder_view(view);
  renderer.render({s.camera, s.cam_from_world, s.frame});
  return renderer.read_image();
}

cv::Point pixel_of(const Scene& s, const cv::Point3d& p) {
  std::vector<cv::Point2d> out;
  cv::projectPoints(std::vector<cv::Point3d>{p}, cv::Mat(s.cam_from_world.rodrigues()), cv::Mat(s.cam_from_world.t),
                    cv::Mat(s.camera.K()), cv::Mat(), out);
  return cv::Point(cvRound(out[0].x), cvRound(out[0].y));
}

bool is_colour(const cv::Mat& image, cv::Point p, const cv::Scalar& c) {
  const cv::Vec3b v = image.at<cv::Vec3b>(p);
  return std::abs(v[0] - c[0]) <= 2 && std::abs(v[1] - c[1]) <= 2 && std::abs(v[2] - c[2]) <= 2;
}

// Points on the faces the camera sees: top (y = -0.2) and front (z = -0.2).
const std::vector<cv::Point3d> kAboveFloor = {{0.0, -0.2, 0.0},  {-0.12, -0.2, 0.1}, {0.12, -0.2, -0.1},
                                              {0.0, -0.1, -0.2}, {-0.12, -0.05, -0.2}, {0.12, -0.15, -0.2}};
const std::vector<cv::Point3d> kBelowFloor = {{0.0, 0.1, -0.2}, {-0.12, 0.05, -0.2}, {0.12, 0.15, -0.2},
                                              {0.0, 0.18, -0.2}};

TEST(Occlusion, CubeHalfBehindTheScanShowsOnlyItsFrontHalf) {
  const Scene s;
  const cv::Mat hidden = render(s, true);
  const cv::Mat control = render(s, false);
  for (const auto& p : kAboveFloor) {
    EXPECT_TRUE(is_colour(hidden, pixel_of(s, p), kCubeColour)) << "above the floor, should be visible: " << p;
    EXPECT_TRUE(is_colour(control, pixel_of(s, p), kCubeColour)) << p;
  }
  for (const auto& p : kBelowFloor) {
    EXPECT_TRUE(is_colour(hidden, pixel_of(s, p), kBackground)) << "below the floor, should be hidden: " << p;
    EXPECT_TRUE(is_colour(control, pixel_of(s, p), kCubeColour)) << "control without occluder: " << p;
  }
  // Area check: the visible cube is the projected top face plus the upper half of the front face.
  auto area = [&](std::vector<cv::Point3d> quad) {
    std::vector<cv::Point2d> px;
    cv::projectPoints(quad, cv::Mat(s.cam_from_world.rodrigues()), cv::Mat(s.cam_from_world.t), cv::Mat(s.camera.K()),
                      cv::Mat(), px);
    std::vector<cv::Point2f> pf(px.begin(), px.end());
    return cv::contourArea(pf);
  };
  const double top = area({{-0.2, -0.2, -0.2}, {0.2, -0.2, -0.2}, {0.2, -0.2, 0.2}, {-0.2, -0.2, 0.2}});
  const double front_upper = area({{-0.2, -0.2, -0.2}, {0.2, -0.2, -0.2}, {0.2, 0.0, -0.2}, {-0.2, 0.0, -0.2}});
  const double front_lower = area({{-0.2, 0.0, -0.2}, {0.2, 0.0, -0.2}, {0.2, 0.2, -0.2}, {-0.2, 0.2, -0.2}});
  cv::Mat red_mask;
  cv::inRange(hidden, cv::Scalar(0, 0, 128), cv::Scalar(60, 60, 255), red_mask);
  const double visible = cv::countNonZero(red_mask);
  EXPECT_NEAR(visible, top + front_upper, 0.03 * (top + front_upper));
  cv::inRange(control, cv::Scalar(0, 0, 128), cv::Scalar(60, 60, 255), red_mask);
  EXPECT_NEAR(cv::countNonZero(red_mask), top + front_upper + front_lower, 0.03 * (top + front_upper + front_lower));
}

TEST(Occlusion, TheOccluderItselfIsInvisible) {
  const Scene s;
  RendererOptions options;
  options.size = s.camera.image_size;
  Renderer renderer(options);
  renderer.set_occluder(scanned_floor());
  renderer.render({s.camera, s.cam_from_world, s.frame});
  EXPECT_EQ(test::mean_abs_diff(renderer.read_image(), s.frame), 0.0);
}

TEST(Occlusion, DebugViewsDrawTheScan) {
  const Scene s;
  // Depth view: the floor is coloured, nearer rows (image bottom) redder than farther ones.
  const cv::Mat depth = render(s, true, OccluderView::kDepth);
  const cv::Vec3b near_px = depth.at<cv::Vec3b>(230, 20), far_px = depth.at<cv::Vec3b>(100, 20);
  EXPECT_GT(near_px[2], far_px[2]) << "near " << near_px << " far " << far_px;
  EXPECT_LT(near_px[0], far_px[0] + 1) << "near " << near_px << " far " << far_px;
  EXPECT_FALSE(is_colour(depth, {20, 230}, kBackground));
  // The cube still occludes the floor where it is in front of it.
  EXPECT_TRUE(is_colour(depth, pixel_of(s, {0.0, -0.1, -0.2}), kCubeColour));
  // Wireframe: the floor's diagonal edge from (-2,0,-2) to (2,0,2) passes through the origin,
  // which the cube covers; edges elsewhere are drawn in green over the camera image.
  const cv::Mat wire = render(s, true, OccluderView::kWireframe);
  cv::Mat green;
  cv::inRange(wire, cv::Scalar(0, 200, 0), cv::Scalar(120, 255, 120), green);
  EXPECT_GT(cv::countNonZero(green), 40);
  const cv::Point on_edge = pixel_of(s, {0.5, 0.0, 0.5});
  bool near_edge = false;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) near_edge |= green.at<uchar>(on_edge + cv::Point(dx, dy)) != 0;
  }
  EXPECT_TRUE(near_edge);
  EXPECT_TRUE(is_colour(wire, pixel_of(s, {-0.5, 0.0, 0.5}), kBackground));
}

}  // namespace
}  // namespace gridlight

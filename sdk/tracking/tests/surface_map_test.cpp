#include <gtest/gtest.h>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "gridlight/core/error.hpp"
#include "gridlight/features/surf.hpp"
#include "gridlight/sim/scene_file.hpp"
#include "gridlight/tracking/surface_map.hpp"

namespace gridlight {
namespace {

namespace fs = std::filesystem;

CameraIntrinsics test_camera() {
  CameraIntrinsics c;
  c.image_size = {320, 240};
  c.fx = c.fy = 400;
  c.cx = 160;
  c.cy = 120;
  return c;
}

cv::Mat textured_frame(cv::Size size) {
  cv::Mat tex = sim::procedural_texture(512, 3), out;
  cv::resize(tex, out, size, 0, 0, cv::INTER_AREA);
  return out;
}

TEST(InterpolateDepth, IsBilinearAndRefusesHoles) {
  cv::Mat depth(4, 4, CV_32F);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) depth.at<float>(y, x) = 100.0f + 10.0f * x + 2.0f * y;
  double z = 0;
  ASSERT_TRUE(interpolate_depth(depth, {1.25f, 2.5f}, &z));
  EXPECT_NEAR(z, 100 + 12.5 + 5, 1e-4);
  ASSERT_TRUE(interpolate_depth(depth, {3.0f, 3.0f}, &z));  // the last pixel centre itself
  EXPECT_NEAR(z, 136, 1e-4);
  EXPECT_FALSE(interpolate_depth(depth, {3.5f, 1.0f}, &z));
  EXPECT_FALSE(interpolate_depth(depth, {-0.1f, 1.0f}, &z));
  depth.at<float>(2, 2) = 0;
  EXPECT_FALSE(interpolate_depth(depth, {1.5f, 1.5f}, &z));
  EXPECT_TRUE(interpolate_depth(depth, {0.5f, 0.5f}, &z));
}

TEST(SurfaceMap, PointsLieOnTheSurfaceAndProjectToTheirKeypoint) {
  const CameraIntrinsics cam = test_camera();
  // A tilted plane: Z = 800 + 0.5 * x_px.
  cv::Mat depth(cam.image_size, CV_32F);
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x) depth.at<float>(y, x) = 800.0f + 0.5f * x;
  auto surf = Surf::create({.hessian_threshold = 200});
  SurfaceMapStats stats;
  const SurfaceMap map = build_surface_map(textured_frame(cam.image_size), depth, cam, *surf, {}, &stats);
  ASSERT_GE(map.size(), 30u);
  EXPECT_EQ(stats.kept, static_cast<int>(map.size()));
  EXPECT_EQ(map.detector, "Gridlight.SURF");
  EXPECT_EQ(map.descriptors.rows, static_cast<int>(map.size()));
  for (std::size_t i = 0; i < map.size(); ++i) {
    const cv::Point2f& px = map.keypoints[i].pt;
    EXPECT_NEAR(map.points[i].z, 800.0 + 0.5 * px.x, 1e-3);
    const cv::Point2d back = project(cam, cv::Point3d(map.points[i]));
    EXPECT_NEAR(back.x, px.x, 1e-3);
    EXPECT_NEAR(back.y, px.y, 1e-3);
  }
}

TEST(SurfaceMap, DropsKeypointsOffTheSurfaceAndOnDepthEdges) {
  const CameraIntrinsics cam = test_camera();
  cv::Mat depth(cam.image_size, CV_32F, cv::Scalar(1000));
  depth.colRange(0, 100).setTo(0);       // no surface on the left
  depth.colRange(200, 320).setTo(700);   // a nearer object on the right: an edge at x = 200
  auto surf = Surf::create({.hessian_threshold = 200});
  SurfaceMapStats stats;
  const SurfaceMap map = build_surface_map(textured_frame(cam.image_size), depth, cam, *surf, {}, &stats);
  EXPECT_GT(stats.off_surface, 0);
  EXPECT_GT(stats.discontinuity, 0);
  EXPECT_EQ(stats.detected, stats.kept + stats.off_surface + stats.discontinuity);
  for (const cv::KeyPoint& kp : map.keypoints) {
    EXPECT_GE(kp.pt.x, 100.0f);
    EXPECT_GT(std::abs(kp.pt.x - 200.0f), 2.0f) << "keypoint on the depth edge kept";
  }
}

TEST(SurfaceMap, RefusesTooFewPointsAndBadInputs) {
  const CameraIntrinsics cam = test_camera();
  auto surf = Surf::create({.hessian_threshold = 200});
  const cv::Mat frame = textured_frame(cam.image_size);
  cv::Mat depth(cam.image_size, CV_32F, cv::Scalar(0));
  depth(cv::Rect(150, 110, 12, 12)).setTo(900);  // a tiny patch of surface
  EXPECT_THROW(build_surface_map(frame, depth, cam, *surf), InvalidArgument);
  EXPECT_THROW(build_surface_map(frame, cv::Mat(10, 10, CV_32F, cv::Scalar(1)), cam, *surf), InvalidArgument);
  EXPECT_THROW(build_surface_map(frame, cv::Mat(cam.image_size, CV_64F, cv::Scalar(1)), cam, *surf), InvalidArgument);
  cv::Mat small;
  cv::resize(frame, small, {160, 120});
  EXPECT_THROW(build_surface_map(small, cv::Mat(cam.image_size, CV_32F, cv::Scalar(900)), cam, *surf), InvalidArgument);
  ScanResult empty_scan;
  empty_scan.reason = "no stripes found";
  try {
    build_surface_map(frame, empty_scan, cam, *surf);
    FAIL() << "a scan without depth was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("no stripes found"), std::string::npos);
  }
}

class MapFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("gridlight_map_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    CameraIntrinsics cam = test_camera();
    cam.distortion = {-0.1, 0.01, 0, 0};
    cv::Mat depth(cam.image_size, CV_32F, cv::Scalar(950));
    auto surf = Surf::create({.hessian_threshold = 200});
    map_ = build_surface_map(textured_frame(cam.image_size), depth, cam, *surf);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string read(const std::string& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  static void write(const std::string& p, const std::string& text) { std::ofstream(p) << text; }
  void expect_file_error(const std::string& p, const std::string& key) {
    try {
      load_surface_map(p);
      FAIL() << "loaded a corrupt map";
    } catch (const FileError& e) {
      EXPECT_EQ(e.key(), key) << e.what();
    }
  }

  fs::path dir_;
  SurfaceMap map_;
};

TEST_F(MapFileTest, RoundTripsEverything) {
  for (const char* name : {"map.yml", "map.yml.gz", "map.json"}) {
    save_surface_map(path(name), map_);
    const SurfaceMap back = load_surface_map(path(name));
    ASSERT_EQ(back.size(), map_.size()) << name;
    EXPECT_EQ(back.detector, map_.detector);
    EXPECT_EQ(back.units, map_.units);
    EXPECT_EQ(back.camera.distortion, map_.camera.distortion);
    EXPECT_EQ(back.camera.fx, map_.camera.fx);
    EXPECT_EQ(cv::norm(back.descriptors, map_.descriptors, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(back.reference, map_.reference, cv::NORM_INF), 0.0);
    for (std::size_t i = 0; i < map_.size(); ++i) {
      EXPECT_EQ(back.points[i], map_.points[i]);
      EXPECT_EQ(back.keypoints[i].pt, map_.keypoints[i].pt);
      EXPECT_EQ(back.keypoints[i].class_id, map_.keypoints[i].class_id);
      EXPECT_EQ(back.keypoints[i].size, map_.keypoints[i].size);
    }
    ASSERT_FALSE(map_.patches.empty());
    ASSERT_EQ(back.patches.size(), map_.patches.size()) << name;
    for (std::size_t i = 0; i < map_.patches.size(); ++i) {
      EXPECT_EQ(back.patches[i].reference_px, map_.patches[i].reference_px);
      EXPECT_EQ(back.patches[i].point, map_.patches[i].point);
      EXPECT_EQ(back.patches[i].normal, map_.patches[i].normal);
    }
  }
}

TEST_F(MapFileTest, AVersionOneFileLoadsWithoutAppearancePatches) {
  SurfaceMap v1 = map_;
  v1.patches.clear();
  save_surface_map(path("v2.yml"), v1);
  std::string s = read(path("v2.yml"));
  const auto at = s.find("version: 2");
  ASSERT_NE(at, std::string::npos);
  s.replace(at, 10, "version: 1");
  const auto count = s.find("patch_count: 0\n");
  ASSERT_NE(count, std::string::npos);
  s.erase(count, 15);
  write(path("v1.yml"), s);
  const SurfaceMap back = load_surface_map(path("v1.yml"));
  EXPECT_EQ(back.size(), map_.size());
  EXPECT_TRUE(back.patches.empty());
}

TEST_F(MapFileTest, CorruptFilesGiveFileErrorsNamingTheKey) {
  save_surface_map(path("good.yml"), map_);
  const std::string good = read(path("good.yml"));
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    s.replace(at, from.size(), to);
    return s;
  };
  write(path("version.yml"), replaced("version: 2", "version: 7"));
  expect_file_error(path("version.yml"), "version");
  write(path("format.yml"), replaced("gridlight-surface-map", "something-else"));
  expect_file_error(path("format.yml"), "format");
  write(path("nofx.yml"), replaced("fx:", "fz:"));
  expect_file_error(path("nofx.yml"), "fx");
  write(path("nopatches.yml"), replaced("patch_count:", "patch_cnt:"));
  expect_file_error(path("nopatches.yml"), "patch_count");
  write(path("patchcount.yml"), replaced("patch_count: ", "patch_count: 1"));
  expect_file_error(path("patchcount.yml"), "patches");
  write(path("truncated.yml"), good.substr(0, good.size() / 2));
  EXPECT_THROW(load_surface_map(path("truncated.yml")), FileError);
  write(path("garbage.yml"), "\x01\x02 not a map at all {{{");
  EXPECT_THROW(load_surface_map(path("garbage.yml")), FileError);
  EXPECT_THROW(load_surface_map(path("missing.yml")), FileError);

  // Arrays of different lengths.
  SurfaceMap fewer = map_;
  save_surface_map(path("tmp.yml"), fewer);
  std::string s = read(path("tmp.yml"));
  const auto points_at = s.find("points:");
  const auto rows_at = s.find("rows: ", points_at);
  const auto end = s.find('\n', rows_at);
  s.replace(rows_at, end - rows_at, "rows: 3");
  write(path("lengths.yml"), s);
  EXPECT_THROW(load_surface_map(path("lengths.yml")), FileError);
}

}  // namespace
}  // namespace gridlight

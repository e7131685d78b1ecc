// The pattern against PATTERN.md, pixel for pixel, for the dense and the cropped 800x600 variants.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "gridlight/core/error.hpp"
#include "gridlight/structured_light/pattern.hpp"

namespace gridlight {
namespace {

// PATTERN.md restated per pixel (not per stripe, as the renderer draws): a pixel lies on
// horizontal stripe j when |y - (y(j) - 1)| <= 1 (0-based), which wins over vertical stripes.
cv::Vec3b spec_pixel(int x, int y, int sx, int sy) {
  static const std::vector<int> s = {4, 4, 1, 4, 3, 1, 4, 2, 1, 4, 1, 1, 3, 4, 1, 3, 3, 1, 3, 2, 1, 3,
                                     1, 1, 2, 4, 1, 2, 3, 1, 2, 2, 1, 2, 1, 1, 1, 4, 4, 2, 4, 3, 2, 4,
                                     2, 2, 3, 4, 2, 3, 3, 2, 3, 2, 2, 2, 4, 4, 3, 4, 3, 3, 3, 4, 4, 4};
  // 8-bit BGR of labels 1..8: 0.75 -> 191, 0.25 -> 64, 0.5 -> 128 (MATLAB rounding).
  static const cv::Vec3b bgr[9] = {{0, 0, 0},     {0, 0, 255},   {0, 191, 255}, {0, 255, 128}, {128, 255, 0},
                                   {255, 255, 0}, {255, 64, 0},  {255, 0, 191}, {191, 0, 255}};
  for (int j = 0; j < 66; ++j)
    if (std::abs(y - (12 + sy * j - 1)) <= 1) return bgr[2 * s[j] - 1];
  for (int i = 0; i < 66; ++i)
    if (std::abs(x - (12 + sx * i - 1)) <= 1) return bgr[2 * s[i]];
  return {0, 0, 0};
}

int count_mismatches(const cv::Mat& image, int sx, int sy) {
  int bad = 0;
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) bad += image.at<cv::Vec3b>(y, x) != spec_pixel(x, y, sx, sy);
  return bad;
}

TEST(PatternTest, SequenceIsDeBruijnB43) {
  const std::vector<int>& s = colour_grid_sequence();
  ASSERT_EQ(s.size(), 66u);
  std::set<int> windows;
  for (size_t k = 0; k + 2 < s.size(); ++k) windows.insert(s[k] * 100 + s[k + 1] * 10 + s[k + 2]);
  EXPECT_EQ(windows.size(), 64u);
}

TEST(PatternTest, Dense800x600PixelForPixel) {
  const PatternDescriptor p = make_pattern({800, 600});
  EXPECT_EQ(p.variant, PatternVariant::kDense);
  EXPECT_EQ(p.spacing_x, 11);
  EXPECT_EQ(p.spacing_y, 8);
  EXPECT_EQ(p.visible_cols, 66);
  EXPECT_EQ(p.visible_rows, 66);
  const cv::Mat image = render_pattern(p);
  ASSERT_EQ(image.size(), cv::Size(800, 600));
  ASSERT_EQ(image.type(), CV_8UC3);
  EXPECT_EQ(count_mismatches(image, 11, 8), 0);
  // Spot checks written out from the spec's tables.
  EXPECT_EQ(image.at<cv::Vec3b>(11, 11), cv::Vec3b(255, 0, 191));   // node (0,0): purple (label 7) on top
  EXPECT_EQ(image.at<cv::Vec3b>(0, 55), cv::Vec3b(255, 64, 0));     // vertical stripe 4 (s=3): blue
  EXPECT_EQ(image.at<cv::Vec3b>(67, 0), cv::Vec3b(0, 255, 128));    // horizontal stripe 7 (s=2): lime
  EXPECT_EQ(image.at<cv::Vec3b>(599, 799), cv::Vec3b(0, 0, 0));     // beyond the last stripes: black
}

TEST(PatternTest, Cropped800x600PixelForPixel) {
  const cv::Size canvas = cropped_canvas_size({800, 600});
  EXPECT_EQ(canvas, cv::Size(1920, 1440));
  const PatternDescriptor p = make_pattern({800, 600}, canvas);
  EXPECT_EQ(p.variant, PatternVariant::kCropped);
  EXPECT_EQ(p.spacing_x, 29);
  EXPECT_EQ(p.spacing_y, 21);
  EXPECT_EQ(p.visible_cols, 28);
  EXPECT_EQ(p.visible_rows, 28);
  const cv::Mat image = render_pattern(p);
  ASSERT_EQ(image.size(), cv::Size(800, 600));
  EXPECT_EQ(count_mismatches(image, 29, 21), 0);
  EXPECT_EQ(image.at<cv::Vec3b>(30, 40), cv::Vec3b(191, 0, 255));  // vertical stripe 1 (s=4): magenta
  EXPECT_EQ(image.at<cv::Vec3b>(53, 5), cv::Vec3b(0, 0, 255));     // horizontal stripe 2 (s=1): red
  EXPECT_EQ(image.at<cv::Vec3b>(0, 214), cv::Vec3b(128, 255, 0));  // vertical stripe 7 (s=2): green
  // rig-a reference: projector pixel (128, 495) 1-based is node col 4, row 23.
  EXPECT_EQ(p.projector_pixel(4, 23), cv::Point2d(127, 494));
  EXPECT_EQ(p.col_of_x(127.0), 4);
  EXPECT_EQ(p.row_of_y(494.0), 23);
}

TEST(PatternTest, AnyProjectorSize) {
  const PatternDescriptor p = make_pattern({1280, 800});
  EXPECT_EQ(p.spacing_x, 19);  // the thesis projector
  EXPECT_EQ(p.spacing_y, 11);
  EXPECT_EQ(count_mismatches(render_pattern(p), 19, 11), 0);
  EXPECT_THROW(make_pattern({800, 600}, {640, 600}), InvalidArgument);
  EXPECT_THROW(make_pattern({200, 200}), InvalidArgument);
  EXPECT_THROW(make_pattern({0, 600}), InvalidArgument);
}

TEST(PatternTest, DescriptorRoundTrip) {
  const std::string dir = testing::TempDir();
  const std::string path = descriptor_path_for(dir + "/pattern_test.png");
  EXPECT_EQ(std::filesystem::path(path).extension(), ".yml");
  const PatternDescriptor p = make_pattern({800, 600}, {1920, 1440}, 0.8f);
  save_pattern_descriptor(path, p);
  const PatternDescriptor q = load_pattern_descriptor(path);
  EXPECT_EQ(q.variant, p.variant);
  EXPECT_EQ(q.canvas_size, p.canvas_size);
  EXPECT_EQ(q.col_centres, p.col_centres);
  EXPECT_EQ(q.row_centres, p.row_centres);
  EXPECT_EQ(q.sequence, p.sequence);
  EXPECT_EQ(q.visible_cols, 28);
  EXPECT_FLOAT_EQ(q.brightness, 0.8f);
  EXPECT_EQ(q.label_bgr(2), p.label_bgr(2));
  EXPECT_EQ(cv::norm(render_pattern(q), render_pattern(p), cv::NORM_INF), 0.0);

  const std::string broken = dir + "/pattern_broken.yml";
  std::ofstream(broken) << "%YAML:1.0\nformat: gridlight-colour-grid\nvariant: dense\n";
  EXPECT_THROW(load_pattern_descriptor(broken), FileError);
  EXPECT_THROW(load_pattern_descriptor(dir + "/does_not_exist.yml"), FileError);
}

}  // namespace
}  // namespace gridlight

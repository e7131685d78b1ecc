// The renderer entry points of the C ABI: content lands where the camera model says, and every
// argument is checked.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "gridlight/gridlight.h"

namespace {

std::string last_error() { return gridlight_last_error_message(); }

gridlight_intrinsics camera() {
  gridlight_intrinsics c{};
  c.width = 320;
  c.height = 240;
  c.fx = c.fy = 400;
  c.cx = 150.3;
  c.cy = 121.7;
  return c;
}

const gridlight_pose kIdentity = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}};

class CApiRenderer : public ::testing::Test {
 protected:
  void SetUp() override {
    gridlight_renderer_options o = GRIDLIGHT_RENDERER_OPTIONS_INIT;
    o.width = 320;
    o.height = 240;
    o.msaa_samples = 0;
    ASSERT_EQ(gridlight_renderer_create(&o, &renderer_), GRIDLIGHT_OK) << last_error();
  }
  void TearDown() override { gridlight_renderer_destroy(renderer_); }
  gridlight_renderer* renderer_ = nullptr;
};

TEST_F(CApiRenderer, ACubeAheadOfTheCameraCoversItsProjection) {
  // A 100-unit cube 1000 units ahead: it spans 40 px around the principal point.
  const double world_from_cube[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1000, 0, 0, 0, 1};
  int32_t id = -1;
  ASSERT_EQ(gridlight_renderer_add_shape(renderer_, GRIDLIGHT_SHAPE_CUBE, 100.0, world_from_cube, &id), GRIDLIGHT_OK)
      << last_error();
  EXPECT_GE(id, 0);
  const gridlight_intrinsics cam = camera();
  std::vector<uint8_t> out(320 * 240 * 3, 7);
  ASSERT_EQ(gridlight_renderer_render(renderer_, &cam, &kIdentity, nullptr, out.data(), out.size(), 320 * 3,
                                      GRIDLIGHT_PIXEL_BGR8),
            GRIDLIGHT_OK)
      << last_error();
  auto lit = [&](int x, int y) {
    const uint8_t* p = &out[(static_cast<size_t>(y) * 320 + x) * 3];
    return p[0] + p[1] + p[2] > 30;
  };
  EXPECT_TRUE(lit(150, 122));   // the principal point: the cube's face
  EXPECT_TRUE(lit(150 + 15, 122 - 15));
  EXPECT_FALSE(lit(150 + 30, 122));  // beyond the face's 20 px half-width (the cube's depth adds ~1 px)
  EXPECT_FALSE(lit(10, 10));
}

TEST_F(CApiRenderer, ArgumentsAreChecked) {
  const gridlight_intrinsics cam = camera();
  std::vector<uint8_t> out(320 * 240 * 4);
  EXPECT_EQ(gridlight_renderer_render(renderer_, &cam, &kIdentity, nullptr, out.data(), 100, 320 * 3, GRIDLIGHT_PIXEL_BGR8),
            GRIDLIGHT_ERROR_BUFFER_TOO_SMALL);
  EXPECT_EQ(gridlight_renderer_render(renderer_, &cam, &kIdentity, nullptr, out.data(), out.size(), 10, GRIDLIGHT_PIXEL_BGR8),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_render(renderer_, &cam, &kIdentity, nullptr, out.data(), out.size(), 320 * 4, GRIDLIGHT_PIXEL_YUYV),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_pose bad = kIdentity;
  bad.translation[0] = NAN;
  EXPECT_EQ(gridlight_renderer_render(renderer_, &cam, &bad, nullptr, out.data(), out.size(), 320 * 4, GRIDLIGHT_PIXEL_RGBA8),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_render(renderer_, nullptr, &kIdentity, nullptr, out.data(), out.size(), 320 * 4, GRIDLIGHT_PIXEL_RGBA8),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  std::vector<uint8_t> bg(100 * 100 * 3);
  const gridlight_image_view wrong = {bg.data(), 100, 100, 300, GRIDLIGHT_PIXEL_BGR8, 0};
  EXPECT_EQ(gridlight_renderer_render(renderer_, &cam, &kIdentity, &wrong, out.data(), out.size(), 320 * 4, GRIDLIGHT_PIXEL_RGBA8),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("background is 100x100"), std::string::npos) << last_error();
  int32_t id = 0;
  EXPECT_EQ(gridlight_renderer_add_model(renderer_, "/nonexistent/model.obj", nullptr, &id), GRIDLIGHT_ERROR_FILE);
  EXPECT_EQ(gridlight_renderer_add_shape(renderer_, 99, 1.0, nullptr, &id), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_add_shape(renderer_, GRIDLIGHT_SHAPE_CUBE, -1.0, nullptr, &id), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  const double not_affine[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 1};
  EXPECT_EQ(gridlight_renderer_add_shape(renderer_, GRIDLIGHT_SHAPE_CUBE, 1.0, not_affine, &id), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_set_transform(renderer_, 12345, not_affine), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_set_occluder(nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_set_occluder(renderer_, nullptr), GRIDLIGHT_OK);  // clears
}

TEST_F(CApiRenderer, NullHandlesBuffersAndNonFiniteValuesAreRefused) {
  const gridlight_intrinsics cam = camera();
  std::vector<uint8_t> out(320 * 240 * 4);
  EXPECT_EQ(gridlight_renderer_render(nullptr, &cam, &kIdentity, nullptr, out.data(), out.size(), 320 * 4, GRIDLIGHT_PIXEL_RGBA8),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_render(renderer_, &cam, &kIdentity, nullptr, nullptr, out.size(), 320 * 4, GRIDLIGHT_PIXEL_RGBA8),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_render(renderer_, &cam, nullptr, nullptr, out.data(), out.size(), 320 * 4, GRIDLIGHT_PIXEL_RGBA8),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_render(renderer_, &cam, &kIdentity, nullptr, out.data(), out.size(), -1, GRIDLIGHT_PIXEL_RGBA8),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_render(renderer_, &cam, &kIdentity, nullptr, out.data(), out.size(), 320 * 4, GRIDLIGHT_PIXEL_GRAY8),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_intrinsics bad = cam;
  bad.fx = NAN;
  EXPECT_EQ(gridlight_renderer_render(renderer_, &bad, &kIdentity, nullptr, out.data(), out.size(), 320 * 4, GRIDLIGHT_PIXEL_RGBA8),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  bad = cam;
  bad.distortion_count = 2;
  EXPECT_EQ(gridlight_renderer_render(renderer_, &bad, &kIdentity, nullptr, out.data(), out.size(), 320 * 4, GRIDLIGHT_PIXEL_RGBA8),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  std::vector<uint8_t> bg(320 * 240 * 3);
  const gridlight_image_view short_bg = {bg.data(), 320, 240, 320 * 3 - 1, GRIDLIGHT_PIXEL_BGR8, 0};
  EXPECT_EQ(gridlight_renderer_render(renderer_, &cam, &kIdentity, &short_bg, out.data(), out.size(), 320 * 4, GRIDLIGHT_PIXEL_RGBA8),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);

  int32_t id = 0;
  EXPECT_EQ(gridlight_renderer_add_model(nullptr, "/x.obj", nullptr, &id), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_add_model(renderer_, nullptr, nullptr, &id), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_add_shape(nullptr, GRIDLIGHT_SHAPE_CUBE, 1.0, nullptr, &id), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_add_shape(renderer_, GRIDLIGHT_SHAPE_CUBE, NAN, nullptr, &id), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_add_shape(renderer_, GRIDLIGHT_SHAPE_GRID, 0.0, nullptr, &id), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  double nan_matrix[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  nan_matrix[7] = NAN;
  EXPECT_EQ(gridlight_renderer_add_shape(renderer_, GRIDLIGHT_SHAPE_AXES, 1.0, nan_matrix, &id), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  ASSERT_EQ(gridlight_renderer_add_shape(renderer_, GRIDLIGHT_SHAPE_AXES, 1.0, nullptr, &id), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(gridlight_renderer_set_transform(renderer_, id, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_set_transform(renderer_, id, nan_matrix), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_set_transform(nullptr, id, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  const double identity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_EQ(gridlight_renderer_set_transform(renderer_, id + 1000, identity), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_set_transform(renderer_, id, identity), GRIDLIGHT_OK) << last_error();
}

TEST(CApiRendererCreate, StructSizesPlanesAndSamplesAreChecked) {
  gridlight_renderer* r = reinterpret_cast<gridlight_renderer*>(0x1);
  gridlight_renderer_options o = GRIDLIGHT_RENDERER_OPTIONS_INIT;
  o.struct_size = 16;
  EXPECT_EQ(gridlight_renderer_create(&o, &r), GRIDLIGHT_ERROR_STRUCT_SIZE);
  EXPECT_EQ(r, nullptr);
  struct Newer {
    gridlight_renderer_options v1;
    double future;
  } newer{GRIDLIGHT_RENDERER_OPTIONS_INIT, 1.0};
  newer.v1.struct_size = sizeof(Newer);
  EXPECT_EQ(gridlight_renderer_create(&newer.v1, &r), GRIDLIGHT_ERROR_STRUCT_SIZE);
  o = GRIDLIGHT_RENDERER_OPTIONS_INIT;
  o.near_plane = NAN;
  EXPECT_EQ(gridlight_renderer_create(&o, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_RENDERER_OPTIONS_INIT;
  o.near_plane = 100;
  o.far_plane = 10;
  EXPECT_EQ(gridlight_renderer_create(&o, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_RENDERER_OPTIONS_INIT;
  o.msaa_samples = 3;
  EXPECT_EQ(gridlight_renderer_create(&o, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_RENDERER_OPTIONS_INIT;
  o.width = -640;
  o.height = 480;
  EXPECT_EQ(gridlight_renderer_create(&o, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(r, nullptr);
}

TEST(CApiRendererCreate, OptionsAreChecked) {
  gridlight_renderer* r = nullptr;
  gridlight_renderer_options o = GRIDLIGHT_RENDERER_OPTIONS_INIT;
  o.width = 100000;
  o.height = 100000;
  EXPECT_EQ(gridlight_renderer_create(&o, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_RENDERER_OPTIONS_INIT;
  o.backend = 42;
  EXPECT_EQ(gridlight_renderer_create(&o, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_RENDERER_OPTIONS_INIT;
  o.distortion = 9;
  EXPECT_EQ(gridlight_renderer_create(&o, &r), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_renderer_create(nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(r, nullptr);
  gridlight_renderer_destroy(nullptr);
}

}  // namespace

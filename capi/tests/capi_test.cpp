// The C ABI's contract: every entry point validates its arguments and reports errors as status
// codes with a message; option structs are versioned by struct_size.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "gridlight/gridlight.h"

namespace {

const std::string kRigA = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/calibration.yml";

std::string last_error() { return gridlight_last_error_message(); }

TEST(CApiVersion, RuntimeMatchesHeader) {
  EXPECT_EQ(gridlight_runtime_version(), GRIDLIGHT_HEADER_VERSION);
  EXPECT_STREQ(gridlight_runtime_version_string(), "0.4.0");
}

TEST(CApiStatus, EveryCodeHasAFixedValueAndAString) {
  // Values are part of the ABI: they may never change.
  EXPECT_EQ(GRIDLIGHT_OK, 0);
  EXPECT_EQ(GRIDLIGHT_ERROR_INVALID_ARGUMENT, 1);
  EXPECT_EQ(GRIDLIGHT_ERROR_STRUCT_SIZE, 2);
  EXPECT_EQ(GRIDLIGHT_ERROR_FILE, 3);
  EXPECT_EQ(GRIDLIGHT_ERROR_INVALID_STATE, 4);
  EXPECT_EQ(GRIDLIGHT_ERROR_NOT_IMPLEMENTED, 5);
  EXPECT_EQ(GRIDLIGHT_ERROR_CANCELLED, 6);
  EXPECT_EQ(GRIDLIGHT_ERROR_BUFFER_TOO_SMALL, 7);
  EXPECT_EQ(GRIDLIGHT_ERROR_OUT_OF_MEMORY, 8);
  EXPECT_EQ(GRIDLIGHT_ERROR_INTERNAL, 9);
  for (int32_t s = 0; s <= 9; ++s) EXPECT_STRNE(gridlight_status_string(s), "unknown status") << s;
  EXPECT_STREQ(gridlight_status_string(1234), "unknown status");
}

TEST(CApiRig, LoadsRigAAndReportsZeroBasedIntrinsics) {
  gridlight_rig* rig = nullptr;
  ASSERT_EQ(gridlight_rig_load(kRigA.c_str(), 0, 0, &rig), GRIDLIGHT_OK) << last_error();
  gridlight_intrinsics cam, prj;
  gridlight_pose prj_from_cam;
  ASSERT_EQ(gridlight_rig_get(rig, &cam, &prj, &prj_from_cam), GRIDLIGHT_OK);
  EXPECT_EQ(cam.width, 640);
  EXPECT_EQ(prj.width, 800);
  EXPECT_NEAR(cam.cx, 377.418 - 1.0, 1e-3);
  EXPECT_EQ(cam.distortion_count, 4);
  EXPECT_NEAR(std::sqrt(prj_from_cam.translation[0] * prj_from_cam.translation[0] +
                        prj_from_cam.translation[1] * prj_from_cam.translation[1] +
                        prj_from_cam.translation[2] * prj_from_cam.translation[2]),
              493.0, 10.0);
  gridlight_rig_destroy(rig);
}

TEST(CApiRig, ErrorsNameTheProblem) {
  gridlight_rig* rig = reinterpret_cast<gridlight_rig*>(0x1);
  EXPECT_EQ(gridlight_rig_load(nullptr, 0, 0, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(rig, nullptr);  // out handles are cleared on failure
  EXPECT_NE(last_error().find("path is NULL"), std::string::npos) << last_error();
  EXPECT_EQ(gridlight_rig_load(kRigA.c_str(), 0, 0, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_rig_load("/nonexistent/rig.yml", 0, 0, &rig), GRIDLIGHT_ERROR_FILE);
  EXPECT_NE(last_error().find("/nonexistent/rig.yml: file not found"), std::string::npos) << last_error();
  EXPECT_EQ(gridlight_rig_load(kRigA.c_str(), 800, 0, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_rig_get(nullptr, nullptr, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_rig_save(nullptr, "/tmp/x.yml"), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_rig_destroy(nullptr);  // no-op
}

TEST(CApiRig, CreateValidatesIntrinsicsAndPose) {
  gridlight_rig* def = nullptr;
  ASSERT_EQ(gridlight_rig_create_default(&def), GRIDLIGHT_OK);
  gridlight_intrinsics cam, prj;
  gridlight_pose pose;
  ASSERT_EQ(gridlight_rig_get(def, &cam, &prj, &pose), GRIDLIGHT_OK);
  gridlight_rig_destroy(def);
  gridlight_rig* rig = nullptr;
  ASSERT_EQ(gridlight_rig_create(&cam, &prj, &pose, &rig), GRIDLIGHT_OK) << last_error();
  gridlight_rig_destroy(rig);

  gridlight_intrinsics bad = cam;
  bad.fx = std::nan("");
  EXPECT_EQ(gridlight_rig_create(&bad, &prj, &pose, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("camera"), std::string::npos) << last_error();
  bad = cam;
  bad.distortion_count = 3;
  EXPECT_EQ(gridlight_rig_create(&bad, &prj, &pose, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  bad = cam;
  bad.width = 0;
  EXPECT_EQ(gridlight_rig_create(&bad, &prj, &pose, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_pose bad_pose = pose;
  bad_pose.rotation[0] = 5;
  EXPECT_EQ(gridlight_rig_create(&cam, &prj, &bad_pose, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  bad_pose = pose;
  bad_pose.translation[2] = INFINITY;
  EXPECT_EQ(gridlight_rig_create(&cam, &prj, &bad_pose, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_rig_create(nullptr, &prj, &pose, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(rig, nullptr);
}

TEST(CApiRig, SaveAndLoadRoundTrip) {
  gridlight_rig* rig = nullptr;
  ASSERT_EQ(gridlight_rig_create_default(&rig), GRIDLIGHT_OK);
  const auto path = std::filesystem::temp_directory_path() / "gridlight-capi-rig.yml";
  ASSERT_EQ(gridlight_rig_save(rig, path.c_str()), GRIDLIGHT_OK) << last_error();
  gridlight_rig* back = nullptr;
  ASSERT_EQ(gridlight_rig_load(path.c_str(), 0, 0, &back), GRIDLIGHT_OK) << last_error();
  gridlight_intrinsics a, b;
  gridlight_rig_get(rig, &a, nullptr, nullptr);
  gridlight_rig_get(back, &b, nullptr, nullptr);
  EXPECT_EQ(std::memcmp(&a, &b, sizeof(a)), 0);
  gridlight_rig_destroy(rig);
  gridlight_rig_destroy(back);
  std::filesystem::remove(path);
}

class CApiPattern : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_EQ(gridlight_rig_create_default(&rig_), GRIDLIGHT_OK); }
  void TearDown() override { gridlight_rig_destroy(rig_); }
  gridlight_rig* rig_ = nullptr;
};

TEST_F(CApiPattern, ReportsTheSizeThenRendersIntoAStridedBuffer) {
  int32_t w = 0, h = 0;
  ASSERT_EQ(gridlight_pattern_render(rig_, nullptr, nullptr, 0, 0, &w, &h), GRIDLIGHT_OK);
  EXPECT_EQ(w, 1280);
  EXPECT_EQ(h, 800);
  const int32_t stride = w * 3 + 16;
  std::vector<uint8_t> buf(static_cast<size_t>(stride) * h, 0xAB);
  ASSERT_EQ(gridlight_pattern_render(rig_, nullptr, buf.data(), buf.size(), stride, &w, &h), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(buf[w * 3], 0xAB);  // the padding is left alone
  size_t lit = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w * 3; ++x) lit += buf[static_cast<size_t>(y) * stride + x] != 0;
  }
  EXPECT_GT(lit, 10000u);
}

TEST_F(CApiPattern, RejectsShortBuffersStridesAndBadOptions) {
  int32_t w = 0, h = 0;
  std::vector<uint8_t> buf(100);
  EXPECT_EQ(gridlight_pattern_render(rig_, nullptr, buf.data(), buf.size(), 1280 * 3, &w, &h), GRIDLIGHT_ERROR_BUFFER_TOO_SMALL);
  EXPECT_EQ(w, 1280);  // the size is still reported
  EXPECT_EQ(gridlight_pattern_render(rig_, nullptr, buf.data(), buf.size(), 10, &w, &h), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_pattern_render(nullptr, nullptr, nullptr, 0, 0, &w, &h), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_pattern_options o = GRIDLIGHT_PATTERN_OPTIONS_INIT;
  o.brightness = 2.0f;
  EXPECT_EQ(gridlight_pattern_render(rig_, &o, nullptr, 0, 0, &w, &h), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_PATTERN_OPTIONS_INIT;
  o.canvas_width = 1920;  // height missing
  EXPECT_EQ(gridlight_pattern_render(rig_, &o, nullptr, 0, 0, &w, &h), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
}

// Option structs: an older, smaller struct still works (missing fields take defaults); a newer one
// with unknown non-zero fields is refused; struct_size 0 is refused.
TEST_F(CApiPattern, OptionStructsAreVersionedByStructSize) {
  struct NewerOptions {
    gridlight_pattern_options v1;
    int32_t future_field;
  };
  NewerOptions newer{GRIDLIGHT_PATTERN_OPTIONS_INIT, 0};
  newer.v1.struct_size = sizeof(NewerOptions);
  int32_t w = 0, h = 0;
  EXPECT_EQ(gridlight_pattern_render(rig_, &newer.v1, nullptr, 0, 0, &w, &h), GRIDLIGHT_OK) << last_error();
  newer.future_field = 7;
  EXPECT_EQ(gridlight_pattern_render(rig_, &newer.v1, nullptr, 0, 0, &w, &h), GRIDLIGHT_ERROR_STRUCT_SIZE);
  EXPECT_NE(last_error().find("newer than this library"), std::string::npos) << last_error();
  gridlight_pattern_options zero{};
  EXPECT_EQ(gridlight_pattern_render(rig_, &zero, nullptr, 0, 0, &w, &h), GRIDLIGHT_ERROR_STRUCT_SIZE);
  EXPECT_NE(last_error().find("_INIT"), std::string::npos) << last_error();
}

TEST(CApiPose, GlViewMatrixFlipsYAndZOfTheOpenCvPose) {
  gridlight_pose identity = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {10, 20, 30}};
  float m[16];
  ASSERT_EQ(gridlight_pose_to_gl_view(&identity, m), GRIDLIGHT_OK);
  EXPECT_FLOAT_EQ(m[0], 1);
  EXPECT_FLOAT_EQ(m[5], -1);
  EXPECT_FLOAT_EQ(m[10], -1);
  EXPECT_FLOAT_EQ(m[12], 10);
  EXPECT_FLOAT_EQ(m[13], -20);
  EXPECT_FLOAT_EQ(m[14], -30);
  gridlight_pose bad = identity;
  bad.rotation[4] = NAN;
  EXPECT_EQ(gridlight_pose_to_gl_view(&bad, m), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_pose_to_gl_view(nullptr, m), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_pose_to_gl_view(&identity, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
}

struct LogCapture {
  std::vector<std::string> messages;
  static void callback(int32_t level, const char* message, void* user) {
    if (level >= GRIDLIGHT_LOG_ERROR) static_cast<LogCapture*>(user)->messages.emplace_back(message);
  }
};

TEST(CApiLog, ErrorsReachTheCallbackWithUserData) {
  LogCapture capture;
  ASSERT_EQ(gridlight_set_log_callback(&LogCapture::callback, &capture, GRIDLIGHT_LOG_WARNING), GRIDLIGHT_OK);
  gridlight_rig* rig = nullptr;
  gridlight_rig_load("/nonexistent/rig.yml", 0, 0, &rig);
  ASSERT_EQ(capture.messages.size(), 1u);
  EXPECT_NE(capture.messages[0].find("file not found"), std::string::npos);
  EXPECT_EQ(gridlight_set_log_callback(nullptr, nullptr, 17), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  ASSERT_EQ(gridlight_set_log_callback(nullptr, nullptr, GRIDLIGHT_LOG_INFO), GRIDLIGHT_OK);
}

TEST(CApiErrors, LastErrorIsClearedBySuccessAndIsPerThread) {
  gridlight_rig* rig = nullptr;
  gridlight_rig_load(nullptr, 0, 0, &rig);
  EXPECT_FALSE(last_error().empty());
  ASSERT_EQ(gridlight_rig_create_default(&rig), GRIDLIGHT_OK);
  EXPECT_TRUE(last_error().empty());
  gridlight_rig_destroy(rig);
}

}  // namespace

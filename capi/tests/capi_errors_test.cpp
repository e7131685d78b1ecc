// Error cases of the C ABI's entry points that the flow tests (capi_test, capi_session_test,
// capi_renderer_test) leave out: NULL arguments, struct sizes too small or with an unknown tail,
// zero, negative and giant sizes, short strides, NaN, and calls in the wrong state. Every call
// must return the documented status, leave out-handles NULL and say why in the last error.
// Also the inputs the fuzzers found (capi/fuzz/regressions), each of which must end in an error.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "gridlight/gridlight.h"

namespace {

namespace fs = std::filesystem;

std::string last_error() { return gridlight_last_error_message(); }

// A scratch folder per test binary run, removed at the end.
class Scratch {
 public:
  Scratch() : dir_(fs::temp_directory_path() / ("gridlight-capi-errors-" + std::to_string(::getpid()))) {
    fs::create_directories(dir_);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

 private:
  fs::path dir_;
};

gridlight_pose identity_pose() { return {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}}; }

TEST(CApiErrorsCore, LogLevelAndPoseAreValidated) {
  EXPECT_EQ(gridlight_set_log_callback(nullptr, nullptr, -1), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("min_level -1"), std::string::npos) << last_error();
  EXPECT_EQ(gridlight_set_log_callback(nullptr, nullptr, GRIDLIGHT_LOG_ERROR + 1), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  float m[16];
  gridlight_pose scaled = identity_pose();
  scaled.rotation[0] = 2;  // finite, but not a rotation
  EXPECT_EQ(gridlight_pose_to_gl_view(&scaled, m), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("not a rotation"), std::string::npos) << last_error();
  gridlight_pose inf = identity_pose();
  inf.translation[1] = -INFINITY;
  EXPECT_EQ(gridlight_pose_to_gl_view(&inf, m), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_STREQ(gridlight_status_string(-1), "unknown status");
  EXPECT_STREQ(gridlight_tracking_state_string(-1), "unknown state");
  EXPECT_STREQ(gridlight_tracking_state_string(4), "unknown state");
  EXPECT_STREQ(gridlight_tracking_reason_string(-1), "unknown reason");
  EXPECT_STREQ(gridlight_tracking_reason_string(11), "unknown reason");
}

TEST(CApiErrorsRig, LoadRefusesBadSizesFoldersEmptyAndHugeFiles) {
  const Scratch scratch;
  gridlight_rig* rig = reinterpret_cast<gridlight_rig*>(0x1);
  const std::string good = std::string(GRIDLIGHT_SOURCE_DIR) + "/capi/fuzz/corpus/rig/gridlight-rig.yml";
  EXPECT_EQ(gridlight_rig_load(good.c_str(), -800, -600, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(rig, nullptr);
  EXPECT_EQ(gridlight_rig_load(good.c_str(), 0, 600, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_rig_load(fs::temp_directory_path().c_str(), 0, 0, &rig), GRIDLIGHT_ERROR_FILE);
  EXPECT_NE(last_error().find("folder"), std::string::npos) << last_error();
  EXPECT_EQ(gridlight_rig_load(scratch.file("empty.yml", "").c_str(), 0, 0, &rig), GRIDLIGHT_ERROR_FILE);
  EXPECT_NE(last_error().find("empty"), std::string::npos) << last_error();
  EXPECT_EQ(gridlight_rig_load(scratch.file("blank.yml", "  \n\n").c_str(), 0, 0, &rig), GRIDLIGHT_ERROR_FILE);
  // A sparse 17 MiB file: refused by its size, before anything is read.
  const std::string huge = scratch.file("huge.yml", "%YAML:1.0\n");
  fs::resize_file(huge, 17u << 20);
  EXPECT_EQ(gridlight_rig_load(huge.c_str(), 0, 0, &rig), GRIDLIGHT_ERROR_FILE);
  EXPECT_NE(last_error().find("too big"), std::string::npos) << last_error();
  EXPECT_EQ(rig, nullptr);
  ASSERT_EQ(gridlight_rig_load(good.c_str(), 0, 0, &rig), GRIDLIGHT_OK) << last_error();
  gridlight_rig_destroy(rig);
}

TEST(CApiErrorsRig, CreateGetAndSaveRefuseNullAndBadValues) {
  gridlight_rig* def = nullptr;
  EXPECT_EQ(gridlight_rig_create_default(nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  ASSERT_EQ(gridlight_rig_create_default(&def), GRIDLIGHT_OK);
  gridlight_intrinsics cam, prj;
  gridlight_pose pose;
  ASSERT_EQ(gridlight_rig_get(def, &cam, &prj, &pose), GRIDLIGHT_OK);
  gridlight_rig* rig = reinterpret_cast<gridlight_rig*>(0x1);
  EXPECT_EQ(gridlight_rig_create(&cam, nullptr, &pose, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(rig, nullptr);
  EXPECT_EQ(gridlight_rig_create(&cam, &prj, nullptr, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_rig_create(&cam, &prj, &pose, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_intrinsics bad = cam;
  bad.reserved = 1;
  EXPECT_EQ(gridlight_rig_create(&bad, &prj, &pose, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("reserved"), std::string::npos) << last_error();
  bad = cam;
  bad.height = -480;
  EXPECT_EQ(gridlight_rig_create(&bad, &prj, &pose, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  bad = cam;
  bad.distortion_count = 4;
  bad.distortion[2] = std::nan("");
  EXPECT_EQ(gridlight_rig_create(&bad, &prj, &pose, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  bad = prj;
  bad.cy = INFINITY;
  EXPECT_EQ(gridlight_rig_create(&cam, &bad, &pose, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("projector"), std::string::npos) << last_error();
  gridlight_pose reflection = pose;
  for (int i = 0; i < 3; ++i) reflection.rotation[6 + i] = -reflection.rotation[6 + i];  // det = -1
  EXPECT_EQ(gridlight_rig_create(&cam, &prj, &reflection, &rig), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(rig, nullptr);

  EXPECT_EQ(gridlight_rig_save(def, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_rig_save(def, "/nonexistent-folder/rig.yml"), GRIDLIGHT_ERROR_FILE);
  EXPECT_FALSE(last_error().empty());
  gridlight_rig_destroy(def);
}

TEST(CApiErrorsPattern, NanBrightnessNegativeSizesAndStridesAndOldStructs) {
  gridlight_rig* rig = nullptr;
  ASSERT_EQ(gridlight_rig_create_default(&rig), GRIDLIGHT_OK);
  int32_t w = 0, h = 0;
  gridlight_pattern_options o = GRIDLIGHT_PATTERN_OPTIONS_INIT;
  o.brightness = NAN;
  EXPECT_EQ(gridlight_pattern_render(rig, &o, nullptr, 0, 0, &w, &h), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_PATTERN_OPTIONS_INIT;
  o.brightness = -0.5f;
  EXPECT_EQ(gridlight_pattern_render(rig, &o, nullptr, 0, 0, &w, &h), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_PATTERN_OPTIONS_INIT;
  o.canvas_width = -1920;
  o.canvas_height = -1440;
  EXPECT_EQ(gridlight_pattern_render(rig, &o, nullptr, 0, 0, &w, &h), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_PATTERN_OPTIONS_INIT;
  o.struct_size = 8;  // smaller than the first release
  EXPECT_EQ(gridlight_pattern_render(rig, &o, nullptr, 0, 0, &w, &h), GRIDLIGHT_ERROR_STRUCT_SIZE);
  o.struct_size = 1u << 20;  // implausible: refused before the tail is read
  EXPECT_EQ(gridlight_pattern_render(rig, &o, nullptr, 0, 0, &w, &h), GRIDLIGHT_ERROR_STRUCT_SIZE);
  EXPECT_NE(last_error().find("not plausible"), std::string::npos) << last_error();
  std::vector<uint8_t> buf(16);
  EXPECT_EQ(gridlight_pattern_render(rig, nullptr, buf.data(), buf.size(), -3840, &w, &h), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_pattern_render(rig, nullptr, buf.data(), 0, 1280 * 3, &w, &h), GRIDLIGHT_ERROR_BUFFER_TOO_SMALL);
  // Sizes are optional outputs.
  EXPECT_EQ(gridlight_pattern_render(rig, nullptr, nullptr, 0, 0, nullptr, nullptr), GRIDLIGHT_OK);
  gridlight_rig_destroy(rig);
}

TEST(CApiErrorsSession, CreateRefusesOldStructsUnknownTailsAndNan) {
  gridlight_rig* rig = nullptr;
  ASSERT_EQ(gridlight_rig_create_default(&rig), GRIDLIGHT_OK);
  gridlight_session* s = reinterpret_cast<gridlight_session*>(0x1);
  gridlight_session_options o = GRIDLIGHT_SESSION_OPTIONS_INIT;
  o.struct_size = 4;
  EXPECT_EQ(gridlight_session_create(rig, &o, &s), GRIDLIGHT_ERROR_STRUCT_SIZE);
  EXPECT_EQ(s, nullptr);
  struct Newer {
    gridlight_session_options v1;
    int64_t future;
  } newer;
  // Zeroed first: the padding after v1 is part of the tail the library checks.
  std::memset(&newer, 0, sizeof(newer));
  newer.v1 = GRIDLIGHT_SESSION_OPTIONS_INIT;
  newer.future = 3;
  newer.v1.struct_size = sizeof(Newer);
  EXPECT_EQ(gridlight_session_create(rig, &newer.v1, &s), GRIDLIGHT_ERROR_STRUCT_SIZE);
  EXPECT_NE(last_error().find("newer than this library"), std::string::npos) << last_error();
  newer.future = 0;
  ASSERT_EQ(gridlight_session_create(rig, &newer.v1, &s), GRIDLIGHT_OK) << last_error();
  gridlight_session_destroy(s);
  o = GRIDLIGHT_SESSION_OPTIONS_INIT;
  o.ratio_test = NAN;
  EXPECT_EQ(gridlight_session_create(rig, &o, &s), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_SESSION_OPTIONS_INIT;
  o.ratio_test = -0.1f;
  EXPECT_EQ(gridlight_session_create(rig, &o, &s), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_SESSION_OPTIONS_INIT;
  o.max_keypoints = -1;
  EXPECT_EQ(gridlight_session_create(rig, &o, &s), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_SESSION_OPTIONS_INIT;
  o.use_klt = -2;
  EXPECT_EQ(gridlight_session_create(rig, &o, &s), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_SESSION_OPTIONS_INIT;
  o.canvas_width = -1;
  o.canvas_height = -1;
  EXPECT_EQ(gridlight_session_create(rig, &o, &s), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(s, nullptr);
  gridlight_rig_destroy(rig);
}

// Calls that need no scan: NULL handles and paths, and the states before the first scan.
TEST(CApiErrorsSession, NullArgumentsAndCallsBeforeAScan) {
  const Scratch scratch;
  gridlight_rig* rig = nullptr;
  gridlight_session* s = nullptr;
  ASSERT_EQ(gridlight_rig_create_default(&rig), GRIDLIGHT_OK);
  ASSERT_EQ(gridlight_session_create(rig, nullptr, &s), GRIDLIGHT_OK);
  std::vector<uint8_t> pixels(640 * 480 * 3, 0);
  const gridlight_image_view black = {pixels.data(), 640, 480, 640 * 3, GRIDLIGHT_PIXEL_BGR8, 0.0};
  gridlight_scan* scan = reinterpret_cast<gridlight_scan*>(0x1);
  EXPECT_EQ(gridlight_session_scan(nullptr, &black, &black, nullptr, &scan), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(scan, nullptr);
  EXPECT_EQ(gridlight_session_scan(s, nullptr, &black, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("pattern_frame is NULL"), std::string::npos) << last_error();
  EXPECT_EQ(gridlight_session_scan(s, &black, nullptr, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_error().find("reference_frame is NULL"), std::string::npos) << last_error();
  gridlight_image_view short_stride = black;
  short_stride.stride_bytes = 640 * 3 - 1;
  EXPECT_EQ(gridlight_session_scan(s, &short_stride, &black, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_image_view zero = black;
  zero.width = 0;
  EXPECT_EQ(gridlight_session_scan(s, &black, &zero, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_scan_options so = GRIDLIGHT_SCAN_OPTIONS_INIT;
  so.struct_size = 8;
  EXPECT_EQ(gridlight_session_scan(s, &black, &black, &so, nullptr), GRIDLIGHT_ERROR_STRUCT_SIZE);

  // Before a scan there is no map: save and track are in the wrong state, reset is harmless.
  EXPECT_EQ(gridlight_session_save_map(s, scratch.path("x.map.yml").c_str()), GRIDLIGHT_ERROR_INVALID_STATE);
  gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
  EXPECT_EQ(gridlight_session_track(s, &black, &r), GRIDLIGHT_ERROR_INVALID_STATE);
  EXPECT_EQ(gridlight_session_reset(s), GRIDLIGHT_OK);
  EXPECT_EQ(gridlight_session_reset(nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_session_save_map(nullptr, scratch.path("x.map.yml").c_str()), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_session_save_map(s, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_session_load_map(nullptr, scratch.path("x.map.yml").c_str()), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_session_load_map(s, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_session_load_map(s, scratch.file("empty.map.yml", "").c_str()), GRIDLIGHT_ERROR_FILE);

  EXPECT_EQ(gridlight_scan_get_info(nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_scan_export_ply(nullptr, scratch.path("x.ply").c_str(), GRIDLIGHT_PLY_MESH),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_session_destroy(s);
  gridlight_rig_destroy(rig);
}

TEST(CApiErrorsVirtualRig, CreateAndRenderAreValidated) {
  gridlight_rig* rig = nullptr;
  ASSERT_EQ(gridlight_rig_create_default(&rig), GRIDLIGHT_OK);
  gridlight_virtual_rig* vr = reinterpret_cast<gridlight_virtual_rig*>(0x1);
  EXPECT_EQ(gridlight_virtual_rig_create(nullptr, nullptr, &vr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(vr, nullptr);
  EXPECT_EQ(gridlight_virtual_rig_create(rig, nullptr, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_virtual_rig_options o = GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT;
  o.struct_size = 12;
  EXPECT_EQ(gridlight_virtual_rig_create(rig, &o, &vr), GRIDLIGHT_ERROR_STRUCT_SIZE);
  o = GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT;
  o.supersampling = 9;
  EXPECT_EQ(gridlight_virtual_rig_create(rig, &o, &vr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT;
  o.supersampling = -1;
  EXPECT_EQ(gridlight_virtual_rig_create(rig, &o, &vr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT;
  o.read_noise = NAN;
  EXPECT_EQ(gridlight_virtual_rig_create(rig, &o, &vr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  o = GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT;
  o.scene_path = "/nonexistent/scene.yml";
  EXPECT_EQ(gridlight_virtual_rig_create(rig, &o, &vr), GRIDLIGHT_ERROR_FILE);
  EXPECT_NE(last_error().find("/nonexistent/scene.yml"), std::string::npos) << last_error();
  EXPECT_EQ(vr, nullptr);

  o = GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT;
  o.supersampling = 1;
  ASSERT_EQ(gridlight_virtual_rig_create(rig, &o, &vr), GRIDLIGHT_OK) << last_error();
  std::vector<uint8_t> buf(640 * 480 * 3);
  EXPECT_EQ(gridlight_virtual_rig_render(nullptr, GRIDLIGHT_PROJECT_WHITE, nullptr, 0, buf.data(), buf.size(), 640 * 3),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_virtual_rig_render(vr, GRIDLIGHT_PROJECT_WHITE, nullptr, 0, nullptr, buf.size(), 640 * 3),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_virtual_rig_render(vr, 3, nullptr, 0, buf.data(), buf.size(), 640 * 3), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_virtual_rig_render(vr, -1, nullptr, 0, buf.data(), buf.size(), 640 * 3), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_virtual_rig_render(vr, GRIDLIGHT_PROJECT_WHITE, nullptr, 0, buf.data(), buf.size(), 640 * 3 - 1),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_virtual_rig_render(vr, GRIDLIGHT_PROJECT_WHITE, nullptr, 0, buf.data(), buf.size(), -1),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_virtual_rig_render(vr, GRIDLIGHT_PROJECT_WHITE, nullptr, 0, buf.data(), buf.size() - 1, 640 * 3),
            GRIDLIGHT_ERROR_BUFFER_TOO_SMALL);
  EXPECT_NE(last_error().find("needed"), std::string::npos) << last_error();
  gridlight_pose nan_pose = identity_pose();
  nan_pose.rotation[3] = NAN;
  EXPECT_EQ(gridlight_virtual_rig_render(vr, GRIDLIGHT_PROJECT_WHITE, &nan_pose, 0, buf.data(), buf.size(), 640 * 3),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_pose sheared = identity_pose();
  sheared.rotation[1] = 0.5;
  EXPECT_EQ(gridlight_virtual_rig_render(vr, GRIDLIGHT_PROJECT_WHITE, &sheared, 0, buf.data(), buf.size(), 640 * 3),
            GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  gridlight_virtual_rig_destroy(vr);
  gridlight_virtual_rig_destroy(nullptr);
  gridlight_rig_destroy(rig);
}

TEST(CApiErrorsImageWrite, ViewsPathsAndExtensionsAreChecked) {
  const Scratch scratch;
  std::vector<uint8_t> pixels(8 * 4 * 4, 128);
  const gridlight_image_view rgba = {pixels.data(), 8, 4, 32, GRIDLIGHT_PIXEL_RGBA8, 0.0};
  EXPECT_EQ(gridlight_image_write(&rgba, scratch.path("ok.png").c_str()), GRIDLIGHT_OK) << last_error();
  EXPECT_EQ(gridlight_image_write(nullptr, scratch.path("x.png").c_str()), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_image_write(&rgba, nullptr), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(gridlight_image_write(&rgba, scratch.path("x.unknown-extension").c_str()), GRIDLIGHT_ERROR_FILE);
  EXPECT_EQ(gridlight_image_write(&rgba, "/nonexistent-folder/x.png"), GRIDLIGHT_ERROR_FILE);
  gridlight_image_view bad = rgba;
  bad.stride_bytes = 31;
  EXPECT_EQ(gridlight_image_write(&bad, scratch.path("x.png").c_str()), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  bad = rgba;
  bad.height = -4;
  EXPECT_EQ(gridlight_image_write(&bad, scratch.path("x.png").c_str()), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  bad = rgba;
  bad.width = 20000;  // above the 16384 limit, whatever the stride says
  bad.stride_bytes = 20000 * 4;
  EXPECT_EQ(gridlight_image_write(&bad, scratch.path("x.png").c_str()), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  bad = rgba;
  bad.pixel_format = GRIDLIGHT_PIXEL_YUYV;
  bad.width = 7;  // YUYV needs an even width
  EXPECT_EQ(gridlight_image_write(&bad, scratch.path("x.png").c_str()), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  bad = rgba;
  bad.pixel_format = 0;
  EXPECT_EQ(gridlight_image_write(&bad, scratch.path("x.png").c_str()), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
  bad = rgba;
  bad.timestamp = INFINITY;
  EXPECT_EQ(gridlight_image_write(&bad, scratch.path("x.png").c_str()), GRIDLIGHT_ERROR_INVALID_ARGUMENT);
}

// Inputs the rig-file fuzzer found (crashes, out-of-memory and a parser that never returned):
// each must now end in GRIDLIGHT_ERROR_FILE with a message. A regression that hangs again is
// caught by this test's ctest timeout.
TEST(CApiFuzzRegressions, RigFileInputsEndInAFileError) {
  const fs::path dir = fs::path(GRIDLIGHT_SOURCE_DIR) / "capi/fuzz/regressions/rig";
  ASSERT_TRUE(fs::is_directory(dir)) << dir;
  int n = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    gridlight_rig* rig = reinterpret_cast<gridlight_rig*>(0x1);
    EXPECT_EQ(gridlight_rig_load(entry.path().c_str(), 800, 600, &rig), GRIDLIGHT_ERROR_FILE) << entry.path();
    EXPECT_EQ(rig, nullptr);
    EXPECT_FALSE(last_error().empty());
    ++n;
  }
  EXPECT_GE(n, 3);
}

}  // namespace

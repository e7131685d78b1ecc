#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <filesystem>
#include <fstream>

#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/core/error.hpp"

namespace gridlight {
namespace {

namespace fs = std::filesystem;

const std::string kRigA = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a/calibration.yml";

class RigFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("gridlight-rig-test-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name)) << text;
    return path(name);
  }
  fs::path dir_;
};

RigCalibration sample_rig() {
  RigCalibration rig;
  rig.camera.image_size = {640, 480};
  rig.camera.fx = 1796.10;
  rig.camera.fy = 1792.37;
  rig.camera.cx = 259.97;
  rig.camera.cy = 288.02;
  rig.camera.distortion = {-0.23, -5.46, 0, 0, 0};
  rig.projector.image_size = {1280, 800};
  rig.projector.fx = 1404.45;
  rig.projector.fy = 1348.78;
  rig.projector.cx = 477.97;
  rig.projector.cy = 276.15;
  rig.projector.distortion = {-0.48, 2.57, -0.03, -0.01};
  rig.prj_from_cam = RigidTransform::from_rodrigues({0.1, -0.33, 0.05}, {377.29, -291.63, 243.83});
  return rig;
}

void expect_same(const RigCalibration& a, const RigCalibration& b) {
  for (const auto* pair : {&a.camera, &a.projector}) {
    const CameraIntrinsics& x = *pair;
    const CameraIntrinsics& y = pair == &a.camera ? b.camera : b.projector;
    EXPECT_EQ(x.image_size, y.image_size);
    EXPECT_DOUBLE_EQ(x.fx, y.fx);
    EXPECT_DOUBLE_EQ(x.fy, y.fy);
    EXPECT_NEAR(x.cx, y.cx, 1e-12);
    EXPECT_NEAR(x.cy, y.cy, 1e-12);
    ASSERT_EQ(x.distortion.size(), y.distortion.size());
    for (size_t i = 0; i < x.distortion.size(); ++i) EXPECT_DOUBLE_EQ(x.distortion[i], y.distortion[i]);
  }
  EXPECT_LT(cv::norm(a.prj_from_cam.R - b.prj_from_cam.R), 1e-12);
  EXPECT_LT(cv::norm(a.prj_from_cam.t - b.prj_from_cam.t), 1e-12);
}

TEST_F(RigFileTest, AllThreeFormatsRoundTrip) {
  const RigCalibration rig = sample_rig();
  for (auto format : {RigFileFormat::kGridlight, RigFileFormat::kProCamCalib, RigFileFormat::kOpenCvStereo}) {
    for (const char* ext : {".yml", ".xml", ".json"}) {
      const std::string p = path(std::string("rig-") + to_string(format) + ext);
      save_rig(p, rig, format);
      const LoadedRig loaded = load_rig(p);
      EXPECT_EQ(loaded.format, format) << p;
      expect_same(rig, loaded.rig);
    }
  }
}

TEST_F(RigFileTest, ProCamCalibPixelsAreOneBasedOnDisk) {
  const RigCalibration rig = sample_rig();
  const std::string p = path("procam.yml");
  save_rig(p, rig, RigFileFormat::kProCamCalib);
  cv::FileStorage fs(p, cv::FileStorage::READ);
  cv::Mat camK;
  fs["camK"] >> camK;
  EXPECT_DOUBLE_EQ(camK.at<double>(0, 2), rig.camera.cx + 1.0);
  EXPECT_DOUBLE_EQ(camK.at<double>(1, 2), rig.camera.cy + 1.0);
}

TEST(RigFileRigA, LoadsAndConvertsToZeroBasedPixels) {
  const LoadedRig loaded = load_rig(kRigA);
  EXPECT_EQ(loaded.format, RigFileFormat::kProCamCalib);
  EXPECT_NE(loaded.description.find("calib-info.yml"), std::string::npos) << loaded.description;
  EXPECT_EQ(loaded.rig.camera.image_size, cv::Size(640, 480));
  EXPECT_EQ(loaded.rig.projector.image_size, cv::Size(800, 600));
  EXPECT_NEAR(loaded.rig.camera.cx, 377.41808850498359 - 1.0, 1e-9);
  EXPECT_NEAR(loaded.rig.projector.cy, 634.44386408130072 - 1.0, 1e-9);
  EXPECT_NEAR(cv::norm(loaded.rig.prj_from_cam.t), 493.0, 10.0);
}

// The reference correspondences of view 1 (1-based in the file) lie on their epipolar lines when
// converted to 0-based pixels and undistorted with the loaded rig.
TEST(RigFileRigA, ReferenceCorrespondencesLieOnEpipolarLines) {
  const LoadedRig loaded = load_rig(kRigA);
  cv::FileStorage fs(kRigA, cv::FileStorage::READ);
  cv::Mat cam, prj;
  fs["camImgPts"][0] >> cam;
  fs["prjImgPts"][0] >> prj;
  ASSERT_EQ(cam.rows, prj.rows);
  ASSERT_GT(cam.rows, 20);
  std::vector<cv::Point2d> cam_px, prj_px;
  for (int i = 0; i < cam.rows; ++i) {
    cam_px.push_back({cam.at<double>(i, 0) - 1.0, cam.at<double>(i, 1) - 1.0});
    prj_px.push_back({prj.at<double>(i, 0) - 1.0, prj.at<double>(i, 1) - 1.0});
  }
  const auto cam_u = undistort_pixels(loaded.rig.camera, cam_px);
  const auto prj_u = undistort_pixels(loaded.rig.projector, prj_px);
  const cv::Matx33d F = loaded.rig.fundamental();
  std::vector<double> d;
  for (size_t i = 0; i < cam_u.size(); ++i) d.push_back(epipolar_distance(F, cam_u[i], prj_u[i]));
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  EXPECT_LT(d[d.size() / 2], 0.5);
}

TEST_F(RigFileTest, ProCamCalibWithoutSizesNeedsThemFromTheCaller) {
  cv::FileStorage src(kRigA, cv::FileStorage::READ);
  cv::Mat camK, camKc, prjK, prjKc, R, T;
  src["camK"] >> camK;
  src["camKc"] >> camKc;
  src["prjK"] >> prjK;
  src["prjKc"] >> prjKc;
  src["R"] >> R;
  src["T"] >> T;
  const std::string p = path("bare.yml");
  {
    cv::FileStorage fs(p, cv::FileStorage::WRITE);
    fs << "camK" << camK << "camKc" << camKc << "prjK" << prjK << "prjKc" << prjKc << "R" << R << "T" << T;
  }
  EXPECT_THROW(load_rig(p), FileError);
  RigLoadOptions options;
  options.camera_size = {640, 480};
  options.projector_size = {800, 600};
  EXPECT_EQ(load_rig(p, options).rig.projector.image_size, cv::Size(800, 600));
}

struct BadFile {
  const char* name;
  std::string text;
  const char* expected_fragment;  // must appear in the message
};

std::string gridlight_rig_text(const std::string& camera_extra = "", const std::string& r = "[1,0,0,0,1,0,0,0,1]",
                               const std::string& version = "1", const std::string& fx = "1000") {
  return "%YAML:1.0\n---\nformat: gridlight-rig\nversion: " + version +
         "\nunits: mm\ncamera:\n  width: 640\n  height: 480\n  fx: " + fx +
         "\n  fy: 1000\n  cx: 320\n  cy: 240\n" + camera_extra +
         "projector:\n  width: 800\n  height: 600\n  fx: 1500\n  fy: 1500\n  cx: 400\n  cy: 300\n"
         "prj_from_cam:\n  R: !!opencv-matrix\n    rows: 3\n    cols: 3\n    dt: d\n    data: " + r +
         "\n  T: !!opencv-matrix\n    rows: 3\n    cols: 1\n    dt: d\n    data: [400, 0, 0]\n";
}

TEST_F(RigFileTest, GoodGridlightTextLoads) {
  EXPECT_NO_THROW(load_rig(write("good.yml", gridlight_rig_text())));
}

TEST_F(RigFileTest, EachBadFileGivesAnErrorNamingFileKeyAndProblem) {
  std::string missing_cy = gridlight_rig_text();
  missing_cy.replace(missing_cy.find("  cy: 240\n"), 10, "");
  std::string truncated = gridlight_rig_text();
  truncated.resize(truncated.size() / 2);
  truncated += "  [ 1, 2";
  const std::vector<BadFile> cases = {
      {"empty.yml", "", "empty"},
      {"truncated.yml", truncated, "truncated.yml"},
      {"missing-key.yml", missing_cy, "camera.cy': missing"},
      {"bad-shape.yml", gridlight_rig_text("", "[1,0,0,0,1,0]"), "prj_from_cam.R"},
      {"non-finite.yml", gridlight_rig_text("  distortion: [.nan, 0, 0, 0]\n"), "non-finite"},
      {"bad-distortion.yml", gridlight_rig_text("  distortion: [0.1, 0.2, 0.3]\n"), "distortion coefficients"},
      {"negative-focal.yml", gridlight_rig_text("", "[1,0,0,0,1,0,0,0,1]", "1", "-5"), "camera.fx"},
      {"not-rotation.yml", gridlight_rig_text("", "[1,0,0,0,2,0,0,0,1]"), "not a rotation"},
      {"version.yml", gridlight_rig_text("", "[1,0,0,0,1,0,0,0,1]", "7"), "unknown format version 7"},
      // Past int's range: the message shows it as written (a cast to int there was undefined).
      {"huge-version.yml", gridlight_rig_text("", "[1,0,0,0,1,0,0,0,1]", "777777777777.777777"),
       "unknown format version 7.77778e+11"},
      {"unknown.yml", "%YAML:1.0\n---\nfoo: 1\n", "unrecognised rig format"},
      {"wrong-format.yml", "%YAML:1.0\n---\nformat: something-else\n", "'format'"},
  };
  for (const auto& c : cases) {
    const std::string p = write(c.name, c.text);
    try {
      load_rig(p);
      ADD_FAILURE() << c.name << " loaded without error";
    } catch (const FileError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(c.name), std::string::npos) << c.name << ": " << msg;
      EXPECT_NE(msg.find(c.expected_fragment), std::string::npos) << c.name << ": " << msg;
    }
  }
  EXPECT_THROW(load_rig(path("does-not-exist.yml")), FileError);
}

TEST_F(RigFileTest, FailedSaveLeavesNoFileAndBadRigIsRefused) {
  RigCalibration bad = sample_rig();
  bad.camera.fx = 0;
  const std::string p = path("bad.yml");
  EXPECT_THROW(save_rig(p, bad), InvalidArgument);
  EXPECT_FALSE(fs::exists(p));
  EXPECT_THROW(save_rig(path("no/such/folder/rig.yml"), sample_rig()), FileError);
}

}  // namespace
}  // namespace gridlight

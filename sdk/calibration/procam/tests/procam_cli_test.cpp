// `gridlight calibrate` end to end on rig-a: the command line must write the three files it
// promises, they must parse, and the rig in them must be the library's result for the same views
// and options (the command line adds no processing of its own). Also its failures: a wrong board
// size exits 1 naming every skipped view, a malformed size exits non-zero saying what to type.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <sys/wait.h>
#include <unistd.h>

#include "gridlight/calibration/procam_calibration.hpp"
#include "gridlight/calibration/procam_folder.hpp"
#include "gridlight/calibration/procam_plot.hpp"
#include "gridlight/calibration/rig_file.hpp"

namespace gridlight {
namespace {

namespace fs = std::filesystem;

const std::string kRigA = std::string(GRIDLIGHT_DATA_DIR) + "/procam/rig-a";

struct CliRun {
  int exit_code = -1;
  std::string out, err;
};

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

class CalibrateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kRigA + "/calib-info.yml")) GTEST_SKIP() << "rig-a data not found at " << kRigA;
    dir_ = fs::temp_directory_path() / ("gridlight-calibrate-cli-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    if (!dir_.empty()) fs::remove_all(dir_, ec);
  }

  CliRun run(const std::string& arguments) const {
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const std::string command = std::string("\"") + GRIDLIGHT_CLI + "\" calibrate " + arguments + " > \"" +
                                out.string() + "\" 2> \"" + err.string() + "\"";
    const int status = std::system(command.c_str());
    CliRun r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read_text(out), r.err = read_text(err);
    return r;
  }

  fs::path dir_;
};

TEST_F(CalibrateCli, WritesTheLibrarysRigInBothFormatsAndThePlot) {
  // Four board views and one without a board (10): short, and the skip must be reported.
  const fs::path rig_path = dir_ / "out" / "rig.yml";
  const CliRun r = run("--projector 800x600 --canvas 1920x1440 --views 1-4,10 \"" + kRigA + "\" --out \"" +
                    rig_path.string() + "\"");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  for (const char* line : {"view 01: 54 corners", "view 04: 54 corners",
                           "view 10: skipped: checkerboard of 7x10 squares not found in the white-light image",
                           "4 views (1 skipped)"}) {
    EXPECT_NE(r.out.find(line), std::string::npos) << "missing '" << line << "' in:\n" << r.out;
  }

  const fs::path procam_path = dir_ / "out" / "rig.procamcalib.yml", plot_path = dir_ / "out" / "rig.errors.png";
  ASSERT_TRUE(fs::exists(rig_path)) << r.out;
  ASSERT_TRUE(fs::exists(procam_path)) << r.out;
  ASSERT_TRUE(fs::exists(plot_path)) << r.out;
  const cv::Mat plot = cv::imread(plot_path.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(plot.empty());

  // The library on the same views with the options the command line takes from calib-info.yml.
  const ProcamFolderInfo info = read_procam_folder_info(kRigA);
  ProcamCalibrationOptions options;
  options.board = info.board;
  options.projector_size = {800, 600};
  options.canvas_size = {1920, 1440};
  const ProcamCalibration library = calibrate_procam(load_procam_views(kRigA, {1, 2, 3, 4, 10}), options);
  ASSERT_EQ(library.views.size(), 4u);
  const RigCalibration& expected = library.rig;
  // PNG is lossless: the plot must be the library's, pixel for pixel.
  const cv::Mat expected_plot = plot_view_errors(library);
  ASSERT_EQ(plot.size(), expected_plot.size());
  EXPECT_EQ(cv::norm(plot, expected_plot, cv::NORM_INF), 0.0);

  const LoadedRig gridlight_file = load_rig(rig_path.string());
  EXPECT_EQ(gridlight_file.format, RigFileFormat::kGridlight);
  RigLoadOptions sizes;
  sizes.camera_size = {640, 480};
  sizes.projector_size = {800, 600};
  const LoadedRig procam_file = load_rig(procam_path.string(), sizes);
  EXPECT_EQ(procam_file.format, RigFileFormat::kProCamCalib);
  for (const LoadedRig* file : {&gridlight_file, &procam_file}) {
    const RigCalibration& got = file->rig;
    const char* name = to_string(file->format);
    for (const auto& [a, b] : {std::pair{&got.camera, &expected.camera}, std::pair{&got.projector, &expected.projector}}) {
      EXPECT_EQ(a->image_size, b->image_size) << name;
      EXPECT_NEAR(a->fx, b->fx, 1e-6 * b->fx) << name;
      EXPECT_NEAR(a->fy, b->fy, 1e-6 * b->fy) << name;
      EXPECT_NEAR(a->cx, b->cx, 1e-6) << name;
      EXPECT_NEAR(a->cy, b->cy, 1e-6) << name;
      ASSERT_EQ(a->distortion.size(), b->distortion.size()) << name;
      for (size_t k = 0; k < a->distortion.size(); ++k) EXPECT_NEAR(a->distortion[k], b->distortion[k], 1e-9) << name;
    }
    EXPECT_LT(cv::norm(got.prj_from_cam.t - expected.prj_from_cam.t), 1e-6) << name;
    EXPECT_LT(cv::norm(cv::Mat(got.prj_from_cam.R), cv::Mat(expected.prj_from_cam.R)), 1e-9) << name;
  }
}

// --bent-board N is the library's bent-board model (shape of degree N, sliding points, noise
// levels estimated), reported with its levels; an out-of-range degree is refused.
TEST_F(CalibrateCli, BentBoardIsTheLibrarysShapeModel) {
  const fs::path rig_path = dir_ / "rig.yml";
  const CliRun r = run("--projector 800x600 --canvas 1920x1440 --views 1-4 --bent-board 3 \"" + kRigA + "\" --out \"" +
                    rig_path.string() + "\"");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("bent board of degree 3: noise levels nodes"), std::string::npos) << r.out;
  ProcamCalibrationOptions options;
  options.board = read_procam_folder_info(kRigA).board;
  options.projector_size = {800, 600};
  options.canvas_size = {1920, 1440};
  options.board_shape_degree = 3;
  options.board_points_slide = options.estimate_noise_levels = true;
  const RigCalibration expected = calibrate_procam(load_procam_views(kRigA, {1, 2, 3, 4}), options).rig;
  const RigCalibration got = load_rig(rig_path.string()).rig;
  EXPECT_NEAR(got.camera.fx, expected.camera.fx, 1e-6 * expected.camera.fx);
  EXPECT_NEAR(got.camera.cx, expected.camera.cx, 1e-6);
  EXPECT_NEAR(got.projector.cy, expected.projector.cy, 1e-6);
  EXPECT_LT(cv::norm(got.prj_from_cam.t - expected.prj_from_cam.t), 1e-6);

  const CliRun bad = run("--projector 800x600 --bent-board 9 \"" + kRigA + "\" --out \"" + rig_path.string() + "x\"");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE((bad.out + bad.err).find("--bent-board"), std::string::npos) << bad.out << bad.err;
}

TEST_F(CalibrateCli, WrongBoardSizeExitsOneNamingEverySkippedView) {
  const CliRun r = run("--projector 800x600 --canvas 1920x1440 --board 8x10 --views 1-3 \"" + kRigA + "\" --out \"" +
                    (dir_ / "rig.yml").string() + "\"");
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("0 of 3 usable"), std::string::npos) << r.err;
  for (int id = 1; id <= 3; ++id) {
    EXPECT_NE(r.err.find("view " + std::to_string(id) + " (checkerboard of 8x10 squares not found"), std::string::npos)
        << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "rig.yml"));
}

TEST_F(CalibrateCli, MalformedSizeSaysWhatToType) {
  const CliRun r = run("--projector 800by600 \"" + kRigA + "\" --out \"" + (dir_ / "rig.yml").string() + "\"");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE((r.out + r.err).find("--projector"), std::string::npos) << r.out << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "rig.yml"));
}

}  // namespace
}  // namespace gridlight

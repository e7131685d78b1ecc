// gridlight calibrate: projector-camera calibration from a folder of board poses (one white-light
// and one colour-grid image each, laid out like shared/data/procam/rig-a).
//
//   gridlight calibrate --projector 800x600 --canvas 1920x1440 --board 7x10 --square 24
//                       --views 1-8 DIR --out rig.yml
//
// Writes RIG (Gridlight's format), RIG's stem + ".procamcalib.yml" (the format of the reference
// tool's calibration.yml) and RIG's stem + ".errors.png" (per-view errors).

// Built only where the calibration module is (it needs the structured-light decoder).
#if __has_include("gridlight/calibration/procam_calibration.hpp")

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "cli_util.hpp"
#include "command_registry.hpp"
#include "gridlight/calibration/procam_calibration.hpp"
#include "gridlight/calibration/procam_folder.hpp"
#include "gridlight/calibration/procam_plot.hpp"
#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/core/error.hpp"

namespace gridlight::cli {
namespace {

namespace fs = std::filesystem;

struct CalibrateArgs {
  std::string dir;
  std::string out;
  std::string projector;  // WxH
  std::string canvas;     // WxH, empty: dense pattern
  std::string board;      // COLSxROWS squares, empty: calib-info.yml
  double square = 0.0;    // 0: calib-info.yml
  std::string views;      // empty: calib-info.yml's sets, else 1..99 that exist
  int bent_board = 0;     // > 0: the bent-board model of that polynomial degree
};

std::string sibling(const std::string& rig_path, const std::string& suffix) {
  fs::path p(rig_path);
  return (p.parent_path() / (p.stem().string() + suffix)).string();
}

int run_calibrate(const CalibrateArgs& a) {
  if (!fs::is_directory(a.dir)) throw FileError(a.dir, "", "not a folder");
  const ProcamFolderInfo info = read_procam_folder_info(a.dir);
  ProcamCalibrationOptions options;
  options.board = info.board;
  if (!a.board.empty()) options.board.squares = parse_size(a.board, "--board");
  if (a.square > 0.0) options.board.square_size = a.square;
  options.projector_size = parse_size(a.projector, "--projector");
  if (a.bent_board > 0) {
    // The bent-board model: each view's board a polynomial height, points sliding on it, noise
    // levels estimated (docs/calibration.md, "A bent board").
    options.board_shape_degree = a.bent_board;
    options.board_points_slide = true;
    options.estimate_noise_levels = true;
  }
  if (!a.canvas.empty()) options.canvas_size = parse_size(a.canvas, "--canvas");
  if (!info.projector_size.empty() && info.projector_size != options.projector_size) {
    std::fprintf(stderr, "warning: --projector %dx%d differs from calib-info.yml (%dx%d)\n", options.projector_size.width,
                 options.projector_size.height, info.projector_size.width, info.projector_size.height);
  }
  std::vector<int> ids;
  if (!a.views.empty()) {
    ids = parse_view_list(a.views);
  } else if (!info.sets.empty()) {
    ids = info.sets;
  } else {
    for (int id = 1; id < 100; ++id)
      if (fs::exists(procam_image_path(a.dir, "lightGrid", id))) ids.push_back(id);
  }
  std::printf("calibrating from %s: %zu views, board %dx%d squares of %g, projector %dx%d%s\n", a.dir.c_str(), ids.size(),
              options.board.squares.width, options.board.squares.height, options.board.square_size,
              options.projector_size.width, options.projector_size.height,
              options.canvas_size.empty() ? " (dense pattern)" : " (cropped pattern)");
  std::vector<int> reported;  // views whose skip the progress line already said
  const ProcamCalibration cal = calibrate_procam(
      load_procam_views(a.dir, ids), options, [&reported](const ProcamViewObservations& o, const std::string& reason) {
        if (reason.empty()) {
          std::printf("view %02d: %zu corners, %zu grid nodes\n", o.id, o.corners.size(), o.nodes.size());
        } else {
          std::printf("view %02d: skipped: %s\n", o.id, reason.c_str());
          reported.push_back(o.id);
        }
        std::fflush(stdout);
      });
  for (const SkippedView& s : cal.skipped) {
    if (std::find(reported.begin(), reported.end(), s.id) == reported.end()) {
      std::printf("view %02d: skipped: %s\n", s.id, s.reason.c_str());
    }
  }
  std::printf("view | board px | camera px | projector px | stereo px | nodes used\n");
  for (const ProcamViewErrors& v : cal.views) {
    std::printf("  %02d | %8.3f | %9.3f | %12.3f | %9.3f | %d of %d\n", v.id, v.board_rms_px, v.camera_rms_px,
                v.projector_rms_px, v.stereo_rms_px, v.nodes_used, v.nodes_decoded);
  }
  std::printf("%s\n", cal.summary().c_str());
  if (a.bent_board > 0) {
    std::printf("bent board of degree %d: noise levels nodes %.3f px, corners %.3f px, board points %.3f %s\n",
                a.bent_board, cal.noise.node_px, cal.noise.corner_px, cal.noise.board_point, cal.rig.units.c_str());
  }
  const RigCalibration& rig = cal.rig;
  std::printf("camera    f (%.2f, %.2f) c (%.2f, %.2f)\nprojector f (%.2f, %.2f) c (%.2f, %.2f)\nT (%.2f, %.2f, %.2f) %s\n",
              rig.camera.fx, rig.camera.fy, rig.camera.cx, rig.camera.cy, rig.projector.fx, rig.projector.fy,
              rig.projector.cx, rig.projector.cy, rig.prj_from_cam.t[0], rig.prj_from_cam.t[1], rig.prj_from_cam.t[2],
              rig.units.c_str());
  std::printf("timings: %s\n", cal.timings.summary().c_str());

  const fs::path out_dir = fs::path(a.out).parent_path();
  if (!out_dir.empty()) {
    std::error_code ec;
    fs::create_directories(out_dir, ec);
    if (ec) throw FileError(out_dir.string(), "", "cannot create the output folder: " + ec.message());
  }
  const std::string procam = sibling(a.out, ".procamcalib.yml"), plot = sibling(a.out, ".errors.png");
  save_rig(a.out, rig, RigFileFormat::kGridlight);
  save_rig(procam, rig, RigFileFormat::kProCamCalib);
  write_image(plot, plot_view_errors(cal));
  std::printf("wrote %s, %s, %s\n", a.out.c_str(), procam.c_str(), plot.c_str());
  return 0;
}

const Registration registration("calibrate", [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* sub = app.add_subcommand("calibrate", "calibrate a projector-camera rig from the colour grid");
  sub->add_option("DIR", args->dir, "capture folder: calib-info.yml, lightGridNN.png, colorGridNN.png")->required();
  sub->add_option("--out", args->out, "rig file to write (Gridlight format; .procamcalib.yml and .errors.png beside it)")
      ->required();
  sub->add_option("--projector", args->projector, "projector image size WxH, e.g. 800x600")->required();
  sub->add_option("--canvas", args->canvas, "canvas of the cropped pattern variant WxH, e.g. 1920x1440 (default: dense)");
  sub->add_option("--board", args->board, "checkerboard squares COLSxROWS, e.g. 7x10 (default: calib-info.yml)");
  sub->add_option("--square", args->square, "square size in mm (default: calib-info.yml)")->check(CLI::PositiveNumber);
  sub->add_option("--views", args->views, "views to use, e.g. 1-8 or 1,3,5 (default: calib-info.yml's sets)");
  sub->add_option("--bent-board", args->bent_board,
                  "model each view's board as bent: a polynomial height of this degree (2-6), board points "
                  "sliding on it, noise levels estimated (default: planar board with a 1 mm point prior)")
      ->check(CLI::Range(2, 6));
  return [args]() { return run_calibrate(*args); };
});

}  // namespace
}  // namespace gridlight::cli

#endif

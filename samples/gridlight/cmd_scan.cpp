// gridlight scan: one camera frame of the colour grid -> labelled nodes (CSV), and with a rig a
// point cloud, a mesh and a debug picture.

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <optional>

#include "cli_util.hpp"
#include "command_registry.hpp"
#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/core/error.hpp"
#include "gridlight/structured_light/debug_image.hpp"
#include "gridlight/structured_light/pattern.hpp"
#include "gridlight/structured_light/reconstruction.hpp"
#include "gridlight/structured_light/scanner.hpp"

namespace gridlight::cli {
namespace {

struct ScanArgs {
  std::string rig;
  std::string projector;
  std::string canvas;
  std::string pattern;  // a descriptor file instead of --projector/--canvas
  std::string mask;
  std::string nodes;
  std::string cloud;
  std::string mesh;
  std::string debug;
  std::string frame;
};

int run_scan(const ScanArgs& a) {
  PatternDescriptor pattern;
  if (!a.pattern.empty()) {
    pattern = load_pattern_descriptor(a.pattern);
  } else {
    if (a.projector.empty()) throw CLI::ValidationError("--projector", "give --projector WxH (or --pattern DESCRIPTOR.yml)");
    const cv::Size projector = parse_size(a.projector, "--projector");
    const cv::Size canvas = a.canvas.empty() ? cv::Size() : parse_size(a.canvas, "--canvas");
    pattern = make_pattern(projector, canvas);
  }
  std::optional<RigCalibration> rig;
  if (!a.rig.empty()) {
    RigLoadOptions options;
    options.projector_size = pattern.projector_size;
    rig = load_rig(a.rig, options).rig;
  }
  if ((!a.cloud.empty() || !a.mesh.empty()) && !rig)
    throw CLI::ValidationError("--cloud/--mesh", "3D output needs --rig");

  const cv::Mat frame = read_image(a.frame, cv::IMREAD_COLOR);
  cv::Mat mask;
  if (!a.mask.empty()) {
    mask = read_image(a.mask, cv::IMREAD_GRAYSCALE);
    if (mask.size() != frame.size()) throw InvalidArgument("mask " + a.mask + " does not have the frame's size");
  }
  if (rig && rig->camera.image_size != frame.size())
    throw InvalidArgument("frame is " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) + " but the rig's camera is " +
                          std::to_string(rig->camera.image_size.width) + "x" + std::to_string(rig->camera.image_size.height));

  const Scanner scanner(pattern, rig);
  const ScanResult result = scanner.scan(frame, mask);
  save_scan_nodes_csv(a.nodes, result);
  if (!a.cloud.empty()) save_scan_points_ply(a.cloud, result);
  if (!a.mesh.empty()) save_scan_mesh_ply(a.mesh, result);
  if (!a.debug.empty()) write_image(a.debug, draw_scan_debug(frame, result, pattern));
  std::printf("%s: %s\n", a.frame.c_str(), result.summary().c_str());
  return result.empty() ? 4 : 0;
}

const Registration registration("scan", [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<ScanArgs>();
  CLI::App* sub = app.add_subcommand("scan", "decode one colour-grid frame into labelled nodes and a 3D surface");
  sub->add_option("--rig", args->rig, "rig calibration (Gridlight, ProCamCalib or OpenCV stereo file); enables 3D");
  sub->add_option("--projector", args->projector, "projector image size WxH, e.g. 800x600");
  sub->add_option("--canvas", args->canvas, "canvas WxH of the cropped variant, e.g. 1920x1440 (default: dense)");
  sub->add_option("--pattern", args->pattern, "pattern descriptor (.yml written by `gridlight pattern`) instead of --projector/--canvas");
  sub->add_option("--mask", args->mask, "8-bit mask PNG: only non-zero pixels are searched");
  sub->add_option("--nodes", args->nodes, "output CSV: cam_x,cam_y,col,row,prj_x,prj_y,x,y,z,confidence")->required();
  sub->add_option("--cloud", args->cloud, "output PLY point cloud (needs --rig)");
  sub->add_option("--mesh", args->mesh, "output PLY mesh (needs --rig)");
  sub->add_option("--debug", args->debug, "output PNG: the frame with the decoded nodes and their col,row");
  sub->add_option("FRAME", args->frame, "camera frame of the lit scene (colour image)")->required();
  return [args]() { return run_scan(*args); };
});

}  // namespace
}  // namespace gridlight::cli

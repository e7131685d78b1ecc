// gridlight track: scan once (colour-grid frame + white-light reference at the same pose), then
// track the camera pose of every FRAME against that scan; one CSV row per frame.

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <string>
#include <memory>

#include "cli_util.hpp"
#include "command_registry.hpp"
#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/core/error.hpp"
#include "gridlight/structured_light/pattern.hpp"
#include "gridlight/tracking/session.hpp"

namespace gridlight::cli {
namespace {

struct TrackArgs {
  std::string rig, projector, canvas, scan, reference, poses, save_map, load_map;
  bool independent = false;
  bool klt = false;
  bool smooth = false;
  bool grow_map = false;
  std::vector<std::string> frames;
};

int run_track(const TrackArgs& a) {
  const cv::Size projector = parse_size(a.projector, "--projector");
  const cv::Size canvas = a.canvas.empty() ? cv::Size() : parse_size(a.canvas, "--canvas");
  RigLoadOptions rig_options;
  rig_options.projector_size = projector;
  const RigCalibration rig = load_rig(a.rig, rig_options).rig;

  SessionOptions options;
  options.tracker.independent = a.independent;
  options.tracker.klt.enabled = a.klt && !a.independent;
  options.smoothing.enabled = a.smooth && !a.independent;
  options.tracker.growth.enabled = a.grow_map && !a.independent;
  Session session(rig, make_pattern(projector, canvas), options);
  if (!a.load_map.empty()) {
    session.set_map(load_surface_map(a.load_map));
    std::printf("map: %zu points from %s\n", session.map().size(), a.load_map.c_str());
  } else {
    if (a.scan.empty() || a.reference.empty()) {
      throw CLI::ValidationError("--scan/--reference", "give --scan PATTERN_FRAME and --reference REFERENCE_FRAME (or --map)");
    }
    const ScanResult scan = session.scan(read_image(a.scan, cv::IMREAD_COLOR), read_image(a.reference, cv::IMREAD_COLOR));
    const SurfaceMapStats& s = session.map_stats();
    std::printf("scan: %s\nmap: %zu points (%d keypoints: %d off the surface, %d on depth edges)\n",
                scan.summary().c_str(), session.map().size(), s.detected, s.off_surface, s.discontinuity);
  }
  if (!a.save_map.empty()) save_surface_map(a.save_map, session.map());

  // The CSV is written once every frame is tracked: a frame that cannot be read leaves no file.
  std::string csv = "frame,state,inliers,rms_px,rx,ry,rz,tx,ty,tz\n";
  int posed = 0;
  for (const std::string& path : a.frames) {
    const FrameResult r = session.track(read_image(path, cv::IMREAD_COLOR));
    csv += path + ',' + to_string(r.state) + ',' + std::to_string(r.inliers) + ',' + cv::format("%.4f", r.rms_px);
    if (r.has_pose()) {
      ++posed;
      const cv::Vec3d rv = r.cam_from_world->rodrigues(), t = r.cam_from_world->t;
      csv += cv::format(",%.8f,%.8f,%.8f,%.6f,%.6f,%.6f", rv[0], rv[1], rv[2], t[0], t[1], t[2]);
    } else {
      csv += ",,,,,,";
    }
    csv += '\n';
    std::printf("%s: %s%s%s, %d inliers, %.2f px, %.1f ms\n", path.c_str(), to_string(r.state),
                r.reason == TrackingReason::kNone ? "" : " (", r.reason == TrackingReason::kNone ? "" :
                (std::string(to_string(r.reason)) + ")").c_str(), r.inliers, r.rms_px, r.timings.get("total"));
  }
  write_text_file(a.poses, csv);
  std::printf("posed %d of %zu frames -> %s\n", posed, a.frames.size(), a.poses.c_str());
  return 0;
}

const Registration registration("track", [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<TrackArgs>();
  CLI::App* sub = app.add_subcommand("track", "track camera poses against a scan");
  sub->add_option("--rig", args->rig, "rig calibration (Gridlight, ProCamCalib or OpenCV stereo file)")->required();
  sub->add_option("--projector", args->projector, "projector image size WxH, e.g. 800x600")->required();
  sub->add_option("--canvas", args->canvas, "canvas WxH of the cropped pattern variant, e.g. 1920x1440 (default: dense)");
  sub->add_option("--scan", args->scan, "camera frame of the colour grid (the scan)");
  sub->add_option("--reference", args->reference, "camera frame at the scan pose under white light (the map's features)");
  sub->add_option("--map", args->load_map, "track against a map file saved earlier (--save-map) instead of scanning");
  sub->add_option("--save-map", args->save_map, "write the map (YAML/XML/JSON by extension, .gz allowed)");
  sub->add_flag("--independent", args->independent, "treat every frame on its own (still images, no temporal prior)");
  sub->add_flag("--klt", args->klt, "follow the inliers by KLT between detections (video; ignored with --independent)");
  sub->add_flag("--grow-map", args->grow_map,
                "add points triangulated from well-posed keyframes to the map, to track beyond the scanned part "
                "(video; ignored with --independent; not saved with --save-map)");
  sub->add_flag("--smooth", args->smooth,
                "smooth detection poses, at most one frame of lag (video; ignored with --independent)");
  sub->add_option("--poses", args->poses, "output CSV: frame,state,inliers,rms_px,rx,ry,rz,tx,ty,tz")->required();
  sub->add_option("FRAME", args->frames, "camera frames to track, in order")->required();
  return [args]() { return run_track(*args); };
});

}  // namespace
}  // namespace gridlight::cli

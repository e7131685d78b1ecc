// gridlight demo: the whole pipeline on the virtual rig (the embedded default), with ground truth
// and a timing report. Stages that are not built yet say so.

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <algorithm>
#include <fstream>
#include <vector>

#include "cli_util.hpp"
#include "command_registry.hpp"
#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/core/error.hpp"
#include "gridlight/core/stage_timer.hpp"
#include "gridlight/sim/scene_file.hpp"
#include "gridlight/sim/trajectory.hpp"
#include "gridlight/geometry/rigid_transform.hpp"
#include "gridlight/mesh/triangle_mesh.hpp"
#include "gridlight/renderer/content.hpp"
#include "gridlight/renderer/renderer.hpp"
#include "gridlight/structured_light/pattern.hpp"
#include "gridlight/tracking/session.hpp"

namespace gridlight::cli {
namespace {

namespace fs = std::filesystem;

struct DemoArgs {
  std::string out = "demo-output";
  std::string rig;    // empty: embedded thesis rig
  std::string scene;  // empty: embedded default scene
  std::string data = GRIDLIGHT_DATA_DIR;
  int frames = 30;
  int supersampling = 2;
};

// Ground truth of one frame as files a person or a script can open: depth as 32-bit float TIFF,
// projector coordinates as two float TIFFs (NaN where unlit), surface ids as 16-bit PNG (id + 1,
// 0 = background).
void write_truth(const fs::path& dir, const std::string& stem, const sim::GroundTruth& truth) {
  cv::Mat xy[2];
  cv::split(truth.projector_px, xy);
  cv::Mat ids;
  truth.surface_id.convertTo(ids, CV_16U, 1.0, 1.0);
  write_image((dir / (stem + "_depth.tiff")).string(), truth.depth);
  write_image((dir / (stem + "_prj_x.tiff")).string(), xy[0]);
  write_image((dir / (stem + "_prj_y.tiff")).string(), xy[1]);
  write_image((dir / (stem + "_surface.png")).string(), ids);
}

int count_lit(const sim::GroundTruth& truth) {
  int n = 0;
  for (auto it = truth.projector_px.begin<cv::Vec2f>(); it != truth.projector_px.end<cv::Vec2f>(); ++it) {
    n += std::isfinite((*it)[0]) ? 1 : 0;
  }
  return n;
}

int run_demo(const DemoArgs& a) {
  StageTimings report;
  StageTimer timer, wall;
  const fs::path out(a.out);
  std::error_code ec;
  fs::create_directories(out / "sequence", ec);
  if (ec) throw FileError(a.out, "", "cannot create the output folder: " + ec.message());

  const LoadedRig rig = a.rig.empty() ? sim::default_rig() : load_rig(a.rig);
  const sim::LoadedScene scene = a.scene.empty() ? sim::parse_scene(sim::default_scene_text(), "embedded default scene", a.data)
                                                 : sim::load_scene(a.scene, a.data);
  std::printf("rig:   %s\n", rig.description.c_str());
  std::printf("scene: %s\n", scene.description.c_str());
  sim::VirtualRigOptions options = sim::default_virtual_rig_options();
  options.camera.supersampling = a.supersampling;
  const sim::VirtualRig vr(rig.rig, scene.scene, options);
  timer.lap(report, "setup (rig, scene, ray tables)");

  const PatternDescriptor pattern = make_pattern(rig.rig.projector.image_size);
  const cv::Mat pattern_image = render_pattern(pattern);
  write_image((out / "pattern.png").string(), pattern_image);
  save_pattern_descriptor((out / "pattern.yml").string(), pattern);
  timer.lap(report, "pattern");

  const sim::RenderedFrame scan = vr.render(pattern_image, {}, 0);
  write_image((out / "scan_frame.png").string(), scan.image);
  write_truth(out, "scan_frame", scan.truth);
  timer.lap(report, "render scan frame");
  const cv::Mat white(rig.rig.projector.image_size, CV_8UC3, cv::Scalar::all(255));
  const sim::RenderedFrame reference = vr.render(white, {}, 1);
  write_image((out / "reference_frame.png").string(), reference.image);
  timer.lap(report, "render reference frame");
  std::printf("scan frame: %d of %d pixels lit by the projector (ground truth)\n", count_lit(scan.truth),
              scan.truth.depth.rows * scan.truth.depth.cols);

  // A short orbit around the scene centre, lit by the white projector as at scan time.
  cv::Vec3f centre(0, 0, 0);
  int n = 0;
  for (auto it = scan.truth.point_in_cam.begin<cv::Vec3f>(); it != scan.truth.point_in_cam.end<cv::Vec3f>(); ++it) {
    if (std::isfinite((*it)[2])) {
      centre += *it;
      ++n;
    }
  }
  if (n == 0) throw InvalidArgument("the scene is not in front of the camera: nothing to render");
  centre /= static_cast<float>(n);
  sim::OrbitOptions orbit;
  orbit.frames = a.frames;
  const auto trajectory = sim::orbit_trajectory(cv::Vec3d(centre), orbit);
  // Scan: the pattern frame decoded and triangulated, the map built from the reference frame.
  Session session(rig.rig, pattern);
  timer.lap();
  const ScanResult scan_result = session.scan(scan.image, reference.image);
  report.add("scan (decode + triangulate + map)", timer.lap());
  std::printf("scan: %s\n", scan_result.summary().c_str());
  std::printf("map: %d reference keypoints anchored on the surface\n", session.map_stats().kept);
  save_ply((out / "scan_mesh.ply").string(), scan_result.mesh);

  // Overlay content: a cube before the scene and axes at its centre, hidden behind the scan.
  RendererOptions render_options;
  render_options.size = rig.rig.camera.image_size;
  render_options.near_plane = 10.0;
  render_options.far_plane = 10000.0;
  Renderer renderer(render_options);
  const cv::Vec3d c(centre);
  cv::Matx44d world_from_cube = cv::Matx44d::eye(), world_from_axes = cv::Matx44d::eye();
  for (int k = 0; k < 3; ++k) {
    world_from_cube(k, 3) = c[k] + (k == 2 ? -90.0 : 0.0);
    world_from_axes(k, 3) = c[k];
  }
  world_from_cube(0, 3) += 40.0;
  renderer.add_object(make_cube(60.0), Material{}, world_from_cube);
  renderer.add_object(make_axes(100.0), Material{}, world_from_axes);
  renderer.set_occluder(scan_result.mesh);
  timer.lap(report, "renderer setup (" + renderer.backend_name() + ")");

  // The sequence: render, track, draw the overlay with the tracked pose.
  std::ofstream poses(out / "sequence" / "poses.csv");
  poses << "frame,timestamp,state,inliers,rms_px,rotation_error_deg,translation_error_mm,rx,ry,rz,tx,ty,tz\n";
  double render_ms = 0, track_ms = 0, overlay_ms = 0;
  int tracked = 0;
  std::vector<double> rotation_errors;
  for (size_t i = 0; i < trajectory.size(); ++i) {
    StageTimer frame_timer;
    const sim::RenderedFrame f = vr.render(white, trajectory[i].cam_from_world, rig.rig.prj_from_cam, 100 + i);
    render_ms += frame_timer.lap();
    const FrameResult r = session.track(f.image);
    track_ms += frame_timer.lap();
    char stem[32];
    std::snprintf(stem, sizeof(stem), "frame_%04zu", i);
    write_image((out / "sequence" / (std::string(stem) + ".png")).string(), f.image);
    poses << i << ',' << trajectory[i].timestamp << ',' << to_string(r.state) << ',' << r.inliers << ',' << r.rms_px;
    if (r.cam_from_world) {
      ++tracked;
      const double rot = rotation_angle_between(r.cam_from_world->R, trajectory[i].cam_from_world.R) * 180.0 / CV_PI;
      const double trans = cv::norm(r.cam_from_world->t - trajectory[i].cam_from_world.t);
      rotation_errors.push_back(rot);
      const cv::Vec3d rv = r.cam_from_world->rodrigues();
      const cv::Vec3d& t = r.cam_from_world->t;
      poses << ',' << rot << ',' << trans << ',' << rv[0] << ',' << rv[1] << ',' << rv[2] << ',' << t[0] << ',' << t[1] << ','
            << t[2] << '\n';
      renderer.render({rig.rig.camera, *r.cam_from_world, f.image});
      write_image((out / "sequence" / ("overlay_" + std::string(stem + 6) + ".png")).string(), renderer.read_image());
    } else {
      poses << ",,,,,,,,\n";
    }
    overlay_ms += frame_timer.lap();
  }
  const double n_frames = static_cast<double>(trajectory.size());
  report.add("render sequence, per frame (virtual rig)", render_ms / n_frames);
  report.add("track, per frame (SURF + match + PnP)", track_ms / n_frames);
  report.add("overlay + PNG writing, per frame", overlay_ms / n_frames);
  std::sort(rotation_errors.begin(), rotation_errors.end());
  std::printf("tracking: %d of %zu frames posed", tracked, trajectory.size());
  if (!rotation_errors.empty()) std::printf(", median rotation error %.3f deg", rotation_errors[rotation_errors.size() / 2]);
  std::printf(" (ground truth from the virtual rig)\n");
  std::printf("wrote %s: pattern, scan and reference frames with ground truth, scan mesh, %zu-frame sequence with\n"
              "      poses and overlays\n", a.out.c_str(), trajectory.size());

  std::printf("\ntiming report (one run; medians belong to the benchmarks)\n");
  for (const auto& s : report.stages) std::printf("  %-40s %9.1f ms\n", s.stage.c_str(), s.milliseconds);
  std::printf("  %-40s %9.1f ms\n", "whole demo (wall clock)", wall.lap());
  return 0;
}

const Registration registration("demo", [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* sub = app.add_subcommand("demo", "run the whole pipeline on the virtual rig (the embedded default)");
  sub->add_option("--out", args->out, "output folder")->capture_default_str();
  sub->add_option("--rig", args->rig, "rig file (default: the embedded thesis rig)");
  sub->add_option("--scene", args->scene, "scene file (default: the embedded bunny scene)");
  sub->add_option("--data", args->data, "shared data folder for meshes and textures")->capture_default_str();
  sub->add_option("--frames", args->frames, "frames in the tracking sequence")->capture_default_str()->check(CLI::Range(1, 10000));
  sub->add_option("--supersampling", args->supersampling, "samples per pixel along each axis")
      ->capture_default_str()
      ->check(CLI::Range(1, 8));
  return [args]() { return run_demo(*args); };
});

}  // namespace
}  // namespace gridlight::cli

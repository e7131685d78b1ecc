// gridlight demo: the whole pipeline on the virtual rig (the embedded default), with ground truth
// and a timing report. Stages that are not built yet say so.

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "cli_util.hpp"
#include "command_registry.hpp"
#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/core/error.hpp"
#include "gridlight/core/stage_timer.hpp"
#include "gridlight/sim/scene_file.hpp"
#include "gridlight/sim/trajectory.hpp"
#include "gridlight/structured_light/pattern.hpp"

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
  StageTimer timer;
  const fs::path out(a.out);
  std::error_code ec;
  fs::create_directories(out / "sequence", ec);
  if (ec) throw FileError(a.out, "", "cannot create the output folder: " + ec.message());

  const LoadedRig rig = a.rig.empty() ? sim::default_rig() : load_rig(a.rig);
  const sim::LoadedScene scene = a.scene.empty() ? sim::parse_scene(sim::default_scene_text(), "embedded default scene", a.data)
                                                 : sim::load_scene(a.scene, a.data);
  std::printf("rig:   %s\n", rig.description.c_str());
  std::printf("scene: %s\n", scene.description.c_str());
  sim::VirtualRigOptions options;
  options.camera.supersampling = a.supersampling;
  options.camera.defocus_sigma_px = 0.6f;
  options.camera.read_noise = 1.5f;
  options.camera.shot_noise = 3.0f;
  options.camera.gamma = 1.0f;
  options.projector.defocus_sigma_px = 0.7f;
  options.ambient = 0.06f;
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
  std::ofstream poses(out / "sequence" / "poses.csv");
  poses << "frame,timestamp,rx,ry,rz,tx,ty,tz\n";
  double render_ms = 0;
  for (size_t i = 0; i < trajectory.size(); ++i) {
    StageTimer frame_timer;
    const sim::RenderedFrame f = vr.render(white, trajectory[i].cam_from_world, rig.rig.prj_from_cam, 100 + i);
    char stem[32];
    std::snprintf(stem, sizeof(stem), "frame_%04zu", i);
    write_image((out / "sequence" / (std::string(stem) + ".png")).string(), f.image);
    cv::imwrite((out / "sequence" / (std::string(stem) + "_depth.tiff")).string(), f.truth.depth);
    const cv::Vec3d r = trajectory[i].cam_from_world.rodrigues();
    const cv::Vec3d& t = trajectory[i].cam_from_world.t;
    poses << i << ',' << trajectory[i].timestamp << ',' << r[0] << ',' << r[1] << ',' << r[2] << ',' << t[0] << ','
          << t[1] << ',' << t[2] << '\n';
    render_ms += frame_timer.lap();
  }
  report.add("render sequence (" + std::to_string(trajectory.size()) + " frames)", render_ms);
  timer.lap();
  std::printf("wrote %s: pattern, scan and reference frames with ground truth, %zu-frame sequence with poses\n",
              a.out.c_str(), trajectory.size());

  std::printf("scan (decode + triangulate): not built yet\n");
  std::printf("tracking (SURF + PnP per frame): not built yet\n");
  std::printf("overlay rendering: not built yet\n");

  std::printf("\ntiming report\n");
  for (const auto& s : report.stages) std::printf("  %-40s %9.1f ms\n", s.stage.c_str(), s.milliseconds);
  std::printf("  %-40s %9.1f ms\n", "total", report.total());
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

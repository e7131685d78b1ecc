// gridlight render: virtual content over a camera frame with the rig's camera, headless.
//
//   gridlight render --rig rig-a/calibration.yml --background rig-a/colorGrid01.png
//       --model bunny.ply --scale 1000 --y-up --out out.png
//   gridlight render --rig RIG --builtin cube --builtin axes --frames 60 --video orbit.avi
//   gridlight render --rig RIG --model bunny.ply --repeat 300      (prints frames per second)
//
// Without --pose the camera looks along +z at the content's centre from where it fills about
// two thirds of the image; with --pose it is cam_from_world "rx,ry,rz,tx,ty,tz" (Rodrigues vector
// and translation in rig units, OpenCV axes).

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include <sys/resource.h>

#include "cli_util.hpp"
#include "command_registry.hpp"
#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/core/error.hpp"
#include "gridlight/core/stage_timer.hpp"
#include "gridlight/renderer/image_output.hpp"
#include "gridlight/renderer/renderer.hpp"

namespace gridlight::cli {
namespace {

struct RenderArgs {
  std::string rig;
  std::string pose;
  std::vector<std::string> models;
  std::vector<std::string> builtins;
  double scale = 1.0;
  bool y_up = false;
  std::string background;
  std::string occluder;
  std::string occluder_view = "hidden";
  std::string distortion = "undistort-background";
  std::string shading = "phong";
  std::string size;
  int msaa = 4;
  std::string backend = "auto";
  std::string out;
  std::string video;
  int frames = 60;
  int repeat = 0;
};

RigidTransform parse_pose(const std::string& text) {
  std::stringstream in(text);
  double v[6];
  char comma = 0;
  for (int i = 0; i < 6; ++i) {
    if (!(in >> v[i]) || (i < 5 && (!(in >> comma) || comma != ','))) {
      throw CLI::ValidationError("--pose", "expected rx,ry,rz,tx,ty,tz (six numbers), got '" + text + "'");
    }
  }
  return RigidTransform::from_rodrigues({v[0], v[1], v[2]}, {v[3], v[4], v[5]});
}

Shading parse_shading(const std::string& name) {
  if (name == "unlit") return Shading::kUnlit;
  if (name == "lambert") return Shading::kLambert;
  if (name == "phong") return Shading::kPhong;
  throw CLI::ValidationError("--shading", "expected unlit, lambert or phong, got '" + name + "'");
}

OccluderView parse_view(const std::string& name) {
  if (name == "hidden") return OccluderView::kHidden;
  if (name == "wireframe") return OccluderView::kWireframe;
  if (name == "depth") return OccluderView::kDepth;
  throw CLI::ValidationError("--occluder-view", "expected hidden, wireframe or depth, got '" + name + "'");
}

TriangleMesh builtin(const std::string& name) {
  if (name == "cube") return make_cube(1.0);
  if (name == "axes") return make_axes(1.0);
  if (name == "grid") return make_grid(4.0, 8, 0.02);
  throw CLI::ValidationError("--builtin", "expected cube, axes or grid, got '" + name + "'");
}

// Bounding sphere of everything placed, in world units, for the automatic camera.
struct Bounds {
  cv::Vec3d lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  void add(const TriangleMesh& mesh, const cv::Matx44d& world_from_model) {
    cv::Vec3f a, b;
    mesh.bounds(a, b);
    for (int corner = 0; corner < 8; ++corner) {
      const cv::Vec4d p((corner & 1) ? b[0] : a[0], (corner & 2) ? b[1] : a[1], (corner & 4) ? b[2] : a[2], 1.0);
      const cv::Vec4d w = world_from_model * p;
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], w[k]);
        hi[k] = std::max(hi[k], w[k]);
      }
    }
  }
  cv::Vec3d centre() const { return (lo + hi) * 0.5; }
  double radius() const { return std::max(1e-9, cv::norm(hi - lo) * 0.5); }
};

RigidTransform automatic_pose(const Bounds& bounds, const CameraIntrinsics& camera) {
  // The sphere's radius spans a third of the image height at this distance.
  const double distance = bounds.radius() * 3.0 * camera.fy / camera.image_size.height;
  RigidTransform pose;
  pose.t = cv::Vec3d(0, 0, distance) - bounds.centre();
  return pose;
}

// CPU time of the whole process (llvmpipe's threads included), in ms: on a shared machine the
// wall-clock frame rate says more about the neighbours than about the renderer.
double process_cpu_ms() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return (u.ru_utime.tv_sec + u.ru_stime.tv_sec) * 1e3 + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e3;
}

int run_render(const RenderArgs& a) {
  if (a.out.empty() && a.video.empty() && a.repeat == 0) {
    throw CLI::ValidationError("--out", "give --out OUT.png, --video OUT.avi or --repeat N");
  }
  const LoadedRig loaded = load_rig(a.rig);
  const CameraIntrinsics& camera = loaded.rig.camera;
  std::printf("rig: %s\n", loaded.description.c_str());

  RendererOptions options;
  options.size = a.size.empty() ? camera.image_size : parse_size(a.size, "--size");
  options.msaa_samples = a.msaa;
  options.backend = parse_gl_backend(a.backend);
  options.distortion = parse_distortion_mode(a.distortion);
  // Scenes are in rig units (mm for most rigs): clip planes that suit both mm and m.
  options.near_plane = 1e-3;
  options.far_plane = 1e6;
  Renderer renderer(options);
  std::printf("backend: %s, %s (%s), MSAA %d, %dx%d, distortion %s\n", renderer.backend_name().c_str(),
              renderer.gl_renderer().c_str(), renderer.gl_version().c_str(), renderer.msaa_samples(),
              options.size.width, options.size.height, to_string(options.distortion));

  Material material;
  material.shading = parse_shading(a.shading);
  // y-up models (most OBJ/PLY files) turn half a turn about x into the OpenCV world (y down).
  const double flip = a.y_up ? -1.0 : 1.0;
  const cv::Matx44d world_from_model =
      cv::Matx44d(a.scale, 0, 0, 0, 0, flip * a.scale, 0, 0, 0, 0, flip * a.scale, 0, 0, 0, 0, 1);
  Bounds bounds;
  for (const auto& path : a.models) {
    const TriangleMesh mesh = load_mesh(path);
    renderer.add_object(mesh, material, world_from_model);
    bounds.add(mesh, world_from_model);
    std::printf("model: %s (%zu triangles)\n", path.c_str(), mesh.triangles.size());
  }
  std::vector<std::string> builtins = a.builtins;
  if (a.models.empty() && builtins.empty()) builtins = {"cube", "axes"};
  for (const auto& name : builtins) {
    const TriangleMesh mesh = builtin(name);
    Material m = material;
    if (name != "cube") m.shading = Shading::kUnlit;
    renderer.add_object(mesh, m, world_from_model);
    bounds.add(mesh, world_from_model);
  }
  if (!a.occluder.empty()) {
    renderer.set_occluder(load_mesh(a.occluder), world_from_model);
    renderer.set_occluder_view(parse_view(a.occluder_view));
  }

  CameraFrame frame;
  frame.intrinsics = camera;
  frame.cam_from_world = a.pose.empty() ? automatic_pose(bounds, camera) : parse_pose(a.pose);
  if (!a.background.empty()) {
    frame.image = read_image(a.background, cv::IMREAD_COLOR);
    if (frame.image.size() != camera.image_size) {
      throw FileError(a.background, "", "is " + std::to_string(frame.image.cols) + "x" +
                                            std::to_string(frame.image.rows) + " but the rig's camera is " +
                                            std::to_string(camera.image_size.width) + "x" +
                                            std::to_string(camera.image_size.height));
    }
  }

  RenderResult result = renderer.render(frame);
  if (!a.out.empty()) {
    const cv::Mat image = renderer.read_image();
    write_image_file(a.out, image);
    std::printf("wrote %s (%s)\n", a.out.c_str(), result.timings.summary().c_str());
  }
  if (!a.video.empty()) {
    // Orbit the content's centre about the camera's vertical axis, a full turn over the frames.
    VideoSink sink(a.video, options.size, 30.0);
    const RigidTransform start = frame.cam_from_world;
    const cv::Vec3d centre = bounds.centre();
    for (int i = 0; i < a.frames; ++i) {
      const double angle = 2.0 * CV_PI * i / a.frames;
      RigidTransform spin = RigidTransform::from_rodrigues({0, angle, 0}, {0, 0, 0});
      RigidTransform to_centre, from_centre;
      to_centre.t = -centre;
      from_centre.t = centre;
      frame.cam_from_world = start * from_centre * spin * to_centre;
      renderer.render(frame);
      sink.write(renderer.read_image());
    }
    sink.close();
    std::printf("wrote %s (%d frames)\n", a.video.c_str(), sink.frames_written());
  }
  if (a.repeat > 0) {
    std::vector<unsigned char> buffer(static_cast<size_t>(options.size.area()) * 3);
    for (int i = 0; i < 5; ++i) {  // shader variants compile on first use
      renderer.render(frame);
      renderer.read_pixels(buffer.data(), PixelFormat::kBgr8);
    }
    StageTimings total;
    const double cpu_start = process_cpu_ms();
    StageTimer timer;
    for (int i = 0; i < a.repeat; ++i) {
      RenderResult r = renderer.render(frame);
      renderer.read_pixels(buffer.data(), PixelFormat::kBgr8, 0, &r.timings);
      for (const auto& s : r.timings.stages) total.add(s.stage, s.milliseconds / a.repeat);
    }
    const double ms = timer.lap() / a.repeat;
    const double cpu_ms = (process_cpu_ms() - cpu_start) / a.repeat;
    std::printf("%d frames: %.2f ms per frame (render + BGR readback), %.1f frames/s; CPU %.2f ms per frame (all threads)\n",
                a.repeat, ms, 1000.0 / ms, cpu_ms);
    std::printf("per frame (CPU side; the GPU works asynchronously until readback): render %.2f ms, readback %.2f ms\n",
                total.get("total"), total.get("readback"));
  }
  return 0;
}

const Registration registration("render", [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* sub = app.add_subcommand("render", "render virtual content over camera frames");
  sub->add_option("--rig", args->rig, "rig file; its camera intrinsics (and distortion) are used")->required();
  sub->add_option("--pose", args->pose, "cam_from_world rx,ry,rz,tx,ty,tz (default: look at the content)");
  sub->add_option("--model", args->models, "OBJ or PLY model (repeatable)");
  sub->add_option("--builtin", args->builtins, "cube, axes or grid (repeatable; default cube + axes without --model)");
  sub->add_option("--scale", args->scale, "scale from model units to rig units (e.g. 1000 for m -> mm)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_flag("--y-up", args->y_up, "models are y-up (most OBJ/PLY): turn them into the y-down OpenCV world");
  sub->add_option("--background", args->background, "camera image of the rig camera's size");
  sub->add_option("--occluder", args->occluder, "scan mesh (PLY/OBJ) that hides content behind it");
  sub->add_option("--occluder-view", args->occluder_view, "hidden, wireframe or depth")->capture_default_str();
  sub->add_option("--distortion", args->distortion, "ignore, undistort-background or distort-content")
      ->capture_default_str();
  sub->add_option("--shading", args->shading, "unlit, lambert or phong")->capture_default_str();
  sub->add_option("--size", args->size, "output WxH (default: the camera's size)");
  sub->add_option("--msaa", args->msaa, "samples: 0 (off), 2, 4, 8")->capture_default_str();
  sub->add_option("--backend", args->backend, "auto, egl, egl-surfaceless, egl-device or osmesa")->capture_default_str();
  sub->add_option("--out", args->out, "output image (PNG)");
  sub->add_option("--video", args->video, "output video (MJPG AVI) orbiting the content");
  sub->add_option("--frames", args->frames, "frames in the video")->capture_default_str()->check(CLI::Range(1, 100000));
  sub->add_option("--repeat", args->repeat, "render N more frames and print the frame rate")->check(CLI::Range(0, 1000000));
  return [args]() { return run_render(*args); };
});

}  // namespace
}  // namespace gridlight::cli

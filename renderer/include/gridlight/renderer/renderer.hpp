#pragma once
// Offscreen AR renderer: virtual content over camera frames, with no display.
//
//   RendererOptions options;                       // 640x480, 4x MSAA, backend auto
//   Renderer renderer(options);
//   ObjectId bunny = renderer.add_object(load_mesh("bunny.ply"), Material{}, world_from_bunny);
//   renderer.set_occluder(scan);                   // hides content behind the real object
//   CameraFrame frame{intrinsics, cam_from_world, camera_image};
//   RenderResult r = renderer.render(frame);        // draws; r.timings has the stages
//   cv::Mat bgr = renderer.read_image();           // or read_pixels() into your own buffer
//
// Conventions (one set, shared with the rest of Gridlight):
//  - poses are cam_from_world in OpenCV camera axes (x right, y down, z forward); the view and
//    projection matrices come from gridlight/geometry/gl_camera.hpp, nothing else converts axes;
//  - pixels are OpenCV's: 0-based, (0,0) the centre of the top-left pixel, rows top-down in every
//    image the renderer returns;
//  - a 3D point lands where cv::projectPoints puts it (distortion: see DistortionMode).
//
// Threads: a Renderer is used by one thread at a time, any thread; renderers are independent, so
// two threads may each drive their own. Every call makes the renderer's context current and
// releases it before returning (except with a host platform, whose context the host keeps
// current).

#include <opencv2/core.hpp>

#include <cstddef>
#include <memory>
#include <string>

#include "gridlight/core/stage_timer.hpp"
#include "gridlight/geometry/camera_model.hpp"
#include "gridlight/geometry/rigid_transform.hpp"
#include "gridlight/mesh/triangle_mesh.hpp"
#include "gridlight/renderer/content.hpp"
#include "gridlight/renderer/gl_platform.hpp"

namespace gridlight {

// How lens distortion in CameraIntrinsics::distortion is handled.
enum class DistortionMode {
  // Pinhole only: the coefficients are not used. Content lands on cv::projectPoints with zero
  // distortion; the background is shown as captured.
  kIgnore,
  // The output is the ideal pinhole image of the same K: the background is undistorted
  // (cv::initUndistortRectifyMap with P = K, bilinear), content is drawn with the pinhole
  // projection. Content lands on cv::projectPoints with zero distortion, and so does every real
  // point of the undistorted background.
  kUndistortBackground,
  // The output matches the raw frame: background as captured, content rendered pinhole (on a
  // canvas large enough for the distorted field of view) and then warped through the distortion
  // model. Content lands on cv::projectPoints with the distortion coefficients.
  kDistortContent,
};
const char* to_string(DistortionMode mode);
DistortionMode parse_distortion_mode(const std::string& name);  // "ignore", "undistort-background", "distort-content"

// Debug view of the occluder (the scan): off, edges drawn over the image, or the scan's surface
// coloured by its distance from the camera (near red, far blue).
enum class OccluderView { kHidden, kWireframe, kDepth };

struct RendererOptions {
  cv::Size size{640, 480};          // output image size in pixels, 1..max framebuffer size
  int msaa_samples = 4;             // 0 or 1: off; else 2, 4, 8 (limited to what the driver offers)
  double near_plane = 0.01;         // clip distances in scene units (> 0, far > near)
  double far_plane = 1000.0;
  DistortionMode distortion = DistortionMode::kUndistortBackground;
  cv::Scalar clear_color{0, 0, 0};  // BGR 0..255: shown where there is no background image
  Lighting lighting;
  GlBackend backend = GlBackend::kAuto;
  // On a CPU rasteriser (llvmpipe), raise glibc's malloc trim and mmap thresholds (mallopt,
  // process-wide, once) so llvmpipe's per-frame scratch memory stays mapped instead of being
  // page-faulted in again every frame: 4-5x faster frames here. Freed heap memory up to 64 MB is
  // then kept by the process. No effect on GPU drivers or without glibc.
  bool tune_malloc_for_software_gl = true;

  // Throws InvalidArgument naming the bad field (sizes up to 16384 per side; the driver's own
  // limit is checked when the renderer opens).
  void check() const;
};

// The pixel layouts read_pixels writes. Rows are top-down; row_stride is in bytes and at least
// width * bytes_per_pixel.
enum class PixelFormat { kRgba8, kRgb8, kBgr8 };
int bytes_per_pixel(PixelFormat format);

struct CameraFrame {
  CameraIntrinsics intrinsics;     // the camera that took `image`; fx, fy, cx, cy at its image_size
  RigidTransform cam_from_world;   // OpenCV axes
  // The camera image (CV_8UC1, CV_8UC3 BGR or CV_8UC4 BGRA) of intrinsics.image_size; empty:
  // clear colour. It is scaled to the output size when the sizes differ (intrinsics too).
  cv::Mat image;
};

struct RenderResult {
  // "upload" (camera image, undistorted on the CPU when asked), "background", "occluder",
  // "content", "composite", "total", in ms of CPU time on the calling thread: GL runs
  // asynchronously, and the wait for the rasteriser shows up in read_pixels' "readback".
  StageTimings timings;
  std::string backend;   // platform that drew it ("egl-surfaceless", "osmesa", ...)
};

using ObjectId = int;

class Renderer {
 public:
  // Opens the backend options.backend names. Throws InvalidArgument (options), InvalidState (no
  // usable OpenGL 3.3 core context, with every backend tried; size beyond the driver's limits).
  explicit Renderer(const RendererOptions& options = {});
  // Renders in a context the caller provides (see make_host_gl_platform); options.backend is
  // ignored.
  Renderer(const RendererOptions& options, std::unique_ptr<GlPlatform> platform);
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  const RendererOptions& options() const;
  std::string backend_name() const;  // "egl-surfaceless", "egl-device", "osmesa", "host"
  std::string gl_renderer() const;   // GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string gl_version() const;    // GL_VERSION
  int msaa_samples() const;          // samples actually used

  // Content. `world_from_model` maps model coordinates to world coordinates (any affine matrix,
  // so meshes in mm can be scaled into a scene in m). Meshes are uploaded once; the TriangleMesh
  // is not kept. Throws InvalidArgument (empty or invalid mesh, material) or FileError (texture).
  ObjectId add_object(const TriangleMesh& mesh, const Material& material = {},
                      const cv::Matx44d& world_from_model = cv::Matx44d::eye());
  // Loads an OBJ or PLY with load_mesh (FileError naming the file on any problem).
  ObjectId add_model(const std::string& path, const Material& material = {},
                     const cv::Matx44d& world_from_model = cv::Matx44d::eye());
  void set_transform(ObjectId id, const cv::Matx44d& world_from_model);
  void set_visible(ObjectId id, bool visible);
  void remove_object(ObjectId id);  // InvalidArgument for an unknown id
  int object_count() const;

  // Occlusion: the scan of the real scene, drawn into depth only, so content behind real surfaces
  // is hidden while the camera image stays visible there. One occluder; setting replaces it.
  void set_occluder(const TriangleMesh& scan, const cv::Matx44d& world_from_scan = cv::Matx44d::eye());
  void clear_occluder();
  void set_occluder_view(OccluderView view);

  void set_lighting(const Lighting& lighting);

  // Draws one frame into the renderer's framebuffer. Throws InvalidArgument for a bad frame
  // (intrinsics, image type or size), InvalidState for GL failures.
  RenderResult render(const CameraFrame& frame);

  // Copies the last frame out: rows top-down, `row_stride` bytes apart (0: tight), so the
  // destination holds at least (height - 1) * row_stride + width * bytes_per_pixel bytes of the
  // output size. Records "readback" in `timings` when given.
  void read_pixels(void* destination, PixelFormat format, std::size_t row_stride = 0,
                   StageTimings* timings = nullptr);
  // The last frame as a CV_8UC3 BGR image.
  cv::Mat read_image();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gridlight

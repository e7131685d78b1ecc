// The frame pipeline. Two shapes of frame:
//  - pinhole output (kIgnore, kUndistortBackground, or no distortion), MSAA off: background,
//    occluder depth, content and occluder view all go into one framebuffer at the output size;
//  - pinhole output with MSAA: the background goes straight into the single-sample output
//    framebuffer (it needs no anti-aliasing, and llvmpipe would store and resolve every sample of
//    it); occluder depth and content go into a multisampled framebuffer cleared to transparent,
//    then are resolved and blended over the background in one pass (premultiplied coverage). The
//    multisampled work is scissored to the content's projected bounding box;
//  - distorted output (kDistortContent with distortion): occluder and content go into a
//    transparent pinhole canvas, resolved into a texture; the output framebuffer gets the raw
//    background and then the canvas warped through the distortion map, blended over it.

#include "gridlight/renderer/renderer.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <string>

#include "camera_maps.hpp"
#include "gl_functions.hpp"
#include "gpu_resources.hpp"
#include "gridlight/core/error.hpp"
#include "gridlight/geometry/gl_camera.hpp"
#include "image_pass.hpp"
#include "malloc_tuning.hpp"
#include "pixel_copy.hpp"
#include "scene_pass.hpp"

namespace gridlight {
namespace {

// Every public call runs with the renderer's context current and leaves it released, so
// renderers can share a thread or move between threads.
class ContextScope {
 public:
  explicit ContextScope(GlPlatform& platform) : platform_(platform) { platform_.make_current(); }
  ~ContextScope() { platform_.release_current(); }
  ContextScope(const ContextScope&) = delete;
  ContextScope& operator=(const ContextScope&) = delete;

 private:
  GlPlatform& platform_;
};

std::string size_text(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

void check_affine(const cv::Matx44d& m, const char* what) {
  for (int i = 0; i < 16; ++i) {
    if (!std::isfinite(m.val[i])) throw InvalidArgument(std::string(what) + " has non-finite entries");
  }
  if (m(3, 0) != 0.0 || m(3, 1) != 0.0 || m(3, 2) != 0.0 || m(3, 3) != 1.0) {
    throw InvalidArgument(std::string(what) + " must be affine (last row 0 0 0 1)");
  }
  const cv::Matx33d linear = m.get_minor<3, 3>(0, 0);
  if (std::abs(cv::determinant(linear)) < 1e-300) throw InvalidArgument(std::string(what) + " is singular");
}

cv::Vec4f clear_rgba(const cv::Scalar& bgr) {
  return cv::Vec4f(static_cast<float>(bgr[2] / 255.0), static_cast<float>(bgr[1] / 255.0),
                   static_cast<float>(bgr[0] / 255.0), 1.0f);
}

cv::Mat read_texture_image(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw FileError(path, "", "texture file not found");
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_COLOR);
  } catch (const cv::Exception&) {
  }
  if (image.empty()) throw FileError(path, "", "texture is not a readable image");
  return image;
}

}  // namespace

struct Renderer::Impl {
  RendererOptions options;
  std::unique_ptr<GlPlatform> platform;
  detail::GlFunctions gl;
  bool gl_ready = false;
  std::string gl_renderer, gl_version;
  int samples = 0;
  int max_texture_side = 0;

  detail::ScenePass scene;
  detail::ImagePass image_pass;
  detail::Framebuffer scene_fb;   // output size with depth; with MSAA, multisampled content only
  detail::Framebuffer output_fb;  // output size, single sample: background + composite, warp target
  detail::Framebuffer canvas_fb;  // distorted output: pinhole canvas with depth
  detail::Framebuffer canvas_texture_fb;
  detail::GpuImage background;
  detail::GpuMap warp_map;
  detail::UndistortionMap undistort_map;
  cv::Mat undistorted;  // the background after undistortion, at the output size
  CameraIntrinsics undistort_key, warp_key;
  CameraIntrinsics canvas;
  GLuint final_fbo = 0;

  std::map<ObjectId, detail::SceneObject> objects;
  ObjectId next_id = 1;
  detail::Occluder occluder;
  OccluderView occluder_view = OccluderView::kHidden;
  cv::Mat staging;  // RGBA as glReadPixels returns it

  ~Impl() {
    if (!platform || !gl_ready) return;
    try {
      ContextScope scope(*platform);
      for (auto& [id, object] : objects) {
        object.mesh.destroy(gl);
        object.texture.destroy(gl);
      }
      occluder.mesh.destroy(gl);
      scene.destroy(gl);
      image_pass.destroy(gl);
      for (detail::Framebuffer* fb : {&scene_fb, &output_fb, &canvas_fb, &canvas_texture_fb}) fb->destroy(gl);
      background.destroy(gl);
      warp_map.destroy(gl);
    } catch (const std::exception&) {
      // The context could not be made current (host context gone): the driver frees the objects
      // with the context.
    }
  }

  void open() {
    ContextScope scope(*platform);
    gl.load(*platform);
    gl_ready = true;
    gl_renderer = reinterpret_cast<const char*>(gl.GetString(GL_RENDERER));
    gl_version = reinterpret_cast<const char*>(gl.GetString(GL_VERSION));
    if (options.tune_malloc_for_software_gl && detail::is_software_renderer(gl_renderer)) {
      detail::keep_freed_heap_mapped();
    }
    GLint max_renderbuffer = 0, max_texture = 0, max_samples = 0, max_viewport[2] = {0, 0};
    gl.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_renderbuffer);
    gl.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max_texture);
    gl.GetIntegerv(GL_MAX_VIEWPORT_DIMS, max_viewport);
    gl.GetIntegerv(GL_MAX_SAMPLES, &max_samples);
    // The content's colour is a multisampled texture the composite pass reads.
    GLint max_color_texture_samples = 0;
    gl.GetIntegerv(GL_MAX_COLOR_TEXTURE_SAMPLES, &max_color_texture_samples);
    max_samples = std::min(max_samples, max_color_texture_samples);
    const int limit = std::min({max_renderbuffer, max_texture, max_viewport[0], max_viewport[1]});
    if (options.size.width > limit || options.size.height > limit) {
      throw InvalidArgument("renderer size " + size_text(options.size) + " exceeds what " + gl_renderer +
                            " allows: " + std::to_string(limit) + " pixels per side");
    }
    max_texture_side = max_texture;
    samples = options.msaa_samples > 1 ? std::min(options.msaa_samples, max_samples) : 0;
    if (samples < 2) samples = 0;
    scene_fb.create(gl, options.size, samples, true, samples > 0);
    output_fb.create(gl, options.size, 0, false, false);
    check_gl(gl, "creating the renderer");
  }

  int max_side() const {
    GLint max_renderbuffer = 0;
    gl.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_renderbuffer);
    return std::min<int>(max_renderbuffer, 4 * std::max(options.size.width, options.size.height));
  }

  void draw_scene(const detail::SceneCamera& camera, StageTimer& timer, StageTimings& timings) {
    scene.draw_occluder_depth(gl, camera, occluder);
    timer.lap(timings, "occluder");
    scene.draw_objects(gl, camera, objects, options.lighting);
    scene.draw_occluder_view(gl, camera, occluder, occluder_view);
    timer.lap(timings, "content");
  }

  void clear(const detail::Framebuffer& fb, const cv::Vec4f& rgba) {
    gl.BindFramebuffer(GL_FRAMEBUFFER, fb.fbo);
    gl.Viewport(0, 0, fb.size.width, fb.size.height);
    gl.ClearColor(rgba[0], rgba[1], rgba[2], rgba[3]);
    gl.ClearDepth(1.0);
    gl.DepthMask(GL_TRUE);
    gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  }

  void blit(const detail::Framebuffer& from, const detail::Framebuffer& to) {
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, from.fbo);
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, to.fbo);
    gl.BlitFramebuffer(0, 0, from.size.width, from.size.height, 0, 0, to.size.width, to.size.height,
                       GL_COLOR_BUFFER_BIT, GL_NEAREST);
    gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  }

  // The background goes up as it will be shown: undistorted on the CPU with cv::remap (SIMD,
  // about a millisecond at 640x480), which on llvmpipe is several times cheaper than a per-pixel
  // map lookup in a shader, and leaves the plain textured-triangle path for every mode.
  void upload_background(const CameraFrame& frame, const CameraIntrinsics& out, bool undistort) {
    if (frame.image.empty()) return;
    if (!undistort) {
      background.upload(gl, frame.image);
      return;
    }
    if (!detail::same_camera(undistort_key, frame.intrinsics)) {
      undistort_map = detail::undistortion_map(frame.intrinsics, out);
      undistort_key = frame.intrinsics;
    }
    cv::remap(frame.image, undistorted, undistort_map.xy, undistort_map.frac, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
              options.clear_color);
    background.upload(gl, undistorted);
  }

  void render_pinhole(bool with_background, const CameraIntrinsics& out,
                      detail::SceneCamera& camera, StageTimer& timer, StageTimings& timings) {
    if (samples > 0) {
      render_pinhole_multisampled(with_background, out, camera, timer, timings);
      return;
    }
    const cv::Vec4f clear_colour = clear_rgba(options.clear_color);
    clear(scene_fb, clear_colour);
    if (with_background) {
      image_pass.draw(gl, {background.texture, background.size, false}, 0, options.size, clear_colour);
    }
    timer.lap(timings, "background");
    camera.projection = gl_projection_matrix(out, options.near_plane, options.far_plane);
    draw_scene(camera, timer, timings);
    final_fbo = scene_fb.fbo;
    timer.lap(timings, "composite");
  }

  // Background first: llvmpipe rasterises it on its worker threads while this thread transforms
  // and bins the content.
  void render_pinhole_multisampled(bool with_background, const CameraIntrinsics& out, detail::SceneCamera& camera,
                                   StageTimer& timer, StageTimings& timings) {
    const cv::Vec4f clear_colour = clear_rgba(options.clear_color);
    if (with_background) {
      // The copy covers every pixel opaquely: no clear needed.
      gl.BindFramebuffer(GL_FRAMEBUFFER, output_fb.fbo);
      gl.Viewport(0, 0, output_fb.size.width, output_fb.size.height);
      image_pass.draw(gl, {background.texture, background.size, false}, 0, options.size, clear_colour);
    } else {
      clear(output_fb, clear_colour);
    }
    final_fbo = output_fb.fbo;
    timer.lap(timings, "background");
    camera.projection = gl_projection_matrix(out, options.near_plane, options.far_plane);
    const cv::Rect box = detail::content_window_bounds(camera, objects, occluder, occluder_view, options.size);
    if (box.empty()) return;  // nothing on screen: the frame is the background
    // The clear covers the whole buffer, outside the scissor: llvmpipe clears whole tiles
    // natively (no shader), measured as fast as a scissored clear, which Mesa draws as a quad.
    clear(scene_fb, cv::Vec4f(0, 0, 0, 0));
    gl.Enable(GL_SCISSOR_TEST);
    gl.Scissor(box.x, box.y, box.width, box.height);
    draw_scene(camera, timer, timings);
    gl.BindFramebuffer(GL_FRAMEBUFFER, output_fb.fbo);
    image_pass.composite_multisample(gl, scene_fb.color_tex, samples);
    gl.Disable(GL_SCISSOR_TEST);
    timer.lap(timings, "composite");
  }

  void render_distorted(bool with_background, const CameraIntrinsics& out, detail::SceneCamera& camera,
                        StageTimer& timer, StageTimings& timings) {
    if (!detail::same_camera(warp_key, out) || !canvas_fb.valid()) {
      detail::DistortedContentWarp warp = detail::distorted_content_warp(out, max_side());
      warp_map.upload(gl, warp.map);
      canvas = warp.canvas;
      warp_key = out;
      if (canvas_fb.size != canvas.image_size) {
        canvas_fb.create(gl, canvas.image_size, samples, true, false);
        canvas_texture_fb.create(gl, canvas.image_size, 0, false, true);
      }
    }
    // Content first, into a transparent canvas: alpha is coverage, so MSAA edges blend smoothly.
    clear(canvas_fb, cv::Vec4f(0, 0, 0, 0));
    camera.projection = gl_projection_matrix(canvas, options.near_plane, options.far_plane);
    draw_scene(camera, timer, timings);
    blit(canvas_fb, canvas_texture_fb);
    const cv::Vec4f clear_colour = clear_rgba(options.clear_color);
    clear(output_fb, clear_colour);
    if (with_background) {
      image_pass.draw(gl, {background.texture, background.size, false}, 0, options.size, clear_colour);
    }
    timer.lap(timings, "background");
    gl.Enable(GL_BLEND);
    gl.BlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);  // the resolved canvas is premultiplied
    image_pass.draw(gl, {canvas_texture_fb.color_tex, canvas.image_size, true}, warp_map.texture, options.size,
                    cv::Vec4f(0, 0, 0, 0));
    gl.Disable(GL_BLEND);
    final_fbo = output_fb.fbo;
    timer.lap(timings, "composite");
  }

  // Resolves a material's colour source against what the mesh carries; loads the texture.
  ColorSource resolve_colors(const TriangleMesh& mesh, const Material& material, cv::Mat& texture) const {
    const bool has_texture_image = !material.texture.empty() || !mesh.texture_path.empty();
    switch (material.color_source) {
      case ColorSource::kAuto:
        if (!mesh.uvs.empty() && has_texture_image) break;
        return mesh.colors.empty() ? ColorSource::kUniform : ColorSource::kVertex;
      case ColorSource::kUniform: return ColorSource::kUniform;
      case ColorSource::kVertex:
        if (mesh.colors.empty()) throw InvalidArgument("material asks for vertex colours but the mesh has none");
        return ColorSource::kVertex;
      case ColorSource::kTexture:
        if (mesh.uvs.empty()) throw InvalidArgument("material asks for a texture but the mesh has no UVs");
        if (!has_texture_image) {
          throw InvalidArgument("material asks for a texture but neither Material::texture nor the mesh's "
                                "texture_path is set");
        }
        break;
    }
    texture = !material.texture.empty() ? material.texture : read_texture_image(mesh.texture_path);
    return ColorSource::kTexture;
  }
};

Renderer::Renderer(const RendererOptions& options) : impl_(std::make_unique<Impl>()) {
  options.check();
  impl_->options = options;
  impl_->platform = create_gl_platform(options.backend);
  impl_->open();
}

Renderer::Renderer(const RendererOptions& options, std::unique_ptr<GlPlatform> platform)
    : impl_(std::make_unique<Impl>()) {
  options.check();
  if (!platform) throw InvalidArgument("Renderer: the platform is null");
  impl_->options = options;
  impl_->platform = std::move(platform);
  impl_->open();
}

Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

const RendererOptions& Renderer::options() const { return impl_->options; }
std::string Renderer::backend_name() const { return impl_->platform->name(); }
std::string Renderer::gl_renderer() const { return impl_->gl_renderer; }
std::string Renderer::gl_version() const { return impl_->gl_version; }
int Renderer::msaa_samples() const { return impl_->samples; }

ObjectId Renderer::add_object(const TriangleMesh& mesh, const Material& material, const cv::Matx44d& world_from_model) {
  material.check();
  mesh.check();
  if (mesh.empty()) throw InvalidArgument("add_object: the mesh has no triangles");
  check_affine(world_from_model, "add_object: world_from_model");
  detail::SceneObject object;
  object.material = material;
  object.world_from_model = world_from_model;
  object.bounds = detail::VertexBounds::of(mesh.vertices);
  cv::Mat texture;
  object.color_source = impl_->resolve_colors(mesh, material, texture);
  TriangleMesh with_normals;
  const TriangleMesh* source = &mesh;
  if (mesh.normals.empty()) {
    with_normals = mesh;
    with_normals.compute_normals();
    source = &with_normals;
  }
  ContextScope scope(*impl_->platform);
  try {
    object.mesh.upload(impl_->gl, *source);
    if (!texture.empty()) object.texture.upload(impl_->gl, texture, true);
  } catch (...) {
    object.mesh.destroy(impl_->gl);
    object.texture.destroy(impl_->gl);
    throw;
  }
  const ObjectId id = impl_->next_id++;
  impl_->objects.emplace(id, std::move(object));
  return id;
}

ObjectId Renderer::add_model(const std::string& path, const Material& material, const cv::Matx44d& world_from_model) {
  return add_object(load_mesh(path), material, world_from_model);
}

void Renderer::set_transform(ObjectId id, const cv::Matx44d& world_from_model) {
  auto it = impl_->objects.find(id);
  if (it == impl_->objects.end()) throw InvalidArgument("set_transform: no object " + std::to_string(id));
  check_affine(world_from_model, "set_transform: world_from_model");
  it->second.world_from_model = world_from_model;
}

void Renderer::set_visible(ObjectId id, bool visible) {
  auto it = impl_->objects.find(id);
  if (it == impl_->objects.end()) throw InvalidArgument("set_visible: no object " + std::to_string(id));
  it->second.visible = visible;
}

void Renderer::remove_object(ObjectId id) {
  auto it = impl_->objects.find(id);
  if (it == impl_->objects.end()) throw InvalidArgument("remove_object: no object " + std::to_string(id));
  ContextScope scope(*impl_->platform);
  it->second.mesh.destroy(impl_->gl);
  it->second.texture.destroy(impl_->gl);
  impl_->objects.erase(it);
}

int Renderer::object_count() const { return static_cast<int>(impl_->objects.size()); }

void Renderer::set_occluder(const TriangleMesh& scan, const cv::Matx44d& world_from_scan) {
  scan.check();
  if (scan.empty()) throw InvalidArgument("set_occluder: the scan has no triangles");
  check_affine(world_from_scan, "set_occluder: world_from_scan");
  TriangleMesh with_normals;
  const TriangleMesh* source = &scan;
  if (scan.normals.empty()) {
    with_normals = scan;
    with_normals.compute_normals();
    source = &with_normals;
  }
  cv::Vec3f lo, hi;
  scan.bounds(lo, hi);
  const cv::Vec3f centre = (lo + hi) * 0.5f;
  const cv::Matx33d linear = world_from_scan.get_minor<3, 3>(0, 0);
  const cv::Vec3d centre_world = linear * cv::Vec3d(centre) + cv::Vec3d(world_from_scan(0, 3), world_from_scan(1, 3),
                                                                      world_from_scan(2, 3));
  ContextScope scope(*impl_->platform);
  detail::GpuMesh mesh;
  try {
    mesh.upload(impl_->gl, *source);
  } catch (...) {
    mesh.destroy(impl_->gl);
    throw;
  }
  impl_->occluder.mesh.destroy(impl_->gl);
  impl_->occluder.mesh = mesh;
  impl_->occluder.world_from_scan = world_from_scan;
  impl_->occluder.centre_in_world = centre_world;
  impl_->occluder.bounds = detail::VertexBounds::of(scan.vertices);
  // Largest stretch of the linear part bounds how far the half-diagonal can reach.
  cv::Mat singular;
  cv::SVD::compute(cv::Mat(linear), singular, cv::SVD::NO_UV);
  impl_->occluder.radius = cv::norm(hi - lo) * 0.5 * singular.at<double>(0);
}

void Renderer::clear_occluder() {
  ContextScope scope(*impl_->platform);
  impl_->occluder.mesh.destroy(impl_->gl);
}

void Renderer::set_occluder_view(OccluderView view) { impl_->occluder_view = view; }

void Renderer::set_lighting(const Lighting& lighting) {
  lighting.check();
  impl_->options.lighting = lighting;
}

RenderResult Renderer::render(const CameraFrame& frame) {
  StageTimer total, timer;
  frame.intrinsics.check("camera");
  if (!frame.image.empty()) {
    const int type = frame.image.type();
    if (type != CV_8UC1 && type != CV_8UC3 && type != CV_8UC4) {
      throw InvalidArgument("frame image must be CV_8UC1, CV_8UC3 (BGR) or CV_8UC4 (BGRA)");
    }
    if (frame.image.size() != frame.intrinsics.image_size) {
      throw InvalidArgument("frame image is " + size_text(frame.image.size()) + " but the intrinsics are for " +
                            size_text(frame.intrinsics.image_size));
    }
  }
  Impl& r = *impl_;
  if (frame.image.cols > r.max_texture_side || frame.image.rows > r.max_texture_side) {
    throw InvalidArgument("frame image " + size_text(frame.image.size()) + " exceeds what " + r.gl_renderer +
                          " can sample: " + std::to_string(r.max_texture_side) + " pixels per side");
  }
  RenderResult result;
  result.backend = r.platform->name();
  ContextScope scope(*r.platform);
  const CameraIntrinsics out = detail::scale_intrinsics(frame.intrinsics, r.options.size);
  const bool distorted = frame.intrinsics.has_distortion();
  const bool distort_content = distorted && r.options.distortion == DistortionMode::kDistortContent;
  const bool undistort = distorted && r.options.distortion == DistortionMode::kUndistortBackground;
  // A host context may come with its own scissor or blending on; every pass here assumes off.
  r.gl.Disable(GL_SCISSOR_TEST);
  r.gl.Disable(GL_BLEND);
  r.upload_background(frame, out, undistort);
  timer.lap(result.timings, "upload");

  detail::SceneCamera camera;
  camera.view = gl_view_matrix(frame.cam_from_world);
  camera.camera_centre_in_world = frame.cam_from_world.target_origin_in_source();
  r.final_fbo = 0;
  const bool with_background = !frame.image.empty();
  if (distort_content) {
    r.render_distorted(with_background, out, camera, timer, result.timings);
  } else {
    r.render_pinhole(with_background, out, camera, timer, result.timings);
  }
  detail::check_gl(r.gl, "rendering a frame");
  result.timings.add("total", total.lap());
  return result;
}

void Renderer::read_pixels(void* destination, PixelFormat format, std::size_t row_stride, StageTimings* timings) {
  Impl& r = *impl_;
  StageTimer timer;
  if (destination == nullptr) throw InvalidArgument("read_pixels: destination is null");
  const std::size_t tight = static_cast<std::size_t>(r.options.size.width) * bytes_per_pixel(format);
  if (row_stride == 0) row_stride = tight;
  if (row_stride < tight) {
    throw InvalidArgument("read_pixels: row_stride " + std::to_string(row_stride) + " is less than width * " +
                          std::to_string(bytes_per_pixel(format)) + " = " + std::to_string(tight));
  }
  if (r.final_fbo == 0) throw InvalidState("read_pixels: nothing rendered yet (call render first)");
  ContextScope scope(*r.platform);
  r.staging.create(r.options.size, CV_8UC4);
  r.gl.BindFramebuffer(GL_READ_FRAMEBUFFER, r.final_fbo);
  r.gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
  r.gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  r.gl.PixelStorei(GL_PACK_ROW_LENGTH, 0);
  r.gl.ReadPixels(0, 0, r.options.size.width, r.options.size.height, GL_RGBA, GL_UNSIGNED_BYTE, r.staging.data);
  r.gl.BindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  detail::check_gl(r.gl, "reading pixels back");
  detail::copy_gl_rgba(r.staging, destination, format, row_stride);
  if (timings != nullptr) timings->add("readback", timer.lap());
}

cv::Mat Renderer::read_image() {
  cv::Mat bgr(impl_->options.size, CV_8UC3);
  read_pixels(bgr.data, PixelFormat::kBgr8, bgr.step[0]);
  return bgr;
}

}  // namespace gridlight

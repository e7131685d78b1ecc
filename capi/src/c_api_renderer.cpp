// The offscreen renderer through the C ABI.

#include <cmath>
#include <memory>

#include "c_api_support.hpp"
#include "gridlight/renderer/renderer.hpp"
#include "handles.hpp"

using namespace gridlight;

struct gridlight_renderer {
  std::unique_ptr<Renderer> renderer;
};

static_assert(sizeof(gridlight_renderer_options) == 40, "version 1 of gridlight_renderer_options is 40 bytes");

namespace {

Renderer& checked(gridlight_renderer* r) {
  if (r == nullptr) throw InvalidArgument("renderer is NULL");
  return *r->renderer;
}

int32_t hand_out_id(int32_t* out_id, ObjectId id) {
  if (out_id) *out_id = id;
  return GRIDLIGHT_OK;
}

}  // namespace

extern "C" {

GRIDLIGHT_API int32_t gridlight_renderer_create(const gridlight_renderer_options* options, gridlight_renderer** out) {
  return capi::guarded("gridlight_renderer_create", [&] {
    if (out == nullptr) throw InvalidArgument("out_renderer is NULL");
    *out = nullptr;
    gridlight_renderer_options o = GRIDLIGHT_RENDERER_OPTIONS_INIT;
    if (const int32_t s = capi::read_options("gridlight_renderer_create", options, sizeof(o), o)) return s;
    RendererOptions ro;
    if (o.width != 0 || o.height != 0) ro.size = {o.width, o.height};
    if (o.msaa_samples >= 0) ro.msaa_samples = o.msaa_samples;
    switch (o.backend) {
      case GRIDLIGHT_GL_AUTO: ro.backend = GlBackend::kAuto; break;
      case GRIDLIGHT_GL_EGL: ro.backend = GlBackend::kEgl; break;
      case GRIDLIGHT_GL_OSMESA: ro.backend = GlBackend::kOsMesa; break;
      default: throw InvalidArgument("options.backend must be a GRIDLIGHT_GL_* value, got " + std::to_string(o.backend));
    }
    switch (o.distortion) {
      case GRIDLIGHT_DISTORTION_UNDISTORT_BACKGROUND: ro.distortion = DistortionMode::kUndistortBackground; break;
      case GRIDLIGHT_DISTORTION_DISTORT_CONTENT: ro.distortion = DistortionMode::kDistortContent; break;
      case GRIDLIGHT_DISTORTION_IGNORE: ro.distortion = DistortionMode::kIgnore; break;
      default: throw InvalidArgument("options.distortion must be a GRIDLIGHT_DISTORTION_* value");
    }
    // Scenes are in rig units (millimetres for every rig Gridlight ships).
    ro.near_plane = o.near_plane == 0 ? 1.0 : o.near_plane;
    ro.far_plane = o.far_plane == 0 ? 10000.0 : o.far_plane;
    ro.check();
    auto handle = std::make_unique<gridlight_renderer>();
    handle->renderer = std::make_unique<Renderer>(ro);
    capi::log(GRIDLIGHT_LOG_INFO, "renderer: " + handle->renderer->backend_name() + ", " + handle->renderer->gl_renderer());
    *out = handle.release();
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API void gridlight_renderer_destroy(gridlight_renderer* renderer) { delete renderer; }

GRIDLIGHT_API int32_t gridlight_renderer_add_model(gridlight_renderer* renderer, const char* path,
                                                   const double world_from_model[16], int32_t* out_id) {
  return capi::guarded("gridlight_renderer_add_model", [&] {
    Renderer& r = checked(renderer);
    if (path == nullptr) throw InvalidArgument("path is NULL");
    const cv::Matx44d M = capi::matrix_from_c(world_from_model, "world_from_model");
    return hand_out_id(out_id, r.add_model(path, Material{}, M));
  });
}

GRIDLIGHT_API int32_t gridlight_renderer_add_shape(gridlight_renderer* renderer, int32_t shape, double size,
                                                   const double world_from_model[16], int32_t* out_id) {
  return capi::guarded("gridlight_renderer_add_shape", [&] {
    Renderer& r = checked(renderer);
    if (!std::isfinite(size) || size <= 0) throw InvalidArgument("size must be positive and finite");
    const cv::Matx44d M = capi::matrix_from_c(world_from_model, "world_from_model");
    TriangleMesh mesh;
    switch (shape) {
      case GRIDLIGHT_SHAPE_AXES: mesh = make_axes(size); break;
      case GRIDLIGHT_SHAPE_CUBE: mesh = make_cube(size); break;
      case GRIDLIGHT_SHAPE_GRID: mesh = make_grid(size); break;
      default: throw InvalidArgument("shape must be a GRIDLIGHT_SHAPE_* value, got " + std::to_string(shape));
    }
    return hand_out_id(out_id, r.add_object(mesh, Material{}, M));
  });
}

GRIDLIGHT_API int32_t gridlight_renderer_set_transform(gridlight_renderer* renderer, int32_t object_id,
                                                       const double world_from_model[16]) {
  return capi::guarded("gridlight_renderer_set_transform", [&] {
    Renderer& r = checked(renderer);
    if (world_from_model == nullptr) throw InvalidArgument("world_from_model is NULL");
    r.set_transform(object_id, capi::matrix_from_c(world_from_model, "world_from_model"));
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API int32_t gridlight_renderer_set_occluder(gridlight_renderer* renderer, const gridlight_scan* scan) {
  return capi::guarded("gridlight_renderer_set_occluder", [&] {
    Renderer& r = checked(renderer);
    if (scan == nullptr) {
      r.clear_occluder();
    } else {
      if (scan->result.mesh.empty()) throw InvalidState("the scan has no surface mesh (" + scan->result.reason + ")");
      r.set_occluder(scan->result.mesh);
    }
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API int32_t gridlight_renderer_render(gridlight_renderer* renderer, const gridlight_intrinsics* camera,
                                                const gridlight_pose* cam_from_world,
                                                const gridlight_image_view* background, uint8_t* out, size_t out_bytes,
                                                int32_t out_stride_bytes, int32_t out_format) {
  return capi::guarded("gridlight_renderer_render", [&] {
    Renderer& r = checked(renderer);
    PixelFormat format;
    switch (out_format) {
      case GRIDLIGHT_PIXEL_RGBA8: format = PixelFormat::kRgba8; break;
      case GRIDLIGHT_PIXEL_RGB8: format = PixelFormat::kRgb8; break;
      case GRIDLIGHT_PIXEL_BGR8: format = PixelFormat::kBgr8; break;
      default: throw InvalidArgument("out_format must be GRIDLIGHT_PIXEL_RGBA8, RGB8 or BGR8");
    }
    if (out == nullptr) throw InvalidArgument("out is NULL");
    const cv::Size size = r.options().size;
    const int64_t row = static_cast<int64_t>(size.width) * bytes_per_pixel(format);
    if (out_stride_bytes < row) throw InvalidArgument("out_stride_bytes is shorter than a row (" + std::to_string(row) + " bytes)");
    const uint64_t needed = static_cast<uint64_t>(out_stride_bytes) * (size.height - 1) + static_cast<uint64_t>(row);
    if (out_bytes < needed) {
      return capi::fail(GRIDLIGHT_ERROR_BUFFER_TOO_SMALL, "gridlight_renderer_render: buffer of " + std::to_string(out_bytes) +
                                                              " bytes, " + std::to_string(needed) + " needed");
    }
    CameraFrame frame;
    frame.intrinsics = capi::intrinsics_from_c(camera, "camera");
    frame.cam_from_world = capi::pose_from_c(cam_from_world, "cam_from_world");
    if (background != nullptr) {
      frame.image = background->pixel_format == GRIDLIGHT_PIXEL_GRAY8 ? capi::wrap_image(background, "background")
                                                                       : capi::to_bgr(background, "background");
      if (frame.image.size() != frame.intrinsics.image_size) {
        throw InvalidArgument("background is " + std::to_string(frame.image.cols) + "x" + std::to_string(frame.image.rows) +
                              " but the camera is " + std::to_string(frame.intrinsics.image_size.width) + "x" +
                              std::to_string(frame.intrinsics.image_size.height));
      }
    }
    r.render(frame);
    r.read_pixels(out, format, static_cast<size_t>(out_stride_bytes));
    return GRIDLIGHT_OK;
  });
}

}  // extern "C"

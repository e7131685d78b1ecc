// Rigs and patterns through the C ABI.

#include <cmath>
#include <memory>

#include "c_api_support.hpp"
#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/sim/scene_file.hpp"
#include "gridlight/structured_light/pattern.hpp"
#include "handles.hpp"

using namespace gridlight;

namespace {

int32_t hand_out(gridlight_rig** out, RigCalibration rig) {
  *out = new gridlight_rig{std::move(rig)};
  return GRIDLIGHT_OK;
}

}  // namespace

extern "C" {

GRIDLIGHT_API int32_t gridlight_rig_load(const char* path, int32_t projector_width, int32_t projector_height,
                                         gridlight_rig** out_rig) {
  return capi::guarded("gridlight_rig_load", [&] {
    if (out_rig == nullptr) throw InvalidArgument("out_rig is NULL");
    *out_rig = nullptr;
    if (path == nullptr) throw InvalidArgument("path is NULL");
    if (projector_width < 0 || projector_height < 0 || (projector_width == 0) != (projector_height == 0)) {
      throw InvalidArgument("projector size must be both 0 (from the file) or both positive");
    }
    RigLoadOptions options;
    options.projector_size = {projector_width, projector_height};
    const LoadedRig loaded = load_rig(path, options);
    capi::log(GRIDLIGHT_LOG_INFO, "loaded rig " + loaded.description);
    return hand_out(out_rig, loaded.rig);
  });
}

GRIDLIGHT_API int32_t gridlight_rig_create_default(gridlight_rig** out_rig) {
  return capi::guarded("gridlight_rig_create_default", [&] {
    if (out_rig == nullptr) throw InvalidArgument("out_rig is NULL");
    *out_rig = nullptr;
    return hand_out(out_rig, sim::default_rig().rig);
  });
}

GRIDLIGHT_API int32_t gridlight_rig_create(const gridlight_intrinsics* camera, const gridlight_intrinsics* projector,
                                           const gridlight_pose* prj_from_cam, gridlight_rig** out_rig) {
  return capi::guarded("gridlight_rig_create", [&] {
    if (out_rig == nullptr) throw InvalidArgument("out_rig is NULL");
    *out_rig = nullptr;
    RigCalibration rig;
    rig.camera = capi::intrinsics_from_c(camera, "camera");
    rig.projector = capi::intrinsics_from_c(projector, "projector");
    rig.prj_from_cam = capi::pose_from_c(prj_from_cam, "prj_from_cam");
    rig.check();
    return hand_out(out_rig, std::move(rig));
  });
}

GRIDLIGHT_API void gridlight_rig_destroy(gridlight_rig* rig) { delete rig; }

GRIDLIGHT_API int32_t gridlight_rig_get(const gridlight_rig* rig, gridlight_intrinsics* camera,
                                        gridlight_intrinsics* projector, gridlight_pose* prj_from_cam) {
  return capi::guarded("gridlight_rig_get", [&] {
    if (rig == nullptr) throw InvalidArgument("rig is NULL");
    if (camera) capi::intrinsics_to_c(rig->rig.camera, camera);
    if (projector) capi::intrinsics_to_c(rig->rig.projector, projector);
    if (prj_from_cam) capi::pose_to_c(rig->rig.prj_from_cam, prj_from_cam);
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API int32_t gridlight_rig_save(const gridlight_rig* rig, const char* path) {
  return capi::guarded("gridlight_rig_save", [&] {
    if (rig == nullptr) throw InvalidArgument("rig is NULL");
    if (path == nullptr) throw InvalidArgument("path is NULL");
    save_rig(path, rig->rig);
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API int32_t gridlight_pattern_render(const gridlight_rig* rig, const gridlight_pattern_options* options,
                                               uint8_t* bgr, size_t buffer_bytes, int32_t stride_bytes,
                                               int32_t* out_width, int32_t* out_height) {
  return capi::guarded("gridlight_pattern_render", [&] {
    if (rig == nullptr) throw InvalidArgument("rig is NULL");
    gridlight_pattern_options o = GRIDLIGHT_PATTERN_OPTIONS_INIT;
    if (const int32_t s = capi::read_options("gridlight_pattern_render", options, sizeof(gridlight_pattern_options), o)) return s;
    if (o.brightness == 0.0f) o.brightness = 1.0f;
    if (!std::isfinite(o.brightness) || o.brightness < 0 || o.brightness > 1) {
      throw InvalidArgument("options.brightness must be in (0, 1]");
    }
    if (o.canvas_width < 0 || o.canvas_height < 0 || (o.canvas_width == 0) != (o.canvas_height == 0)) {
      throw InvalidArgument("options.canvas_width/height must be both 0 (dense) or both positive (cropped)");
    }
    const cv::Size projector = rig->rig.projector.image_size;
    if (out_width) *out_width = projector.width;
    if (out_height) *out_height = projector.height;
    if (bgr == nullptr) return GRIDLIGHT_OK;
    const int64_t row = static_cast<int64_t>(projector.width) * 3;
    if (stride_bytes < row) {
      throw InvalidArgument("stride_bytes " + std::to_string(stride_bytes) + " is shorter than a row (" + std::to_string(row) + ")");
    }
    const uint64_t needed = static_cast<uint64_t>(stride_bytes) * (projector.height - 1) + row;
    if (buffer_bytes < needed) {
      return capi::fail(GRIDLIGHT_ERROR_BUFFER_TOO_SMALL, "gridlight_pattern_render: buffer of " + std::to_string(buffer_bytes) +
                                                              " bytes, " + std::to_string(needed) + " needed");
    }
    const PatternDescriptor pattern = make_pattern(projector, {o.canvas_width, o.canvas_height}, o.brightness);
    const cv::Mat image = render_pattern(pattern);
    cv::Mat dst(projector.height, projector.width, CV_8UC3, bgr, static_cast<size_t>(stride_bytes));
    image.copyTo(dst);
    return GRIDLIGHT_OK;
  });
}

}  // extern "C"

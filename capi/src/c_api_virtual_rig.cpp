// The virtual rig and image writing through the C ABI.

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <memory>

#include "c_api_support.hpp"
#include "gridlight/sim/scene_file.hpp"
#include "gridlight/structured_light/pattern.hpp"
#include "handles.hpp"

using namespace gridlight;

struct gridlight_virtual_rig {
  std::unique_ptr<sim::VirtualRig> rig;
  cv::Mat pattern, white;
};

static_assert(sizeof(gridlight_virtual_rig_options) == 40, "version 1 of gridlight_virtual_rig_options is 40 bytes");

extern "C" {

GRIDLIGHT_API int32_t gridlight_virtual_rig_create(const gridlight_rig* rig, const gridlight_virtual_rig_options* options,
                                                   gridlight_virtual_rig** out) {
  return capi::guarded("gridlight_virtual_rig_create", [&] {
    if (out == nullptr) throw InvalidArgument("out_virtual_rig is NULL");
    *out = nullptr;
    if (rig == nullptr) throw InvalidArgument("rig is NULL");
    gridlight_virtual_rig_options o = GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT;
    if (const int32_t s = capi::read_options("gridlight_virtual_rig_create", options, sizeof(o), o)) return s;
    if (o.supersampling < 0 || o.supersampling > 8) throw InvalidArgument("options.supersampling must be 0..8");
    if (!std::isfinite(o.read_noise) || o.read_noise > 100) throw InvalidArgument("options.read_noise must be finite and <= 100");
    const std::string data = o.data_dir ? o.data_dir : GRIDLIGHT_DATA_DIR;
    const sim::LoadedScene scene = o.scene_path ? sim::load_scene(o.scene_path, data)
                                                : sim::parse_scene(sim::default_scene_text(), "embedded default scene", data);
    capi::log(GRIDLIGHT_LOG_INFO, "virtual rig scene: " + scene.description);
    sim::VirtualRigOptions vo = sim::default_virtual_rig_options();
    if (o.supersampling != 0) vo.camera.supersampling = o.supersampling;
    if (o.read_noise >= 0) vo.camera.read_noise = o.read_noise;
    if (o.seed != 0) vo.seed = o.seed;
    auto handle = std::make_unique<gridlight_virtual_rig>();
    handle->rig = std::make_unique<sim::VirtualRig>(rig->rig, scene.scene, vo);
    handle->pattern = render_pattern(make_pattern(rig->rig.projector.image_size));
    handle->white = cv::Mat(rig->rig.projector.image_size, CV_8UC3, cv::Scalar::all(255));
    *out = handle.release();
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API void gridlight_virtual_rig_destroy(gridlight_virtual_rig* virtual_rig) { delete virtual_rig; }

GRIDLIGHT_API int32_t gridlight_virtual_rig_render(gridlight_virtual_rig* vr, int32_t what, const gridlight_pose* pose,
                                                   uint64_t frame_index, uint8_t* bgr, size_t buffer_bytes,
                                                   int32_t stride_bytes) {
  return capi::guarded("gridlight_virtual_rig_render", [&] {
    if (vr == nullptr) throw InvalidArgument("virtual_rig is NULL");
    if (bgr == nullptr) throw InvalidArgument("bgr is NULL");
    cv::Mat projector;
    switch (what) {
      case GRIDLIGHT_PROJECT_NOTHING: break;
      case GRIDLIGHT_PROJECT_WHITE: projector = vr->white; break;
      case GRIDLIGHT_PROJECT_PATTERN: projector = vr->pattern; break;
      default: throw InvalidArgument("what must be a GRIDLIGHT_PROJECT_* value, got " + std::to_string(what));
    }
    const RigidTransform cam_from_world = pose ? capi::pose_from_c(pose, "cam_from_world") : RigidTransform{};
    const cv::Size size = vr->rig->rig().camera.image_size;
    if (stride_bytes < size.width * 3) throw InvalidArgument("stride_bytes is shorter than a row of BGR8 pixels");
    const uint64_t needed = static_cast<uint64_t>(stride_bytes) * (size.height - 1) + size.width * 3;
    if (buffer_bytes < needed) {
      return capi::fail(GRIDLIGHT_ERROR_BUFFER_TOO_SMALL, "gridlight_virtual_rig_render: buffer of " + std::to_string(buffer_bytes) +
                                                              " bytes, " + std::to_string(needed) + " needed");
    }
    const sim::RenderedFrame f = vr->rig->render(projector, cam_from_world, vr->rig->rig().prj_from_cam, frame_index);
    f.image.copyTo(cv::Mat(size, CV_8UC3, bgr, static_cast<size_t>(stride_bytes)));
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API int32_t gridlight_image_write(const gridlight_image_view* image, const char* path) {
  return capi::guarded("gridlight_image_write", [&] {
    if (path == nullptr) throw InvalidArgument("path is NULL");
    const cv::Mat m = image != nullptr && image->pixel_format == GRIDLIGHT_PIXEL_GRAY8 ? capi::wrap_image(image, "image")
                                                                                      : capi::to_bgr(image, "image");
    bool ok = false;
    try {
      ok = cv::imwrite(path, m);
    } catch (const cv::Exception& e) {
      throw FileError(path, "", std::string("cannot be written: ") + e.what());
    }
    if (!ok) throw FileError(path, "", "cannot be written (unknown extension or unwritable folder)");
    return GRIDLIGHT_OK;
  });
}

}  // extern "C"

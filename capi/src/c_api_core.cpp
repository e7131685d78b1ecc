// Versions, status codes, errors, logging and pose helpers of the C ABI.

#include <cmath>

#include "c_api_support.hpp"
#include "gridlight/geometry/gl_camera.hpp"

namespace gridlight::capi {
const std::string& last_error();
void set_log_callback(gridlight_log_callback callback, void* user_data, int32_t min_level);
}  // namespace gridlight::capi

using namespace gridlight;

// The frozen value types must never change layout: these pin it (x86-64 and arm64 LP64).
static_assert(sizeof(gridlight_image_view) == 32, "gridlight_image_view layout is frozen");
static_assert(offsetof(gridlight_image_view, width) == 8 && offsetof(gridlight_image_view, pixel_format) == 20 &&
                  offsetof(gridlight_image_view, timestamp) == 24,
              "gridlight_image_view layout is frozen");
static_assert(sizeof(gridlight_pose) == 96 && offsetof(gridlight_pose, translation) == 72, "gridlight_pose layout is frozen");
static_assert(sizeof(gridlight_intrinsics) == 144 && offsetof(gridlight_intrinsics, fx) == 8 &&
                  offsetof(gridlight_intrinsics, distortion_count) == 40 && offsetof(gridlight_intrinsics, distortion) == 48,
              "gridlight_intrinsics layout is frozen");
static_assert(sizeof(gridlight_pattern_options) == 16, "version 1 of gridlight_pattern_options is 16 bytes");

extern "C" {

GRIDLIGHT_API int32_t gridlight_runtime_version(void) { return GRIDLIGHT_HEADER_VERSION; }

GRIDLIGHT_API const char* gridlight_runtime_version_string(void) {
#define GRIDLIGHT_STR2(x) #x
#define GRIDLIGHT_STR(x) GRIDLIGHT_STR2(x)
  return GRIDLIGHT_STR(GRIDLIGHT_VERSION_MAJOR) "." GRIDLIGHT_STR(GRIDLIGHT_VERSION_MINOR) "." GRIDLIGHT_STR(GRIDLIGHT_VERSION_PATCH);
}

GRIDLIGHT_API const char* gridlight_status_string(int32_t status) {
  switch (status) {
    case GRIDLIGHT_OK: return "ok";
    case GRIDLIGHT_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case GRIDLIGHT_ERROR_STRUCT_SIZE: return "unsupported struct_size";
    case GRIDLIGHT_ERROR_FILE: return "file error";
    case GRIDLIGHT_ERROR_INVALID_STATE: return "invalid state";
    case GRIDLIGHT_ERROR_NOT_IMPLEMENTED: return "not implemented in this build";
    case GRIDLIGHT_ERROR_CANCELLED: return "cancelled";
    case GRIDLIGHT_ERROR_BUFFER_TOO_SMALL: return "buffer too small";
    case GRIDLIGHT_ERROR_OUT_OF_MEMORY: return "out of memory";
    case GRIDLIGHT_ERROR_INTERNAL: return "internal error";
    case GRIDLIGHT_ERROR_TIMEOUT: return "timeout";
    case GRIDLIGHT_ERROR_END_OF_STREAM: return "end of stream";
    case GRIDLIGHT_ERROR_DEVICE_LOST: return "device lost";
    default: return "unknown status";
  }
}

GRIDLIGHT_API const char* gridlight_last_error_message(void) { return capi::last_error().c_str(); }

GRIDLIGHT_API int32_t gridlight_set_log_callback(gridlight_log_callback callback, void* user_data, int32_t min_level) {
  return capi::guarded("gridlight_set_log_callback", [&] {
    if (min_level < GRIDLIGHT_LOG_DEBUG || min_level > GRIDLIGHT_LOG_ERROR) {
      return capi::fail(GRIDLIGHT_ERROR_INVALID_ARGUMENT,
                        "gridlight_set_log_callback: min_level " + std::to_string(min_level) + " is not a GRIDLIGHT_LOG_* value");
    }
    capi::set_log_callback(callback, user_data, min_level);
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API int32_t gridlight_pose_to_gl_view(const gridlight_pose* pose, float out_matrix[16]) {
  return capi::guarded("gridlight_pose_to_gl_view", [&] {
    if (out_matrix == nullptr) throw InvalidArgument("out_matrix is NULL");
    const RigidTransform T = capi::pose_from_c(pose, "cam_from_world");
    const GlMatrix m = to_gl_matrix(gl_view_matrix(T));
    for (int i = 0; i < 16; ++i) out_matrix[i] = m[i];
    return GRIDLIGHT_OK;
  });
}

}  // extern "C"

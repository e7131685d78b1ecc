#pragma once
// What every entry point of the C ABI shares: the exception firewall, the thread-local error
// message, option-struct versioning and the log sink. Private to libgridlight.

#include <opencv2/core.hpp>

#include <cstdint>
#include <cstring>
#include <string>

#include "gridlight/geometry/camera_model.hpp"
#include "gridlight/geometry/rigid_transform.hpp"
#include "gridlight/gridlight.h"

namespace gridlight::capi {

// The frozen value types to and from the SDK's, validated (InvalidArgument naming `what`).
CameraIntrinsics intrinsics_from_c(const gridlight_intrinsics* in, const char* what);
void intrinsics_to_c(const CameraIntrinsics& in, gridlight_intrinsics* out);
// `require_rotation`: the rotation must be orthonormal (poses); finite values are always required.
RigidTransform pose_from_c(const gridlight_pose* pose, const char* what);
void pose_to_c(const RigidTransform& pose, gridlight_pose* out);
// A row-major 4x4 affine matrix; NULL gives the identity.
cv::Matx44d matrix_from_c(const double* m, const char* what);

// Records `message` as this thread's last error and returns `status`.
int32_t fail(int32_t status, const std::string& message);
void clear_error();

// Runs `body` (returning a status) with every exception turned into a status and a message.
template <typename Body>
int32_t guarded(const char* function, Body&& body) noexcept;

// Copies a caller's option struct over `defaults`, accepting older (smaller) structs and rejecting
// a larger struct whose unknown tail is not zero. `min_size` is the size of the first released
// version of the struct. NULL means "all defaults".
template <typename T>
int32_t read_options(const char* function, const T* in, size_t min_size, T& out) {
  if (in == nullptr) return GRIDLIGHT_OK;
  const uint32_t size = in->struct_size;
  if (size < min_size) {
    return fail(GRIDLIGHT_ERROR_STRUCT_SIZE, std::string(function) + ": struct_size " + std::to_string(size) +
                                                 " is smaller than any released version (" + std::to_string(min_size) +
                                                 "); initialise the struct with its _INIT macro");
  }
  if (size > (1u << 16)) {
    return fail(GRIDLIGHT_ERROR_STRUCT_SIZE, std::string(function) + ": struct_size " + std::to_string(size) + " is not plausible");
  }
  const unsigned char* bytes = reinterpret_cast<const unsigned char*>(in);
  for (size_t i = sizeof(T); i < size; ++i) {
    if (bytes[i] != 0) {
      return fail(GRIDLIGHT_ERROR_STRUCT_SIZE, std::string(function) + ": struct_size " + std::to_string(size) +
                                                   " is newer than this library (" + std::to_string(sizeof(T)) +
                                                   ") and sets fields it does not know");
    }
  }
  std::memcpy(&out, in, std::min<size_t>(size, sizeof(T)));
  out.struct_size = static_cast<uint32_t>(sizeof(T));
  return GRIDLIGHT_OK;
}

// Sends a message to the host's log callback, if any and if the level passes.
void log(int32_t level, const std::string& message);

// Validates an image view and wraps it (no copy) as a cv::Mat of its native layout; `what` names
// the argument in messages. Throws gridlight::InvalidArgument.
cv::Mat wrap_image(const gridlight_image_view* view, const char* what);
// The view converted to BGR8 (a copy only when the format needs converting).
cv::Mat to_bgr(const gridlight_image_view* view, const char* what);

}  // namespace gridlight::capi

#include "c_api_support_inl.hpp"

namespace gridlight::capi {

// Fills a caller's output struct from `value`, as much as the caller's struct_size holds (an app
// built against an older header gets the fields it knows). `min_size`: first released size.
template <typename T>
int32_t write_output(const char* function, T* out, size_t min_size, T value) {
  if (out == nullptr) return fail(GRIDLIGHT_ERROR_INVALID_ARGUMENT, std::string(function) + ": output struct is NULL");
  const uint32_t size = out->struct_size;
  if (size < min_size || size > (1u << 16)) {
    return fail(GRIDLIGHT_ERROR_STRUCT_SIZE, std::string(function) + ": output struct_size " + std::to_string(size) +
                                                 " is not a released size; initialise it with its _INIT macro");
  }
  value.struct_size = size < sizeof(T) ? size : static_cast<uint32_t>(sizeof(T));
  std::memcpy(out, &value, std::min<size_t>(size, sizeof(T)));
  return GRIDLIGHT_OK;
}

}  // namespace gridlight::capi

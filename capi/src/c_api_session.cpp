// Sessions (scan + track) through the C ABI.

#include <cmath>
#include <cstddef>
#include <memory>

#include "c_api_support.hpp"
#include "gridlight/core/stage_timer.hpp"
#include "gridlight/mesh/triangle_mesh.hpp"
#include "gridlight/tracking/session.hpp"
#include "handles.hpp"
#include "scan_function.hpp"

using namespace gridlight;

struct gridlight_session {
  std::unique_ptr<Session> session;
  capi::ScanFunction scan;
};


static_assert(offsetof(gridlight_session_options, smooth_pose) == 24 &&
                  offsetof(gridlight_session_options, grow_map) == 28 && sizeof(gridlight_session_options) == 32,
              "version 1 (0.1.0) of gridlight_session_options is 24 bytes; 0.2.0 added smooth_pose, 0.3.0 grow_map");
static_assert(sizeof(gridlight_scan_options) == 24, "version 1 of gridlight_scan_options is 24 bytes");
static_assert(sizeof(gridlight_scan_info) == 40, "version 1 of gridlight_scan_info is 40 bytes");
static_assert(offsetof(gridlight_frame_result, cam_from_world) == 40 && offsetof(gridlight_frame_result, pose_source) == 152 &&
                  sizeof(gridlight_frame_result) == 192,
              "version 1 (0.1.0-0.3.0) of gridlight_frame_result is 152 bytes; 0.4.0 appended pose_source .. position_sigma_percent");

namespace {

// The first released size: older callers get the fields that fit.
constexpr size_t kFrameResultV1Size = offsetof(gridlight_frame_result, pose_source);

int32_t state_code(TrackingState s) {
  switch (s) {
    case TrackingState::kInitializing: return GRIDLIGHT_TRACKING_INITIALIZING;
    case TrackingState::kTracking: return GRIDLIGHT_TRACKING_TRACKING;
    case TrackingState::kLimited: return GRIDLIGHT_TRACKING_LIMITED;
    case TrackingState::kLost: return GRIDLIGHT_TRACKING_LOST;
  }
  return GRIDLIGHT_TRACKING_LOST;
}

int32_t reason_code(TrackingReason r) {
  switch (r) {
    case TrackingReason::kNone: return GRIDLIGHT_REASON_NONE;
    case TrackingReason::kTooDark: return GRIDLIGHT_REASON_TOO_DARK;
    case TrackingReason::kTooBlurred: return GRIDLIGHT_REASON_TOO_BLURRED;
    case TrackingReason::kTooFewFeatures: return GRIDLIGHT_REASON_TOO_FEW_FEATURES;
    case TrackingReason::kTooFewMatches: return GRIDLIGHT_REASON_TOO_FEW_MATCHES;
    case TrackingReason::kTooFewInliers: return GRIDLIGHT_REASON_TOO_FEW_INLIERS;
    case TrackingReason::kLowInlierRatio: return GRIDLIGHT_REASON_LOW_INLIER_RATIO;
    case TrackingReason::kHighReprojectionError: return GRIDLIGHT_REASON_HIGH_REPROJECTION_ERROR;
    case TrackingReason::kImplausiblePose: return GRIDLIGHT_REASON_IMPLAUSIBLE_POSE;
    case TrackingReason::kFewInliers: return GRIDLIGHT_REASON_FEW_INLIERS;
    case TrackingReason::kAmbiguousPose: return GRIDLIGHT_REASON_AMBIGUOUS_POSE;
  }
  return GRIDLIGHT_REASON_NONE;
}

gridlight_session* checked(gridlight_session* s) {
  if (s == nullptr) throw InvalidArgument("session is NULL");
  return s;
}

// Calls the progress callback; true when the caller asked to stop.
bool cancelled(const gridlight_scan_options& o, float fraction, const char* stage) {
  return o.progress != nullptr && o.progress(fraction, stage, o.user_data) != 0;
}

}  // namespace

extern "C" {

GRIDLIGHT_API int32_t gridlight_session_create(const gridlight_rig* rig, const gridlight_session_options* options,
                                               gridlight_session** out_session) {
  return capi::guarded("gridlight_session_create", [&] {
    if (out_session == nullptr) throw InvalidArgument("out_session is NULL");
    *out_session = nullptr;
    if (rig == nullptr) throw InvalidArgument("rig is NULL");
    gridlight_session_options o = GRIDLIGHT_SESSION_OPTIONS_INIT;
    // 0.1.0 released the struct without smooth_pose (24 bytes, asserted above), 0.2.0 without grow_map.
    if (const int32_t s = capi::read_options("gridlight_session_create", options, 24, o)) return s;
    if (o.canvas_width < 0 || o.canvas_height < 0 || (o.canvas_width == 0) != (o.canvas_height == 0)) {
      throw InvalidArgument("options.canvas_width/height must be both 0 (dense) or both positive (cropped)");
    }
    if (o.max_keypoints < 0) throw InvalidArgument("options.max_keypoints must be >= 0");
    if (!std::isfinite(o.ratio_test) || o.ratio_test < 0 || o.ratio_test >= 1) {
      throw InvalidArgument("options.ratio_test must be in [0, 1) (0: default)");
    }
    if (o.use_klt < -1 || o.use_klt > 1) throw InvalidArgument("options.use_klt must be -1, 0 or 1");
    if (o.smooth_pose < -1 || o.smooth_pose > 1) throw InvalidArgument("options.smooth_pose must be -1, 0 or 1");
    if (o.grow_map < -1 || o.grow_map > 1) throw InvalidArgument("options.grow_map must be -1, 0 or 1");
    SessionOptions so;
    if (o.max_keypoints > 0) so.frame_features.max_keypoints = o.max_keypoints;
    if (o.ratio_test > 0) so.tracker.pose.ratio = o.ratio_test;
    if (o.use_klt >= 0) so.tracker.klt.enabled = o.use_klt == 1;
    if (o.smooth_pose >= 0) so.smoothing.enabled = o.smooth_pose == 1;
    if (o.grow_map >= 0) so.tracker.growth.enabled = o.grow_map == 1;
    auto handle = std::make_unique<gridlight_session>();
    handle->scan = capi::make_scan_function(rig->rig, {o.canvas_width, o.canvas_height});
    handle->session = std::make_unique<Session>(rig->rig, so, handle->scan);
    *out_session = handle.release();
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API void gridlight_session_destroy(gridlight_session* session) { delete session; }

GRIDLIGHT_API int32_t gridlight_session_scan(gridlight_session* session, const gridlight_image_view* pattern_frame,
                                             const gridlight_image_view* reference_frame,
                                             const gridlight_scan_options* options, gridlight_scan** out_scan) {
  return capi::guarded("gridlight_session_scan", [&] {
    if (out_scan) *out_scan = nullptr;
    checked(session);
    gridlight_scan_options o = GRIDLIGHT_SCAN_OPTIONS_INIT;
    if (const int32_t s = capi::read_options("gridlight_session_scan", options, sizeof(gridlight_scan_options), o)) return s;
    const cv::Mat pattern = capi::to_bgr(pattern_frame, "pattern_frame");
    const cv::Mat reference = capi::to_bgr(reference_frame, "reference_frame");
    StageTimer timer;
    if (cancelled(o, 0.0f, "decode")) return capi::fail(GRIDLIGHT_ERROR_CANCELLED, "gridlight_session_scan: cancelled before decoding");
    auto scan = std::make_unique<gridlight_scan>();
    scan->result = session->scan(pattern);
    if (cancelled(o, 0.6f, "map")) return capi::fail(GRIDLIGHT_ERROR_CANCELLED, "gridlight_session_scan: cancelled before building the map");
    // build_map leaves the previous map in place when it throws: nothing is half-done.
    session->session->build_map(scan->result, reference);
    scan->map_points = session->session->map_stats().kept;
    scan->milliseconds = timer.lap();
    cancelled(o, 1.0f, "done");
    capi::log(GRIDLIGHT_LOG_INFO, "scan: " + scan->result.summary());
    if (out_scan) *out_scan = scan.release();
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API int32_t gridlight_scan_get_info(const gridlight_scan* scan, gridlight_scan_info* out_info) {
  return capi::guarded("gridlight_scan_get_info", [&] {
    if (scan == nullptr) throw InvalidArgument("scan is NULL");
    gridlight_scan_info info = GRIDLIGHT_SCAN_INFO_INIT;
    const ScanCounts& c = scan->result.counts;
    info.candidates = c.candidates;
    info.decoded = c.decoded;
    info.amended = c.amended;
    info.rejected = c.rejected;
    info.triangulated = c.triangulated;
    info.triangles = c.triangles;
    info.map_points = scan->map_points;
    info.milliseconds = scan->milliseconds;
    return capi::write_output("gridlight_scan_get_info", out_info, sizeof(gridlight_scan_info), info);
  });
}

GRIDLIGHT_API int32_t gridlight_scan_export_ply(const gridlight_scan* scan, const char* path, int32_t what) {
  return capi::guarded("gridlight_scan_export_ply", [&] {
    if (scan == nullptr) throw InvalidArgument("scan is NULL");
    if (path == nullptr) throw InvalidArgument("path is NULL");
    if (what != GRIDLIGHT_PLY_POINTS && what != GRIDLIGHT_PLY_MESH) {
      throw InvalidArgument("what must be GRIDLIGHT_PLY_POINTS or GRIDLIGHT_PLY_MESH");
    }
    TriangleMesh mesh = scan->result.mesh;
    if (mesh.vertices.empty()) throw InvalidState("the scan has no 3D points to export (" + scan->result.reason + ")");
    if (what == GRIDLIGHT_PLY_POINTS) mesh.triangles.clear();
    save_ply(path, mesh);
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API void gridlight_scan_destroy(gridlight_scan* scan) { delete scan; }

namespace {

// Writes the session's scan map, or the working map (with the grown points), in the map format.
int32_t save_map_of(const char* function, const gridlight_session* session, const char* path, bool working) {
  return capi::guarded(function, [&] {
    if (session == nullptr) throw InvalidArgument("session is NULL");
    if (path == nullptr) throw InvalidArgument("path is NULL");
    save_surface_map(path, working ? session->session->working_map() : session->session->map());
    return GRIDLIGHT_OK;
  });
}

}  // namespace

GRIDLIGHT_API int32_t gridlight_session_save_map(const gridlight_session* session, const char* path) {
  return save_map_of("gridlight_session_save_map", session, path, false);
}

GRIDLIGHT_API int32_t gridlight_session_save_working_map(const gridlight_session* session, const char* path) {
  return save_map_of("gridlight_session_save_working_map", session, path, true);
}

GRIDLIGHT_API int32_t gridlight_session_load_map(gridlight_session* session, const char* path) {
  return capi::guarded("gridlight_session_load_map", [&] {
    checked(session);
    if (path == nullptr) throw InvalidArgument("path is NULL");
    session->session->set_map(load_surface_map(path));
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API int32_t gridlight_session_track(gridlight_session* session, const gridlight_image_view* frame,
                                              gridlight_frame_result* out_result) {
  return capi::guarded("gridlight_session_track", [&] {
    checked(session);
    if (out_result == nullptr) throw InvalidArgument("out_result is NULL");
    if (out_result->struct_size < kFrameResultV1Size) {
      return capi::write_output("gridlight_session_track", out_result, kFrameResultV1Size, gridlight_frame_result{});
    }
    const cv::Mat image = frame != nullptr && frame->pixel_format == GRIDLIGHT_PIXEL_GRAY8 ? capi::wrap_image(frame, "frame")
                                                                                          : capi::to_bgr(frame, "frame");
    const FrameResult r = session->session->track(image);
    gridlight_frame_result out = GRIDLIGHT_FRAME_RESULT_INIT;
    out.state = state_code(r.state);
    out.reason = reason_code(r.reason);
    out.has_pose = r.has_pose() ? 1 : 0;
    out.keypoints = r.keypoints;
    out.matches = r.matches;
    out.inliers = r.inliers;
    out.rms_px = r.rms_px;
    if (r.cam_from_world) capi::pose_to_c(*r.cam_from_world, &out.cam_from_world);
    out.timestamp = frame->timestamp;
    out.milliseconds = r.timings.get("total");
    out.pose_source = r.source == PoseSource::kDetection ? GRIDLIGHT_POSE_SOURCE_DETECTION
                      : r.source == PoseSource::kKlt     ? GRIDLIGHT_POSE_SOURCE_KLT
                                                         : GRIDLIGHT_POSE_SOURCE_NONE;
    out.seed = !r.has_pose() ? GRIDLIGHT_SEED_RATIO_TEST
               : r.cluster_seed_kept ? GRIDLIGHT_SEED_CLUSTER
               : r.weak_seed_kept    ? GRIDLIGHT_SEED_WEAK
                                     : GRIDLIGHT_SEED_RATIO_TEST;
    out.guided_matches = r.guided_matches;
    out.clusters_tried = r.clusters_tried;
    out.grown_points = r.grown_points;
    out.map_points = session->session->working_map_points();
    if (r.has_pose()) {
      out.rotation_sigma_deg = r.sigma.rotation_deg;
      out.position_sigma_percent = r.sigma.position_percent;
    }
    return capi::write_output("gridlight_session_track", out_result, kFrameResultV1Size, out);
  });
}

GRIDLIGHT_API int32_t gridlight_session_reset(gridlight_session* session) {
  return capi::guarded("gridlight_session_reset", [&] {
    checked(session)->session->reset();
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API const char* gridlight_tracking_state_string(int32_t state) {
  switch (state) {
    case GRIDLIGHT_TRACKING_INITIALIZING: return "initializing";
    case GRIDLIGHT_TRACKING_TRACKING: return "tracking";
    case GRIDLIGHT_TRACKING_LIMITED: return "limited";
    case GRIDLIGHT_TRACKING_LOST: return "lost";
    default: return "unknown state";
  }
}

GRIDLIGHT_API const char* gridlight_tracking_reason_string(int32_t reason) {
  switch (reason) {
    case GRIDLIGHT_REASON_NONE: return "none";
    case GRIDLIGHT_REASON_TOO_DARK: return "image too dark";
    case GRIDLIGHT_REASON_TOO_BLURRED: return "image too blurred";
    case GRIDLIGHT_REASON_TOO_FEW_FEATURES: return "too few features";
    case GRIDLIGHT_REASON_TOO_FEW_MATCHES: return "too few matches";
    case GRIDLIGHT_REASON_TOO_FEW_INLIERS: return "too few inliers";
    case GRIDLIGHT_REASON_LOW_INLIER_RATIO: return "low inlier ratio";
    case GRIDLIGHT_REASON_HIGH_REPROJECTION_ERROR: return "high reprojection error";
    case GRIDLIGHT_REASON_IMPLAUSIBLE_POSE: return "implausible pose";
    case GRIDLIGHT_REASON_FEW_INLIERS: return "few inliers";
    case GRIDLIGHT_REASON_AMBIGUOUS_POSE: return "ambiguous pose";
    default: return "unknown reason";
  }
}

}  // extern "C"

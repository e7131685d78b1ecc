// Frame sources (cameras, image folders, videos, the virtual rig, recordings) and the session
// recorder through the C ABI: thin wrappers over gridlight_platform.

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <memory>
#include <sstream>

#include "c_api_platform.hpp"
#include "c_api_support.hpp"
#include "gridlight/platform/image_folder_source.hpp"
#include "gridlight/platform/recording.hpp"
#include "gridlight/platform/replay_source.hpp"
#include "gridlight/platform/source_factory.hpp"
#include "gridlight/platform/v4l2_camera.hpp"
#include "gridlight/platform/video_file_source.hpp"
#include "gridlight/platform/virtual_rig_source.hpp"
#include "gridlight/sim/scene_file.hpp"
#include "gridlight/sim/trajectory.hpp"
#include "gridlight/structured_light/pattern.hpp"
#include "handles.hpp"

using namespace gridlight;

struct gridlight_source {
  int32_t kind = 0;
  std::unique_ptr<FrameSource> source;
  // Typed views of `source` for the calls only one kind has (not owning).
  VirtualRigSource* virtual_rig = nullptr;
  ReplaySource* replay = nullptr;
  V4l2Camera* camera = nullptr;
  cv::Mat pattern, white;  // what a virtual rig's projector can show
  Frame frame;             // the last frame read: out_frame points into it
  std::string description;
};

struct gridlight_recorder {
  std::unique_ptr<SessionRecorder> recorder;
  std::ofstream tracking;  // tracking.csv, beside the platform's files
};

static_assert(sizeof(gridlight_camera_options) == 56, "version 1 of gridlight_camera_options is 56 bytes");
static_assert(sizeof(gridlight_file_source_options) == 24, "version 1 of gridlight_file_source_options is 24 bytes");
static_assert(sizeof(gridlight_virtual_rig_source_options) == 88,
              "version 1 of gridlight_virtual_rig_source_options is 88 bytes");
static_assert(sizeof(gridlight_frame_info) == 120 && offsetof(gridlight_frame_info, cam_from_world) == 24,
              "version 1 of gridlight_frame_info is 120 bytes");
static_assert(sizeof(gridlight_source_info) == 48, "version 1 of gridlight_source_info is 48 bytes");
static_assert(sizeof(gridlight_recorder_options) == 48, "version 1 of gridlight_recorder_options is 48 bytes");

namespace {

gridlight_source* checked(gridlight_source* s) {
  if (s == nullptr) throw InvalidArgument("source is NULL");
  return s;
}

Pacing pacing_from_c(int32_t pacing) {
  switch (pacing) {
    case GRIDLIGHT_PACING_AS_FAST_AS_POSSIBLE: return Pacing::kAsFastAsPossible;
    case GRIDLIGHT_PACING_RECORDED: return Pacing::kRecorded;
    default: throw InvalidArgument("options.pacing must be a GRIDLIGHT_PACING_* value, got " + std::to_string(pacing));
  }
}

// open() + start(), closing again when start() fails so that the handle is never half-open.
void open_and_start(FrameSource& source) {
  source.open();
  try {
    source.start();
  } catch (...) {
    source.close();
    throw;
  }
}

int32_t finish_open(std::unique_ptr<gridlight_source> handle, gridlight_source** out) {
  open_and_start(*handle->source);
  if (handle->camera != nullptr) {
    for (const std::string& note : handle->camera->negotiation().notes) capi::log(GRIDLIGHT_LOG_WARNING, "camera: " + note);
  }
  capi::log(GRIDLIGHT_LOG_INFO, "source: " + handle->source->info().description);
  *out = handle.release();
  return GRIDLIGHT_OK;
}

// The centre of what the camera sees from the scan-time pose: the orbit turns about it.
cv::Vec3d scene_centre(const sim::VirtualRig& rig) {
  const sim::RenderedFrame f = rig.render(cv::Mat(), {}, 0);
  cv::Vec3d sum(0, 0, 0);
  long long n = 0;
  for (auto it = f.truth.point_in_cam.begin<cv::Vec3f>(); it != f.truth.point_in_cam.end<cv::Vec3f>(); ++it) {
    if (std::isfinite((*it)[2])) {
      sum += cv::Vec3d(*it);
      ++n;
    }
  }
  if (n == 0) throw InvalidArgument("the virtual rig's camera sees no surface at the scan-time pose");
  return sum / static_cast<double>(n);
}

std::string csv_number(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

}  // namespace

namespace gridlight::capi {

int32_t open_camera_source(const gridlight_camera_options* options, std::shared_ptr<V4l2System> system,
                           gridlight_source** out) {
  if (out == nullptr) throw InvalidArgument("out_source is NULL");
  *out = nullptr;
  gridlight_camera_options o = GRIDLIGHT_CAMERA_OPTIONS_INIT;
  if (const int32_t s = read_options("gridlight_source_open_camera", options, sizeof(o), o)) return s;
  V4l2CameraOptions co;
  if (o.device != nullptr) co.device = o.device;
  if ((o.width == 0) != (o.height == 0)) throw InvalidArgument("options.width and height must be both 0 or both set");
  if (o.width != 0) co.size = {o.width, o.height};
  if (!std::isfinite(o.fps) || o.fps < 0) throw InvalidArgument("options.fps must be finite and >= 0 (0: 30)");
  if (o.fps > 0) co.fps = o.fps;
  switch (o.pixel_format) {
    case GRIDLIGHT_V4L2_FORMAT_ANY: co.format = V4l2PixelFormat::kAny; break;
    case GRIDLIGHT_V4L2_FORMAT_YUYV: co.format = V4l2PixelFormat::kYuyv; break;
    case GRIDLIGHT_V4L2_FORMAT_MJPEG: co.format = V4l2PixelFormat::kMjpeg; break;
    default: throw InvalidArgument("options.pixel_format must be a GRIDLIGHT_V4L2_FORMAT_* value");
  }
  if (o.buffer_count != 0) co.buffer_count = o.buffer_count;
  if (!std::isfinite(o.exposure_ms) || o.exposure_ms < 0) throw InvalidArgument("options.exposure_ms must be finite and >= 0");
  if (o.exposure_ms > 0) co.exposure_ms = o.exposure_ms;
  if (o.gain < -1) throw InvalidArgument("options.gain must be >= 0, or -1 to leave it");
  if (o.gain >= 0) co.gain = o.gain;
  if (o.require_controls != 0 && o.require_controls != 1) throw InvalidArgument("options.require_controls must be 0 or 1");
  co.require_controls = o.require_controls == 1;
  co.check();
  auto handle = std::make_unique<gridlight_source>();
  handle->kind = GRIDLIGHT_SOURCE_V4L2;
  auto camera = std::make_unique<V4l2Camera>(co, std::move(system));
  handle->camera = camera.get();
  handle->source = std::move(camera);
  return finish_open(std::move(handle), out);
}

}  // namespace gridlight::capi

extern "C" {

GRIDLIGHT_API int32_t gridlight_source_open_camera(const gridlight_camera_options* options, gridlight_source** out_source) {
  return capi::guarded("gridlight_source_open_camera",
                       [&] { return capi::open_camera_source(options, kernel_v4l2_system(), out_source); });
}

GRIDLIGHT_API int32_t gridlight_source_open_file(const char* path, const gridlight_file_source_options* options,
                                                 gridlight_source** out) {
  return capi::guarded("gridlight_source_open_file", [&] {
    if (out == nullptr) throw InvalidArgument("out_source is NULL");
    *out = nullptr;
    if (path == nullptr || *path == '\0') throw InvalidArgument("path is NULL or empty");
    gridlight_file_source_options o = GRIDLIGHT_FILE_SOURCE_OPTIONS_INIT;
    if (const int32_t s = capi::read_options("gridlight_source_open_file", options, sizeof(o), o)) return s;
    const Pacing pacing = pacing_from_c(o.pacing);
    if (!std::isfinite(o.fps) || o.fps < 0) throw InvalidArgument("options.fps must be finite and >= 0 (0: the default)");
    int32_t kind = o.kind;
    if (kind == 0) {
      switch (classify_source(path)) {
        case SourceKind::kReplay: kind = GRIDLIGHT_SOURCE_REPLAY; break;
        case SourceKind::kImageFolder: kind = GRIDLIGHT_SOURCE_IMAGE_FOLDER; break;
        case SourceKind::kVideoFile: kind = GRIDLIGHT_SOURCE_VIDEO_FILE; break;
        case SourceKind::kV4l2Camera:
          throw InvalidArgument(std::string(path) + " is a camera: open it with gridlight_source_open_camera");
      }
    }
    auto handle = std::make_unique<gridlight_source>();
    handle->kind = kind;
    switch (kind) {
      case GRIDLIGHT_SOURCE_IMAGE_FOLDER: {
        ImageFolderOptions fo;
        fo.folder = path;
        if (o.fps > 0) fo.fps = o.fps;
        fo.pacing = pacing;
        fo.check();
        handle->source = std::make_unique<ImageFolderSource>(fo);
        break;
      }
      case GRIDLIGHT_SOURCE_VIDEO_FILE: {
        VideoFileOptions vo;
        vo.path = path;
        vo.fps = o.fps;
        vo.pacing = pacing;
        vo.check();
        handle->source = std::make_unique<VideoFileSource>(vo);
        break;
      }
      case GRIDLIGHT_SOURCE_REPLAY: {
        ReplayOptions ro;
        ro.folder = path;
        ro.pacing = pacing;
        ro.check();
        auto replay = std::make_unique<ReplaySource>(ro);
        handle->replay = replay.get();
        handle->source = std::move(replay);
        break;
      }
      default:
        throw InvalidArgument("options.kind must be 0, GRIDLIGHT_SOURCE_IMAGE_FOLDER, _VIDEO_FILE or _REPLAY, got " +
                              std::to_string(kind));
    }
    return finish_open(std::move(handle), out);
  });
}

GRIDLIGHT_API int32_t gridlight_source_open_virtual_rig(const gridlight_rig* rig,
                                                        const gridlight_virtual_rig_source_options* options,
                                                        gridlight_source** out) {
  return capi::guarded("gridlight_source_open_virtual_rig", [&] {
    if (out == nullptr) throw InvalidArgument("out_source is NULL");
    *out = nullptr;
    if (rig == nullptr) throw InvalidArgument("rig is NULL");
    gridlight_virtual_rig_source_options o = GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT;
    if (const int32_t s = capi::read_options("gridlight_source_open_virtual_rig", options, sizeof(o), o)) return s;
    gridlight_virtual_rig_options vro = GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT;
    if (const int32_t s = capi::read_options("gridlight_source_open_virtual_rig", o.virtual_rig, sizeof(vro), vro)) return s;
    const Pacing pacing = pacing_from_c(o.pacing);
    if (o.scan_frames < -1 || o.scan_frames > 1000) throw InvalidArgument("options.scan_frames must be -1 (2) or 0..1000");
    const int scan_frames = o.scan_frames < 0 ? 2 : o.scan_frames;
    if (!std::isfinite(o.fps) || o.fps < 0) throw InvalidArgument("options.fps must be finite and >= 0 (0: 30)");
    const double fps = o.fps > 0 ? o.fps : 30.0;
    if (o.projector != GRIDLIGHT_PROJECT_NOTHING && o.projector != GRIDLIGHT_PROJECT_WHITE &&
        o.projector != GRIDLIGHT_PROJECT_PATTERN) {
      throw InvalidArgument("options.projector must be a GRIDLIGHT_PROJECT_* value");
    }
    if (vro.supersampling < 0 || vro.supersampling > 8) throw InvalidArgument("options.virtual_rig->supersampling must be 0..8");
    if (!std::isfinite(vro.read_noise) || vro.read_noise > 100) {
      throw InvalidArgument("options.virtual_rig->read_noise must be finite and <= 100");
    }

    const std::string data = vro.data_dir ? vro.data_dir : GRIDLIGHT_DATA_DIR;
    const sim::LoadedScene scene = vro.scene_path ? sim::load_scene(vro.scene_path, data)
                                                  : sim::parse_scene(sim::default_scene_text(), "embedded default scene", data);
    sim::VirtualRigOptions vo = sim::default_virtual_rig_options();
    if (vro.supersampling != 0) vo.camera.supersampling = vro.supersampling;
    if (vro.read_noise >= 0) vo.camera.read_noise = vro.read_noise;
    if (vro.seed != 0) vo.seed = vro.seed;
    auto virtual_rig = std::make_shared<sim::VirtualRig>(rig->rig, scene.scene, vo);

    std::vector<sim::TimedPose> trajectory;
    for (int i = 0; i < scan_frames; ++i) trajectory.push_back({i / fps, RigidTransform{}});
    if (o.poses != nullptr) {
      if (o.pose_count < 1 || o.pose_count > 1000000) throw InvalidArgument("options.pose_count must be 1..1000000 with poses");
      for (int32_t i = 0; i < o.pose_count; ++i) {
        const std::string what = "options.poses[" + std::to_string(i) + "]";
        trajectory.push_back({(scan_frames + i) / fps, capi::pose_from_c(&o.poses[i], what.c_str())});
      }
    } else {
      if (o.pose_count != 0) throw InvalidArgument("options.pose_count is set but options.poses is NULL");
      sim::OrbitOptions orbit;
      if (o.frames < 0 || o.frames > 1000000) throw InvalidArgument("options.frames must be 0 (30) or up to 1000000");
      if (o.frames > 0) orbit.frames = o.frames;
      orbit.fps = fps;
      const double to_rad = CV_PI / 180.0;
      if (!std::isfinite(o.yaw_amplitude_deg) || !std::isfinite(o.pitch_amplitude_deg)) {
        throw InvalidArgument("options.yaw/pitch_amplitude_deg must be finite (negative: the default)");
      }
      if (o.yaw_amplitude_deg >= 0) orbit.yaw_amplitude_rad = o.yaw_amplitude_deg * to_rad;
      if (o.pitch_amplitude_deg >= 0) orbit.pitch_amplitude_rad = o.pitch_amplitude_deg * to_rad;
      if (!std::isfinite(o.distance_min) || !std::isfinite(o.distance_max) || o.distance_min < 0 || o.distance_max < 0) {
        throw InvalidArgument("options.distance_min/max must be finite and >= 0 (0: 1)");
      }
      if (o.distance_min > 0) orbit.distance_min = o.distance_min;
      if (o.distance_max > 0) orbit.distance_max = o.distance_max;
      orbit.check();
      for (sim::TimedPose p : sim::orbit_trajectory(scene_centre(*virtual_rig), orbit)) {
        p.timestamp += scan_frames / fps;
        trajectory.push_back(p);
      }
    }
    if (trajectory.empty()) throw InvalidArgument("the trajectory is empty (scan_frames 0 and no orbit or poses)");

    auto handle = std::make_unique<gridlight_source>();
    handle->kind = GRIDLIGHT_SOURCE_VIRTUAL_RIG;
    handle->pattern = render_pattern(make_pattern(rig->rig.projector.image_size));
    handle->white = cv::Mat(rig->rig.projector.image_size, CV_8UC3, cv::Scalar::all(255));
    auto source = std::make_unique<VirtualRigSource>(virtual_rig, std::move(trajectory), pacing);
    handle->virtual_rig = source.get();
    handle->source = std::move(source);
    handle->virtual_rig->set_projector_image(o.projector == GRIDLIGHT_PROJECT_PATTERN ? handle->pattern
                                             : o.projector == GRIDLIGHT_PROJECT_WHITE ? handle->white
                                                                                      : cv::Mat());
    return finish_open(std::move(handle), out);
  });
}

GRIDLIGHT_API int32_t gridlight_source_set_projector(gridlight_source* source, int32_t what) {
  return capi::guarded("gridlight_source_set_projector", [&] {
    checked(source);
    if (source->virtual_rig == nullptr) {
      throw InvalidState("only a virtual rig source has a projector to set; show the pattern on the real projector");
    }
    switch (what) {
      case GRIDLIGHT_PROJECT_NOTHING: source->virtual_rig->set_projector_image(cv::Mat()); break;
      case GRIDLIGHT_PROJECT_WHITE: source->virtual_rig->set_projector_image(source->white); break;
      case GRIDLIGHT_PROJECT_PATTERN: source->virtual_rig->set_projector_image(source->pattern); break;
      default: throw InvalidArgument("what must be a GRIDLIGHT_PROJECT_* value, got " + std::to_string(what));
    }
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API void gridlight_source_destroy(gridlight_source* source) { delete source; }

GRIDLIGHT_API int32_t gridlight_source_read(gridlight_source* source, int32_t timeout_ms, gridlight_image_view* out_frame,
                                            gridlight_frame_info* out_info) {
  return capi::guarded("gridlight_source_read", [&] {
    checked(source);
    if (out_frame == nullptr) throw InvalidArgument("out_frame is NULL");
    *out_frame = gridlight_image_view{nullptr, 0, 0, 0, 0, 0.0};
    gridlight_frame_info info = GRIDLIGHT_FRAME_INFO_INIT;
    if (out_info != nullptr) {
      // Checked before reading, so that a bad struct never costs a frame.
      if (const int32_t s = capi::write_output("gridlight_source_read", out_info, sizeof(info), info)) return s;
    }
    const std::chrono::milliseconds timeout(timeout_ms < 0 ? -1 : timeout_ms);
    switch (source->source->next(source->frame, timeout)) {
      case FrameStatus::kFrame: break;
      case FrameStatus::kTimeout:
        return capi::fail(GRIDLIGHT_ERROR_TIMEOUT, "gridlight_source_read: no frame within " + std::to_string(timeout_ms) + " ms");
      case FrameStatus::kEndOfStream:
        return capi::fail(GRIDLIGHT_ERROR_END_OF_STREAM, "gridlight_source_read: end of stream (every frame was read)");
      case FrameStatus::kDeviceLost:
        return capi::fail(GRIDLIGHT_ERROR_DEVICE_LOST,
                          "gridlight_source_read: the device was lost (" +
                              (source->camera ? source->camera->last_error() : std::string("no detail")) +
                              "); call gridlight_source_reopen once it is back");
    }
    const Frame& f = source->frame;
    if (f.image.type() != CV_8UC3 || f.image.empty()) throw Error("the source delivered a frame that is not BGR8");
    out_frame->data = f.image.data;
    out_frame->width = f.image.cols;
    out_frame->height = f.image.rows;
    out_frame->stride_bytes = static_cast<int32_t>(f.image.step[0]);
    out_frame->pixel_format = GRIDLIGHT_PIXEL_BGR8;
    out_frame->timestamp = f.timestamp;
    if (out_info != nullptr) {
      info.sequence = f.sequence;
      info.timestamp = f.timestamp;
      if (f.cam_from_world) {
        info.has_pose = 1;
        capi::pose_to_c(*f.cam_from_world, &info.cam_from_world);
      }
      return capi::write_output("gridlight_source_read", out_info, sizeof(info), info);
    }
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API int32_t gridlight_source_reopen(gridlight_source* source) {
  return capi::guarded("gridlight_source_reopen", [&] {
    checked(source);
    source->source->close();
    source->frame = Frame{};
    open_and_start(*source->source);
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API int32_t gridlight_source_get_info(gridlight_source* source, gridlight_source_info* out_info) {
  return capi::guarded("gridlight_source_get_info", [&] {
    checked(source);
    if (!source->source->is_open()) {
      throw InvalidState("the source is closed (the device was lost); call gridlight_source_reopen");
    }
    const SourceInfo si = source->source->info();
    source->description = si.description;
    gridlight_source_info info = GRIDLIGHT_SOURCE_INFO_INIT;
    info.kind = source->kind;
    info.width = si.image_size.width;
    info.height = si.image_size.height;
    info.pixel_format = GRIDLIGHT_PIXEL_BGR8;
    info.fps = si.fps;
    info.frame_count = si.frame_count;
    info.description = source->description.c_str();
    return capi::write_output("gridlight_source_get_info", out_info, sizeof(info), info);
  });
}

GRIDLIGHT_API int32_t gridlight_source_get_rig(const gridlight_source* source, gridlight_rig** out_rig) {
  return capi::guarded("gridlight_source_get_rig", [&] {
    if (out_rig == nullptr) throw InvalidArgument("out_rig is NULL");
    *out_rig = nullptr;
    if (source == nullptr) throw InvalidArgument("source is NULL");
    if (source->replay == nullptr) throw InvalidState("only a recording has a rig; this source is not one");
    if (!source->replay->is_open()) throw InvalidState("the recording is not open");
    if (!source->replay->rig()) throw InvalidState("the recording has no rig.yml");
    *out_rig = new gridlight_rig{*source->replay->rig()};
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API int32_t gridlight_recorder_create(const gridlight_recorder_options* options, gridlight_recorder** out) {
  return capi::guarded("gridlight_recorder_create", [&] {
    if (out == nullptr) throw InvalidArgument("out_recorder is NULL");
    *out = nullptr;
    if (options == nullptr) throw InvalidArgument("options is NULL (the folder is required)");
    gridlight_recorder_options o = GRIDLIGHT_RECORDER_OPTIONS_INIT;
    if (const int32_t s = capi::read_options("gridlight_recorder_create", options, sizeof(o), o)) return s;
    if (o.folder == nullptr || *o.folder == '\0') throw InvalidArgument("options.folder is NULL or empty");
    if (o.overwrite != 0 && o.overwrite != 1) throw InvalidArgument("options.overwrite must be 0 or 1");
    if (o.png_compression < -1 || o.png_compression > 9) throw InvalidArgument("options.png_compression must be -1 or 0..9");
    RecordingOptions ro;
    ro.folder = o.folder;
    if (o.source_description != nullptr) ro.source_description = o.source_description;
    ro.overwrite = o.overwrite == 1;
    if (o.png_compression >= 0) ro.png_compression = o.png_compression;
    ro.check();
    auto handle = std::make_unique<gridlight_recorder>();
    handle->recorder = std::make_unique<SessionRecorder>(ro);
    if (o.rig != nullptr) handle->recorder->save_rig(o.rig->rig);
    if (o.pattern_descriptor != nullptr) handle->recorder->copy_pattern_descriptor(o.pattern_descriptor);
    const std::string tracking = ro.folder + "/tracking.csv";
    handle->tracking.open(tracking, std::ios::trunc);
    if (!handle->tracking) throw FileError(tracking, "", "cannot be written");
    handle->tracking << "index,timestamp,state,reason,has_pose,keypoints,matches,inliers,rms_px,"
                        "r00,r01,r02,r10,r11,r12,r20,r21,r22,tx,ty,tz\n";
    handle->tracking.flush();
    *out = handle.release();
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API int32_t gridlight_recorder_write(gridlight_recorder* recorder, const gridlight_image_view* frame,
                                               const gridlight_frame_info* info, const gridlight_frame_result* result) {
  return capi::guarded("gridlight_recorder_write", [&] {
    if (recorder == nullptr) throw InvalidArgument("recorder is NULL");
    gridlight_frame_info fi = GRIDLIGHT_FRAME_INFO_INIT;
    if (const int32_t s = capi::read_options("gridlight_recorder_write", info, sizeof(fi), fi)) return s;
    gridlight_frame_result fr = GRIDLIGHT_FRAME_RESULT_INIT;
    if (const int32_t s = capi::read_options("gridlight_recorder_write", result, sizeof(fr), fr)) return s;
    if (fi.has_pose != 0 && fi.has_pose != 1) throw InvalidArgument("info.has_pose must be 0 or 1");
    if (fr.has_pose != 0 && fr.has_pose != 1) throw InvalidArgument("result.has_pose must be 0 or 1");
    const long long index = recorder->recorder->frame_count();
    Frame f;
    f.image = capi::to_bgr(frame, "frame");
    if (info != nullptr) {
      if (!std::isfinite(fi.timestamp)) throw InvalidArgument("info.timestamp is not finite");
      f.timestamp = fi.timestamp;
      f.sequence = fi.sequence;
      if (fi.has_pose) f.cam_from_world = capi::pose_from_c(&fi.cam_from_world, "info.cam_from_world");
    } else {
      if (!std::isfinite(frame->timestamp)) throw InvalidArgument("frame.timestamp is not finite");
      f.timestamp = frame->timestamp;
      f.sequence = static_cast<std::uint64_t>(index);
    }
    std::string row;
    if (result != nullptr) {
      std::ostringstream s;
      s << index << ',' << csv_number(f.timestamp) << ',' << fr.state << ',' << fr.reason << ',' << fr.has_pose << ','
        << fr.keypoints << ',' << fr.matches << ',' << fr.inliers << ',' << csv_number(fr.rms_px);
      for (double r : fr.cam_from_world.rotation) s << ',' << csv_number(r);
      for (double t : fr.cam_from_world.translation) s << ',' << csv_number(t);
      row = s.str();
    }
    // The frame first: a tracking row never names a frame that is not there.
    recorder->recorder->write(f);
    if (!row.empty()) {
      recorder->tracking << row << '\n';
      recorder->tracking.flush();
      if (!recorder->tracking) throw FileError(recorder->recorder->folder() + "/tracking.csv", "", "write failed");
    }
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API int32_t gridlight_recorder_finish(gridlight_recorder* recorder) {
  return capi::guarded("gridlight_recorder_finish", [&] {
    if (recorder == nullptr) throw InvalidArgument("recorder is NULL");
    recorder->recorder->finish();
    recorder->tracking.close();
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API void gridlight_recorder_destroy(gridlight_recorder* recorder) { delete recorder; }

}  // extern "C"

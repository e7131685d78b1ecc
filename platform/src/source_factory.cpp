#include "gridlight/platform/source_factory.hpp"

#include <filesystem>

#include "gridlight/core/error.hpp"
#include "gridlight/platform/image_folder_source.hpp"
#include "gridlight/platform/replay_source.hpp"
#include "gridlight/platform/v4l2_camera.hpp"
#include "gridlight/platform/video_file_source.hpp"

namespace gridlight {
namespace fs = std::filesystem;

const char* to_string(SourceKind kind) {
  switch (kind) {
    case SourceKind::kV4l2Camera: return "V4L2 camera";
    case SourceKind::kReplay: return "recording";
    case SourceKind::kImageFolder: return "image folder";
    case SourceKind::kVideoFile: return "video file";
  }
  return "unknown";
}

SourceKind classify_source(const std::string& spec) {
  if (spec.empty()) throw InvalidArgument("frame source: empty name");
  std::error_code error;
  const fs::file_status status = fs::status(spec, error);
  if (spec.rfind("/dev/", 0) == 0 || fs::is_character_file(status)) return SourceKind::kV4l2Camera;
  if (fs::is_directory(status))
    return fs::is_regular_file(fs::path(spec) / "manifest.yml", error) ? SourceKind::kReplay : SourceKind::kImageFolder;
  if (fs::is_regular_file(status)) return SourceKind::kVideoFile;
  throw FileError(spec, "", "no such camera, folder or video");
}

std::unique_ptr<FrameSource> make_frame_source(const SourceRequest& request) {
  switch (classify_source(request.spec)) {
    case SourceKind::kV4l2Camera: {
      V4l2CameraOptions options;
      options.device = request.spec;
      options.size = request.camera_size;
      options.fps = request.fps;
      options.exposure_ms = request.exposure_ms;
      options.gain = request.gain;
      return std::make_unique<V4l2Camera>(options);
    }
    case SourceKind::kReplay: {
      ReplayOptions options;
      options.folder = request.spec;
      options.pacing = request.pacing;
      return std::make_unique<ReplaySource>(options);
    }
    case SourceKind::kImageFolder: {
      ImageFolderOptions options;
      options.folder = request.spec;
      options.fps = request.fps;
      options.pacing = request.pacing;
      return std::make_unique<ImageFolderSource>(options);
    }
    case SourceKind::kVideoFile: {
      VideoFileOptions options;
      options.path = request.spec;
      options.pacing = request.pacing;
      return std::make_unique<VideoFileSource>(options);
    }
  }
  throw InvalidArgument("frame source: unknown kind");
}

}  // namespace gridlight

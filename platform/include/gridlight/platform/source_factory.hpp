#pragma once
// One string names a frame source, as a command line gives it: a V4L2 node, a recording, a
// folder of images or a video file. The virtual rig is not named by a path: build a
// VirtualRigSource for it.

#include <memory>
#include <optional>
#include <string>

#include "gridlight/platform/frame_source.hpp"

namespace gridlight {

enum class SourceKind {
  kV4l2Camera,   // a character device, or a path under /dev/
  kReplay,       // a folder with a manifest.yml
  kImageFolder,  // any other folder
  kVideoFile,    // a regular file
};

const char* to_string(SourceKind kind);

// Throws FileError when `spec` names nothing that exists (a /dev/ path need not exist yet: the
// camera's open() reports it).
SourceKind classify_source(const std::string& spec);

struct SourceRequest {
  std::string spec;
  // Cameras: the mode and controls (see V4l2CameraOptions). Image folders: fps is their rate.
  cv::Size camera_size = {640, 480};
  double fps = 30.0;
  std::optional<double> exposure_ms;
  std::optional<int> gain;
  // Finite sources (folders, videos, replays).
  Pacing pacing = Pacing::kAsFastAsPossible;
};

// The source, constructed but not opened.
std::unique_ptr<FrameSource> make_frame_source(const SourceRequest& request);

}  // namespace gridlight

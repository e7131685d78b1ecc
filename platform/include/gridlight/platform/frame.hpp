#pragma once
// One camera frame as every frame source delivers it: BGR8, a time stamp and a sequence number.

#include <opencv2/core.hpp>

#include <cstdint>
#include <optional>

#include "gridlight/geometry/rigid_transform.hpp"

namespace gridlight {

struct Frame {
  cv::Mat image;  // CV_8UC3, BGR (as cv::imread gives), owned by the frame (never aliases a driver buffer)
  // Seconds. Cameras: the driver's capture time on CLOCK_MONOTONIC. Files, replays and the virtual
  // rig: the time of the frame within the stream (first frame of an image folder at 0).
  double timestamp = 0.0;
  // Cameras: the driver's frame counter, so a gap means the driver dropped frames. Other sources:
  // 0-based index of the frame in the stream.
  std::uint64_t sequence = 0;
  // The camera pose when the source knows it: ground truth from the virtual rig, or the pose a
  // recording stored with the frame. Empty for cameras, image folders and videos.
  std::optional<RigidTransform> cam_from_world;
};

// What FrameSource::next() reports. Errors that need a person (bad options, missing files,
// protocol violations) are thrown instead; these are the outcomes a capture loop handles.
enum class FrameStatus {
  kFrame,        // `frame` holds a new frame
  kTimeout,      // no frame arrived within the timeout; the source is still running (a stall)
  kEndOfStream,  // a finite source (folder, video, replay, trajectory) has delivered every frame
  kDeviceLost,   // the device went away (unplugged, ENODEV, I/O error); the source is now closed
                 // and open() may be tried again
};

const char* to_string(FrameStatus status);

}  // namespace gridlight

// Frame sequences to video files through the C ABI (renderer's VideoSink).

#include <cmath>
#include <memory>
#include <string>

#include "c_api_support.hpp"
#include "gridlight/renderer/image_output.hpp"

using namespace gridlight;

struct gridlight_video_writer {
  std::unique_ptr<VideoSink> sink;
  int width = 0, height = 0;
};

extern "C" {

GRIDLIGHT_API int32_t gridlight_video_writer_create(const char* path, int32_t width, int32_t height, double fps,
                                                    gridlight_video_writer** out) {
  return capi::guarded("gridlight_video_writer_create", [&] {
    if (out == nullptr) throw InvalidArgument("out_writer is NULL");
    *out = nullptr;
    if (path == nullptr || *path == '\0') throw InvalidArgument("path is NULL or empty");
    if (width < 1 || width > 16384 || height < 1 || height > 16384) {
      throw InvalidArgument("frame size " + std::to_string(width) + "x" + std::to_string(height) +
                            " is outside 1..16384");
    }
    if (!std::isfinite(fps) || fps <= 0 || fps > 1000) throw InvalidArgument("fps must be in (0, 1000]");
    auto handle = std::make_unique<gridlight_video_writer>();
    handle->sink = std::make_unique<VideoSink>(path, cv::Size(width, height), fps);
    handle->width = width;
    handle->height = height;
    *out = handle.release();
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API int32_t gridlight_video_writer_write(gridlight_video_writer* writer, const gridlight_image_view* frame) {
  return capi::guarded("gridlight_video_writer_write", [&] {
    if (writer == nullptr) throw InvalidArgument("writer is NULL");
    if (!writer->sink) throw InvalidState("the video writer is finished");
    const cv::Mat bgr = capi::to_bgr(frame, "frame");
    if (bgr.cols != writer->width || bgr.rows != writer->height) {
      throw InvalidArgument("frame is " + std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) +
                            ", the video is " + std::to_string(writer->width) + "x" + std::to_string(writer->height));
    }
    writer->sink->write(bgr);
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API int32_t gridlight_video_writer_finish(gridlight_video_writer* writer) {
  return capi::guarded("gridlight_video_writer_finish", [&] {
    if (writer == nullptr) throw InvalidArgument("writer is NULL");
    if (!writer->sink) throw InvalidState("the video writer is finished");
    writer->sink->close();
    writer->sink.reset();
    return GRIDLIGHT_OK;
  });
}

GRIDLIGHT_API void gridlight_video_writer_destroy(gridlight_video_writer* writer) {
  if (writer == nullptr) return;
  try {
    if (writer->sink) writer->sink->close();
  } catch (...) {
    // destroy() cannot report; a caller who needs the status calls finish() first.
  }
  delete writer;
}

}  // extern "C"

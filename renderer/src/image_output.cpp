#include "gridlight/renderer/image_output.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "gridlight/core/error.hpp"

namespace gridlight {

void write_image_file(const std::string& path, const cv::Mat& image) {
  if (image.empty()) throw InvalidArgument("write_image_file: the image is empty");
  bool ok = false;
  try {
    ok = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    throw FileError(path, "", std::string("cannot be written: ") + e.what());
  }
  if (!ok) throw FileError(path, "", "cannot be written (folder missing or unknown extension?)");
}

struct VideoSink::Impl {
  cv::VideoWriter writer;
};

VideoSink::VideoSink(const std::string& path, cv::Size size, double fps, const std::string& fourcc)
    : impl_(std::make_unique<Impl>()), path_(path), size_(size) {
  if (size.width <= 0 || size.height <= 0) throw InvalidArgument("video size must be positive");
  if (!(fps > 0.0 && fps <= 1000.0)) throw InvalidArgument("video fps must be in (0, 1000]");
  if (fourcc.size() != 4) throw InvalidArgument("video fourcc must be four characters, e.g. MJPG");
  const int code = cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]);
  try {
    impl_->writer.open(path, code, fps, size, true);
  } catch (const cv::Exception& e) {
    throw FileError(path, "", std::string("cannot open a video writer: ") + e.what());
  }
  if (!impl_->writer.isOpened()) {
    throw FileError(path, "", "cannot open a video writer for codec " + fourcc + " (folder missing or codec unavailable)");
  }
}

VideoSink::~VideoSink() = default;

void VideoSink::write(const cv::Mat& bgr) {
  if (!impl_->writer.isOpened()) throw InvalidState("VideoSink for " + path_ + " is closed");
  if (bgr.type() != CV_8UC3 || bgr.size() != size_) {
    throw InvalidArgument("VideoSink::write needs a CV_8UC3 BGR frame of " + std::to_string(size_.width) + "x" +
                          std::to_string(size_.height));
  }
  impl_->writer.write(bgr);
  ++frames_;
}

void VideoSink::close() { impl_->writer.release(); }

}  // namespace gridlight

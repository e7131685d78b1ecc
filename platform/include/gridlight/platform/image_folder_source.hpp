#pragma once
// A folder of images as a frame source: files sorted by name (byte order, so number them with
// leading zeros), time stamps index / fps from 0.

#include <string>
#include <vector>

#include "gridlight/platform/frame_pacer.hpp"
#include "gridlight/platform/frame_source.hpp"

namespace gridlight {

struct ImageFolderOptions {
  std::string folder;
  double fps = 30.0;
  Pacing pacing = Pacing::kAsFastAsPossible;
  // Matched without regard to case. Other files in the folder are ignored.
  std::vector<std::string> extensions = {".png", ".jpg", ".jpeg", ".bmp", ".ppm", ".pgm", ".tif", ".tiff"};
  // Throws InvalidArgument naming the bad field.
  void check() const;
};

// open() throws FileError when the folder is missing or holds no images, or its first image does
// not decode; next() throws FileError for an image that does not decode or whose size differs
// from the first one's. Grey or 16-bit images are converted to BGR8.
class ImageFolderSource final : public FrameSource {
 public:
  explicit ImageFolderSource(ImageFolderOptions options);
  ~ImageFolderSource() override;

  void open() override;
  void start() override;
  FrameStatus next(Frame& frame, std::chrono::milliseconds timeout) override;
  void stop() override;
  void close() noexcept override;
  bool is_open() const override { return open_; }
  bool is_started() const override { return started_; }
  SourceInfo info() const override;

  // The images in delivery order (valid after open()).
  const std::vector<std::string>& files() const { return files_; }

 private:
  ImageFolderOptions options_;
  std::vector<std::string> files_;
  cv::Size size_;
  std::size_t next_index_ = 0;
  bool open_ = false, started_ = false;
  FramePacer pacer_;
};

}  // namespace gridlight

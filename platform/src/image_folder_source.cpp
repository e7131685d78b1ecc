#include "gridlight/platform/image_folder_source.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "gridlight/core/error.hpp"
#include "to_bgr8.hpp"

namespace gridlight {
namespace fs = std::filesystem;

namespace {

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return text;
}

}  // namespace

void ImageFolderOptions::check() const {
  if (folder.empty()) throw InvalidArgument("ImageFolderOptions.folder: empty path");
  if (!(fps > 0.0) || !std::isfinite(fps)) throw InvalidArgument("ImageFolderOptions.fps: must be positive");
  if (extensions.empty()) throw InvalidArgument("ImageFolderOptions.extensions: empty list");
}

ImageFolderSource::ImageFolderSource(ImageFolderOptions options) : options_(std::move(options)), pacer_(options_.pacing) {
  options_.check();
}

ImageFolderSource::~ImageFolderSource() = default;

void ImageFolderSource::open() {
  if (open_) throw InvalidState(options_.folder + ": image folder already open");
  std::error_code error;
  if (!fs::is_directory(options_.folder, error)) throw FileError(options_.folder, "", "not a folder");
  std::vector<std::string> files;
  std::vector<std::string> extensions;
  for (const auto& e : options_.extensions) extensions.push_back(lower(e));
  for (const auto& entry : fs::directory_iterator(options_.folder, error)) {
    if (!entry.is_regular_file()) continue;
    const std::string extension = lower(entry.path().extension().string());
    if (std::find(extensions.begin(), extensions.end(), extension) != extensions.end()) files.push_back(entry.path().string());
  }
  if (error) throw FileError(options_.folder, "", "cannot list: " + error.message());
  if (files.empty()) {
    std::ostringstream list;
    for (const auto& e : options_.extensions) list << " " << e;
    throw FileError(options_.folder, "", "no images (looked for" + list.str() + ")");
  }
  std::sort(files.begin(), files.end());
  const cv::Mat first = cv::imread(files.front(), cv::IMREAD_COLOR);
  if (first.empty()) throw FileError(files.front(), "", "does not decode as an image");
  files_ = std::move(files);
  size_ = first.size();
  next_index_ = 0;
  open_ = true;
}

void ImageFolderSource::start() {
  if (!open_) throw InvalidState(options_.folder + ": start() before open()");
  if (started_) return;
  started_ = true;
  pacer_.restart();
}

FrameStatus ImageFolderSource::next(Frame& frame, std::chrono::milliseconds timeout) {
  if (!started_) throw InvalidState(options_.folder + ": next() outside start() and stop()");
  if (next_index_ >= files_.size()) return FrameStatus::kEndOfStream;
  const double timestamp = double(next_index_) / options_.fps;
  if (!pacer_.wait_until_due(timestamp, timeout)) return FrameStatus::kTimeout;
  const std::string& path = files_[next_index_];
  cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  if (image.empty()) throw FileError(path, "", "does not decode as an image");
  if (image.size() != size_) {
    std::ostringstream problem;
    problem << "is " << image.cols << "x" << image.rows << ", the folder's first image is " << size_.width << "x"
            << size_.height;
    throw FileError(path, "", problem.str());
  }
  frame.image = to_bgr8(image);
  frame.timestamp = timestamp;
  frame.sequence = next_index_;
  frame.cam_from_world.reset();
  ++next_index_;
  return FrameStatus::kFrame;
}

void ImageFolderSource::stop() { started_ = false; }

void ImageFolderSource::close() noexcept {
  started_ = false;
  open_ = false;
  files_.clear();
}

SourceInfo ImageFolderSource::info() const {
  if (!open_) throw InvalidState(options_.folder + ": image folder not open");
  SourceInfo info;
  std::ostringstream text;
  text << "image folder " << options_.folder << " (" << files_.size() << " images, " << size_.width << "x" << size_.height
       << ", " << options_.fps << " fps)";
  info.description = text.str();
  info.image_size = size_;
  info.fps = options_.fps;
  info.frame_count = static_cast<long long>(files_.size());
  return info;
}

}  // namespace gridlight

#include "cli_util.hpp"

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>

#include "gridlight/core/error.hpp"

namespace gridlight::cli {

cv::Size parse_size(const std::string& text, const std::string& option) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') || w <= 0 || h <= 0) {
    throw CLI::ValidationError(option, "expected WIDTHxHEIGHT such as 800x600, got '" + text + "'");
  }
  return {w, h};
}

cv::Mat read_image(const std::string& path, int flags) {
  if (!std::filesystem::exists(path)) throw FileError(path, "", "file not found");
  cv::Mat image;
  try {
    image = cv::imread(path, flags);
  } catch (const cv::Exception&) {
  }
  if (image.empty()) throw FileError(path, "", "not a readable image (corrupted or unsupported format)");
  return image;
}

void write_image(const std::string& path, const cv::Mat& image) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    throw FileError(path, "", std::string("cannot be written: ") + e.what());
  }
  if (!ok) throw FileError(path, "", "cannot be written");
}

}  // namespace gridlight::cli

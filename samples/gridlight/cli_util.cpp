#include "cli_util.hpp"

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>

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

void write_text_file(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path tmp = target.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw FileError(path, "", "cannot be opened for writing");
    out << text;
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw FileError(path, "", "could not be written completely");
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw FileError(path, "", "cannot be written (rename failed)");
  }
}

}  // namespace gridlight::cli

#pragma once
// Small helpers shared by the subcommands.

#include <opencv2/core.hpp>

#include <string>

namespace gridlight::cli {

// Parses "WxH" (e.g. "800x600"); throws CLI::ValidationError with a message that says what to type.
cv::Size parse_size(const std::string& text, const std::string& option);

// Reads an image or throws gridlight::FileError saying why.
cv::Mat read_image(const std::string& path, int flags);

// Writes an image, creating nothing half-way; throws gridlight::FileError on failure.
void write_image(const std::string& path, const cv::Mat& image);

}  // namespace gridlight::cli

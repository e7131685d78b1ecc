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

// Writes `text` to `path` through a temporary file beside it and a rename, so a failure leaves
// no file (or the previous one) behind; throws gridlight::FileError saying why.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace gridlight::cli

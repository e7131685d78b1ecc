#include "gridlight/structured_light/pattern.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <set>

#include "gridlight/core/error.hpp"

namespace gridlight {
namespace {

constexpr int kStripes = 66;

// The colour table of PATTERN.md, RGB 0..1, labels 1..8.
const std::array<cv::Vec3f, 8> kColours = {{
    {1.0f, 0.0f, 0.0f},    // 1 red       (horizontal)
    {1.0f, 0.75f, 0.0f},   // 2 yellow    (vertical)
    {0.5f, 1.0f, 0.0f},    // 3 lime      (horizontal)
    {0.0f, 1.0f, 0.5f},    // 4 green     (vertical)
    {0.0f, 1.0f, 1.0f},    // 5 cyan      (horizontal)
    {0.0f, 0.25f, 1.0f},   // 6 blue      (vertical)
    {0.75f, 0.0f, 1.0f},   // 7 purple    (horizontal)
    {1.0f, 0.0f, 0.75f},   // 8 magenta   (vertical)
}};

// MATLAB's im2uint8 rounds half away from zero; values here are >= 0, so floor(v*255 + 0.5).
uchar to_8bit(float v) {
  const double scaled = std::floor(static_cast<double>(v) * 255.0 + 0.5);
  return cv::saturate_cast<uchar>(scaled);
}

}  // namespace

const std::vector<int>& colour_grid_sequence() {
  static const std::vector<int> sequence = {
      4, 4, 1, 4, 3, 1, 4, 2, 1, 4, 1, 1, 3, 4, 1, 3, 3, 1, 3, 2, 1, 3, 1, 1, 2, 4, 1, 2, 3, 1, 2, 2, 1,
      2, 1, 1, 1, 4, 4, 2, 4, 3, 2, 4, 2, 2, 3, 4, 2, 3, 3, 2, 3, 2, 2, 2, 4, 4, 3, 4, 3, 3, 3, 4, 4, 4};
  return sequence;
}

const char* to_string(PatternVariant variant) {
  return variant == PatternVariant::kDense ? "dense" : "cropped";
}

cv::Vec3b PatternDescriptor::label_bgr(int label) const {
  if (label < 1 || label > 8) throw InvalidArgument("colour label must be 1..8, got " + std::to_string(label));
  const cv::Vec3f rgb = colours[label - 1] * brightness;
  return {to_8bit(rgb[2]), to_8bit(rgb[1]), to_8bit(rgb[0])};
}

cv::Point2d PatternDescriptor::projector_pixel(int col, int row) const {
  return {col_centres.at(col), row_centres.at(row)};
}

int PatternDescriptor::col_of_x(double x) const {
  const double i = (x - (margin + 1)) / spacing_x;
  const int k = static_cast<int>(std::lround(i));
  if (k < 0 || k >= kStripes || std::abs(i - k) > 0.5) return -1;
  return k;
}

int PatternDescriptor::row_of_y(double y) const {
  const double j = (y - (margin + 1)) / spacing_y;
  const int k = static_cast<int>(std::lround(j));
  if (k < 0 || k >= kStripes || std::abs(j - k) > 0.5) return -1;
  return k;
}

void PatternDescriptor::check() const {
  if (projector_size.width <= 0 || projector_size.height <= 0) throw InvalidArgument("pattern: projector size must be positive");
  if (canvas_size.width < projector_size.width || canvas_size.height < projector_size.height)
    throw InvalidArgument("pattern: canvas must be at least the projector size");
  if (static_cast<int>(sequence.size()) != kStripes) throw InvalidArgument("pattern: sequence must have 66 symbols");
  for (int s : sequence)
    if (s < 1 || s > 4) throw InvalidArgument("pattern: sequence symbols must be 1..4");
  if (spacing_x < stripe_width || spacing_y < stripe_width) throw InvalidArgument("pattern: stripe spacing smaller than the stripe width");
  if (static_cast<int>(col_centres.size()) != kStripes || static_cast<int>(row_centres.size()) != kStripes)
    throw InvalidArgument("pattern: 66 stripe centres per direction expected");
  if (visible_cols < 3 || visible_rows < 3 || visible_cols > kStripes || visible_rows > kStripes)
    throw InvalidArgument("pattern: fewer than 3 stripes visible per direction");
  if (!(brightness > 0.0f && brightness <= 1.0f)) throw InvalidArgument("pattern: brightness must be in (0, 1]");
}

cv::Size cropped_canvas_size(cv::Size projector_size) {
  if (projector_size.width <= 0 || projector_size.height <= 0) throw InvalidArgument("projector size must be positive");
  const int width = std::max(1920, projector_size.width);
  const int height = std::max(static_cast<int>((1920LL * projector_size.height) / projector_size.width), projector_size.height);
  return {width, height};
}

PatternDescriptor make_pattern(cv::Size projector_size, cv::Size canvas_size, float brightness) {
  if (projector_size.width <= 0 || projector_size.height <= 0)
    throw InvalidArgument("pattern: projector size must be positive");
  if (canvas_size.empty()) canvas_size = projector_size;
  if (canvas_size.width < projector_size.width || canvas_size.height < projector_size.height)
    throw InvalidArgument("pattern: canvas " + std::to_string(canvas_size.width) + "x" + std::to_string(canvas_size.height) +
                          " is smaller than the projector");
  PatternDescriptor p;
  p.variant = canvas_size == projector_size ? PatternVariant::kDense : PatternVariant::kCropped;
  p.projector_size = projector_size;
  p.canvas_size = canvas_size;
  p.brightness = brightness;
  p.sequence = colour_grid_sequence();
  p.colours = kColours;
  const int reserved = 2 * p.margin + p.stripe_width - 1;  // 22: margins plus the last stripe's width
  p.spacing_x = (canvas_size.width - reserved) / (kStripes - 1);
  p.spacing_y = (canvas_size.height - reserved) / (kStripes - 1);
  if (p.spacing_x < p.stripe_width + 1 || p.spacing_y < p.stripe_width + 1)
    throw InvalidArgument("pattern: canvas too small for 66 separated stripes (needs at least 282x282)");
  const int half = p.stripe_width / 2;
  for (int k = 0; k < kStripes; ++k) {
    p.col_centres.push_back(p.margin + 1 + p.spacing_x * k);  // 1-based 12 + sx*k, minus 1
    p.row_centres.push_back(p.margin + 1 + p.spacing_y * k);
    if (p.col_centres.back() + half <= projector_size.width - 1) p.visible_cols = k + 1;
    if (p.row_centres.back() + half <= projector_size.height - 1) p.visible_rows = k + 1;
  }
  p.check();
  return p;
}

cv::Mat render_pattern(const PatternDescriptor& pattern) {
  pattern.check();
  const cv::Size size = pattern.projector_size;
  cv::Mat image(size, CV_8UC3, cv::Scalar::all(0));
  const int half = pattern.stripe_width / 2;
  // Vertical first, horizontal on top: a crossing shows the horizontal stripe's colour.
  for (int i = 0; i < kStripes; ++i) {
    const int x0 = static_cast<int>(pattern.col_centres[i]) - half;
    const cv::Rect stripe = cv::Rect(x0, 0, pattern.stripe_width, size.height) & cv::Rect(cv::Point(), size);
    if (stripe.area() > 0) image(stripe).setTo(pattern.label_bgr(pattern.vertical_label(i)));
  }
  for (int j = 0; j < kStripes; ++j) {
    const int y0 = static_cast<int>(pattern.row_centres[j]) - half;
    const cv::Rect stripe = cv::Rect(0, y0, size.width, pattern.stripe_width) & cv::Rect(cv::Point(), size);
    if (stripe.area() > 0) image(stripe).setTo(pattern.label_bgr(pattern.horizontal_label(j)));
  }
  return image;
}

std::string descriptor_path_for(const std::string& image_path) {
  return std::filesystem::path(image_path).replace_extension(".yml").string();
}

void save_pattern_descriptor(const std::string& path, const PatternDescriptor& pattern) {
  pattern.check();
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    if (!fs.isOpened()) throw FileError(path, "", "cannot be opened for writing");
    fs << "format" << "gridlight-colour-grid";
    fs << "version" << 1;
    fs << "variant" << to_string(pattern.variant);
    fs << "projector_size" << pattern.projector_size;
    fs << "canvas_size" << pattern.canvas_size;
    fs << "margin" << pattern.margin << "stripe_width" << pattern.stripe_width;
    fs << "spacing_x" << pattern.spacing_x << "spacing_y" << pattern.spacing_y;
    fs << "brightness" << pattern.brightness;
    fs << "sequence" << pattern.sequence;
    cv::Mat colours(8, 3, CV_32F);
    for (int k = 0; k < 8; ++k)
      for (int c = 0; c < 3; ++c) colours.at<float>(k, c) = pattern.colours[k][c];
    fs << "colours_rgb" << colours;
    fs << "col_centres" << pattern.col_centres << "row_centres" << pattern.row_centres;
    fs << "visible_cols" << pattern.visible_cols << "visible_rows" << pattern.visible_rows;
    fs << "pixel_convention" << "0-based (1-based = value + 1)";
  } catch (const cv::Exception& e) {
    throw FileError(path, "", std::string("cannot be written: ") + e.what());
  }
}

PatternDescriptor load_pattern_descriptor(const std::string& path) {
  if (!std::filesystem::exists(path)) throw FileError(path, "", "file not found");
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw FileError(path, "", std::string("not a readable FileStorage file: ") + e.what());
  }
  if (!fs.isOpened()) throw FileError(path, "", "not a readable FileStorage file");
  auto require = [&](const char* key) {
    cv::FileNode node = fs[key];
    if (node.empty()) throw FileError(path, key, "missing");
    return node;
  };
  if (static_cast<std::string>(require("format")) != "gridlight-colour-grid")
    throw FileError(path, "format", "not a gridlight-colour-grid descriptor");
  PatternDescriptor p;
  try {
    const std::string variant = static_cast<std::string>(require("variant"));
    if (variant != "dense" && variant != "cropped") throw FileError(path, "variant", "must be dense or cropped");
    p.variant = variant == "dense" ? PatternVariant::kDense : PatternVariant::kCropped;
    require("projector_size") >> p.projector_size;
    require("canvas_size") >> p.canvas_size;
    require("margin") >> p.margin;
    require("stripe_width") >> p.stripe_width;
    require("spacing_x") >> p.spacing_x;
    require("spacing_y") >> p.spacing_y;
    require("brightness") >> p.brightness;
    require("sequence") >> p.sequence;
    cv::Mat colours;
    require("colours_rgb") >> colours;
    if (colours.rows != 8 || colours.cols != 3) throw FileError(path, "colours_rgb", "must be 8x3");
    colours.convertTo(colours, CV_32F);
    for (int k = 0; k < 8; ++k)
      for (int c = 0; c < 3; ++c) p.colours[k][c] = colours.at<float>(k, c);
    require("col_centres") >> p.col_centres;
    require("row_centres") >> p.row_centres;
    require("visible_cols") >> p.visible_cols;
    require("visible_rows") >> p.visible_rows;
  } catch (const cv::Exception& e) {
    throw FileError(path, "", std::string("malformed: ") + e.what());
  }
  try {
    p.check();
  } catch (const InvalidArgument& e) {
    throw FileError(path, "", e.what());
  }
  return p;
}

}  // namespace gridlight

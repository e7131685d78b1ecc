// Option checks and names: every rejection says which field and what is accepted.

#include <cmath>
#include <string>

#include "gridlight/core/error.hpp"
#include "gridlight/renderer/renderer.hpp"

namespace gridlight {
namespace {

std::string size_text(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

bool in_unit_range(double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; }

bool is_colour(const cv::Scalar& c) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(c[i]) || c[i] < 0 || c[i] > 255) return false;
  }
  return true;
}

}  // namespace

// Larger than any camera, and what llvmpipe and most GPUs allow per side; the driver's own limit
// is checked again when the renderer opens.
constexpr int kMaxRenderSide = 16384;

void RendererOptions::check() const {
  if (size.width <= 0 || size.height <= 0) {
    throw InvalidArgument("renderer size " + size_text(size) + " is empty: width and height must be at least 1");
  }
  if (size.width > kMaxRenderSide || size.height > kMaxRenderSide) {
    throw InvalidArgument("renderer size " + size_text(size) + " is too large: at most " +
                          std::to_string(kMaxRenderSide) + " pixels per side");
  }
  if (!(msaa_samples == 0 || msaa_samples == 1 || msaa_samples == 2 || msaa_samples == 4 || msaa_samples == 8)) {
    throw InvalidArgument("msaa_samples " + std::to_string(msaa_samples) + " must be 0, 1, 2, 4 or 8");
  }
  if (!std::isfinite(near_plane) || !std::isfinite(far_plane) || near_plane <= 0.0 || far_plane <= near_plane) {
    throw InvalidArgument("near_plane " + std::to_string(near_plane) + " and far_plane " + std::to_string(far_plane) +
                          " must satisfy 0 < near < far");
  }
  if (!is_colour(clear_color)) throw InvalidArgument("clear_color must be BGR values in 0..255");
  lighting.check();
}

void Lighting::check() const {
  if (!std::isfinite(direction_in_camera[0]) || !std::isfinite(direction_in_camera[1]) ||
      !std::isfinite(direction_in_camera[2]) || cv::norm(direction_in_camera) == 0.0) {
    throw InvalidArgument("lighting direction_in_camera must be a finite, non-zero vector");
  }
  if (!in_unit_range(ambient)) throw InvalidArgument("lighting ambient must be in 0..1");
  if (!in_unit_range(diffuse)) throw InvalidArgument("lighting diffuse must be in 0..1");
}

void Material::check() const {
  if (!is_colour(color)) throw InvalidArgument("material color must be BGR values in 0..255");
  if (!in_unit_range(specular)) throw InvalidArgument("material specular must be in 0..1");
  if (!std::isfinite(shininess) || shininess <= 0.0) throw InvalidArgument("material shininess must be > 0");
  if (!texture.empty() && texture.type() != CV_8UC3 && texture.type() != CV_8UC4) {
    throw InvalidArgument("material texture must be CV_8UC3 (BGR) or CV_8UC4 (BGRA)");
  }
}

namespace {
Material shaded(Shading shading, cv::Scalar bgr) {
  Material m;
  m.shading = shading;
  m.color = bgr;
  return m;
}
}  // namespace

Material Material::unlit(cv::Scalar bgr) { return shaded(Shading::kUnlit, bgr); }
Material Material::lambert(cv::Scalar bgr) { return shaded(Shading::kLambert, bgr); }
Material Material::phong(cv::Scalar bgr) { return shaded(Shading::kPhong, bgr); }

int bytes_per_pixel(PixelFormat format) {
  switch (format) {
    case PixelFormat::kRgba8: return 4;
    case PixelFormat::kRgb8: return 3;
    case PixelFormat::kBgr8: return 3;
  }
  throw InvalidArgument("unknown pixel format");
}

const char* to_string(DistortionMode mode) {
  switch (mode) {
    case DistortionMode::kIgnore: return "ignore";
    case DistortionMode::kUndistortBackground: return "undistort-background";
    case DistortionMode::kDistortContent: return "distort-content";
  }
  return "?";
}

DistortionMode parse_distortion_mode(const std::string& name) {
  if (name == "ignore") return DistortionMode::kIgnore;
  if (name == "undistort-background") return DistortionMode::kUndistortBackground;
  if (name == "distort-content") return DistortionMode::kDistortContent;
  throw InvalidArgument("unknown distortion mode '" + name +
                        "': expected ignore, undistort-background or distort-content");
}

}  // namespace gridlight

#pragma once
// Helpers for the file-based source and recording tests: a scratch folder and a small virtual rig.

#include <opencv2/core.hpp>

#include <filesystem>
#include <memory>
#include <string>

#include "gridlight/sim/virtual_rig.hpp"

namespace gridlight::testing {

// A fresh folder under the system temp folder, removed with everything in it at the end.
class ScratchFolder {
 public:
  explicit ScratchFolder(const std::string& name);
  ~ScratchFolder();
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return (std::filesystem::path(path_) / name).string(); }

 private:
  std::string path_;
};

// The thesis rig scaled to a quarter (camera 160x120, projector 320x200), looking at a procedurally textured plane,
// with read noise so that frames differ by index. Renders in milliseconds.
std::shared_ptr<const sim::VirtualRig> small_virtual_rig();

// Exactly equal images (type, size and every byte).
bool identical(const cv::Mat& a, const cv::Mat& b);

void write_text(const std::string& path, const std::string& text);
std::string read_text(const std::string& path);

}  // namespace gridlight::testing

#include "platform_test_support.hpp"

#include <unistd.h>

#include <fstream>
#include <sstream>

#include "gridlight/sim/scene_file.hpp"

namespace gridlight::testing {

ScratchFolder::ScratchFolder(const std::string& name) {
  const auto base = std::filesystem::temp_directory_path() /
                    ("gridlight-platform-" + std::to_string(::getpid()) + "-" + name);
  std::filesystem::remove_all(base);
  std::filesystem::create_directories(base);
  path_ = base.string();
}

ScratchFolder::~ScratchFolder() {
  std::error_code error;
  std::filesystem::remove_all(path_, error);
}

std::shared_ptr<const sim::VirtualRig> small_virtual_rig() {
  RigCalibration rig = sim::default_rig().rig;
  // Both devices at a quarter of their size: the projector's shadow pass costs as much as the
  // camera's image.
  for (CameraIntrinsics* device : {&rig.camera, &rig.projector}) {
    const double s = 0.25;
    device->image_size = cv::Size(int(device->image_size.width * s), int(device->image_size.height * s));
    device->fx *= s;
    device->fy *= s;
    device->cx = (device->cx + 0.5) * s - 0.5;
    device->cy = (device->cy + 0.5) * s - 0.5;
  }
  const std::string scene_text =
      "%YAML:1.0\n---\n"
      "objects:\n"
      "  - name: backdrop\n"
      "    shape: plane\n"
      "    size: [ 700., 560. ]\n"
      "    cells: [ 2, 2 ]\n"
      "    rvec: [ 0., 0., 0. ]\n"
      "    t: [ 0., 0., 1150. ]\n"
      "    texture: procedural\n"
      "    albedo: [ 0.7, 0.7, 0.7 ]\n";
  sim::LoadedScene scene = sim::parse_scene(scene_text, "platform test scene", GRIDLIGHT_DATA_DIR);
  sim::VirtualRigOptions options;
  options.camera.supersampling = 1;
  options.camera.read_noise = 1.5f;
  options.ambient = 0.3f;
  return std::make_shared<const sim::VirtualRig>(rig, scene.scene, options);
}

bool identical(const cv::Mat& a, const cv::Mat& b) {
  if (a.type() != b.type() || a.size() != b.size()) return false;
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  return cv::countNonZero(diff.reshape(1)) == 0;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

}  // namespace gridlight::testing

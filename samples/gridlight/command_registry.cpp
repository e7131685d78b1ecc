#include "command_registry.hpp"

namespace gridlight::cli {

std::vector<CommandInfo>& command_registry() {
  static std::vector<CommandInfo> registry;
  return registry;
}

Registration::Registration(const std::string& name, CommandFactory factory) {
  command_registry().push_back({name, std::move(factory)});
}

const std::vector<std::pair<std::string, std::string>>& planned_commands() {
  static const std::vector<std::pair<std::string, std::string>> planned = {
      {"pattern", "render the colour-grid pattern for a projector"},
      {"scan", "decode one colour-grid frame into a 3D surface"},
      {"features", "detect and describe SURF keypoints"},
      {"track", "track camera poses against a scan"},
      {"render", "render virtual content over camera frames"},
      {"calibrate", "calibrate a projector-camera rig from the colour grid"},
      {"demo", "run the whole pipeline on the virtual rig"},
  };
  return planned;
}

}  // namespace gridlight::cli

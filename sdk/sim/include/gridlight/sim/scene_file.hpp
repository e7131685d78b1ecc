#pragma once
// Scenes and rigs for the virtual rig, described as data (YAML read with cv::FileStorage).
//
// A scene file lists `objects`, each with a `name`, either `mesh: PATH` (relative to the data
// folder, or absolute) with an optional `scale`, or `shape: plane|box|sphere|cylinder` with its
// sizes (`size: [w, h]`, `cells: [nx, ny]`, `size: [x, y, z]`, `radius`, `height`); a pose
// `rvec` (Rodrigues) and `t` (world_from_object, rig units); an `albedo: [b, g, r]` and an
// optional `texture: PATH` (or `procedural`, a seeded random texture with corners for
// tracking), with `texture_grey: 1` to drop its colours and `texture_range: [lo, hi]` to map
// it into that albedo range. An optional `fallback` list is used instead when a file of `objects` is missing.

#include <string>

#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/sim/virtual_rig.hpp"

namespace gridlight::sim {

struct LoadedScene {
  Scene scene;
  bool used_fallback = false;
  std::string description;  // what was loaded, or why the fallback was used
};

LoadedScene load_scene(const std::string& path, const std::string& data_dir);
LoadedScene parse_scene(const std::string& text, const std::string& name, const std::string& data_dir);

// The presets compiled into the SDK (copies of sdk/sim/presets/*.yml made at build time).
std::string default_rig_text();    // the thesis rig
std::string default_scene_text();  // bunny on a textured backdrop, about 1 m away
std::string textured_head_scene_text();  // the tracking scene: textured head before a photo plane
LoadedRig default_rig();
// The sensor and light the demo, the C ABI and the samples render with: a slightly defocused,
// noisy camera and projector, dim ambient light, 2x2 supersampling.
VirtualRigOptions default_virtual_rig_options();

// A seeded texture of random blobs and edges: corners for feature tracking without a photo.
cv::Mat procedural_texture(int size, std::uint64_t seed);

}  // namespace gridlight::sim

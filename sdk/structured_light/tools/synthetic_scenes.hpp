#pragma once
// The synthetic scenes of issue 3, shared by gridlight_sl_synthetic, gridlight_sl_diagnose and
// the tests: the realistic sensor settings and the sweep of random scenes (a sphere, a box or a
// cylinder at a random pose before a tilted backdrop, random albedos, ambient light and noise).

#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "gridlight/sim/scene_file.hpp"
#include "gridlight/sim/virtual_rig.hpp"

namespace gridlight::synthetic {

// The SDK's default sensor and light (sim::default_virtual_rig_options) with a given noise seed.
inline sim::VirtualRigOptions realistic(std::uint64_t seed) {
  sim::VirtualRigOptions o = sim::default_virtual_rig_options();
  o.seed = seed;
  return o;
}

struct SweepScene {
  std::string name;
  sim::Scene scene;
  sim::VirtualRigOptions options;
};

// The first `count` scenes of the sweep (deterministic: seeded with 2026).
inline std::vector<SweepScene> sweep_scenes(int count) {
  std::mt19937_64 rng(2026);
  auto uni = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  std::vector<SweepScene> out;
  for (int k = 0; k < count; ++k) {
    SweepScene sw;
    sim::SceneObject back;
    back.name = "backdrop";
    back.mesh = sim::make_plane(900, 700, 8, 8);
    // Every draw is its own statement: C++ leaves the order of function arguments unspecified
    // (GCC evaluates the last first, clang the first), and the sweep must be the same scenes for
    // every compiler. The order is the one GCC used when the figures in the docs were measured.
    const double back_z = uni(1050, 1300);
    const double back_rx = uni(-0.3, 0.3), back_ry = uni(-0.3, 0.3);
    back.world_from_object = RigidTransform::from_rodrigues({back_rx, back_ry, 0}, {0, 0, back_z});
    const float a = static_cast<float>(uni(0.3, 0.95));
    back.albedo = {a * static_cast<float>(uni(0.8, 1.0)), a * static_cast<float>(uni(0.8, 1.0)), a};
    sw.scene.objects.push_back(back);
    sim::SceneObject obj;
    obj.name = "object";
    const int shape = k % 3;
    if (shape == 0) {
      obj.mesh = sim::make_sphere(static_cast<float>(uni(60, 120)));
    } else if (shape == 1) {
      const float side_c = static_cast<float>(uni(80, 180));
      const float side_b = static_cast<float>(uni(80, 180));
      const float side_a = static_cast<float>(uni(80, 180));
      obj.mesh = sim::make_box(side_a, side_b, side_c);
    } else {
      const float second = static_cast<float>(uni(150, 250));
      const float first = static_cast<float>(uni(50, 100));
      obj.mesh = sim::make_cylinder(first, second);
    }
    const cv::Vec3d obj_t{uni(-60, 60), uni(40, 160), uni(850, 1050)};  // braces: left to right
    const cv::Vec3d obj_r{uni(-0.6, 0.6), uni(-0.6, 0.6), uni(-0.6, 0.6)};
    obj.world_from_object = RigidTransform::from_rodrigues(obj_r, obj_t);
    const float b = static_cast<float>(uni(0.4, 0.95));
    obj.albedo = {b, b * static_cast<float>(uni(0.85, 1.0)), b * static_cast<float>(uni(0.85, 1.0))};
    sw.scene.objects.push_back(obj);
    sw.options = realistic(100 + k);
    sw.options.ambient = static_cast<float>(uni(0.0, 0.15));
    sw.options.camera.read_noise = static_cast<float>(uni(0.5, 3.0));
    sw.options.camera.shot_noise = static_cast<float>(uni(1.0, 5.0));
    sw.options.camera.defocus_sigma_px = static_cast<float>(uni(0.3, 0.9));
    sw.options.projector.brightness = static_cast<float>(uni(0.7, 1.0));
    char name[64];
    std::snprintf(name, sizeof(name), "sweep %02d (%s)", k, shape == 0 ? "sphere" : shape == 1 ? "box" : "cylinder");
    sw.name = name;
    out.push_back(std::move(sw));
  }
  return out;
}

// The tracking issue's scene (the sim preset textured-head-scene.yml,
// shared with sdk/tracking/testing): the Lee Perry-Smith textured
// head ~0.95 m from the thesis camera before the textured Oxford graf plane at 1.15 m, the pattern
// shot with the room light nearly off (ambient 0.02), light sensor noise.
inline SweepScene head_scene(const std::string& data_dir, int supersampling = 2) {
  SweepScene h;
  h.name = "textured head";
  h.scene = sim::parse_scene(sim::textured_head_scene_text(), "textured head scene", data_dir).scene;
  h.options = sim::VirtualRigOptions{};
  h.options.ambient = 0.02f;
  h.options.camera.read_noise = 1.0f;
  h.options.camera.shot_noise = 2.0f;
  h.options.camera.supersampling = supersampling;
  return h;
}

}  // namespace gridlight::synthetic

#include "gridlight/sim/scene_file.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>

#include "gridlight/core/error.hpp"

namespace gridlight::sim {
namespace {

namespace fs = std::filesystem;

std::string resolve(const std::string& p, const std::string& data_dir) {
  if (p.empty() || fs::path(p).is_absolute()) return p;
  return (fs::path(data_dir) / p).string();
}

std::vector<double> numbers(const cv::FileNode& n, const std::string& file, const std::string& key, size_t count) {
  std::vector<double> v;
  if (n.empty()) throw FileError(file, key, "missing");
  try {
    n >> v;
  } catch (const cv::Exception&) {
    throw FileError(file, key, "expected a list of numbers");
  }
  if (v.size() != count) throw FileError(file, key, "expected " + std::to_string(count) + " numbers");
  for (double x : v) {
    if (!std::isfinite(x)) throw FileError(file, key, "non-finite value");
  }
  return v;
}

double number(const cv::FileNode& n, const std::string& file, const std::string& key) {
  if (n.empty() || (!n.isReal() && !n.isInt())) throw FileError(file, key, "expected a number");
  return static_cast<double>(n);
}

// Reads one object; returns false (with `missing` set) when a file it names does not exist.
bool read_object(const cv::FileNode& n, const std::string& file, const std::string& data_dir, size_t index,
                 SceneObject& obj, std::string& missing) {
  const std::string key = "objects[" + std::to_string(index) + "]";
  obj.name = n["name"].empty() ? key : static_cast<std::string>(n["name"]);
  const std::string k = key + " (" + obj.name + ")";
  if (!n["mesh"].empty()) {
    const std::string path = resolve(static_cast<std::string>(n["mesh"]), data_dir);
    if (!fs::exists(path)) {
      missing = path;
      return false;
    }
    obj.mesh = load_mesh(path);
    const float scale = n["scale"].empty() ? 1.0f : static_cast<float>(number(n["scale"], file, k + ".scale"));
    if (!(scale > 0)) throw FileError(file, k + ".scale", "must be positive");
    obj.mesh.transform(cv::Matx33f::eye(), cv::Vec3f(0, 0, 0), scale);
  } else if (!n["shape"].empty()) {
    const std::string shape = n["shape"];
    if (shape == "plane") {
      const auto s = numbers(n["size"], file, k + ".size", 2);
      int cx = 1, cy = 1;
      if (!n["cells"].empty()) {
        const auto c = numbers(n["cells"], file, k + ".cells", 2);
        cx = static_cast<int>(c[0]);
        cy = static_cast<int>(c[1]);
      }
      obj.mesh = make_plane(static_cast<float>(s[0]), static_cast<float>(s[1]), cx, cy);
    } else if (shape == "box") {
      const auto s = numbers(n["size"], file, k + ".size", 3);
      obj.mesh = make_box(static_cast<float>(s[0]), static_cast<float>(s[1]), static_cast<float>(s[2]));
    } else if (shape == "sphere") {
      obj.mesh = make_sphere(static_cast<float>(number(n["radius"], file, k + ".radius")));
    } else if (shape == "cylinder") {
      obj.mesh = make_cylinder(static_cast<float>(number(n["radius"], file, k + ".radius")),
                               static_cast<float>(number(n["height"], file, k + ".height")));
    } else {
      throw FileError(file, k + ".shape", "unknown shape '" + shape + "' (plane, box, sphere, cylinder)");
    }
  } else {
    throw FileError(file, k, "needs either 'mesh' or 'shape'");
  }
  const auto r = numbers(n["rvec"], file, k + ".rvec", 3);
  const auto t = numbers(n["t"], file, k + ".t", 3);
  obj.world_from_object = RigidTransform::from_rodrigues({r[0], r[1], r[2]}, {t[0], t[1], t[2]});
  if (!n["albedo"].empty()) {
    const auto a = numbers(n["albedo"], file, k + ".albedo", 3);
    obj.albedo = cv::Vec3f(static_cast<float>(a[0]), static_cast<float>(a[1]), static_cast<float>(a[2]));
  }
  if (!n["texture"].empty()) {
    const std::string tex = n["texture"];
    if (tex == "procedural") {
      obj.texture = procedural_texture(1024, 7 + index);
    } else {
      const std::string path = resolve(tex, data_dir);
      if (!fs::exists(path)) {
        missing = path;
        return false;
      }
      obj.texture = cv::imread(path, cv::IMREAD_COLOR);
      if (obj.texture.empty()) throw FileError(path, "", "not a readable image");
    }
    if (obj.mesh.uvs.empty()) throw FileError(file, k + ".texture", "the mesh has no uvs to map a texture");
    // A grey texture keeps the projected colours' hues (what a colour-coded pattern is decoded
    // by) while still giving the tracker texture; `texture_range` maps it into [lo, hi] albedo.
    if (!n["texture_grey"].empty() && static_cast<int>(n["texture_grey"]) != 0) {
      cv::Mat grey;
      cv::cvtColor(obj.texture, grey, cv::COLOR_BGR2GRAY);
      cv::cvtColor(grey, obj.texture, cv::COLOR_GRAY2BGR);
    }
    if (!n["texture_range"].empty()) {
      const auto r = numbers(n["texture_range"], file, k + ".texture_range", 2);
      if (!(r[0] >= 0 && r[1] <= 1 && r[0] < r[1])) throw FileError(file, k + ".texture_range", "expected 0 <= lo < hi <= 1");
      obj.texture.convertTo(obj.texture, CV_8UC3, r[1] - r[0], 255.0 * r[0]);
    }
  }
  return true;
}

LoadedScene read_scene(const cv::FileStorage& fs, const std::string& name, const std::string& data_dir) {
  const cv::FileNode root = fs.root();
  auto read_list = [&](const cv::FileNode& list, Scene& scene, std::string& missing) {
    if (!list.isSeq() || list.size() == 0) throw FileError(name, "objects", "expected a non-empty list");
    size_t i = 0;
    for (auto it = list.begin(); it != list.end(); ++it, ++i) {
      SceneObject obj;
      if (!read_object(*it, name, data_dir, i, obj, missing)) return false;
      scene.objects.push_back(std::move(obj));
    }
    return true;
  };
  LoadedScene out;
  std::string missing;
  if (root["objects"].empty()) throw FileError(name, "objects", "missing");
  if (read_list(root["objects"], out.scene, missing)) {
    out.description = name + ": " + std::to_string(out.scene.objects.size()) + " objects";
    return out;
  }
  if (root["fallback"].empty()) throw FileError(missing, "", "file not found (needed by scene " + name + ")");
  out.scene = Scene{};
  std::string missing2;
  if (!read_list(root["fallback"], out.scene, missing2)) throw FileError(missing2, "", "file not found");
  out.used_fallback = true;
  out.description = name + ": fallback scene (" + missing + " not found)";
  return out;
}

}  // namespace

LoadedScene load_scene(const std::string& path, const std::string& data_dir) {
  if (!fs::exists(path)) throw FileError(path, "", "file not found");
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception&) {
    throw FileError(path, "", "cannot be parsed");
  }
  if (!fs.isOpened()) throw FileError(path, "", "cannot be opened");
  return read_scene(fs, path, data_dir);
}

LoadedScene parse_scene(const std::string& text, const std::string& name, const std::string& data_dir) {
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  } catch (const cv::Exception&) {
    throw FileError(name, "", "cannot be parsed");
  }
  if (!fs.isOpened()) throw FileError(name, "", "cannot be parsed");
  return read_scene(fs, name, data_dir);
}

LoadedRig default_rig() { return parse_rig(default_rig_text(), "preset thesis-rig.yml"); }

VirtualRigOptions default_virtual_rig_options() {
  VirtualRigOptions o;
  o.camera.supersampling = 2;
  o.camera.defocus_sigma_px = 0.6f;
  o.camera.read_noise = 1.5f;
  o.camera.shot_noise = 3.0f;
  o.camera.gamma = 1.0f;
  o.projector.defocus_sigma_px = 0.7f;
  o.ambient = 0.06f;
  return o;
}

cv::Mat procedural_texture(int size, std::uint64_t seed) {
  cv::RNG rng(seed);
  // Each draw is its own statement: C++ leaves the order of function arguments unspecified (GCC
  // evaluates the last first, clang the first), and a texture must not depend on the compiler.
  // The order is the one GCC used when the scenes' figures in the docs were measured.
  const auto draw_colour = [&](int lo, int hi) {
    const int c2 = rng.uniform(lo, hi), c1 = rng.uniform(lo, hi), c0 = rng.uniform(lo, hi);
    return cv::Scalar(c0, c1, c2);
  };
  const auto draw_point = [&](int lo, int hi) {
    const int y = rng.uniform(lo, hi), x = rng.uniform(lo, hi);
    return cv::Point(x, y);
  };
  cv::Mat tex(size, size, CV_8UC3);
  tex.setTo(draw_colour(80, 200));
  for (int i = 0; i < 600; ++i) {
    const cv::Scalar colour = draw_colour(0, 256);
    const cv::Point c = draw_point(0, size);
    const int r = rng.uniform(size / 200 + 2, size / 12);
    if (rng.uniform(0, 3) == 0) {
      cv::rectangle(tex, c, c + draw_point(-r, r), colour, cv::FILLED);
    } else if (rng.uniform(0, 2) == 0) {
      cv::circle(tex, c, r, colour, cv::FILLED, cv::LINE_AA);
    } else {
      const int thickness = rng.uniform(1, 4);
      cv::line(tex, c, c + draw_point(-3 * r, 3 * r), colour, thickness, cv::LINE_AA);
    }
  }
  return tex;
}

}  // namespace gridlight::sim

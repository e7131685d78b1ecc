#include "gridlight/sim/virtual_rig.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "gridlight/core/error.hpp"
#include "visibility_buffer.hpp"

namespace gridlight::sim {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct Bounds {
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  void add(const cv::Point2d& p) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  void pad(double m) {
    x0 -= m;
    x1 += m;
    y0 -= m;
    y1 += m;
  }
  bool contains(double x, double y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
};

// Undistorted normalized extent of a device's image, from its border pixels.
Bounds normalized_bounds(const CameraIntrinsics& in) {
  Bounds b;
  const int W = in.image_size.width, H = in.image_size.height;
  const int steps = 64;
  for (int i = 0; i <= steps; ++i) {
    const double x = -0.5 + (W * i) / double(steps), y = -0.5 + (H * i) / double(steps);
    b.add(pixel_to_normalized(in, {x, -0.5}));
    b.add(pixel_to_normalized(in, {x, H - 0.5}));
    b.add(pixel_to_normalized(in, {-0.5, y}));
    b.add(pixel_to_normalized(in, {W - 0.5, y}));
  }
  return b;
}

cv::Vec3f bilinear(const cv::Mat& img, float x, float y) {
  // Pixel centres at integer coordinates; outside the image is black.
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const float fx = x - x0, fy = y - y0;
  cv::Vec3f out(0, 0, 0);
  const float w[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
  const int xs[4] = {x0, x0 + 1, x0, x0 + 1}, ys[4] = {y0, y0, y0 + 1, y0 + 1};
  for (int k = 0; k < 4; ++k) {
    if (xs[k] < 0 || ys[k] < 0 || xs[k] >= img.cols || ys[k] >= img.rows) continue;
    out += w[k] * img.at<cv::Vec3f>(ys[k], xs[k]);
  }
  return out;
}

cv::Vec3f clamp_bilinear(const cv::Mat& img, float x, float y) {
  x = std::clamp(x, 0.0f, static_cast<float>(img.cols - 1));
  y = std::clamp(y, 0.0f, static_cast<float>(img.rows - 1));
  return bilinear(img, x, y);
}

// Everything a frame needs from the scene, in one device frame.
DeviceTriangles to_device(const Scene& scene, const RigidTransform& device_from_world) {
  DeviceTriangles d;
  size_t total = 0;
  for (const auto& o : scene.objects) total += o.mesh.triangles.size();
  d.a.reserve(total);
  d.b.reserve(total);
  d.c.reserve(total);
  d.object.reserve(total);
  d.local.reserve(total);
  std::vector<cv::Vec3f> v;
  for (size_t oi = 0; oi < scene.objects.size(); ++oi) {
    const SceneObject& o = scene.objects[oi];
    const RigidTransform T = device_from_world * o.world_from_object;
    const cv::Matx33f R(T.R);
    const cv::Vec3f t(T.t);
    v.resize(o.mesh.vertices.size());
    for (size_t i = 0; i < v.size(); ++i) v[i] = R * o.mesh.vertices[i] + t;
    for (size_t ti = 0; ti < o.mesh.triangles.size(); ++ti) {
      const cv::Vec3i& tri = o.mesh.triangles[ti];
      d.a.push_back(v[tri[0]]);
      d.b.push_back(v[tri[1]]);
      d.c.push_back(v[tri[2]]);
      d.object.push_back(static_cast<int>(oi));
      d.local.push_back(static_cast<int>(ti));
    }
  }
  return d;
}

}  // namespace

void VirtualRigOptions::check() const {
  auto finite_nonneg = [](float v, const char* name) {
    if (!std::isfinite(v) || v < 0) throw InvalidArgument(std::string("virtual rig: ") + name + " must be finite and >= 0");
  };
  finite_nonneg(projector.brightness, "projector.brightness");
  finite_nonneg(projector.defocus_sigma_px, "projector.defocus_sigma_px");
  finite_nonneg(camera.exposure, "camera.exposure");
  finite_nonneg(camera.defocus_sigma_px, "camera.defocus_sigma_px");
  finite_nonneg(camera.shot_noise, "camera.shot_noise");
  finite_nonneg(camera.read_noise, "camera.read_noise");
  finite_nonneg(ambient, "ambient");
  if (!(camera.gamma > 0) || !std::isfinite(camera.gamma)) throw InvalidArgument("virtual rig: camera.gamma must be > 0");
  if (camera.supersampling < 1 || camera.supersampling > 8) {
    throw InvalidArgument("virtual rig: camera.supersampling must be 1..8");
  }
  for (float v : camera.crosstalk.val) {
    if (!std::isfinite(v)) throw InvalidArgument("virtual rig: camera.crosstalk must be finite");
  }
  if (!(near_plane > 0)) throw InvalidArgument("virtual rig: near_plane must be > 0");
}

VirtualRig::VirtualRig(RigCalibration rig, Scene scene, VirtualRigOptions options)
    : rig_(std::move(rig)), scene_(std::move(scene)), options_(options) {
  rig_.check();
  options_.check();
  // Undistorting is an iterative solve: do it once per sample position, not once per frame.
  const CameraIntrinsics& cam = rig_.camera;
  const int W = cam.image_size.width, H = cam.image_size.height, S = options_.camera.supersampling;
  rays_.samples.resize(static_cast<size_t>(W) * S * H * S);
  for (int y = 0; y < H * S; ++y) {
    for (int x = 0; x < W * S; ++x) {
      const cv::Point2d n = pixel_to_normalized(cam, {(x + 0.5) / S - 0.5, (y + 0.5) / S - 0.5});
      rays_.samples[static_cast<size_t>(y) * W * S + x] = cv::Vec2f(static_cast<float>(n.x), static_cast<float>(n.y));
    }
  }
  rays_.centres.resize(static_cast<size_t>(W) * H);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const cv::Point2d n = pixel_to_normalized(cam, {double(x), double(y)});
      rays_.centres[static_cast<size_t>(y) * W + x] = cv::Vec2f(static_cast<float>(n.x), static_cast<float>(n.y));
    }
  }
  if (scene_.objects.empty()) throw InvalidArgument("virtual rig: the scene has no objects");
  for (auto& o : scene_.objects) {
    try {
      o.mesh.check();
    } catch (const InvalidArgument& e) {
      throw InvalidArgument("virtual rig: object '" + o.name + "': " + e.what());
    }
    if (o.mesh.empty()) throw InvalidArgument("virtual rig: object '" + o.name + "' has no triangles");
    if (o.mesh.normals.empty()) o.mesh.compute_normals();
    if (!o.texture.empty()) {
      if (o.mesh.uvs.empty()) throw InvalidArgument("virtual rig: object '" + o.name + "' has a texture but no uvs");
      if (o.texture.type() == CV_8UC3) {
        o.texture.convertTo(o.texture, CV_32FC3, 1.0 / 255.0);
      } else if (o.texture.type() != CV_32FC3) {
        throw InvalidArgument("virtual rig: object '" + o.name + "': texture must be BGR8 or BGR float");
      }
    }
  }
}

RenderedFrame VirtualRig::render(const cv::Mat& projector_image, const RigidTransform& cam_from_world,
                                 std::uint64_t frame_index) const {
  return render(projector_image, cam_from_world, rig_.prj_from_cam, frame_index);
}

RenderedFrame VirtualRig::render(const cv::Mat& projector_image, const RigidTransform& cam_from_world,
                                 const RigidTransform& prj_from_world, std::uint64_t frame_index) const {
  StageTimer timer;
  RenderedFrame out;
  out.cam_from_world = cam_from_world;
  const CameraIntrinsics& cam = rig_.camera;
  const CameraIntrinsics& prj = rig_.projector;
  const int W = cam.image_size.width, H = cam.image_size.height;
  const int S = options_.camera.supersampling;

  // Projector image as linear BGR float at the projector's size, blurred by its defocus.
  cv::Mat light;
  if (!projector_image.empty()) {
    if (projector_image.type() == CV_8UC3) {
      projector_image.convertTo(light, CV_32FC3, 1.0 / 255.0);
    } else if (projector_image.type() == CV_32FC3) {
      light = projector_image.clone();
    } else {
      throw InvalidArgument("virtual rig: projector image must be BGR8 or BGR float (CV_8UC3 or CV_32FC3)");
    }
    if (light.size() != prj.image_size) cv::resize(light, light, prj.image_size, 0, 0, cv::INTER_NEAREST);
    if (options_.projector.defocus_sigma_px > 0) {
      cv::GaussianBlur(light, light, cv::Size(), options_.projector.defocus_sigma_px);
    }
    light *= options_.projector.brightness;
  }
  timer.lap(out.timings, "projector image");

  // Visibility from the camera and from the projector (for shadows).
  const DeviceTriangles cam_tris = to_device(scene_, cam_from_world);
  Bounds cb = normalized_bounds(cam);
  const double cam_scale = std::max(cam.fx, cam.fy) * S;
  cb.pad(2.0 / cam_scale);
  VisibilityBuffer cam_buffer(cb.x0, cb.x1, cb.y0, cb.y1, cam_scale);
  cam_buffer.rasterize(cam_tris, static_cast<float>(options_.near_plane));
  const RigidTransform prj_from_cam = prj_from_world * cam_from_world.inverse();
  (void)cam;
  const cv::Vec3d prj_centre_in_cam = prj_from_cam.target_origin_in_source();
  Bounds pb = normalized_bounds(prj);
  // Twice the projector's resolution: fewer dense-mesh triangles fall between buffer pixels.
  const double prj_scale = 2.0 * std::max(prj.fx, prj.fy);
  pb.pad(2.0 / prj_scale);
  // Built even with the projector off: the ground truth says which projector pixel would light
  // each point.
  const DeviceTriangles prj_tris = to_device(scene_, prj_from_world);
  VisibilityBuffer prj_buffer(pb.x0, pb.x1, pb.y0, pb.y1, prj_scale);
  prj_buffer.rasterize(prj_tris, static_cast<float>(options_.near_plane));
  timer.lap(out.timings, "rasterize");

  const cv::Matx33f R_pc(prj_from_cam.R);
  const cv::Vec3f t_pc(prj_from_cam.t);
  const cv::Vec3f prj_centre(prj_centre_in_cam);
  const float ambient = options_.ambient;

  // Shades the camera ray (x, y, 1); fills the geometry outputs when asked.
  struct Shade {
    cv::Vec3f radiance{0, 0, 0};
    RayHit hit;
    cv::Vec3f point{0, 0, 0};
    cv::Point2f prj_px{kNaN, kNaN};
  };
  auto shade = [&](float x, float y, bool want_projector_px) {
    Shade s;
    s.hit = cam_buffer.intersect(cam_tris, x, y);
    if (s.hit.triangle < 0) return s;
    const int ti = s.hit.triangle;
    const SceneObject& obj = scene_.objects[cam_tris.object[ti]];
    const cv::Vec3i& tri = obj.mesh.triangles[cam_tris.local[ti]];
    const float w1 = s.hit.u, w2 = s.hit.v, w0 = 1 - w1 - w2;
    s.point = cv::Vec3f(x, y, 1.0f) * s.hit.t;
    cv::Vec3f albedo = obj.albedo;
    if (!obj.texture.empty()) {
      const cv::Vec2f uv = w0 * obj.mesh.uvs[tri[0]] + w1 * obj.mesh.uvs[tri[1]] + w2 * obj.mesh.uvs[tri[2]];
      albedo = clamp_bilinear(obj.texture, uv[0] * (obj.texture.cols - 1), (1 - uv[1]) * (obj.texture.rows - 1));
    }
    cv::Vec3f projected(0, 0, 0);
    const cv::Vec3f p = R_pc * s.point + t_pc;
    if (p[2] > 0) {
      const float nx = p[0] / p[2], ny = p[1] / p[2];
      // Outside the projector's undistorted extent the distortion polynomial folds back: no light.
      if (pb.contains(nx, ny)) {
        const cv::Point2d px = normalized_to_pixel(prj, {nx, ny});
        const bool inside = px.x >= -0.5 && px.y >= -0.5 && px.x <= prj.image_size.width - 0.5 &&
                            px.y <= prj.image_size.height - 0.5;
        if (inside) {
          const RayHit ph = prj_buffer.intersect(prj_tris, nx, ny);
          // Exact test when the projector ray's hit is found; otherwise (a triangle smaller than
          // a buffer pixel) compare with the buffer's depths around it, with a looser tolerance.
          const bool unshadowed = ph.triangle >= 0 ? ph.t >= p[2] * (1.0f - 1e-4f) - 1e-3f
                                                   : prj_buffer.farthest_depth_near(nx, ny) >= p[2] * (1.0f - 5e-3f);
          const cv::Vec3f n_obj =
              w0 * obj.mesh.normals[tri[0]] + w1 * obj.mesh.normals[tri[1]] + w2 * obj.mesh.normals[tri[2]];
          cv::Vec3f n = cv::normalize(cv::Matx33f(cam_from_world.R * obj.world_from_object.R) * n_obj);
          if (n.dot(s.point) > 0) n = -n;  // two-sided surfaces: the side the camera sees
          const float cosine = n.dot(cv::normalize(prj_centre - s.point));
          if (unshadowed && cosine > 0) {
            if (want_projector_px) s.prj_px = cv::Point2f(static_cast<float>(px.x), static_cast<float>(px.y));
            if (!light.empty()) projected = bilinear(light, static_cast<float>(px.x), static_cast<float>(px.y)) * cosine;
          }
        }
      }
    }
    s.radiance = cv::Vec3f(albedo[0] * (ambient + projected[0]), albedo[1] * (ambient + projected[1]),
                           albedo[2] * (ambient + projected[2]));
    return s;
  };

  // Supersampled image, box-filtered to pixels.
  cv::Mat linear(H, W, CV_32FC3, cv::Scalar::all(0));
  const float inv_samples = 1.0f / (S * S);
  for (int v = 0; v < H; ++v) {
    cv::Vec3f* row = linear.ptr<cv::Vec3f>(v);
    for (int u = 0; u < W; ++u) {
      cv::Vec3f acc(0, 0, 0);
      for (int sy = 0; sy < S; ++sy) {
        const cv::Vec2f* rays = &rays_.samples[(static_cast<size_t>(v) * S + sy) * W * S + static_cast<size_t>(u) * S];
        for (int sx = 0; sx < S; ++sx) acc += shade(rays[sx][0], rays[sx][1], false).radiance;
      }
      row[u] = acc * inv_samples * options_.camera.exposure;
    }
  }
  timer.lap(out.timings, "shade");

  // Ground truth along the pixel-centre rays.
  out.truth.depth = cv::Mat(H, W, CV_32F, cv::Scalar(0));
  out.truth.point_in_cam = cv::Mat(H, W, CV_32FC3, cv::Scalar::all(kNaN));
  out.truth.surface_id = cv::Mat(H, W, CV_32S, cv::Scalar(-1));
  out.truth.projector_px = cv::Mat(H, W, CV_32FC2, cv::Scalar::all(kNaN));
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const cv::Vec2f& n = rays_.centres[static_cast<size_t>(v) * W + u];
      const Shade s = shade(n[0], n[1], true);
      if (s.hit.triangle < 0) continue;
      out.truth.depth.at<float>(v, u) = s.point[2];
      out.truth.point_in_cam.at<cv::Vec3f>(v, u) = s.point;
      out.truth.surface_id.at<int>(v, u) = cam_tris.object[s.hit.triangle];
      out.truth.projector_px.at<cv::Vec2f>(v, u) = cv::Vec2f(s.prj_px.x, s.prj_px.y);
    }
  }
  timer.lap(out.timings, "ground truth");

  // Sensor: defocus, crosstalk, noise, gamma, 8-bit.
  const CameraSettings& cs = options_.camera;
  if (cs.defocus_sigma_px > 0) cv::GaussianBlur(linear, linear, cv::Size(), cs.defocus_sigma_px);
  if (cs.crosstalk != cv::Matx33f::eye()) cv::transform(linear, linear, cs.crosstalk);
  if (cs.shot_noise > 0 || cs.read_noise > 0) {
    cv::RNG rng(options_.seed * 0x9E3779B97F4A7C15ull + frame_index * 0xBF58476D1CE4E5B9ull + 1);
    cv::Mat noise(H, W, CV_32FC3);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    const float shot = cs.shot_noise / 255.0f, read = cs.read_noise / 255.0f;
    for (int v = 0; v < H; ++v) {
      cv::Vec3f* l = linear.ptr<cv::Vec3f>(v);
      const cv::Vec3f* z = noise.ptr<cv::Vec3f>(v);
      for (int u = 0; u < W; ++u) {
        for (int k = 0; k < 3; ++k) {
          const float signal = std::max(0.0f, l[u][k]);
          l[u][k] += z[u][k] * std::sqrt(shot * shot * signal + read * read);
        }
      }
    }
  }
  cv::max(linear, 0.0, linear);
  cv::min(linear, 1.0, linear);
  if (cs.gamma != 1.0f) cv::pow(linear, 1.0 / cs.gamma, linear);
  linear.convertTo(out.image, CV_8UC3, 255.0);
  timer.lap(out.timings, "sensor");
  return out;
}

}  // namespace gridlight::sim

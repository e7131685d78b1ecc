#pragma once
// The virtual rig: a CPU renderer of what a real projector-camera rig sees, with ground truth.
//
// Frames: the world frame is the camera frame at scan time unless a pose says otherwise. The
// projector stays where the rig put it at scan time (prj_from_world = rig.prj_from_cam) unless a
// frame passes its own prj_from_world, so a moving camera sees static projector lighting, as with
// a real tripod-mounted projector.
//
// Image formation per camera sample (supersampled, then box-filtered to pixels):
//   linear = albedo * (ambient + brightness * projector_rgb(prj_px) * max(0, n . l)) * exposure
// where projector_rgb is the projector image (blurred by its defocus) and is zero in projector
// shadow; then camera defocus blur, 3x3 colour crosstalk, shot noise (Poisson-like, variance
// proportional to signal), read noise, gamma and 8-bit quantisation, BGR like cv::imread.

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "gridlight/core/stage_timer.hpp"
#include "gridlight/geometry/rig.hpp"
#include "gridlight/mesh/triangle_mesh.hpp"

namespace gridlight::sim {

struct SceneObject {
  std::string name;
  TriangleMesh mesh;                   // in object coordinates (rig units, e.g. mm)
  RigidTransform world_from_object;
  cv::Vec3f albedo = {0.8f, 0.8f, 0.8f};  // BGR reflectance 0..1, used when there is no texture
  cv::Mat texture;                     // optional BGR8 image addressed by mesh.uvs (u right, v up)
};

struct Scene {
  std::vector<SceneObject> objects;
};

struct ProjectorSettings {
  float brightness = 1.0f;     // scales the projector image (0..1 colours)
  float defocus_sigma_px = 0.0f;  // Gaussian blur of the projected image, projector pixels
};

struct CameraSettings {
  float exposure = 1.0f;
  float defocus_sigma_px = 0.0f;      // Gaussian blur on the sensor, camera pixels
  cv::Matx33f crosstalk = cv::Matx33f::eye();  // applied to linear BGR: out = M * in
  float gamma = 1.0f;                 // output = linear^(1/gamma)
  float shot_noise = 0.0f;            // noise sigma (in 8-bit levels) at full scale; scales with sqrt(signal)
  float read_noise = 0.0f;            // noise sigma in 8-bit levels
  int supersampling = 2;              // samples per pixel along each axis (2 -> 4 samples)
};

struct VirtualRigOptions {
  ProjectorSettings projector;
  CameraSettings camera;
  float ambient = 0.05f;              // ambient light, fraction of full white
  std::uint64_t seed = 1;             // noise seed; frames are deterministic for a seed and index
  double near_plane = 1.0;            // rig units
  // Throws InvalidArgument naming the bad field.
  void check() const;
};

// Ground truth per camera pixel, for the ray through the pixel centre.
struct GroundTruth {
  cv::Mat depth;         // CV_32F, Z in the camera frame; 0 where no surface
  cv::Mat point_in_cam;  // CV_32FC3, NaN where no surface
  cv::Mat surface_id;    // CV_32S, index into Scene::objects; -1 where no surface
  cv::Mat projector_px;  // CV_32FC2, projector pixel (0-based, distorted) lighting it; NaN when unlit or outside the projector image
};

struct RenderedFrame {
  cv::Mat image;  // CV_8UC3 BGR, camera image size
  GroundTruth truth;
  RigidTransform cam_from_world;
  double timestamp = 0.0;
  StageTimings timings;
};

class VirtualRig {
 public:
  // Checks the rig, the scene and the options (throws InvalidArgument).
  VirtualRig(RigCalibration rig, Scene scene, VirtualRigOptions options = {});

  const RigCalibration& rig() const { return rig_; }
  const Scene& scene() const { return scene_; }
  const VirtualRigOptions& options() const { return options_; }

  // Renders one camera frame with the projector showing `projector_image` (BGR8 or BGR float
  // 0..1, any size: it is resized to the projector's image size; empty = projector off).
  // `frame_index` selects the noise realisation.
  RenderedFrame render(const cv::Mat& projector_image, const RigidTransform& cam_from_world = {},
                       std::uint64_t frame_index = 0) const;
  RenderedFrame render(const cv::Mat& projector_image, const RigidTransform& cam_from_world,
                       const RigidTransform& prj_from_world, std::uint64_t frame_index) const;

 private:
  // Undistorted normalized ray (x, y) of every supersample and of every pixel centre.
  struct RayTable {
    std::vector<cv::Vec2f> samples;
    std::vector<cv::Vec2f> centres;
  };
  RigCalibration rig_;
  Scene scene_;
  VirtualRigOptions options_;
  RayTable rays_;
};

// A camera pose with its time stamp.
struct TimedPose {
  double timestamp = 0.0;
  RigidTransform cam_from_world;
};

// Analytic shapes, tessellated, with uvs (u, v in [0,1]) for textures. Centred on the origin.
TriangleMesh make_plane(float width, float height, int cells_x = 1, int cells_y = 1);  // z = 0, normal -z (faces a camera at -z looking +z)
TriangleMesh make_box(float size_x, float size_y, float size_z);
TriangleMesh make_sphere(float radius, int segments = 64, int rings = 32);
TriangleMesh make_cylinder(float radius, float height, int segments = 64);  // axis along y, open ends

}  // namespace gridlight::sim

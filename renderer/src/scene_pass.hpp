#pragma once
// Draws the 3D part of a frame into the bound framebuffer (depth test on): the occluder into depth
// only, then the content objects, then the occluder's debug view if one is asked for.

#include <opencv2/core.hpp>

#include <map>
#include <vector>

#include "gl_functions.hpp"
#include "gpu_resources.hpp"
#include "gridlight/renderer/renderer.hpp"

namespace gridlight::detail {

// Axis-aligned boxes around runs of consecutive vertices (at most 256 runs): far tighter on
// screen than one box around a mesh seen at an angle, since meshes list their vertices in
// spatially coherent order; correct for any order, because together they hold every vertex.
struct VertexBounds {
  std::vector<cv::Vec3f> min_corners, max_corners;
  static VertexBounds of(const std::vector<cv::Vec3f>& vertices);
};

struct SceneObject {
  GpuMesh mesh;
  GpuImage texture;  // only for ColorSource::kTexture
  Material material;
  ColorSource color_source = ColorSource::kUniform;  // resolved: never kAuto
  cv::Matx44d world_from_model = cv::Matx44d::eye();
  VertexBounds bounds;  // model coordinates
  bool visible = true;
};

struct Occluder {
  GpuMesh mesh;
  cv::Matx44d world_from_scan = cv::Matx44d::eye();
  cv::Vec3d centre_in_world;  // bounding sphere, for the depth-colour range
  double radius = 0.0;
  VertexBounds bounds;  // scan coordinates
  bool present() const { return mesh.vao != 0; }
};

struct SceneCamera {
  cv::Matx44d view;        // gl_view_matrix(cam_from_world)
  cv::Matx44d projection;  // gl_projection_matrix(...)
  cv::Vec3d camera_centre_in_world;
};

// The window rectangle (GL convention: origin at the bottom-left pixel) holding every pixel that
// the visible objects, and the occluder when its debug view is shown, can cover, with a margin
// for rasterisation and sample positions. The whole viewport when a bounding box reaches the
// camera plane (its projection is unbounded); empty when nothing is drawn or all of it is off
// screen. The occluder's depth-only pass matters only under content, so it does not widen it.
cv::Rect content_window_bounds(const SceneCamera& camera, const std::map<ObjectId, SceneObject>& objects,
                               const Occluder& occluder, OccluderView view, cv::Size viewport);

class ScenePass {
 public:
  void destroy(const GlFunctions& gl);
  void draw_occluder_depth(const GlFunctions& gl, const SceneCamera& camera, const Occluder& occluder);
  void draw_objects(const GlFunctions& gl, const SceneCamera& camera, const std::map<ObjectId, SceneObject>& objects,
                    const Lighting& lighting);
  void draw_occluder_view(const GlFunctions& gl, const SceneCamera& camera, const Occluder& occluder,
                          OccluderView view);

 private:
  struct Program {
    GLuint id = 0;
    GLint model_view = -1, projection = -1, normal_matrix = -1, color = -1, texture = -1, light_direction = -1,
          ambient = -1, diffuse = -1, specular = -1, shininess = -1, two_sided = -1, depth_range = -1;
  };
  static Program locate(const GlFunctions& gl, GLuint id);
  // The fragment shader variant for shading code 0..3 and colour code 0..2, built on first use.
  const Program& variant(const GlFunctions& gl, int shading, int color_source);
  const Program& depth_program(const GlFunctions& gl);
  void set_transform(const GlFunctions& gl, const Program& p, const SceneCamera& camera,
                     const cv::Matx44d& world_from_model);

  std::map<int, Program> variants_;
  Program depth_;
};

}  // namespace gridlight::detail

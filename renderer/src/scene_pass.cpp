#include "scene_pass.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "gridlight/geometry/gl_camera.hpp"
#include "shader_program.hpp"
#include "shader_sources.hpp"

namespace gridlight::detail {
namespace {

std::array<float, 9> normal_matrix(const cv::Matx44d& model_view) {
  const cv::Matx33d linear(model_view(0, 0), model_view(0, 1), model_view(0, 2), model_view(1, 0), model_view(1, 1),
                           model_view(1, 2), model_view(2, 0), model_view(2, 1), model_view(2, 2));
  // Inverse transpose keeps normals perpendicular under non-uniform scale.
  const cv::Matx33d n = linear.inv().t();
  std::array<float, 9> out{};
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) out[c * 3 + r] = static_cast<float>(n(r, c));
  }
  return out;
}

int shading_code(Shading s) {
  switch (s) {
    case Shading::kUnlit: return 0;
    case Shading::kLambert: return 1;
    case Shading::kPhong: return 2;
  }
  return 1;
}

int color_code(ColorSource c) {
  switch (c) {
    case ColorSource::kVertex: return 1;
    case ColorSource::kTexture: return 2;
    default: return 0;
  }
}

// Grows `lo`/`hi` (window pixels) by the projection of a box; false when a corner is at or
// behind the camera plane, where the projection is unbounded.
bool add_projected_box(const cv::Matx44d& clip_from_model, const cv::Vec3f& box_min, const cv::Vec3f& box_max,
                       cv::Size viewport, cv::Vec2d& lo, cv::Vec2d& hi) {
  for (int corner = 0; corner < 8; ++corner) {
    const cv::Vec4d p(corner & 1 ? box_max[0] : box_min[0], corner & 2 ? box_max[1] : box_min[1],
                      corner & 4 ? box_max[2] : box_min[2], 1.0);
    const cv::Vec4d clip = clip_from_model * p;
    // Nearer than 1e-9 (or NaN) counts as behind: the division would blow up.
    if (!(clip[3] > 1e-9)) return false;
    for (int k = 0; k < 2; ++k) {
      const double size = k == 0 ? viewport.width : viewport.height;
      const double window = (clip[k] / clip[3] * 0.5 + 0.5) * size;
      lo[k] = std::min(lo[k], window);
      hi[k] = std::max(hi[k], window);
    }
  }
  return true;
}

bool add_projected_boxes(const cv::Matx44d& clip_from_model, const VertexBounds& bounds, cv::Size viewport,
                         cv::Vec2d& lo, cv::Vec2d& hi) {
  for (size_t b = 0; b < bounds.min_corners.size(); ++b) {
    if (!add_projected_box(clip_from_model, bounds.min_corners[b], bounds.max_corners[b], viewport, lo, hi)) {
      return false;
    }
  }
  return true;
}

}  // namespace

VertexBounds VertexBounds::of(const std::vector<cv::Vec3f>& vertices) {
  VertexBounds out;
  const size_t run = std::max<size_t>(1, (vertices.size() + 255) / 256);
  for (size_t begin = 0; begin < vertices.size(); begin += run) {
    const size_t end = std::min(vertices.size(), begin + run);
    cv::Vec3f lo = vertices[begin], hi = vertices[begin];
    for (size_t i = begin + 1; i < end; ++i) {
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], vertices[i][k]);
        hi[k] = std::max(hi[k], vertices[i][k]);
      }
    }
    out.min_corners.push_back(lo);
    out.max_corners.push_back(hi);
  }
  return out;
}

cv::Rect content_window_bounds(const SceneCamera& camera, const std::map<ObjectId, SceneObject>& objects,
                               const Occluder& occluder, OccluderView view, cv::Size viewport) {
  const cv::Rect whole(0, 0, viewport.width, viewport.height);
  const double inf = std::numeric_limits<double>::infinity();
  cv::Vec2d lo(inf, inf), hi(-inf, -inf);
  const cv::Matx44d clip_from_world = camera.projection * camera.view;
  for (const auto& [id, object] : objects) {
    if (!object.visible) continue;
    if (!add_projected_boxes(clip_from_world * object.world_from_model, object.bounds, viewport, lo, hi)) {
      return whole;
    }
  }
  if (occluder.present() && view != OccluderView::kHidden &&
      !add_projected_boxes(clip_from_world * occluder.world_from_scan, occluder.bounds, viewport, lo, hi)) {
    return whole;
  }
  if (!(lo[0] <= hi[0]) || !(lo[1] <= hi[1])) return {};
  // Two pixels of margin: one for pixels whose samples the projected outline only grazes, one for
  // the float rounding of the GPU's transform against this double-precision one (and line width).
  const double margin = 2.0;
  const double x0 = std::max(0.0, std::floor(lo[0] - margin)), y0 = std::max(0.0, std::floor(lo[1] - margin));
  const double x1 = std::min<double>(viewport.width, std::ceil(hi[0] + margin));
  const double y1 = std::min<double>(viewport.height, std::ceil(hi[1] + margin));
  if (x1 <= x0 || y1 <= y0) return {};
  return cv::Rect(static_cast<int>(x0), static_cast<int>(y0), static_cast<int>(x1 - x0), static_cast<int>(y1 - y0));
}

ScenePass::Program ScenePass::locate(const GlFunctions& gl, GLuint id) {
  Program p;
  p.id = id;
  p.model_view = gl.GetUniformLocation(id, "u_model_view");
  p.projection = gl.GetUniformLocation(id, "u_projection");
  p.normal_matrix = gl.GetUniformLocation(id, "u_normal_matrix");
  p.color = gl.GetUniformLocation(id, "u_color");
  p.texture = gl.GetUniformLocation(id, "u_texture");
  p.light_direction = gl.GetUniformLocation(id, "u_light_direction");
  p.ambient = gl.GetUniformLocation(id, "u_ambient");
  p.diffuse = gl.GetUniformLocation(id, "u_diffuse");
  p.specular = gl.GetUniformLocation(id, "u_specular");
  p.shininess = gl.GetUniformLocation(id, "u_shininess");
  p.two_sided = gl.GetUniformLocation(id, "u_two_sided");
  p.depth_range = gl.GetUniformLocation(id, "u_depth_range");
  return p;
}

// Programs are built on first use: a renderer that never draws an occluder never pays for its
// shader, and creating a renderer stays cheap (llvmpipe compiles each program on its first draw).
const ScenePass::Program& ScenePass::depth_program(const GlFunctions& gl) {
  if (depth_.id == 0) depth_ = locate(gl, build_program(gl, kMeshVertexShader, kDepthFragmentShader, "occluder depth"));
  return depth_;
}

const ScenePass::Program& ScenePass::variant(const GlFunctions& gl, int shading, int color_source) {
  const int key = shading * 4 + color_source;
  auto it = variants_.find(key);
  if (it != variants_.end()) return it->second;
  const std::string fragment = mesh_fragment_shader(shading, color_source);
  const GLuint id = build_program(gl, kMeshVertexShader, fragment.c_str(), "mesh");
  return variants_.emplace(key, locate(gl, id)).first->second;
}

void ScenePass::destroy(const GlFunctions& gl) {
  for (auto& [key, program] : variants_) gl.DeleteProgram(program.id);
  variants_.clear();
  if (depth_.id) gl.DeleteProgram(depth_.id);
  depth_ = {};
}

void ScenePass::set_transform(const GlFunctions& gl, const Program& p, const SceneCamera& camera,
                              const cv::Matx44d& world_from_model) {
  const cv::Matx44d model_view = camera.view * world_from_model;
  const GlMatrix mv = to_gl_matrix(model_view), proj = to_gl_matrix(camera.projection);
  gl.UniformMatrix4fv(p.model_view, 1, GL_FALSE, mv.data());
  gl.UniformMatrix4fv(p.projection, 1, GL_FALSE, proj.data());
  if (p.normal_matrix >= 0) {
    const auto n = normal_matrix(model_view);
    gl.UniformMatrix3fv(p.normal_matrix, 1, GL_FALSE, n.data());
  }
}

void ScenePass::draw_occluder_depth(const GlFunctions& gl, const SceneCamera& camera, const Occluder& occluder) {
  if (!occluder.present()) return;
  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LESS);
  gl.ColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
  const Program& p = depth_program(gl);
  gl.UseProgram(p.id);
  set_transform(gl, p, camera, occluder.world_from_scan);
  occluder.mesh.draw(gl);
  gl.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
}

void ScenePass::draw_objects(const GlFunctions& gl, const SceneCamera& camera,
                             const std::map<ObjectId, SceneObject>& objects, const Lighting& lighting) {
  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LESS);
  // The light is given in OpenCV camera axes; eye space is OpenGL's (y up, z backward).
  cv::Vec3d l = lighting.direction_in_camera;
  const double norm = cv::norm(l);
  l = norm > 0 ? l / norm : cv::Vec3d(0, 0, 1);
  gl.ActiveTexture(GL_TEXTURE0);
  for (const auto& [id, object] : objects) {
    if (!object.visible) continue;
    const Material& m = object.material;
    const Program& p = variant(gl, shading_code(m.shading), color_code(object.color_source));
    gl.UseProgram(p.id);
    set_transform(gl, p, camera, object.world_from_model);
    gl.Uniform3f(p.light_direction, static_cast<float>(l[0]), static_cast<float>(-l[1]), static_cast<float>(-l[2]));
    gl.Uniform1f(p.ambient, static_cast<float>(lighting.ambient));
    gl.Uniform1f(p.diffuse, static_cast<float>(lighting.diffuse));
    gl.Uniform1i(p.texture, 0);
    gl.Uniform3f(p.color, static_cast<float>(m.color[2] / 255.0), static_cast<float>(m.color[1] / 255.0),
                 static_cast<float>(m.color[0] / 255.0));
    gl.Uniform1f(p.specular, static_cast<float>(m.specular));
    gl.Uniform1f(p.shininess, static_cast<float>(m.shininess));
    gl.Uniform1i(p.two_sided, m.two_sided ? 1 : 0);
    gl.BindTexture(GL_TEXTURE_2D, object.texture.texture);
    if (m.cull_back_faces) {
      gl.Enable(GL_CULL_FACE);
      gl.CullFace(GL_BACK);
      gl.FrontFace(GL_CCW);
    }
    object.mesh.draw(gl);
    gl.Disable(GL_CULL_FACE);
  }
}

void ScenePass::draw_occluder_view(const GlFunctions& gl, const SceneCamera& camera, const Occluder& occluder,
                                   OccluderView view) {
  if (!occluder.present() || view == OccluderView::kHidden) return;
  gl.Enable(GL_DEPTH_TEST);
  // Same vertices, same transform: LEQUAL lets the surface pass against its own depth.
  gl.DepthFunc(GL_LEQUAL);
  if (view == OccluderView::kWireframe) {
    const Program& p = variant(gl, 0, 0);
    gl.UseProgram(p.id);
    set_transform(gl, p, camera, occluder.world_from_scan);
    gl.Uniform3f(p.color, 0.1f, 1.0f, 0.3f);
    // Lines are rasterised with other depths than the filled triangles they came from; pull them
    // forward so the scan's own depth does not hide half of its edges.
    gl.Enable(GL_POLYGON_OFFSET_LINE);
    gl.PolygonOffset(-1.0f, -1.0f);
    gl.PolygonMode(GL_FRONT_AND_BACK, GL_LINE);
    occluder.mesh.draw(gl);
    gl.PolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    gl.Disable(GL_POLYGON_OFFSET_LINE);
  } else {
    const double distance = cv::norm(occluder.centre_in_world - camera.camera_centre_in_world);
    const Program& p = variant(gl, 3, 0);
    gl.UseProgram(p.id);
    set_transform(gl, p, camera, occluder.world_from_scan);
    gl.Uniform2f(p.depth_range, static_cast<float>(std::max(0.0, distance - occluder.radius)),
                 static_cast<float>(distance + occluder.radius));
    occluder.mesh.draw(gl);
  }
  gl.DepthFunc(GL_LESS);
}

}  // namespace gridlight::detail

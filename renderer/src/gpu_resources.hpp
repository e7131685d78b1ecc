#pragma once
// GL objects the renderer owns. Plain structs with explicit destroy(): they are always released
// with the renderer's context current, which a destructor could not guarantee.

#include <opencv2/core.hpp>

#include "gl_functions.hpp"
#include "gridlight/mesh/triangle_mesh.hpp"

namespace gridlight::detail {

// A mesh in one interleaved vertex buffer: position, normal, colour (RGB8), uv.
struct GpuMesh {
  GLuint vao = 0, vbo = 0, ebo = 0;
  GLsizei index_count = 0;
  bool has_colors = false, has_uvs = false;

  // `mesh` must have passed TriangleMesh::check() and have normals.
  void upload(const GlFunctions& gl, const TriangleMesh& mesh);
  void draw(const GlFunctions& gl) const;
  void destroy(const GlFunctions& gl);
};

// An 8-bit image texture (CV_8UC1, CV_8UC3 BGR, CV_8UC4 BGRA), sampled as RGB(A). Re-uploads in
// place when the size and type stay the same, which is the per-frame case for the background.
struct GpuImage {
  GLuint texture = 0;
  cv::Size size;
  int type = -1;
  cv::Mat bgra;  // scratch: 3-channel images go up as BGRA, the driver's native layout

  void upload(const GlFunctions& gl, const cv::Mat& image, bool mipmaps = false);
  void destroy(const GlFunctions& gl);
};

// A two-channel float map (CV_32FC2) sampled with texelFetch.
struct GpuMap {
  GLuint texture = 0;
  cv::Size size;
  void upload(const GlFunctions& gl, const cv::Mat& map);
  void destroy(const GlFunctions& gl);
};

// A framebuffer with an RGBA8 colour buffer and optionally a depth buffer. With samples > 1 both
// are multisampled; with `color_texture` the colour is a texture (GL_TEXTURE_2D, or
// GL_TEXTURE_2D_MULTISAMPLE with samples > 1) so later passes can sample it, otherwise a
// renderbuffer. Depth is always a renderbuffer.
struct Framebuffer {
  GLuint fbo = 0, color_rb = 0, color_tex = 0, depth_rb = 0;
  cv::Size size;
  int samples = 0;

  // Throws InvalidState when the driver cannot allocate it (incomplete or out of memory).
  void create(const GlFunctions& gl, cv::Size size, int samples, bool depth, bool color_texture);
  void destroy(const GlFunctions& gl);
  bool valid() const { return fbo != 0; }
};

}  // namespace gridlight::detail

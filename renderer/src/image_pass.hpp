#pragma once
// Full-screen pass that draws an image into the bound framebuffer, either scaled to it or through
// a per-pixel map (undistorting the background, or warping pinhole content into the distorted
// frame).

#include <opencv2/core.hpp>

#include "gl_functions.hpp"

namespace gridlight::detail {

class ImagePass {
 public:
  void destroy(const GlFunctions& gl);

  struct Source {
    GLuint texture = 0;
    cv::Size size;
    bool bottom_up = false;  // GL-rendered images have row 0 at the bottom
  };
  // Draws `source` over the whole viewport of `output_size`. `map` (0: none) is a GpuMap texture
  // of output_size; `outside` (RGBA 0..1) fills pixels whose source lies outside the image.
  void draw(const GlFunctions& gl, const Source& source, GLuint map, cv::Size output_size, const cv::Vec4f& outside);
  // Blends a multisampled colour texture of the viewport's size, drawn over transparent black,
  // over the bound framebuffer pixel for pixel (premultiplied alpha). Only the scissor box, if
  // the caller set one, is touched.
  void composite_multisample(const GlFunctions& gl, GLuint texture, int samples);

 private:
  // Programs are built on first use (see ScenePass).
  void build_general(const GlFunctions& gl);
  void build_copy(const GlFunctions& gl);
  void build_resolve(const GlFunctions& gl, int samples);
  GLuint program_ = 0, copy_program_ = 0, resolve_program_ = 0, vao_ = 0;
  int resolve_samples_ = 0;
  GLint u_copy_image_ = -1, u_resolve_content_ = -1;
  GLint u_image_ = -1, u_map_ = -1, u_use_map_ = -1, u_bottom_up_ = -1, u_output_size_ = -1, u_source_size_ = -1,
        u_outside_ = -1;
};

}  // namespace gridlight::detail

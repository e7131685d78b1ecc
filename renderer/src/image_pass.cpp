#include "image_pass.hpp"

#include <string>

#include "shader_program.hpp"
#include "shader_sources.hpp"

namespace gridlight::detail {

void ImagePass::build_general(const GlFunctions& gl) {
  program_ = build_program(gl, kImageVertexShader, kImageFragmentShader, "image");
  u_image_ = gl.GetUniformLocation(program_, "u_image");
  u_map_ = gl.GetUniformLocation(program_, "u_map");
  u_use_map_ = gl.GetUniformLocation(program_, "u_use_map");
  u_bottom_up_ = gl.GetUniformLocation(program_, "u_source_bottom_up");
  u_output_size_ = gl.GetUniformLocation(program_, "u_output_size");
  u_source_size_ = gl.GetUniformLocation(program_, "u_source_size");
  u_outside_ = gl.GetUniformLocation(program_, "u_outside");
}

void ImagePass::build_copy(const GlFunctions& gl) {
  copy_program_ = build_program(gl, kImageCopyVertexShader, kImageCopyFragmentShader, "image copy");
  u_copy_image_ = gl.GetUniformLocation(copy_program_, "u_image");
}

void ImagePass::build_resolve(const GlFunctions& gl, int samples) {
  if (resolve_program_) gl.DeleteProgram(resolve_program_);
  resolve_program_ = 0;
  const std::string fragment = resolve_fragment_shader(samples);
  resolve_program_ = build_program(gl, kImageVertexShader, fragment.c_str(), "multisample composite");
  resolve_samples_ = samples;
  u_resolve_content_ = gl.GetUniformLocation(resolve_program_, "u_content");
}

void ImagePass::destroy(const GlFunctions& gl) {
  if (program_) gl.DeleteProgram(program_);
  if (copy_program_) gl.DeleteProgram(copy_program_);
  if (resolve_program_) gl.DeleteProgram(resolve_program_);
  if (vao_) gl.DeleteVertexArrays(1, &vao_);
  program_ = copy_program_ = resolve_program_ = vao_ = 0;
  resolve_samples_ = 0;
}

void ImagePass::composite_multisample(const GlFunctions& gl, GLuint texture, int samples) {
  if (vao_ == 0) gl.GenVertexArrays(1, &vao_);
  if (resolve_program_ == 0 || resolve_samples_ != samples) build_resolve(gl, samples);
  gl.Disable(GL_DEPTH_TEST);
  gl.DepthMask(GL_FALSE);
  gl.Enable(GL_BLEND);
  gl.BlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  gl.BindVertexArray(vao_);
  gl.ActiveTexture(GL_TEXTURE0);
  gl.BindTexture(GL_TEXTURE_2D_MULTISAMPLE, texture);
  gl.UseProgram(resolve_program_);
  gl.Uniform1i(u_resolve_content_, 0);
  gl.DrawArrays(GL_TRIANGLES, 0, 3);
  gl.BindTexture(GL_TEXTURE_2D_MULTISAMPLE, 0);
  gl.Disable(GL_BLEND);
  gl.DepthMask(GL_TRUE);
}

void ImagePass::draw(const GlFunctions& gl, const Source& source, GLuint map, cv::Size output_size,
                     const cv::Vec4f& outside) {
  // Core profile draws nothing without a bound vertex array, even one with no attributes.
  if (vao_ == 0) gl.GenVertexArrays(1, &vao_);
  gl.Disable(GL_DEPTH_TEST);
  gl.DepthMask(GL_FALSE);
  gl.BindVertexArray(vao_);
  gl.ActiveTexture(GL_TEXTURE0);
  gl.BindTexture(GL_TEXTURE_2D, source.texture);
  if (map == 0 && !source.bottom_up) {
    // Same size: every output pixel centre is a texel centre, so nearest gives what linear
    // would, cheaper. Scaled: linear.
    const GLint filter = source.size == output_size ? GL_NEAREST : GL_LINEAR;
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter);
    if (copy_program_ == 0) build_copy(gl);
    gl.UseProgram(copy_program_);
    gl.Uniform1i(u_copy_image_, 0);
    gl.DrawArrays(GL_TRIANGLES, 0, 3);
    gl.DepthMask(GL_TRUE);
    return;
  }
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  if (program_ == 0) build_general(gl);
  gl.UseProgram(program_);
  gl.Uniform1i(u_image_, 0);
  gl.ActiveTexture(GL_TEXTURE1);
  gl.BindTexture(GL_TEXTURE_2D, map);
  gl.Uniform1i(u_map_, 1);
  gl.ActiveTexture(GL_TEXTURE0);
  gl.Uniform1i(u_use_map_, map != 0 ? 1 : 0);
  gl.Uniform1i(u_bottom_up_, source.bottom_up ? 1 : 0);
  gl.Uniform2f(u_output_size_, static_cast<float>(output_size.width), static_cast<float>(output_size.height));
  gl.Uniform2f(u_source_size_, static_cast<float>(source.size.width), static_cast<float>(source.size.height));
  gl.Uniform4f(u_outside_, outside[0], outside[1], outside[2], outside[3]);
  gl.DrawArrays(GL_TRIANGLES, 0, 3);
  gl.DepthMask(GL_TRUE);
}

}  // namespace gridlight::detail

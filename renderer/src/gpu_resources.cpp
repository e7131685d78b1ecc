#include "gpu_resources.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "gridlight/core/error.hpp"

namespace gridlight::detail {
namespace {

struct Vertex {
  float position[3];
  float normal[3];
  std::uint8_t color[4];
  float uv[2];
};
static_assert(sizeof(Vertex) == 36, "vertex layout is what the attribute pointers say");

void set_unpack(const GlFunctions& gl, const cv::Mat& image) {
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  gl.PixelStorei(GL_UNPACK_ROW_LENGTH, static_cast<GLint>(image.step[0] / image.elemSize()));
}

}  // namespace

void GpuMesh::upload(const GlFunctions& gl, const TriangleMesh& mesh) {
  has_colors = !mesh.colors.empty();
  has_uvs = !mesh.uvs.empty();
  std::vector<Vertex> vertices(mesh.vertices.size());
  for (size_t i = 0; i < vertices.size(); ++i) {
    Vertex& v = vertices[i];
    for (int k = 0; k < 3; ++k) {
      v.position[k] = mesh.vertices[i][k];
      v.normal[k] = mesh.normals[i][k];
    }
    if (has_colors) {
      // TriangleMesh colours are BGR; the shaders work in RGB.
      v.color[0] = mesh.colors[i][2];
      v.color[1] = mesh.colors[i][1];
      v.color[2] = mesh.colors[i][0];
    } else {
      v.color[0] = v.color[1] = v.color[2] = 255;
    }
    v.color[3] = 255;
    v.uv[0] = has_uvs ? mesh.uvs[i][0] : 0.0f;
    v.uv[1] = has_uvs ? mesh.uvs[i][1] : 0.0f;
  }
  std::vector<GLuint> indices;
  indices.reserve(mesh.triangles.size() * 3);
  for (const cv::Vec3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) indices.push_back(static_cast<GLuint>(t[k]));
  }
  index_count = static_cast<GLsizei>(indices.size());

  gl.GenVertexArrays(1, &vao);
  gl.BindVertexArray(vao);
  gl.GenBuffers(1, &vbo);
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(Vertex)), vertices.data(),
                GL_STATIC_DRAW);
  gl.GenBuffers(1, &ebo);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo);
  gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices.size() * sizeof(GLuint)), indices.data(),
                GL_STATIC_DRAW);
  const auto stride = static_cast<GLsizei>(sizeof(Vertex));
  gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(Vertex, position)));
  gl.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(Vertex, normal)));
  gl.VertexAttribPointer(2, 3, GL_UNSIGNED_BYTE, GL_TRUE, stride, reinterpret_cast<void*>(offsetof(Vertex, color)));
  gl.VertexAttribPointer(3, 2, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(Vertex, uv)));
  for (GLuint a = 0; a < 4; ++a) gl.EnableVertexAttribArray(a);
  gl.BindVertexArray(0);
  check_gl(gl, "uploading a mesh");
}

void GpuMesh::draw(const GlFunctions& gl) const {
  gl.BindVertexArray(vao);
  gl.DrawElements(GL_TRIANGLES, index_count, GL_UNSIGNED_INT, nullptr);
}

void GpuMesh::destroy(const GlFunctions& gl) {
  if (ebo) gl.DeleteBuffers(1, &ebo);
  if (vbo) gl.DeleteBuffers(1, &vbo);
  if (vao) gl.DeleteVertexArrays(1, &vao);
  vao = vbo = ebo = 0;
  index_count = 0;
}

void GpuImage::upload(const GlFunctions& gl, const cv::Mat& input, bool mipmaps) {
  if (input.type() != CV_8UC1 && input.type() != CV_8UC3 && input.type() != CV_8UC4) {
    throw InvalidArgument("image type must be CV_8UC1, CV_8UC3 or CV_8UC4");
  }
  // Packed 3-byte BGR makes Mesa convert pixel by pixel; OpenCV's SIMD conversion to BGRA and a
  // BGRA upload (llvmpipe's own layout) is several times cheaper per camera frame.
  const cv::Mat* source = &input;
  if (input.type() == CV_8UC3) {
    cv::cvtColor(input, bgra, cv::COLOR_BGR2BGRA);
    source = &bgra;
  }
  const cv::Mat& image = *source;
  const GLenum format = image.type() == CV_8UC1 ? GL_RED : GL_BGRA;
  set_unpack(gl, image);
  if (texture == 0) gl.GenTextures(1, &texture);
  gl.BindTexture(GL_TEXTURE_2D, texture);
  if (image.size() == size && image.type() == type) {
    gl.TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, image.cols, image.rows, format, GL_UNSIGNED_BYTE, image.data);
  } else {
    const GLint internal = image.type() == CV_8UC1 ? GL_R8 : GL_RGBA8;
    gl.TexImage2D(GL_TEXTURE_2D, 0, internal, image.cols, image.rows, 0, format, GL_UNSIGNED_BYTE, image.data);
    size = image.size();
    type = image.type();
    // Grey images read as grey, not red; the swizzle stays with the texture, so reset it for
    // colour images that replace a grey one.
    const bool grey = image.type() == CV_8UC1;
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_SWIZZLE_G, grey ? GL_RED : GL_GREEN);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_SWIZZLE_B, grey ? GL_RED : GL_BLUE);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, mipmaps ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR);
  }
  if (mipmaps) gl.GenerateMipmap(GL_TEXTURE_2D);
  gl.PixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  check_gl(gl, "uploading an image texture");
}

void GpuImage::destroy(const GlFunctions& gl) {
  if (texture) gl.DeleteTextures(1, &texture);
  texture = 0;
  size = cv::Size();
  type = -1;
}

void GpuMap::upload(const GlFunctions& gl, const cv::Mat& map) {
  CV_Assert(map.type() == CV_32FC2);
  set_unpack(gl, map);
  if (texture == 0) gl.GenTextures(1, &texture);
  gl.BindTexture(GL_TEXTURE_2D, texture);
  gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RG32F, map.cols, map.rows, 0, GL_RG, GL_FLOAT, map.data);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  gl.PixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  size = map.size();
  check_gl(gl, "uploading a distortion map");
}

void GpuMap::destroy(const GlFunctions& gl) {
  if (texture) gl.DeleteTextures(1, &texture);
  texture = 0;
  size = cv::Size();
}

void Framebuffer::create(const GlFunctions& gl, cv::Size new_size, int new_samples, bool depth, bool color_texture) {
  destroy(gl);
  size = new_size;
  samples = new_samples > 1 ? new_samples : 0;
  gl.GenFramebuffers(1, &fbo);
  gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
  if (color_texture && samples > 0) {
    // Fixed sample locations: the depth renderbuffer has them implicitly, and a framebuffer
    // mixing the two is complete only if the texture has them too.
    gl.GenTextures(1, &color_tex);
    gl.BindTexture(GL_TEXTURE_2D_MULTISAMPLE, color_tex);
    gl.TexImage2DMultisample(GL_TEXTURE_2D_MULTISAMPLE, samples, GL_RGBA8, size.width, size.height, GL_TRUE);
    gl.BindTexture(GL_TEXTURE_2D_MULTISAMPLE, 0);
    gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D_MULTISAMPLE, color_tex, 0);
  } else if (color_texture) {
    gl.GenTextures(1, &color_tex);
    gl.BindTexture(GL_TEXTURE_2D, color_tex);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, size.width, size.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color_tex, 0);
  } else {
    gl.GenRenderbuffers(1, &color_rb);
    gl.BindRenderbuffer(GL_RENDERBUFFER, color_rb);
    gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, size.width, size.height);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_rb);
  }
  if (depth) {
    gl.GenRenderbuffers(1, &depth_rb);
    gl.BindRenderbuffer(GL_RENDERBUFFER, depth_rb);
    gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, size.width, size.height);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb);
  }
  const GLenum error = gl.GetError();
  const GLenum status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
  gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  if (error != GL_NO_ERROR || status != GL_FRAMEBUFFER_COMPLETE) {
    destroy(gl);
    throw InvalidState("cannot allocate a " + std::to_string(new_size.width) + "x" + std::to_string(new_size.height) +
                       " framebuffer with " + std::to_string(new_samples) + " samples (" +
                       (error != GL_NO_ERROR ? gl_error_name(error) : "framebuffer incomplete") + ")");
  }
}

void Framebuffer::destroy(const GlFunctions& gl) {
  if (fbo) gl.DeleteFramebuffers(1, &fbo);
  if (color_rb) gl.DeleteRenderbuffers(1, &color_rb);
  if (color_tex) gl.DeleteTextures(1, &color_tex);
  if (depth_rb) gl.DeleteRenderbuffers(1, &depth_rb);
  fbo = color_rb = color_tex = depth_rb = 0;
  size = cv::Size();
  samples = 0;
}

}  // namespace gridlight::detail

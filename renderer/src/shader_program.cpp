#include "shader_program.hpp"

#include <string>
#include <vector>

#include "gridlight/core/error.hpp"

namespace gridlight::detail {
namespace {

GLuint compile(const GlFunctions& gl, GLenum type, const char* source, const char* name) {
  GLuint shader = gl.CreateShader(type);
  gl.ShaderSource(shader, 1, &source, nullptr);
  gl.CompileShader(shader);
  GLint ok = GL_FALSE;
  gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    gl.GetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::vector<char> log(static_cast<size_t>(length > 1 ? length : 1), '\0');
    gl.GetShaderInfoLog(shader, static_cast<GLsizei>(log.size()), nullptr, log.data());
    gl.DeleteShader(shader);
    throw InvalidState(std::string(name) + (type == GL_VERTEX_SHADER ? " vertex" : " fragment") +
                       " shader does not compile: " + log.data());
  }
  return shader;
}

}  // namespace

GLuint build_program(const GlFunctions& gl, const char* vertex_source, const char* fragment_source,
                     const char* name) {
  const GLuint vs = compile(gl, GL_VERTEX_SHADER, vertex_source, name);
  GLuint fs = 0;
  try {
    fs = compile(gl, GL_FRAGMENT_SHADER, fragment_source, name);
  } catch (...) {
    gl.DeleteShader(vs);
    throw;
  }
  const GLuint program = gl.CreateProgram();
  gl.AttachShader(program, vs);
  gl.AttachShader(program, fs);
  gl.LinkProgram(program);
  // Shaders are flagged for deletion now and go away with the program.
  gl.DeleteShader(vs);
  gl.DeleteShader(fs);
  GLint ok = GL_FALSE;
  gl.GetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    gl.GetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
    std::vector<char> log(static_cast<size_t>(length > 1 ? length : 1), '\0');
    gl.GetProgramInfoLog(program, static_cast<GLsizei>(log.size()), nullptr, log.data());
    gl.DeleteProgram(program);
    throw InvalidState(std::string(name) + " program does not link: " + log.data());
  }
  return program;
}

}  // namespace gridlight::detail

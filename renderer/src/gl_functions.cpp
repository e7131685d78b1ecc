#include "gl_functions.hpp"

#include <string>

#include "gridlight/core/error.hpp"
#include "gridlight/renderer/gl_platform.hpp"

namespace gridlight::detail {

void GlFunctions::load(GlPlatform& platform) {
#define GRIDLIGHT_GL_LOAD(fn_type, fn)                                                           \
  fn = reinterpret_cast<fn_type>(platform.get_proc_address("gl" #fn));                          \
  if (fn == nullptr) {                                                                          \
    throw InvalidState(platform.name() + ": OpenGL function gl" #fn " is not available in this context"); \
  }
  GRIDLIGHT_GL_FUNCTIONS(GRIDLIGHT_GL_LOAD)
#undef GRIDLIGHT_GL_LOAD
}

const char* gl_error_name(GLenum error) {
  switch (error) {
    case GL_NO_ERROR: return "GL_NO_ERROR";
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    default: return "unknown GL error";
  }
}

void check_gl(const GlFunctions& gl, const char* what) {
  const GLenum error = gl.GetError();
  if (error == GL_NO_ERROR) return;
  // Drain the queue so one failure is not reported again by the next check.
  for (int i = 0; i < 16 && gl.GetError() != GL_NO_ERROR; ++i) {
  }
  throw InvalidState(std::string("OpenGL error ") + gl_error_name(error) + " while " + what);
}

}  // namespace gridlight::detail

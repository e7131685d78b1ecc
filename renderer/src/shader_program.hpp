#pragma once
// Compiling and linking GLSL, with the driver's log in the exception when it fails.

#include "gl_functions.hpp"

namespace gridlight::detail {

// Returns the linked program; throws InvalidState("<name> shader: <driver log>") on failure.
GLuint build_program(const GlFunctions& gl, const char* vertex_source, const char* fragment_source,
                     const char* name);

}  // namespace gridlight::detail

#pragma once
// The concrete platforms behind create_gl_platform. Each opener either returns a platform whose
// context exists (not yet checked for GL 3.3) or throws InvalidState saying what failed.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "gridlight/renderer/gl_platform.hpp"

namespace gridlight::detail {

std::unique_ptr<GlPlatform> open_egl_surfaceless();
std::unique_ptr<GlPlatform> open_egl_device();
std::unique_ptr<GlPlatform> open_osmesa();

struct PlatformCandidate {
  std::string name;
  std::function<std::unique_ptr<GlPlatform>()> open;
};

// Returns the first candidate that opens and gives an OpenGL >= 3.3 core context. Otherwise
// throws InvalidState: "no OpenGL 3.3 core context for backend '<requested>'; tried: <name>:
// <why>; <name>: <why>".
std::unique_ptr<GlPlatform> open_first_working(const std::vector<PlatformCandidate>& candidates,
                                               const std::string& requested);

}  // namespace gridlight::detail

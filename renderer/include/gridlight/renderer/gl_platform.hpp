#pragma once
// Where the renderer's OpenGL 3.3 core context comes from.
//
// The renderer never opens a window. It draws into its own framebuffer objects inside a context
// that a GlPlatform provides:
//  - egl-surfaceless: Mesa's EGL_MESA_platform_surfaceless (no display, no device node needed);
//  - egl-device:      EGL_EXT_platform_device, the first EGL device (a GPU, or Mesa's software
//                     device);
//  - osmesa:          Mesa's off-screen library (llvmpipe), the fallback where EGL is unusable;
//  - host:            a context the application already owns and keeps current (mobile apps,
//                     editors); the renderer only looks up functions through it.
// kAuto tries egl-surfaceless, egl-device, osmesa in that order (or what the environment variable
// GRIDLIGHT_GL_BACKEND names, e.g. "osmesa") and, when none gives a 3.3 core
// context, throws InvalidState naming every backend tried and why each failed.

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace gridlight {

enum class GlBackend { kAuto, kEgl, kEglSurfaceless, kEglDevice, kOsMesa };

// "auto", "egl" (surfaceless, then device), "egl-surfaceless", "egl-device", "osmesa".
// Throws InvalidArgument listing the accepted names.
GlBackend parse_gl_backend(const std::string& name);
const char* to_string(GlBackend backend);

using GlProc = void (*)();

// One OpenGL context and the means to use it. Implementations make the context current on the
// calling thread in make_current() and let go of it in release_current(); the renderer brackets
// every call with the two, so a renderer may move between threads (one thread at a time) and
// several renderers, even on different backends, may share a thread.
class GlPlatform {
 public:
  virtual ~GlPlatform() = default;
  // The backend that was opened ("egl-surfaceless", "egl-device", "osmesa", "host").
  virtual std::string name() const = 0;
  // Throws InvalidState when the context cannot be made current.
  virtual void make_current() = 0;
  virtual void release_current() = 0;
  // Address of a GL function (core or extension) for this context, nullptr when unknown.
  virtual GlProc get_proc_address(const char* function_name) = 0;
};

// Opens a context of the backend asked for (kAuto / kEgl try several, see above). Throws
// InvalidState, naming every backend tried and what failed, when none works.
std::unique_ptr<GlPlatform> create_gl_platform(GlBackend backend = GlBackend::kAuto);

// Wraps a context the host application created and keeps current on the thread that calls the
// renderer. make_current/release_current do nothing: the host owns the context. The renderer
// creates its own framebuffers in it and changes GL state (bound program, framebuffer,
// viewport, capabilities); the host re-establishes its own state after rendering.
std::unique_ptr<GlPlatform> make_host_gl_platform(std::function<GlProc(const char*)> get_proc_address,
                                                  std::string name = "host");

}  // namespace gridlight

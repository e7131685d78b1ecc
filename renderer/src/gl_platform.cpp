#include "gridlight/renderer/gl_platform.hpp"

#include <GL/glcorearb.h>

#include <cstdlib>
#include <string>

#include "gridlight/core/error.hpp"
#include "platform_backends.hpp"

namespace gridlight {
namespace {

class HostGlPlatform final : public GlPlatform {
 public:
  HostGlPlatform(std::function<GlProc(const char*)> get_proc_address, std::string name)
      : get_proc_address_(std::move(get_proc_address)), name_(std::move(name)) {}
  std::string name() const override { return name_; }
  void make_current() override {}
  void release_current() override {}
  GlProc get_proc_address(const char* function_name) override { return get_proc_address_(function_name); }

 private:
  std::function<GlProc(const char*)> get_proc_address_;
  std::string name_;
};

// An opened context is only useful if it really is 3.3 core or newer (OSMesa and some EGL
// drivers hand out older versions instead of failing).
void check_version(GlPlatform& platform) {
  auto get_integer = reinterpret_cast<PFNGLGETINTEGERVPROC>(platform.get_proc_address("glGetIntegerv"));
  auto get_string = reinterpret_cast<PFNGLGETSTRINGPROC>(platform.get_proc_address("glGetString"));
  if (get_integer == nullptr || get_string == nullptr) throw InvalidState("glGetIntegerv/glGetString not found");
  platform.make_current();
  GLint major = 0, minor = 0;
  get_integer(GL_MAJOR_VERSION, &major);
  get_integer(GL_MINOR_VERSION, &minor);
  const auto* version = reinterpret_cast<const char*>(get_string(GL_VERSION));
  platform.release_current();
  if (major * 10 + minor < 33) {
    throw InvalidState(std::string("context is OpenGL ") + (version ? version : "?") + ", 3.3 core is needed");
  }
}

}  // namespace

GlBackend parse_gl_backend(const std::string& name) {
  if (name == "auto") return GlBackend::kAuto;
  if (name == "egl") return GlBackend::kEgl;
  if (name == "egl-surfaceless") return GlBackend::kEglSurfaceless;
  if (name == "egl-device") return GlBackend::kEglDevice;
  if (name == "osmesa") return GlBackend::kOsMesa;
  throw InvalidArgument("unknown OpenGL backend '" + name +
                        "': expected auto, egl, egl-surfaceless, egl-device or osmesa");
}

const char* to_string(GlBackend backend) {
  switch (backend) {
    case GlBackend::kAuto: return "auto";
    case GlBackend::kEgl: return "egl";
    case GlBackend::kEglSurfaceless: return "egl-surfaceless";
    case GlBackend::kEglDevice: return "egl-device";
    case GlBackend::kOsMesa: return "osmesa";
  }
  return "?";
}

std::unique_ptr<GlPlatform> create_gl_platform(GlBackend backend) {
  using detail::PlatformCandidate;
  const PlatformCandidate surfaceless{"egl-surfaceless", detail::open_egl_surfaceless};
  const PlatformCandidate device{"egl-device", detail::open_egl_device};
  const PlatformCandidate osmesa{"osmesa", detail::open_osmesa};
  // GRIDLIGHT_GL_BACKEND lets a deployment pin the backend without code changes (as
  // LIBGL_ALWAYS_SOFTWARE does for Mesa); it only applies when the code asked for "auto".
  if (backend == GlBackend::kAuto) {
    if (const char* forced = std::getenv("GRIDLIGHT_GL_BACKEND"); forced != nullptr && *forced != '\0') {
      backend = parse_gl_backend(forced);
      if (backend != GlBackend::kAuto) return create_gl_platform(backend);
    }
  }
  switch (backend) {
    case GlBackend::kAuto: return detail::open_first_working({surfaceless, device, osmesa}, "auto");
    case GlBackend::kEgl: return detail::open_first_working({surfaceless, device}, "egl");
    case GlBackend::kEglSurfaceless: return detail::open_first_working({surfaceless}, "egl-surfaceless");
    case GlBackend::kEglDevice: return detail::open_first_working({device}, "egl-device");
    case GlBackend::kOsMesa: return detail::open_first_working({osmesa}, "osmesa");
  }
  throw InvalidArgument("unknown OpenGL backend");
}

std::unique_ptr<GlPlatform> make_host_gl_platform(std::function<GlProc(const char*)> get_proc_address,
                                                  std::string name) {
  if (!get_proc_address) throw InvalidArgument("host OpenGL platform: get_proc_address is empty");
  return std::make_unique<HostGlPlatform>(std::move(get_proc_address), std::move(name));
}

namespace detail {

std::unique_ptr<GlPlatform> open_first_working(const std::vector<PlatformCandidate>& candidates,
                                               const std::string& requested) {
  std::string failures;
  for (const auto& candidate : candidates) {
    try {
      auto platform = candidate.open();
      check_version(*platform);
      return platform;
    } catch (const Error& e) {
      // Openers name themselves in their messages; the version check does not.
      std::string why = e.what();
      if (why.rfind(candidate.name + ":", 0) != 0) why = candidate.name + ": " + why;
      failures += (failures.empty() ? "" : "; ") + why;
    }
  }
  throw InvalidState("no OpenGL 3.3 core context for backend '" + requested + "'; tried " + failures);
}

}  // namespace detail
}  // namespace gridlight

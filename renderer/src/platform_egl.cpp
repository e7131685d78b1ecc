// EGL without a window: a context made current with no surface (EGL_KHR_surfaceless_context);
// the renderer draws only into its own framebuffer objects.

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstring>
#include <set>
#include <mutex>
#include <string>

#include "gridlight/core/error.hpp"
#include "platform_backends.hpp"

namespace gridlight::detail {
namespace {

std::string egl_error_text() {
  const EGLint e = eglGetError();
  switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: return "EGL error 0x" + std::to_string(e);
  }
}

bool has_extension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  }
  return false;
}

// EGL hands out one EGLDisplay per native display, shared by every renderer in the process, and
// eglTerminate would end it for all of them (on every thread). So each display is initialised
// once and left to Mesa's exit handler: re-initialising costs ~40 ms (driver load) per renderer.
void initialize_once(EGLDisplay display, const std::string& name) {
  static std::mutex mutex;
  static std::set<EGLDisplay> initialized;
  std::lock_guard<std::mutex> lock(mutex);
  if (initialized.count(display)) return;
  EGLint major = 0, minor = 0;
  if (!eglInitialize(display, &major, &minor)) {
    throw InvalidState(name + ": eglInitialize failed (" + egl_error_text() + ")");
  }
  initialized.insert(display);
}

class EglPlatform final : public GlPlatform {
 public:
  EglPlatform(std::string name, EGLDisplay display) : name_(std::move(name)), display_(display) {
    initialize_once(display_, name_);
    create_context();
  }

  ~EglPlatform() override {
    if (eglGetCurrentContext() == context_) release_current();
    eglDestroyContext(display_, context_);
  }

  std::string name() const override { return name_; }

  void make_current() override {
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) {
      throw InvalidState(name_ + ": eglMakeCurrent failed (" + egl_error_text() + ")");
    }
  }

  void release_current() override { eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT); }

  GlProc get_proc_address(const char* function_name) override {
    return reinterpret_cast<GlProc>(eglGetProcAddress(function_name));
  }

 private:
  void create_context() {
    const char* extensions = eglQueryString(display_, EGL_EXTENSIONS);
    if (!has_extension(extensions, "EGL_KHR_surfaceless_context")) {
      throw InvalidState(name_ + ": the display lacks EGL_KHR_surfaceless_context");
    }
    if (!eglBindAPI(EGL_OPENGL_API)) throw InvalidState(name_ + ": desktop OpenGL is not offered (eglBindAPI failed)");
    EGLConfig config = EGL_NO_CONFIG_KHR;
    if (!has_extension(extensions, "EGL_KHR_no_config_context")) {
      const EGLint wanted[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, EGL_DONT_CARE, EGL_NONE};
      EGLint count = 0;
      if (!eglChooseConfig(display_, wanted, &config, 1, &count) || count == 0) {
        throw InvalidState(name_ + ": no EGL config renders OpenGL");
      }
    }
    const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                                 EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, attributes);
    if (context_ == EGL_NO_CONTEXT) {
      throw InvalidState(name_ + ": eglCreateContext for OpenGL 3.3 core failed (" + egl_error_text() + ")");
    }
  }

  std::string name_;
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
};

PFNEGLGETPLATFORMDISPLAYEXTPROC platform_display_function(const char* name) {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!has_extension(client, "EGL_EXT_platform_base")) {
    throw InvalidState(std::string(name) + ": EGL_EXT_platform_base is missing (libEGL too old or absent)");
  }
  auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_display == nullptr) throw InvalidState(std::string(name) + ": eglGetPlatformDisplayEXT not found");
  return get_display;
}

}  // namespace

std::unique_ptr<GlPlatform> open_egl_surfaceless() {
  const char* name = "egl-surfaceless";
  auto get_display = platform_display_function(name);
  if (!has_extension(eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS), "EGL_MESA_platform_surfaceless")) {
    throw InvalidState(std::string(name) + ": EGL_MESA_platform_surfaceless is not offered (not Mesa's EGL?)");
  }
  EGLDisplay display = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (display == EGL_NO_DISPLAY) throw InvalidState(std::string(name) + ": no display (" + egl_error_text() + ")");
  return std::make_unique<EglPlatform>(name, display);
}

std::unique_ptr<GlPlatform> open_egl_device() {
  const char* name = "egl-device";
  auto get_display = platform_display_function(name);
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!has_extension(client, "EGL_EXT_platform_device")) {
    throw InvalidState(std::string(name) + ": EGL_EXT_platform_device is not offered");
  }
  auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  if (query_devices == nullptr) throw InvalidState(std::string(name) + ": eglQueryDevicesEXT not found");
  EGLDeviceEXT devices[16];
  EGLint count = 0;
  if (!query_devices(16, devices, &count) || count == 0) {
    throw InvalidState(std::string(name) + ": no EGL devices (" + egl_error_text() + ")");
  }
  std::string failures;
  for (EGLint i = 0; i < count; ++i) {
    EGLDisplay display = get_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
    if (display == EGL_NO_DISPLAY) {
      failures += " device " + std::to_string(i) + ": no display (" + egl_error_text() + ");";
      continue;
    }
    try {
      return std::make_unique<EglPlatform>(name, display);
    } catch (const InvalidState& e) {
      failures += std::string(" device ") + std::to_string(i) + ": " + e.what() + ";";
    }
  }
  throw InvalidState(std::string(name) + ": " + std::to_string(count) + " device(s), none usable:" + failures);
}

}  // namespace gridlight::detail

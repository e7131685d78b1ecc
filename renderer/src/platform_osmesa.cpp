// Mesa's off-screen library. OSMesa wants a client buffer to be current; the renderer never draws
// into it (it draws into its own framebuffer objects), so a 1x1 one is enough.

#include <GL/osmesa.h>

#include <array>
#include <string>

#include "gridlight/core/error.hpp"
#include "platform_backends.hpp"

namespace gridlight::detail {
namespace {

class OsMesaPlatform final : public GlPlatform {
 public:
  OsMesaPlatform() {
    const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0,
                              OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                              OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    context_ = OSMesaCreateContextAttribs(attributes, nullptr);
    if (context_ == nullptr) throw InvalidState("osmesa: OSMesaCreateContextAttribs for OpenGL 3.3 core failed");
  }

  ~OsMesaPlatform() override {
    if (OSMesaGetCurrentContext() == context_) release_current();
    OSMesaDestroyContext(context_);
  }

  std::string name() const override { return "osmesa"; }

  void make_current() override {
    if (!OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, 1, 1)) {
      throw InvalidState("osmesa: OSMesaMakeCurrent failed");
    }
  }

  void release_current() override { OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0); }

  GlProc get_proc_address(const char* function_name) override {
    return reinterpret_cast<GlProc>(OSMesaGetProcAddress(function_name));
  }

 private:
  OSMesaContext context_ = nullptr;
  alignas(4) std::array<unsigned char, 4> buffer_{};
};

}  // namespace

std::unique_ptr<GlPlatform> open_osmesa() { return std::make_unique<OsMesaPlatform>(); }

}  // namespace gridlight::detail

// The OSMesa back-end (Mesa llvmpipe, no display). Removed from Mesa in 25.1: built only
// with LFSIM_WITH_OSMESA (docs/rendering.md, "Back-ends").
#include "render/gl_context.hpp"

#include <GL/osmesa.h>

#include <array>

namespace lfsim::sim::render {
namespace {

class OsMesaContext final : public GlContext {
 public:
  OsMesaContext() {
    const std::array<int, 11> attribs{OSMESA_FORMAT,  OSMESA_RGBA,         OSMESA_DEPTH_BITS,
                                      0,              OSMESA_PROFILE,      OSMESA_CORE_PROFILE,
                                      OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION,
                                      3,              0};
    ctx_ = OSMesaCreateContextAttribs(attribs.data(), nullptr);
    if (ctx_ == nullptr) throw BackendUnavailable("OSMesa: cannot create an OpenGL 3.3 core context");
    try {
      make_current();
      load("OSMesa", [](const char* name) { return OSMesaGetProcAddress(name); });
    } catch (...) {
      OSMesaDestroyContext(ctx_);
      throw;
    }
  }
  ~OsMesaContext() override { OSMesaDestroyContext(ctx_); }
  OsMesaContext(const OsMesaContext&) = delete;
  OsMesaContext& operator=(const OsMesaContext&) = delete;

  std::string backend() const override { return "osmesa"; }

 protected:
  void bind() override {
    // The window-system buffer is a dummy: all drawing goes to framebuffer objects.
    if (OSMesaMakeCurrent(ctx_, dummy_.data(), GL_UNSIGNED_BYTE, kDummy, kDummy) == 0) {
      throw BackendUnavailable("OSMesa: OSMesaMakeCurrent failed");
    }
  }

 private:
  static constexpr int kDummy = 4;
  OSMesaContext ctx_ = nullptr;
  std::array<unsigned char, kDummy * kDummy * 4> dummy_{};
};

}  // namespace

std::unique_ptr<GlContext> make_osmesa_context() { return std::make_unique<OsMesaContext>(); }

}  // namespace lfsim::sim::render

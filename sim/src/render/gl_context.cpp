#include "render/gl_context.hpp"

#include "render/gl.hpp"

#include <GL/osmesa.h>

#include <array>
#include <stdexcept>

// GCC says __SANITIZE_ADDRESS__, clang __has_feature(address_sanitizer).
#if defined(__SANITIZE_ADDRESS__)
#define LFSIM_GL_CONTEXT_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define LFSIM_GL_CONTEXT_ASAN 1
#endif
#endif

#if defined(LFSIM_GL_CONTEXT_ASAN)
// OSMesa keeps the buffer objects that OSMesaMakeCurrent creates in a global list and
// never frees them (Mesa 22.3); they are not ours to free. Every executable that draws
// links this file, so LeakSanitizer picks the suppression up without extra options.
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }
// Without this LeakSanitizer lists the suppressions it used on stderr at every exit, after
// the one line a failed command prints.
extern "C" const char* __lsan_default_options() { return "print_suppressions=0"; }
#endif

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
    if (ctx_ == nullptr) {
      throw std::runtime_error("OSMesa: cannot create an OpenGL 3.3 core context");
    }
    make_current();
  }
  ~OsMesaContext() override { OSMesaDestroyContext(ctx_); }
  OsMesaContext(const OsMesaContext&) = delete;
  OsMesaContext& operator=(const OsMesaContext&) = delete;

  void make_current() override {
    // Binding again costs a framebuffer validation; one renderer per thread is the
    // common case.
    if (OSMesaGetCurrentContext() == ctx_) return;
    // The window-system buffer is a dummy: all drawing goes to framebuffer objects.
    if (OSMesaMakeCurrent(ctx_, dummy_.data(), GL_UNSIGNED_BYTE, kDummy, kDummy) == 0) {
      throw std::runtime_error("OSMesa: OSMesaMakeCurrent failed");
    }
  }
  std::string backend() const override { return "osmesa"; }

 private:
  static constexpr int kDummy = 4;
  OSMesaContext ctx_ = nullptr;
  std::array<unsigned char, kDummy * kDummy * 4> dummy_{};
};

void check_fbo(const char* what) {
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    throw std::runtime_error(std::string("OpenGL: incomplete framebuffer (") + what + ", status " +
                             std::to_string(status) + ")");
  }
}

GLuint make_fbo(int w, int h, int samples, GLenum colour_format, GLuint& colour, GLuint& depth) {
  auto storage = [&](GLuint rb, GLenum format) {
    glBindRenderbuffer(GL_RENDERBUFFER, rb);
    if (samples > 1) {
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, format, w, h);
    } else {
      glRenderbufferStorage(GL_RENDERBUFFER, format, w, h);
    }
  };
  GLuint fbo = 0;
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glGenRenderbuffers(1, &colour);
  glGenRenderbuffers(1, &depth);
  storage(colour, colour_format);
  storage(depth, GL_DEPTH_COMPONENT24);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
  check_fbo(samples > 1 ? "multisampled colour" : "colour");
  return fbo;
}

}  // namespace

std::unique_ptr<GlContext> make_osmesa_context() { return std::make_unique<OsMesaContext>(); }

std::unique_ptr<GlContext> make_default_context() { return make_osmesa_context(); }

RenderTarget::RenderTarget(int width, int height, int samples)
    : width_(width), height_(height), samples_(samples) {
  GLint max_size = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  if (width > max_size || height > max_size) {
    throw std::invalid_argument("render target " + std::to_string(width) + "x" +
                                std::to_string(height) + " exceeds GL_MAX_RENDERBUFFER_SIZE " +
                                std::to_string(max_size));
  }
  if (samples_ > 1) ms_fbo_ = make_fbo(width, height, samples, GL_RGB32F, ms_colour_, ms_depth_);
  fbo_ = make_fbo(width, height, 1, GL_RGB32F, colour_, depth_);
  id_fbo_ = make_fbo(width, height, 1, GL_R8, id_, id_depth_);
}

RenderTarget::~RenderTarget() {
  const std::array<GLuint, 6> rbs{ms_colour_, ms_depth_, colour_, depth_, id_, id_depth_};
  for (GLuint rb : rbs) {
    if (rb != 0) glDeleteRenderbuffers(1, &rb);
  }
  const std::array<GLuint, 3> fbos{ms_fbo_, fbo_, id_fbo_};
  for (GLuint f : fbos) {
    if (f != 0) glDeleteFramebuffers(1, &f);
  }
}

void RenderTarget::bind_colour() const {
  glBindFramebuffer(GL_FRAMEBUFFER, samples_ > 1 ? ms_fbo_ : fbo_);
  glViewport(0, 0, width_, height_);
  glDisable(GL_SCISSOR_TEST);
}

void RenderTarget::bind_id(int x0, int y0, int x1, int y1) const {
  glBindFramebuffer(GL_FRAMEBUFFER, id_fbo_);
  glViewport(0, 0, width_, height_);
  glEnable(GL_SCISSOR_TEST);
  glScissor(x0, y0, x1 - x0, y1 - y0);
}

void RenderTarget::read_rgb(float* dst) const {
  if (samples_ > 1) {
    glDisable(GL_SCISSOR_TEST);  // blits are scissored
    glBindFramebuffer(GL_READ_FRAMEBUFFER, ms_fbo_);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo_);
    glBlitFramebuffer(0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadPixels(0, 0, width_, height_, GL_RGB, GL_FLOAT, dst);
}

void RenderTarget::read_id(int x0, int y0, int w, int h, unsigned char* dst) const {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, id_fbo_);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(x0, y0, w, h, GL_RED, GL_UNSIGNED_BYTE, dst);
}

}  // namespace lfsim::sim::render

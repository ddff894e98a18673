#include "render/gl_context.hpp"

#include "render/gl.hpp"
#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/sim/render/render_config.hpp"

#include "lfsim/sim/render/renderer.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdlib>
#include <mutex>
#include <thread>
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

namespace lfsim::sim {

const std::vector<std::string>& built_render_backends() {
  static const std::vector<std::string> built{
#if defined(LFSIM_HAVE_EGL)
      "egl",
#endif
#if defined(LFSIM_HAVE_OSMESA)
      "osmesa",
#endif
  };
  return built;
}

namespace {

std::mutex threads_mutex;
bool context_made = false;  // Mesa has read LP_NUM_THREADS: changing it is too late
RenderThreads threads_state;
bool threads_known = false;

// The environment's value as Mesa will see it, before lfsim has chosen (caller locks).
void observe_environment() {
  if (threads_known) return;
  threads_known = true;
  if (const char* v = std::getenv("LP_NUM_THREADS")) {
    threads_state.lp_num_threads = v;
    threads_state.chosen_by = "user";
  }
}

}  // namespace

nlohmann::json RenderThreads::to_json() const {
  return {{"lp_num_threads", lp_num_threads.empty() ? nlohmann::json(nullptr) : nlohmann::json(lp_num_threads)},
          {"chosen_by", chosen_by.empty() ? std::string("llvmpipe default") : chosen_by},
          {"reason", reason}};
}

RenderThreads choose_render_threads(int side_by_side) {
  choose_camera_threads(side_by_side);  // the camera model's threads follow the same use
  const std::lock_guard<std::mutex> lock(threads_mutex);
  observe_environment();
  if (context_made || !threads_state.chosen_by.empty()) return threads_state;
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  // One renderer on a few cores: llvmpipe's threads only fight the loop's own thread
  // (camera model, vision) for them; several renderers side by side already fill them.
  if (side_by_side > 1) {
    threads_state.reason = std::to_string(side_by_side).append(" renderers side by side");
  } else if (cores <= kFewCores) {
    threads_state.reason = std::string("one renderer on ").append(std::to_string(cores)).append(" cores");
  } else {
    return threads_state;  // one renderer with cores to spare: llvmpipe's default
  }
  static const std::string kZero = "0";
  ::setenv("LP_NUM_THREADS", kZero.c_str(), 1);
  threads_state.lp_num_threads = kZero;
  threads_state.chosen_by = std::string("lfsim");
  return threads_state;
}

RenderThreads render_threads() {
  const std::lock_guard<std::mutex> lock(threads_mutex);
  observe_environment();
  return threads_state;
}

namespace render {
namespace {

std::atomic<std::uint64_t> next_serial{1};
// The serial of the context this thread last made current (0: none). Our own record, not
// eglGetCurrentContext or OSMesaGetCurrentContext: each library knows only its own
// contexts, and making one current leaves the other's answer stale.
thread_local std::uint64_t current_serial = 0;

std::string built_backends_text() {
  std::string out;
  for (const std::string& b : built_render_backends()) out.append(out.empty() ? "" : ", ").append(b);
  return out.empty() ? std::string("none") : out;
}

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

GlContext::GlContext() : serial_(next_serial.fetch_add(1)) {}

GlContext::~GlContext() {
  if (current_serial == serial_) {
    current_serial = 0;
    current_gl_api = nullptr;
  }
}

void GlContext::make_current() {
  // Binding again costs a framebuffer validation; one renderer per thread is the
  // common case.
  if (current_serial == serial_) return;
  bind();
  current_serial = serial_;
  current_gl_api = &api_;
}

std::unique_ptr<GlContext> make_context(const std::string& backend) {
  {
    const std::lock_guard<std::mutex> lock(threads_mutex);
    observe_environment();  // what Mesa reads now is what render_threads() reports
    context_made = true;
  }
  // A back-end asked for by name that does not initialise: failed work, named.
  const auto named = [&](auto make) -> std::unique_ptr<GlContext> {
    try {
      return make();
    } catch (const BackendUnavailable& e) {
      throw BackendUnavailable(std::string("render.backend ").append(backend).append(": cannot initialise: ").append(e.what()));
    }
  };
#if defined(LFSIM_HAVE_EGL)
  if (backend == "egl") return named(make_egl_context);
#endif
#if defined(LFSIM_HAVE_OSMESA)
  if (backend == "osmesa") return named(make_osmesa_context);
#endif
  if (backend != "auto") {
    throw std::invalid_argument(std::string("render.backend: '")
                                    .append(backend)
                                    .append("' is not built into this lfsim (built: ")
                                    .append(built_backends_text())
                                    .append(")"));
  }
  std::string why;
#if defined(LFSIM_HAVE_EGL)
  try {
    return make_egl_context();
  } catch (const BackendUnavailable& e) {
    why = e.what();
  }
#endif
#if defined(LFSIM_HAVE_OSMESA)
  return make_osmesa_context();
#endif
  throw BackendUnavailable(std::string("render.backend auto: no back-end initialises (").append(why).append(")"));
}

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

}  // namespace render
}  // namespace lfsim::sim

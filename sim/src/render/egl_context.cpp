// The EGL back-end: a context without any surface (EGL_KHR_surfaceless_context) that draws
// into the renderer's framebuffer objects. The display is a GPU's EGL device where a
// driver offers one (EGL_EXT_platform_device), else Mesa's surfaceless platform
// (EGL_MESA_platform_surfaceless: llvmpipe, no display server, no /dev/dri);
// LFSIM_EGL_PLATFORM chooses (shared_display).
#include "render/gl_context.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace lfsim::sim::render {
namespace {

bool has_extension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    const bool starts = p == list || p[-1] == ' ';
    const bool ends = p[n] == '\0' || p[n] == ' ';
    if (starts && ends) return true;
  }
  return false;
}

std::string egl_error_text(const char* call) {
  char code[16];
  std::snprintf(code, sizeof code, "0x%04X", static_cast<unsigned>(eglGetError()));
  return std::string("EGL: ").append(call).append(" failed (error ").append(code).append(")");
}

// The first EGL device that initialises, Mesa's software device (llvmpipe) included only
// when `software`; EGL_NO_DISPLAY when none does.
EGLDisplay device_display(PFNEGLGETPLATFORMDISPLAYEXTPROC get_display, bool software) {
  const auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  const auto query_string =
      reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
  if (query_devices == nullptr || query_string == nullptr) return EGL_NO_DISPLAY;
  std::array<EGLDeviceEXT, 16> devices{};
  EGLint n = 0;
  if (query_devices(static_cast<EGLint>(devices.size()), devices.data(), &n) != EGL_TRUE) return EGL_NO_DISPLAY;
  for (EGLint i = 0; i < n; ++i) {
    const char* ext = query_string(devices[static_cast<std::size_t>(i)], EGL_EXTENSIONS);
    if (!software && has_extension(ext, "EGL_MESA_device_software")) continue;  // surfaceless is the same
    EGLDisplay d = get_display(EGL_PLATFORM_DEVICE_EXT, devices[static_cast<std::size_t>(i)], nullptr);
    if (d == EGL_NO_DISPLAY) continue;
    EGLint major = 0, minor = 0;
    if (eglInitialize(d, &major, &minor) == EGL_TRUE) return d;
  }
  return EGL_NO_DISPLAY;
}

// LFSIM_EGL_PLATFORM (docs/rendering.md, "Back-ends"): auto (unset or empty), device or
// surfaceless. Throws std::invalid_argument for any other value: bad input, not a back-end
// that fails to initialise (auto would fall back to OSMesa and hide it).
enum class EglPlatform { automatic, device, surfaceless };
EglPlatform egl_platform_asked() {
  const char* v = std::getenv("LFSIM_EGL_PLATFORM");
  const std::string s = v == nullptr ? "" : v;
  if (s.empty() || s == "auto") return EglPlatform::automatic;
  if (s == "device") return EglPlatform::device;
  if (s == "surfaceless") return EglPlatform::surfaceless;
  throw std::invalid_argument("LFSIM_EGL_PLATFORM: '" + s + "' unknown (allowed auto, device, surfaceless)");
}

struct SharedDisplay {
  EGLDisplay display = EGL_NO_DISPLAY;
  const char* platform = "";  // "device" | "surfaceless"
};

// The process's EGL display, initialised once and kept for the process's life: every
// renderer shares it, and eglTerminate would pull it from under the others. By default a
// GPU's EGL device where one initialises, else the surfaceless platform;
// LFSIM_EGL_PLATFORM=device takes the first device, Mesa's software one included, and
// =surfaceless never looks for one.
SharedDisplay shared_display() {
  static std::mutex mutex;
  static SharedDisplay shared;
  const std::lock_guard<std::mutex> lock(mutex);
  if (shared.display != EGL_NO_DISPLAY) return shared;
  const EglPlatform asked = egl_platform_asked();
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client == nullptr) throw BackendUnavailable("EGL: no client extensions (no EGL 1.5 / EGL_EXT_client_extensions)");
  const auto get_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_display == nullptr) throw BackendUnavailable("EGL: no eglGetPlatformDisplayEXT");
  EGLDisplay d = EGL_NO_DISPLAY;
  const char* platform = "device";
  if (asked != EglPlatform::surfaceless && has_extension(client, "EGL_EXT_platform_device")) {
    d = device_display(get_display, asked == EglPlatform::device);
  }
  if (d == EGL_NO_DISPLAY && asked == EglPlatform::device) {
    throw BackendUnavailable("EGL: LFSIM_EGL_PLATFORM=device, but no EGL device initialises");
  }
  if (d == EGL_NO_DISPLAY) {
    platform = "surfaceless";
    if (!has_extension(client, "EGL_MESA_platform_surfaceless")) {
      throw BackendUnavailable("EGL: neither a GPU device nor EGL_MESA_platform_surfaceless");
    }
    d = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (d == EGL_NO_DISPLAY) throw BackendUnavailable(egl_error_text("eglGetPlatformDisplayEXT(surfaceless)"));
    EGLint major = 0, minor = 0;
    if (eglInitialize(d, &major, &minor) != EGL_TRUE) throw BackendUnavailable(egl_error_text("eglInitialize"));
  }
  if (!has_extension(eglQueryString(d, EGL_EXTENSIONS), "EGL_KHR_surfaceless_context")) {
    throw BackendUnavailable("EGL: the display lacks EGL_KHR_surfaceless_context");
  }
  shared = {d, platform};
  return shared;
}

class EglContext final : public GlContext {
 public:
  EglContext() : EglContext(shared_display()) {}
  explicit EglContext(const SharedDisplay& shared) : display_(shared.display), platform_(shared.platform) {
    if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) throw BackendUnavailable(egl_error_text("eglBindAPI(EGL_OPENGL_API)"));
    // No surface is ever made, but a config must still name one: EGL_WINDOW_BIT, the
    // default, matches no config on the surfaceless platform.
    const std::array<EGLint, 5> config_attribs{EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                                               EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint n = 0;
    if (eglChooseConfig(display_, config_attribs.data(), &config, 1, &n) != EGL_TRUE || n < 1) {
      throw BackendUnavailable("EGL: no config renders OpenGL");
    }
    const std::array<EGLint, 7> context_attribs{EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                                                EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                                EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    ctx_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, context_attribs.data());
    if (ctx_ == EGL_NO_CONTEXT) throw BackendUnavailable("EGL: cannot create an OpenGL 3.3 core context");
    try {
      make_current();
      load("EGL", [](const char* name) { return eglGetProcAddress(name); });
    } catch (...) {
      release();
      throw;
    }
  }
  ~EglContext() override { release(); }
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  std::string backend() const override { return "egl"; }
  std::string platform() const override { return platform_; }

 protected:
  void bind() override {
    // EGL's own record may still name this context after another library (OSMesa) made
    // its context current on this thread: unbind first so that the bind really happens.
    if (eglGetCurrentContext() == ctx_) eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_) != EGL_TRUE) {
      throw BackendUnavailable(egl_error_text("eglMakeCurrent"));
    }
  }

 private:
  void release() {
    if (eglGetCurrentContext() == ctx_) eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, ctx_);
  }

  EGLDisplay display_;
  std::string platform_;
  EGLContext ctx_ = EGL_NO_CONTEXT;
};

}  // namespace

std::unique_ptr<GlContext> make_egl_context() { return std::make_unique<EglContext>(); }

}  // namespace lfsim::sim::render

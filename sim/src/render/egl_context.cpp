// The EGL back-end: a context without any surface (EGL_KHR_surfaceless_context) that draws
// into the renderer's framebuffer objects. The display is a GPU's EGL device where a
// driver offers one (EGL_EXT_platform_device), else Mesa's surfaceless platform
// (EGL_MESA_platform_surfaceless: llvmpipe, no display server, no /dev/dri).
#include "render/gl_context.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <array>
#include <cstdio>
#include <cstring>
#include <mutex>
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

// The first EGL device that is not Mesa's software device, or EGL_NO_DISPLAY.
EGLDisplay gpu_device_display(PFNEGLGETPLATFORMDISPLAYEXTPROC get_display) {
  const auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  const auto query_string =
      reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
  if (query_devices == nullptr || query_string == nullptr) return EGL_NO_DISPLAY;
  std::array<EGLDeviceEXT, 16> devices{};
  EGLint n = 0;
  if (query_devices(static_cast<EGLint>(devices.size()), devices.data(), &n) != EGL_TRUE) return EGL_NO_DISPLAY;
  for (EGLint i = 0; i < n; ++i) {
    const char* ext = query_string(devices[static_cast<std::size_t>(i)], EGL_EXTENSIONS);
    if (has_extension(ext, "EGL_MESA_device_software")) continue;  // llvmpipe: surfaceless is the same
    EGLDisplay d = get_display(EGL_PLATFORM_DEVICE_EXT, devices[static_cast<std::size_t>(i)], nullptr);
    if (d == EGL_NO_DISPLAY) continue;
    EGLint major = 0, minor = 0;
    if (eglInitialize(d, &major, &minor) == EGL_TRUE) return d;
  }
  return EGL_NO_DISPLAY;
}

// The process's EGL display, initialised once and kept for the process's life: every
// renderer shares it, and eglTerminate would pull it from under the others.
EGLDisplay shared_display() {
  static std::mutex mutex;
  static EGLDisplay display = EGL_NO_DISPLAY;
  const std::lock_guard<std::mutex> lock(mutex);
  if (display != EGL_NO_DISPLAY) return display;
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client == nullptr) throw BackendUnavailable("EGL: no client extensions (no EGL 1.5 / EGL_EXT_client_extensions)");
  const auto get_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_display == nullptr) throw BackendUnavailable("EGL: no eglGetPlatformDisplayEXT");
  EGLDisplay d = EGL_NO_DISPLAY;
  if (has_extension(client, "EGL_EXT_platform_device")) d = gpu_device_display(get_display);
  if (d == EGL_NO_DISPLAY) {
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
  display = d;
  return display;
}

class EglContext final : public GlContext {
 public:
  EglContext() : display_(shared_display()) {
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
  EGLContext ctx_ = EGL_NO_CONTEXT;
};

}  // namespace

std::unique_ptr<GlContext> make_egl_context() { return std::make_unique<EglContext>(); }

}  // namespace lfsim::sim::render

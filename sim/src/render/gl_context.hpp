// A current OpenGL >= 3.3 core context, behind an interface so that the back-end can be
// swapped without touching the renderer: Mesa's EGL (surfaceless, or the EGL device
// platform on a GPU) and OSMesa, removed from Mesa in 25.1. The renderer draws into its
// own framebuffer objects (RenderTarget), so a back-end only has to provide a context
// and the table of its GL entry points (render/gl.hpp).
#pragma once

#include "render/gl.hpp"

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace lfsim::sim::render {

class GlContext {
 public:
  GlContext();
  virtual ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  // Makes this context current on the calling thread and its entry points the ones the
  // gl* calls of this thread go through.
  void make_current();
  // Back-end name: "egl" or "osmesa".
  virtual std::string backend() const = 0;
  // EGL's platform: "device" (an EGL device) or "surfaceless"; "" for OSMesa.
  virtual std::string platform() const { return ""; }

 protected:
  // Binds the context in the back-end's own API; throws std::runtime_error.
  virtual void bind() = 0;
  // Fills api_ through the back-end's GetProcAddress; throws std::runtime_error naming
  // the first entry point it lacks. Called by a derived constructor once bound.
  template <class GetProc>
  void load(const char* what, GetProc get) {
    if (const char* missing = load_gl_api(api_, get)) {
      throw std::runtime_error(std::string(what) + ": no address for " + missing);
    }
    current_gl_api = &api_;
  }

 private:
  GlApi api_;
  std::uint64_t serial_;  // never reused, unlike an address
};

// A back-end that is built in but cannot give a context here (no EGL display, no 3.3
// core context): failed work on good input.
class BackendUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

#if defined(LFSIM_HAVE_EGL)
// An EGL context without a surface: the EGL device platform on a GPU that offers one,
// else Mesa's surfaceless platform (llvmpipe; no display, no /dev/dri needed).
std::unique_ptr<GlContext> make_egl_context();
#endif
#if defined(LFSIM_HAVE_OSMESA)
// An OSMesa core-profile context (Mesa llvmpipe: no GPU, no display).
std::unique_ptr<GlContext> make_osmesa_context();
#endif

// A context of `backend`: "egl", "osmesa", or "auto" (EGL when it initialises, OSMesa
// otherwise). Throws std::invalid_argument for a name not built in, BackendUnavailable
// when the back-end (for auto: every one) fails to initialise.
std::unique_ptr<GlContext> make_context(const std::string& backend);

// The renderer's framebuffers, all of one size: a float colour + depth target
// (multisampled when samples > 1) resolved into a single-sample float target that is
// read back, and a single-sample object-id + depth target for the occlusion pass.
class RenderTarget {
 public:
  RenderTarget(int width, int height, int samples);
  ~RenderTarget();
  RenderTarget(const RenderTarget&) = delete;
  RenderTarget& operator=(const RenderTarget&) = delete;

  // Binds the colour framebuffer to draw into and sets the viewport.
  void bind_colour() const;
  // Binds the id framebuffer to draw into, restricted (scissor) to the rectangle
  // [x0, x1) x [y0, y1) of GL window coordinates, and clears that rectangle.
  void bind_id(int x0, int y0, int x1, int y1) const;
  // Reads the colour as tightly packed RGB floats in GL row order (row 0 first),
  // resolving the multisampled target first.
  void read_rgb(float* dst) const;
  // Reads the id channel (0 or 255) in a rectangle.
  void read_id(int x0, int y0, int w, int h, unsigned char* dst) const;

  int width() const { return width_; }
  int height() const { return height_; }

  // Forgets the GL objects without deleting them, for when their context cannot be made
  // current: the destructor would otherwise delete these names in whatever context is.
  // They go when their context is destroyed.
  void abandon() { ms_fbo_ = ms_colour_ = ms_depth_ = fbo_ = colour_ = depth_ = id_fbo_ = id_ = id_depth_ = 0; }

 private:
  int width_, height_, samples_;
  unsigned int ms_fbo_ = 0, ms_colour_ = 0, ms_depth_ = 0;  // samples > 1
  unsigned int fbo_ = 0, colour_ = 0, depth_ = 0;           // single-sample colour
  unsigned int id_fbo_ = 0, id_ = 0, id_depth_ = 0;         // object id
};

}  // namespace lfsim::sim::render

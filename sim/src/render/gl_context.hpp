// A current OpenGL >= 3.3 core context, behind an interface so that the backend
// (OSMesa today; EGL surfaceless or GPU later: OSMesa is gone from Mesa 25.1) can be
// swapped without touching the renderer. The renderer draws into its own
// framebuffer objects (RenderTarget), so a backend only has to provide a context.
#pragma once

#include <memory>
#include <string>

namespace lfsim::sim::render {

class GlContext {
 public:
  virtual ~GlContext() = default;
  // Makes this context current on the calling thread.
  virtual void make_current() = 0;
  // Backend name, e.g. "osmesa".
  virtual std::string backend() const = 0;
};

// An OSMesa core-profile context (Mesa llvmpipe: no GPU, no display). Throws
// std::runtime_error if the library cannot create a 3.3 core context.
std::unique_ptr<GlContext> make_osmesa_context();

// The default backend for this build.
std::unique_ptr<GlContext> make_default_context();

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

 private:
  int width_, height_, samples_;
  unsigned int ms_fbo_ = 0, ms_colour_ = 0, ms_depth_ = 0;  // samples > 1
  unsigned int fbo_ = 0, colour_ = 0, depth_ = 0;           // single-sample colour
  unsigned int id_fbo_ = 0, id_ = 0, id_depth_ = 0;         // object id
};

}  // namespace lfsim::sim::render

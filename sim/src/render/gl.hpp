// OpenGL for the renderer, through a table of entry points per context. OSMesa and
// Mesa's EGL (through libOpenGL) both export the gl* symbols, so with both linked a direct
// call would go to whichever library the linker saw first. Instead each context fills a
// GlApi from its own GetProcAddress, make_current() publishes it for the calling thread,
// and the names below (glClear, ...) are function objects that call through it.
// glcorearb.h gives the types and constants and declares no prototype, so no direct call
// can slip in.
#pragma once

#include <GL/glcorearb.h>

namespace lfsim::sim {
namespace render {

// Every entry point the renderer calls: X(pointer type, name without the gl prefix).
#define LFSIM_GL_ENTRY_POINTS(X) \
  X(PFNGLACTIVETEXTUREPROC, ActiveTexture) \
  X(PFNGLATTACHSHADERPROC, AttachShader) \
  X(PFNGLBINDBUFFERPROC, BindBuffer) \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer) \
  X(PFNGLBINDRENDERBUFFERPROC, BindRenderbuffer) \
  X(PFNGLBINDTEXTUREPROC, BindTexture) \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray) \
  X(PFNGLBLITFRAMEBUFFERPROC, BlitFramebuffer) \
  X(PFNGLBUFFERDATAPROC, BufferData) \
  X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus) \
  X(PFNGLCLEARPROC, Clear) \
  X(PFNGLCLEARCOLORPROC, ClearColor) \
  X(PFNGLCOMPILESHADERPROC, CompileShader) \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram) \
  X(PFNGLCREATESHADERPROC, CreateShader) \
  X(PFNGLCULLFACEPROC, CullFace) \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers) \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers) \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram) \
  X(PFNGLDELETERENDERBUFFERSPROC, DeleteRenderbuffers) \
  X(PFNGLDELETESHADERPROC, DeleteShader) \
  X(PFNGLDELETETEXTURESPROC, DeleteTextures) \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays) \
  X(PFNGLDEPTHFUNCPROC, DepthFunc) \
  X(PFNGLDISABLEPROC, Disable) \
  X(PFNGLDRAWARRAYSPROC, DrawArrays) \
  X(PFNGLENABLEPROC, Enable) \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray) \
  X(PFNGLFRAMEBUFFERRENDERBUFFERPROC, FramebufferRenderbuffer) \
  X(PFNGLFRONTFACEPROC, FrontFace) \
  X(PFNGLGENBUFFERSPROC, GenBuffers) \
  X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers) \
  X(PFNGLGENRENDERBUFFERSPROC, GenRenderbuffers) \
  X(PFNGLGENTEXTURESPROC, GenTextures) \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays) \
  X(PFNGLGENERATEMIPMAPPROC, GenerateMipmap) \
  X(PFNGLGETINTEGERVPROC, GetIntegerv) \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv) \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog) \
  X(PFNGLGETSHADERIVPROC, GetShaderiv) \
  X(PFNGLGETSTRINGPROC, GetString) \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation) \
  X(PFNGLLINKPROGRAMPROC, LinkProgram) \
  X(PFNGLPIXELSTOREIPROC, PixelStorei) \
  X(PFNGLREADPIXELSPROC, ReadPixels) \
  X(PFNGLRENDERBUFFERSTORAGEPROC, RenderbufferStorage) \
  X(PFNGLRENDERBUFFERSTORAGEMULTISAMPLEPROC, RenderbufferStorageMultisample) \
  X(PFNGLSCISSORPROC, Scissor) \
  X(PFNGLSHADERSOURCEPROC, ShaderSource) \
  X(PFNGLTEXIMAGE2DPROC, TexImage2D) \
  X(PFNGLTEXPARAMETERIPROC, TexParameteri) \
  X(PFNGLUNIFORM1FPROC, Uniform1f) \
  X(PFNGLUNIFORM1IPROC, Uniform1i) \
  X(PFNGLUNIFORM2FVPROC, Uniform2fv) \
  X(PFNGLUNIFORM3FVPROC, Uniform3fv) \
  X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv) \
  X(PFNGLUSEPROGRAMPROC, UseProgram) \
  X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer) \
  X(PFNGLVIEWPORTPROC, Viewport)

struct GlApi {
#define LFSIM_GL_MEMBER(type, name) type name = nullptr;
  LFSIM_GL_ENTRY_POINTS(LFSIM_GL_MEMBER)
#undef LFSIM_GL_MEMBER
};

// Fills `api` through `get` ("glClear" -> address or nullptr); returns the first name
// without an address, or nullptr when every entry point was found.
template <class GetProc>
const char* load_gl_api(GlApi& api, GetProc get) {
  const char* missing = nullptr;
#define LFSIM_GL_LOAD(type, name)                     \
  api.name = reinterpret_cast<type>(get("gl" #name)); \
  if (api.name == nullptr && missing == nullptr) missing = "gl" #name;
  LFSIM_GL_ENTRY_POINTS(LFSIM_GL_LOAD)
#undef LFSIM_GL_LOAD
  return missing;
}

// The table of the context current on this thread (set by GlContext::make_current()).
inline thread_local const GlApi* current_gl_api = nullptr;

// A call through the current table, with the entry point's own parameter types.
template <auto Member>
struct GlCall;
template <class R, class... A, R (*GlApi::*Member)(A...)>
struct GlCall<Member> {
  R operator()(A... a) const { return (current_gl_api->*Member)(a...); }
};

}  // namespace render

#define LFSIM_GL_CALL(type, name) inline constexpr render::GlCall<&render::GlApi::name> gl##name{};
LFSIM_GL_ENTRY_POINTS(LFSIM_GL_CALL)
#undef LFSIM_GL_CALL

}  // namespace lfsim::sim

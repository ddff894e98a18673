// GLSL 3.30 sources of the renderer's two programs (docs/rendering.md, "Lighting").
#pragma once

namespace lfsim::sim::render {

inline constexpr int kMaxLights = 8;  // per type (directional, point)

// Colour pass: linear radiance. The fragment source has no #version line: prefix
// "#version 330 core\n#define PATTERN n\n#define PATTERN_FILTER f\n" (render/mesh.hpp's
// Pattern; f = 1 box-filters the pattern over the pixel, 0 point-samples it).
extern const char* const kColourVertexShader;
extern const char* const kColourFragmentShader;
// The identifier plate, with the colour vertex shader: prefix "#version 330 core\n
// #define PATTERN_FILTER f\n#define GLOSSY g\n". f = 1: the checker and frame drawn
// box-filtered from the plate's coordinates (uniforms u_ink_red, u_ink_green, u_frame,
// u_block); g = 1: plus a Blinn-Phong lobe per fragment (u_specular, u_shininess).
extern const char* const kPlateFragmentShader;
// Id pass: 1 on identifier-checker fragments, 0 elsewhere.
extern const char* const kIdVertexShader;
extern const char* const kIdFragmentShader;
// Coverage pass (RenderLayers::foreground): 1 on every fragment, with the id vertex shader.
extern const char* const kCoverageFragmentShader;

}  // namespace lfsim::sim::render

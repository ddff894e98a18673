#include "render/shaders.hpp"

namespace lfsim::sim::render {

// Positions are transformed by u_model (leader body; identity for the static world) and
// then by u_clip_from_world = P * T_camera_world, P the pinhole projection of
// docs/rendering.md acting on OpenCV camera coordinates (w_clip = z_camera).
//
// Lambertian surfaces: radiance = albedo * pattern * irradiance, with the 1/pi folded
// into the light intensities. Irradiance is evaluated per vertex (Gouraud): exact for
// ambient and directional light on planar faces, which is all of the scene but the
// wheels and spheres; point lights are interpolated across faces, which the mesh
// tessellates finely enough (render/mesh.cpp) for a smooth fall-off. Normals are
// turned towards the camera: every surface is two-sided and nothing is culled.
const char* const kColourVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_albedo;
layout(location = 3) in vec2 a_uv;
layout(location = 4) in vec2 a_mat;
uniform mat4 u_model;
uniform mat4 u_clip_from_world;
uniform vec3 u_camera_pos;
uniform vec3 u_ambient;
uniform int u_n_dir;
uniform vec3 u_dir[8];
uniform vec3 u_dir_rgb[8];
uniform int u_n_point;
uniform vec3 u_point_pos[8];
uniform vec3 u_point_rgb[8];
out vec3 v_colour;
out vec2 v_uv;
flat out vec2 v_mat;
out vec3 v_world;   // for the glossy plate's per-fragment lobe
out vec3 v_normal;  // turned towards the camera
void main() {
  vec4 w = u_model * vec4(a_pos, 1.0);
  vec3 n = normalize(mat3(u_model) * a_normal);
  if (dot(n, u_camera_pos - w.xyz) < 0.0) n = -n;
  vec3 e = u_ambient;
  for (int i = 0; i < u_n_dir; ++i) e += u_dir_rgb[i] * max(0.0, -dot(n, u_dir[i]));
  for (int i = 0; i < u_n_point; ++i) {
    vec3 l = u_point_pos[i] - w.xyz;
    float d2 = dot(l, l);
    e += u_point_rgb[i] * (max(0.0, dot(n, l)) * inversesqrt(d2) / d2);
  }
  v_colour = a_albedo * e;
  v_uv = a_uv;
  v_mat = a_mat;
  v_world = w.xyz;
  v_normal = n;
  gl_Position = u_clip_from_world * w;
}
)";

// Patterns are procedural in surface metres, but for the photo pattern (5), which samples
// its surface's texture (u_photo, trilinear: the mipmaps keep a far, tilted floor free of
// moire) at v_uv in copies of the photograph. The program
// is compiled once per pattern (the source is prefixed with "#define PATTERN n" and
// "#define PATTERN_FILTER f"): llvmpipe runs both sides of a divergent branch, so one
// program with every pattern behind ifs would pay for all of them on every fragment.
//
// PATTERN_FILTER 1 (camera.pattern_filter: box) box-filters each pattern over the pixel's
// footprint in pattern space, the bounding box of the pixel's image on the surface:
// w = fwidth(x) = |dx/du_px| + |dx/dv_px| per pattern axis. A pulse train that is 1 where
// fract(x) < d has the integral I(x) = floor(x) d + min(fract(x), d), so its box-filtered
// value (the fraction of the footprint it covers) is (I(x + w/2) - I(x - w/2)) / w, exact
// for any footprint. Lines along both axes combine as a + b - a b, which is exact for a
// separable box because the box filter of a product of functions of u and of v is the
// product of their filtered values. Per-cell random values are not integrated: their
// deviation from the mean fades linearly to none as the footprint's width plus height
// grows to one cell, which removes their aliasing noise far away. PATTERN_FILTER 0 point-samples
// the pattern at the pixel centre (the images as they were before the filter).
const char* const kColourFragmentShader = R"(
in vec3 v_colour;
in vec2 v_uv;
flat in vec2 v_mat;
layout(location = 0) out vec3 o_radiance;
#if PATTERN == 5
uniform sampler2D u_photo;
#endif

// An integer hash of a cell index (Wang-style mixing) in [0, 1): cheaper than the
// usual fract(sin(...)) on a CPU rasteriser and exact across platforms.
float hash(vec2 cell) {
  uvec2 c = uvec2(ivec2(cell) + ivec2(65536));
  uint h = c.x * 0x27d4eb2du ^ (c.y + 0x9e3779b9u);
  h = (h ^ (h >> 15u)) * 0x2c1b3c6du;
  h ^= h >> 12u;
  return float(h >> 8u) * (1.0 / 16777216.0);
}

#if PATTERN_FILTER
// The fraction of [x - w/2, x + w/2] where fract(x) < d (see above). w is bounded
// below so that a footprint far below a period does not divide rounding noise.
// I(x) = floor(x) d + min(x - floor(x), d): four operations per axis.
vec2 pulse_integral(vec2 x, float d) {
  vec2 n = floor(x);
  return d * n + min(x - n, vec2(d));
}
vec2 filtered_pulse(vec2 x, vec2 w, float d) {
  vec2 ww = max(w, vec2(1e-4));
  return (pulse_integral(x + 0.5 * ww, d) - pulse_integral(x - 0.5 * ww, d)) / ww;
}
// A per-cell value h in [0, 1) seen through a footprint `cells` cells wide: its deviation
// from the mean 1/2 fades linearly, to none where the footprint's width plus height
// reaches one cell (no division: this runs on every floor fragment).
float filtered_cell(float h, vec2 cells) { return 0.5 + (h - 0.5) * clamp(1.0 - cells.x - cells.y, 0.0, 1.0); }
#endif

void main() {
  float g = 1.0;
#if PATTERN == 1
  // tiles: 4 % grout lines, +-8 % per-tile variation
  vec2 q = v_uv / v_mat.y;
#if PATTERN_FILTER
  vec2 wq = fwidth(q);
  vec2 l = filtered_pulse(q, wq, 0.04);
  float grout = l.x + l.y - l.x * l.y;
  g = grout * 0.45 + (1.0 - grout) * (0.92 + 0.16 * filtered_cell(hash(floor(q)), wq));
#else
  vec2 f = fract(q);
  g = min(f.x, f.y) < 0.04 ? 0.45 : 0.92 + 0.16 * hash(floor(q));
#endif
#elif PATTERN == 2
  // carpet: 4 mm fibre noise on a coarse mottle
#if PATTERN_FILTER
  vec2 fibre = v_uv * 250.0, mottle = v_uv / v_mat.y;
  g = (0.8 + 0.4 * filtered_cell(hash(floor(fibre)), fwidth(fibre))) *
      (0.9 + 0.2 * filtered_cell(hash(floor(mottle)), fwidth(mottle)));
#else
  g = (0.8 + 0.4 * hash(floor(v_uv * 250.0))) * (0.9 + 0.2 * hash(floor(v_uv / v_mat.y)));
#endif
#elif PATTERN == 3
  // wood: staggered planks (period long, period/4 wide) with a wavy grain
  float period = v_mat.y;
  float w = 0.25 * period;
  float row = floor(v_uv.y / w);
  float x = v_uv.x + period * hash(vec2(row, 7.0));
#if PATTERN_FILTER
  // The footprint from v_uv, not from x: x jumps by the stagger between rows. The grain
  // is a sinusoid in v_uv.y; its box filter over a width W scales the amplitude by
  // sinc(300 W / 2).
  vec2 wuv = fwidth(v_uv);
  float a = 150.0 * wuv.y;
  float sinc = a < 1e-3 ? 1.0 : sin(a) / a;
  float grain = 0.9 + 0.1 * sinc * sin(v_uv.y * 300.0 + 4.0 * fract(x * 1.3 + 0.37 * row));
  float lu = filtered_pulse(vec2(x / period), vec2(wuv.x / period), 0.01).x;
  float lv = filtered_pulse(vec2(v_uv.y / w), vec2(wuv.y / w), 0.04).x;
  float line = lu + lv - lu * lv;
  g = line * 0.55 + (1.0 - line) * (0.8 + 0.35 * filtered_cell(hash(vec2(row, floor(x / period))),
                                                                 vec2(wuv.x / period, wuv.y / w))) * grain;
#else
  float grain = 0.9 + 0.1 * sin(v_uv.y * 300.0 + 4.0 * fract(x * 1.3 + 0.37 * row));
  g = (fract(x / period) < 0.01 || fract(v_uv.y / w) < 0.04)
          ? 0.55 : (0.8 + 0.35 * hash(vec2(row, floor(x / period)))) * grain;
#endif
#endif
#if PATTERN == 5
  o_radiance = v_colour * texture(u_photo, v_uv).rgb;
#else
  o_radiance = v_colour * g;
#endif
}
)";

// The identifier plate (the program of a glossy plate, and of every plate under
// PATTERN_FILTER 1). The source is prefixed with "#define PATTERN_FILTER f" and
// "#define GLOSSY g".
//
// PATTERN_FILTER 1: the plate's vertices carry albedo 1 (v_colour is the irradiance) and
// v_uv = (right, up) in metres from the checker centre, as seen from behind. The whole
// plate, checker and frame, is one pattern box-filtered over the pixel's footprint
// (w = fwidth(v_uv), as for the floor): a step at e filtered by a box of width w is
// S(x, e) = clamp((x - e)/w + 1/2, 0, 1), the covered fraction of the footprint, so the
// columns and rows of the checker cover L = S(x, -bw) - S(x, 0), R = S(x, 0) - S(x, bw),
// B = S(y, -b) - S(y, 0), T = S(y, 0) - S(y, b) (bw the block width, b its height), and
// by separability the blocks cover green = L T + R B, red = R T + L B, the frame the
// rest. Every internal edge, the checker's saddle included, thus carries its exact area
// coverage; the plate's outline stays a silhouette edge. Without a frame u_block is
// huge: the checker's outer edges are its outline.
//
// TAG 1 (a fiducial tag, always with PATTERN_FILTER 1): the plate shows the tag's bitmap,
// u_tag_cells square cells of u_tag_cell metres centred on the plate's centre, texel
// (column, row) of u_tag with row 0 at the top; the frame (u_frame) surrounds it. In
// cells q = (right / c + n/2, n/2 - up / c), the pixel's footprint is the box
// [q - w/2, q + w/2], w = fwidth(q), and its albedo the box filter of the bitmap: the sum
// over the cells it overlaps of (overlap area) x (cell albedo), divided by w.x w.y, with
// the share outside the bitmap given the frame's albedo. Exact for any footprint (the
// cells are constant), so a far tag turns grey instead of aliasing; the loop visits only
// the overlapped cells, at most n x n.
//
// GLOSSY 1: Blinn-Phong with the usual energy-normalising factor (s + 8) / (8 pi)
// (Akenine-Moller, Haines, Hoffman, Real-Time Rendering, 3rd ed., 2008), the 1/pi folded
// into the lights as for the Lambertian term: radiance += k_s (s + 8) / 8 (n.h)^s E_l,
// where E_l is the light's irradiance (n.l) I, h the half vector of the light and view
// directions, k_s = u_specular, s = u_shininess. Ambient light has no direction and adds
// no lobe.
const char* const kPlateFragmentShader = R"(
in vec3 v_colour;
in vec2 v_uv;
in vec3 v_world;
in vec3 v_normal;
layout(location = 0) out vec3 o_radiance;
#if PATTERN_FILTER
uniform vec3 u_ink_red;
uniform vec3 u_ink_green;
uniform vec3 u_frame;
uniform vec2 u_block;  // m, block width and height; huge without a frame

float step_box(float x, float e, float w) { return clamp((x - e) / w + 0.5, 0.0, 1.0); }

vec3 plate_albedo(vec2 p) {
  vec2 w = max(fwidth(p), vec2(1e-7));
  float s0x = step_box(p.x, 0.0, w.x), s0y = step_box(p.y, 0.0, w.y);
  float l = step_box(p.x, -u_block.x, w.x) - s0x, r = s0x - step_box(p.x, u_block.x, w.x);
  float b = step_box(p.y, -u_block.y, w.y) - s0y, t = s0y - step_box(p.y, u_block.y, w.y);
  float green = l * t + r * b, red = r * t + l * b;
  return green * u_ink_green + red * u_ink_red + (1.0 - green - red) * u_frame;
}
#endif
#if TAG
uniform sampler2D u_tag;
uniform int u_tag_cells;   // n, the bitmap's side in cells
uniform float u_tag_cell;  // m, one cell's side
uniform vec3 u_tag_dark;
uniform vec3 u_tag_light;
#if !PATTERN_FILTER
uniform vec3 u_frame;
#endif

vec3 tag_albedo(vec2 p) {
  float n = float(u_tag_cells);
  vec2 q = vec2(p.x / u_tag_cell + 0.5 * n, 0.5 * n - p.y / u_tag_cell);
  vec2 w = max(fwidth(q), vec2(1e-4));
  vec2 lo = q - 0.5 * w, hi = q + 0.5 * w;
  int c0 = max(int(floor(lo.x)), 0), c1 = min(int(floor(hi.x)), u_tag_cells - 1);
  int r0 = max(int(floor(lo.y)), 0), r1 = min(int(floor(hi.y)), u_tag_cells - 1);
  float light = 0.0, inside = 0.0;
  for (int r = r0; r <= r1; ++r) {
    float oy = min(hi.y, float(r + 1)) - max(lo.y, float(r));
    for (int c = c0; c <= c1; ++c) {
      float a = (min(hi.x, float(c + 1)) - max(lo.x, float(c))) * oy;
      inside += a;
      light += a * texelFetch(u_tag, ivec2(c, r), 0).r;
    }
  }
  float area = w.x * w.y;
  light /= area;
  inside /= area;
  return light * u_tag_light + (inside - light) * u_tag_dark + max(1.0 - inside, 0.0) * u_frame;
}
#endif
#if GLOSSY
uniform vec3 u_camera_pos;
uniform int u_n_dir;
uniform vec3 u_dir[8];
uniform vec3 u_dir_rgb[8];
uniform int u_n_point;
uniform vec3 u_point_pos[8];
uniform vec3 u_point_rgb[8];
uniform float u_specular;
uniform float u_shininess;
#endif
void main() {
#if TAG
  vec3 c = tag_albedo(v_uv) * v_colour;
#elif PATTERN_FILTER
  vec3 c = plate_albedo(v_uv) * v_colour;
#else
  vec3 c = v_colour;
#endif
#if GLOSSY
  vec3 n = normalize(v_normal);
  vec3 v = normalize(u_camera_pos - v_world);
  vec3 s = vec3(0.0);
  for (int i = 0; i < u_n_dir; ++i) {
    vec3 l = -normalize(u_dir[i]);
    float nl = dot(n, l);
    if (nl > 0.0) s += u_dir_rgb[i] * (nl * pow(max(0.0, dot(n, normalize(l + v))), u_shininess));
  }
  for (int i = 0; i < u_n_point; ++i) {
    vec3 d = u_point_pos[i] - v_world;
    float d2 = dot(d, d);
    vec3 l = d * inversesqrt(d2);
    float nl = dot(n, l);
    if (nl > 0.0) s += u_point_rgb[i] * (nl / d2 * pow(max(0.0, dot(n, normalize(l + v))), u_shininess));
  }
  o_radiance = c + u_specular * (u_shininess + 8.0) / 8.0 * s;
#else
  o_radiance = c;
#endif
}
)";

const char* const kIdVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 4) in vec2 a_mat;
uniform mat4 u_model;
uniform mat4 u_clip_from_world;
flat out float v_id;
void main() {
  v_id = int(a_mat.x + 0.5) == 4 ? 1.0 : 0.0;
  gl_Position = u_clip_from_world * (u_model * vec4(a_pos, 1.0));
}
)";

const char* const kIdFragmentShader = R"(#version 330 core
flat in float v_id;
layout(location = 0) out float o_id;
void main() { o_id = v_id; }
)";

const char* const kCoverageFragmentShader = R"(#version 330 core
flat in float v_id;
layout(location = 0) out vec3 o_coverage;
void main() { o_coverage = vec3(1.0); }
)";

}  // namespace lfsim::sim::render

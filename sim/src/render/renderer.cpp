// The renderer: one GL program, one static vertex buffer (floor, walls, obstacles,
// distractors, enclosure; split by surface pattern, and refilled when the dressing
// changes) and one for the leader (body, wheels, identifier plate) drawn with its
// pose as model matrix. docs/rendering.md explains the projection and the labels.
#include "lfsim/sim/render/renderer.hpp"

#include "lfsim/sim/geometry.hpp"
#include "lfsim/sim/render/photo_texture.hpp"
#include "render/gl.hpp"
#include "render/gl_context.hpp"
#include "render/mesh.hpp"
#include "render/shaders.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <utility>
#include <cmath>
#include <stdexcept>

namespace lfsim::sim {

using render::Surface;
using render::Mesh;
using render::Pattern;

namespace {

constexpr double kNear = 0.01;  // m, near clip plane
// The enclosure (build_enclosure) is a box of half-width max(kEnclosureMin, 4 x the
// arena's larger side) around the arena; the far plane lies beyond its corners.
constexpr double kEnclosureMin = 40.0;  // m
// The identifier's primary block colours (linear albedo): saturated enough to pass the
// paper's 1.15 x luma test under any plausible white balance.
const Eigen::Vector3d kIdRed(0.70, 0.04, 0.04);
const Eigen::Vector3d kIdGreen(0.05, 0.50, 0.08);
// Process inks on coated paper, ISO 12647-2:2004/Amd 1:2007 paper types 1-2 (FOGRA39),
// white backing, D50/2 deg: red = magenta + yellow overprint L* 47, a* 68, b* 48; green =
// cyan + yellow L* 50, a* -65, b* 27. CIELAB -> XYZ (D50), Bradford to D65, XYZ -> linear
// sRGB (IEC 61966-2-1); the green's red channel (-0.075, outside sRGB) clipped to 0.
const Eigen::Vector3d kPrintRed(0.676, 0.012, 0.017);
const Eigen::Vector3d kPrintGreen(0.0, 0.275, 0.059);
// Frames: white paper; the same standard's black solid (L* 16 -> Y 0.021); an 18 % grey card.
const Eigen::Vector3d kIdWhite(0.85, 0.85, 0.85);
const Eigen::Vector3d kIdBlack(0.021, 0.021, 0.021);
const Eigen::Vector3d kIdGrey(0.18, 0.18, 0.18);
const Eigen::Vector3d kWheel(0.03, 0.03, 0.03);
constexpr int kOcclusionGrid = 16;  // checker sampled on 16 x 16 points for occluded_fraction
constexpr std::size_t kGridPoints = 9;  // the checker's 3 x 3 grid points; a tag's corners follow

Eigen::Vector3d rgb(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

// `photo` is the floor's or the walls' photograph, whichever `photo` names.
Pattern pattern_of(const std::string& name, Pattern photo) {
  if (name == "tiles") return Pattern::tiles;
  if (name == "carpet") return Pattern::carpet;
  if (name == "wood") return Pattern::wood;
  if (name == "plain") return Pattern::plain;
  if (name == "photo") return photo;
  throw std::invalid_argument("material pattern '" + name + "' unknown (allowed tiles, carpet, wood, plain, photo)");
}

// A photo surface's albedo is its texels: the vertex albedo is 1.
Surface material(const sim::Material& m, Pattern photo) {
  const Pattern p = pattern_of(m.pattern, photo);
  if (p == photo) return {Eigen::Vector3d::Ones(), p, 1.0};
  return {rgb(m.colour), p, m.tile_size_m};
}

// Texture coordinates of a photo surface, in copies of the photograph: s along `right`
// from `origin` (the surface's top left corner as seen from the arena), t along `down`.
// One copy covers texture_size_m, or the whole surface (length x height) where that is 0.
void map_photo(Mesh& m, std::size_t from, const sim::Material& mat, const Eigen::Vector3d& origin,
               const Eigen::Vector3d& right, double length, const Eigen::Vector3d& down, double height) {
  const double w = mat.texture_size_m[0] > 0.0 ? mat.texture_size_m[0] : length;
  const double h = mat.texture_size_m[1] > 0.0 ? mat.texture_size_m[1] : height;
  m.map_uv(from, [&](const Eigen::Vector3d& p) {
    return Eigen::Vector2d((p - origin).dot(right) / w + mat.texture_offset[0],
                           (p - origin).dot(down) / h + mat.texture_offset[1]);
  });
}

// The pinhole projection as a GL clip transform on OpenCV camera coordinates
// (docs/rendering.md): x_ndc = 2 (u + 1/2) / W - 1 with u = fx x/z + cx, likewise y
// with v; image row v = 0 lands on GL window row 0, which glReadPixels returns first.
Eigen::Matrix4d gl_projection(double fx, double fy, double cx, double cy, int w, int h, double far) {
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2.0 * fx / w;
  P(0, 2) = 2.0 * (cx + 0.5) / w - 1.0;
  P(1, 1) = 2.0 * fy / h;
  P(1, 2) = 2.0 * (cy + 0.5) / h - 1.0;
  P(2, 2) = (far + kNear) / (far - kNear);
  P(2, 3) = -2.0 * far * kNear / (far - kNear);
  P(3, 2) = 1.0;
  return P;
}

double enclosure_half_width(const WorldConfig& w) { return std::max(kEnclosureMin, 4.0 * std::max(w.size[0], w.size[1])); }

// The background: a closed black box around the arena, so that every view ray hits a
// surface and the colour buffer needs no clear (llvmpipe clears 12-byte RGB32F pixels
// one memcpy at a time, Mesa's generic util_fill_rect: 0.4 ms per 640x480 frame, and a
// full-screen background quad costs as much in depth tests). Its floor is a frame
// around the arena's floor (overlapping it by 1 cm, 1 mm below it), so the two share
// almost no pixels: the box costs only the pixels that show it. Black (albedo 0),
// whatever the light: what no scene surface covers renders as radiance 0. Its faces face
// inwards, the side the camera sees them from (back faces are culled, see Renderer::Impl).
void build_enclosure(Mesh& m, const WorldConfig& w) {
  const Surface black{Eigen::Vector3d::Zero(), Pattern::plain, 1.0};
  constexpr double kOverlap = 0.01, kBelow = 0.001;  // m
  const double hx = 0.5 * w.size[0] - kOverlap, hy = 0.5 * w.size[1] - kOverlap;
  const double H = enclosure_half_width(w), z = -kBelow, top = H;
  // The floor frame: four trapezoids from the arena's edge out to the box's base.
  const std::array<Eigen::Vector3d, 4> in{Eigen::Vector3d(-hx, -hy, z), Eigen::Vector3d(hx, -hy, z),
                                          Eigen::Vector3d(hx, hy, z), Eigen::Vector3d(-hx, hy, z)};
  const std::array<Eigen::Vector3d, 4> out{Eigen::Vector3d(-H, -H, z), Eigen::Vector3d(H, -H, z),
                                           Eigen::Vector3d(H, H, z), Eigen::Vector3d(-H, H, z)};
  const Eigen::Vector3d up(0, 0, top - z);
  for (std::size_t i = 0; i < 4; ++i) {
    const std::size_t j = (i + 1) % 4;
    m.quad(in[i], out[i], out[j], in[j], black);
    m.quad(out[i], out[i] + up, out[j] + up, out[j], black);  // side wall
  }
  m.quad(out[0] + up, out[3] + up, out[2] + up, out[1] + up, black);  // ceiling
}

// Without `surroundings` the floor, the walls and the enclosure are left out: what stays
// (obstacles, distractors) is foreground, like the leader.
Mesh build_static(const Scene& s, bool surroundings = true) {
  Mesh m;
  const WorldConfig& w = s.world;
  const double hx = 0.5 * w.size[0], hy = 0.5 * w.size[1];
  const Surface floor = material(w.floor, Pattern::photo_floor);
  // Point lights are evaluated per vertex: give the floor 0.25 m cells for them.
  const bool point_lights = std::any_of(s.lighting.lights.begin(), s.lighting.lights.end(),
                                        [](const Light& l) { return l.type == "point"; });
  constexpr double kPointLightCell = 0.25;  // m
  const int nu = point_lights ? std::max(1, static_cast<int>(std::ceil(w.size[0] / kPointLightCell))) : 1;
  const int nv = point_lights ? std::max(1, static_cast<int>(std::ceil(w.size[1] / kPointLightCell))) : 1;
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(), Z = Eigen::Vector3d::UnitZ();
  if (surroundings) m.quad_grid({-hx, -hy, 0}, {hx, -hy, 0}, {hx, hy, 0}, {-hx, hy, 0}, nu, nv, floor);
  // Seen from above with +y up: the photograph's top left at (-hx, hy).
  if (surroundings && floor.pattern == Pattern::photo_floor) map_photo(m, 0, w.floor, {-hx, hy, 0}, X, 2 * hx, -Y, 2 * hy);
  if (surroundings && w.walls) {
    const Surface wall = material(w.wall, Pattern::photo_wall);
    const bool photo = wall.pattern == Pattern::photo_wall;
    const double t = 0.5 * w.wall_thickness, zh = 0.5 * w.wall_height, H = w.wall_height;
    // Each wall's inner face shows the whole photograph upright, left to right as seen
    // from inside the arena; its other faces continue the same mapping.
    std::size_t from = m.vertices().size();
    m.box({0, hy + t, zh}, (hx + 2 * t) * X, t * Y, zh * Z, wall);
    if (photo) map_photo(m, from, w.wall, {-hx, hy, H}, X, 2 * hx, -Z, H);
    from = m.vertices().size();
    m.box({0, -hy - t, zh}, (hx + 2 * t) * X, t * Y, zh * Z, wall);
    if (photo) map_photo(m, from, w.wall, {hx, -hy, H}, -X, 2 * hx, -Z, H);
    from = m.vertices().size();
    m.box({hx + t, 0, zh}, t * X, hy * Y, zh * Z, wall);
    if (photo) map_photo(m, from, w.wall, {hx, hy, H}, -Y, 2 * hy, -Z, H);
    from = m.vertices().size();
    m.box({-hx - t, 0, zh}, t * X, hy * Y, zh * Z, wall);
    if (photo) map_photo(m, from, w.wall, {-hx, -hy, H}, Y, 2 * hy, -Z, H);
  }
  for (std::size_t i = 0; i < w.obstacles.size(); ++i) {
    const Obstacle& o = w.obstacles[i];
    const Surface mat{rgb(o.colour), Pattern::plain, 1.0};
    const double c = std::cos(o.pose.theta), sn = std::sin(o.pose.theta);
    const Eigen::Vector3d a(c, sn, 0), b(-sn, c, 0);
    const double zh = 0.5 * o.height;
    if (o.shape == "box") {
      m.box({o.pose.x, o.pose.y, zh}, 0.5 * o.size[0] * a, 0.5 * o.size[1] * b, zh * Z, mat);
    } else if (o.shape == "circle") {
      m.cylinder({o.pose.x, o.pose.y, 0}, Z, o.radius, o.height, 24, mat);
    } else if (o.shape == "polyline") {
      constexpr double kHalfThickness = 0.01;  // m, polylines are drawn as 2 cm walls
      for (std::size_t k = 0; k + 1 < o.points.size(); ++k) {
        auto world = [&](const std::array<double, 2>& p) {
          return Eigen::Vector3d(o.pose.x + c * p[0] - sn * p[1], o.pose.y + sn * p[0] + c * p[1], zh);
        };
        const Eigen::Vector3d p0 = world(o.points[k]), p1 = world(o.points[k + 1]);
        const Eigen::Vector3d d = p1 - p0;
        if (d.norm() < 1e-9) continue;
        const Eigen::Vector3d n = Z.cross(d).normalized();
        m.box(0.5 * (p0 + p1), 0.5 * d, kHalfThickness * n, zh * Z, mat);
      }
    } else {
      throw std::invalid_argument("world.obstacles[" + std::to_string(i) + "].shape: '" + o.shape +
                                  "' unknown (allowed box, circle, polyline)");
    }
  }
  for (std::size_t i = 0; i < s.distractors.size(); ++i) {
    const Distractor& d = s.distractors[i];
    const Surface mat{rgb(d.colour), Pattern::plain, 1.0};
    const Eigen::Vector3d c(d.position[0], d.position[1], d.position[2]);
    const Eigen::Vector3d half = 0.5 * rgb(d.size);
    if (d.shape == "box" || d.shape == "plate") {
      m.box(c, half.x() * X, half.y() * Y, half.z() * Z, mat, true);
    } else if (d.shape == "sphere") {
      m.ellipsoid(c, half, 16, 10, mat);
    } else {
      throw std::invalid_argument("distractors[" + std::to_string(i) + "].shape: '" + d.shape +
                                  "' unknown (allowed box, sphere, plate)");
    }
  }
  if (surroundings) build_enclosure(m, w);
  return m;
}

// The leader in its own frame: x forward, y left, z up, origin at the body centre on
// the floor. The identifier plate is the vertical plane x = -(L/2 + back_offset_m).
// A glossy plate goes to `plate` (its own program adds the specular lobe); a matte one
// to `m` with the body, in the order it always had there, unless the pattern is
// box-filtered (`filtered`): then every plate goes to `plate`, its vertices carry albedo
// 1 and the plate's own coordinates (right, up from the checker centre, m), and the
// plate program draws the checker and frame from them (render/shaders.cpp). The quads
// stay those of the unfiltered plate, so the id pass sees the same checker geometry.
//
// A fiducial tag (identifier.kind apriltag | aruco) always goes to `plate` the filtered
// way: one quad for its bitmap (quiet zone included), the id pattern's, and the frame's
// four around it; the tag program looks its cells up (kPlateFragmentShader, TAG 1).
void build_leader(const RobotConfig& r, Mesh& m, Mesh& plate, bool filtered) {
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(), Z = Eigen::Vector3d::UnitZ();
  const double L = r.footprint[0], W = r.footprint[1];
  const double clearance = 0.5 * r.wheel_radius_m;
  // The body stops 2 mm short of the rear edge so that a plate mounted on it
  // (back_offset_m = 0) never shares its depth.
  constexpr double kPlateGap = 0.002;
  const double x0 = -0.5 * L + kPlateGap, x1 = 0.5 * L;
  const double zb = clearance, zt = std::max(r.body_height_m, clearance + 0.01);
  m.box({0.5 * (x0 + x1), 0, 0.5 * (zb + zt)}, 0.5 * (x1 - x0) * X, 0.5 * W * Y, 0.5 * (zt - zb) * Z,
        {rgb(r.colour), Pattern::plain, 1.0}, true);
  constexpr double kWheelWidth = 0.025;  // m
  for (double side : {1.0, -1.0}) {
    m.cylinder({0, side * 0.5 * W, r.wheel_radius_m}, side * Y, r.wheel_radius_m, kWheelWidth, 16,
               {kWheel, Pattern::plain, 1.0});
  }
  const IdentifierConfig& id = r.identifier;
  const std::optional<TagLayout> tag = tag_layout(id);
  if (tag) filtered = true;
  Mesh& pm = filtered || id.material == "glossy" ? plate : m;
  const std::size_t first = pm.vertices().size();
  // b: block height, w: block width (b x block_aspect).
  const double xp = -0.5 * L - id.back_offset_m, h = id.centre_height_m, b = id.block_size_m;
  const double w = id.block_aspect * b;
  // As seen from behind, "right" is the leader's -y.
  auto P = [&](double right, double up) { return Eigen::Vector3d(xp, -right, h + up); };
  const IdentifierInks inks = identifier_inks(id.inks);
  const Eigen::Vector3d one = Eigen::Vector3d::Ones();
  const Surface red{filtered ? one : inks.red, Pattern::identifier, 1.0};
  const Surface green{filtered ? one : inks.green, Pattern::identifier, 1.0};
  double hw = w, hh = b;  // half-width and half-height of what the frame surrounds
  if (tag) {
    hw = hh = tag->half_side_m;
    pm.quad(P(-hw, -hh), P(hw, -hh), P(hw, hh), P(-hw, hh), {one, Pattern::identifier, 1.0});
  } else {
    pm.quad(P(-w, 0), P(0, 0), P(0, b), P(-w, b), green);  // top left
    pm.quad(P(0, 0), P(w, 0), P(w, b), P(0, b), red);      // top right
    pm.quad(P(-w, -b), P(0, -b), P(0, 0), P(-w, 0), red);  // bottom left
    pm.quad(P(0, -b), P(w, -b), P(w, 0), P(0, 0), green);  // bottom right
  }
  const std::optional<Eigen::Vector3d> frame = identifier_frame_albedo(id.frame_colour);
  if (frame && id.border_m > 0.0) {
    const double ox = hw + id.border_m, oy = hh + id.border_m;
    const Surface s{filtered ? one : *frame, Pattern::plain, 1.0};
    pm.quad(P(-ox, hh), P(ox, hh), P(ox, oy), P(-ox, oy), s);
    pm.quad(P(-ox, -oy), P(ox, -oy), P(ox, -hh), P(-ox, -hh), s);
    pm.quad(P(-ox, -hh), P(-hw, -hh), P(-hw, hh), P(-ox, hh), s);
    pm.quad(P(hw, -hh), P(ox, -hh), P(ox, hh), P(hw, hh), s);
  }
  if (filtered) pm.map_uv(first, [&](const Eigen::Vector3d& p) { return Eigen::Vector2d(-p.y(), p.z() - h); });
}

// The plate program's pattern uniforms (kPlateFragmentShader): inks, frame albedo, and
// the block's width and height, or a size no footprint reaches where there is no frame.
struct PlateLook {
  Eigen::Vector3f red, green, frame;
  Eigen::Vector2f block;
};
PlateLook plate_look(const IdentifierConfig& id) {
  const IdentifierInks inks = identifier_inks(id.inks);
  const std::optional<Eigen::Vector3d> frame = identifier_frame_albedo(id.frame_colour);
  constexpr float kNoEdge = 1e6f;  // m
  const bool framed = frame && id.border_m > 0.0;
  return {inks.red.cast<float>(), inks.green.cast<float>(),
          framed ? Eigen::Vector3f(frame->cast<float>()) : Eigen::Vector3f(Eigen::Vector3f::Zero()),
          framed ? Eigen::Vector2f(static_cast<float>(id.block_aspect * id.block_size_m),
                                   static_cast<float>(id.block_size_m))
                 : Eigen::Vector2f(kNoEdge, kNoEdge)};
}

GLuint compile(GLenum type, const char* src) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (ok == 0) {
    std::string log(4096, '\0');
    glGetShaderInfoLog(s, static_cast<GLsizei>(log.size()), nullptr, log.data());
    throw std::runtime_error("OpenGL: shader compilation failed: " + std::string(log.c_str()));
  }
  return s;
}

struct Program {
  GLuint id = 0;
  GLint model = -1, clip = -1, camera_pos = -1, ambient = -1, n_dir = -1, dir = -1, dir_rgb = -1,
        n_point = -1, point_pos = -1, point_rgb = -1, specular = -1, shininess = -1, ink_red = -1,
        ink_green = -1, frame = -1, block = -1, tag_cells = -1, tag_cell = -1, tag_dark = -1, tag_light = -1;

  void build(const char* vs_src, const char* fs_src) {
    const GLuint vs = compile(GL_VERTEX_SHADER, vs_src);
    const GLuint fs = compile(GL_FRAGMENT_SHADER, fs_src);
    id = glCreateProgram();
    glAttachShader(id, vs);
    glAttachShader(id, fs);
    glLinkProgram(id);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(id, GL_LINK_STATUS, &ok);
    if (ok == 0) throw std::runtime_error("OpenGL: program link failed");
    auto u = [&](const char* name) { return glGetUniformLocation(id, name); };
    model = u("u_model");
    clip = u("u_clip_from_world");
    camera_pos = u("u_camera_pos");
    ambient = u("u_ambient");
    n_dir = u("u_n_dir");
    dir = u("u_dir");
    dir_rgb = u("u_dir_rgb");
    n_point = u("u_n_point");
    point_pos = u("u_point_pos");
    point_rgb = u("u_point_rgb");
    specular = u("u_specular");
    shininess = u("u_shininess");
    ink_red = u("u_ink_red");
    ink_green = u("u_ink_green");
    frame = u("u_frame");
    block = u("u_block");
    tag_cells = u("u_tag_cells");
    tag_cell = u("u_tag_cell");
    tag_dark = u("u_tag_dark");
    tag_light = u("u_tag_light");
  }
};

struct GpuMesh {
  GLuint vao = 0, vbo = 0;
  GLsizei count = 0;
  void upload(const Mesh& m) {
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    fill(m);
    const GLsizei stride = sizeof(render::Vertex);
    const int sizes[5] = {3, 3, 3, 2, 2};
    std::size_t offset = 0;
    for (GLuint i = 0; i < 5; ++i) {
      glEnableVertexAttribArray(i);
      glVertexAttribPointer(i, sizes[i], GL_FLOAT, GL_FALSE, stride,
                            reinterpret_cast<const void*>(offset * sizeof(float)));
      offset += static_cast<std::size_t>(sizes[i]);
    }
  }
  // Replaces the buffer's contents; the vertex array's attribute bindings refer to the
  // buffer object, not to its data store, so they stay valid.
  void refill(const Mesh& m) {
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    fill(m);
  }
  void fill(const Mesh& m) {
    const auto& v = m.vertices();
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(render::Vertex)), v.data(),
                 GL_STATIC_DRAW);
    count = static_cast<GLsizei>(v.size());
  }
  void release() {
    if (vbo != 0) glDeleteBuffers(1, &vbo);
    if (vao != 0) glDeleteVertexArrays(1, &vao);
  }
};

Eigen::Matrix4f to_gl(const Eigen::Matrix4d& m) { return m.cast<float>(); }

constexpr int kPatterns = 4;  // plain, tiles, carpet, wood: one program each, and the photo program
// The static world's meshes: one per procedural pattern, then the photo floor and the
// photo walls (one texture each).
constexpr int kSlots = kPatterns + 2;
constexpr std::size_t kFloorSlot = kPatterns, kWallSlot = kPatterns + 1;

std::array<Mesh, kSlots> split_by_pattern(const Mesh& all) {
  std::array<Mesh, kSlots> parts;
  const auto& v = all.vertices();
  for (std::size_t i = 0; i + 2 < v.size(); i += 3) {
    const int p = static_cast<int>(v[i].pattern + 0.5f);
    const std::size_t slot = p == static_cast<int>(Pattern::photo_floor)  ? kFloorSlot
                             : p == static_cast<int>(Pattern::photo_wall) ? kWallSlot
                                                                          : static_cast<std::size_t>(std::clamp(p, 0, kPatterns - 1));
    parts[slot].append(&v[i], 3);
  }
  return parts;
}

// A photograph as a GL texture: linear RGB floats, a full mipmap chain, trilinear
// filtering, repeated in both directions.
GLuint upload_texture(const PhotoTexture& t) {
  GLuint id = 0;
  glGenTextures(1, &id);
  glBindTexture(GL_TEXTURE_2D, id);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);  // rows of 3 floats per texel: always 4-byte aligned
  const cv::Mat img = t.linear.isContinuous() ? t.linear : t.linear.clone();
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB32F, img.cols, img.rows, 0, GL_RGB, GL_FLOAT, img.data);
  glGenerateMipmap(GL_TEXTURE_2D);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
  return id;
}

// A tag's bitmap as a GL texture (R8, one texel per cell, row 0 = the top row), read
// with texelFetch only: no filtering state matters.
GLuint upload_tag_texture(const cv::Mat& bitmap) {
  GLuint id = 0;
  glGenTextures(1, &id);
  glBindTexture(GL_TEXTURE_2D, id);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  const cv::Mat img = bitmap.isContinuous() ? bitmap : bitmap.clone();
  glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, img.cols, img.rows, 0, GL_RED, GL_UNSIGNED_BYTE, img.data);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  return id;
}

Eigen::Matrix4d leader_model(const Pose2& p) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  const double c = std::cos(p.theta), s = std::sin(p.theta);
  M(0, 0) = c;
  M(0, 1) = -s;
  M(1, 0) = s;
  M(1, 1) = c;
  M(0, 3) = p.x;
  M(1, 3) = p.y;
  return M;
}

}  // namespace

IdentifierInks identifier_inks(const std::string& inks) {
  if (inks == "primary") return {kIdRed, kIdGreen};
  if (inks == "print") return {kPrintRed, kPrintGreen};
  throw std::invalid_argument("identifier.inks: '" + inks + "' unknown (allowed primary, print)");
}

std::optional<Eigen::Vector3d> identifier_frame_albedo(const std::string& frame_colour) {
  if (frame_colour == "white") return kIdWhite;
  if (frame_colour == "black") return kIdBlack;
  if (frame_colour == "grey") return kIdGrey;
  if (frame_colour == "none") return std::nullopt;
  throw std::invalid_argument("identifier.frame_colour: '" + frame_colour +
                              "' unknown (allowed white, black, grey, none)");
}

struct Renderer::Impl {
  Scene scene;
  bool surroundings = true;  // false: RenderLayers::foreground
  Intrinsics out;        // the output image's intrinsics
  int ss = 1;            // supersample factor
  double far = 0.0;      // m, far clip plane: beyond every corner of the enclosure
  // The undistorted pinhole render, in output-resolution pixels: render pixel
  // (u - ou, v - ov) is output pinhole coordinate (u, v). ou = ov = 0 without distortion.
  int rw = 0, rh = 0;
  double ou = 0.0, ov = 0.0;
  std::unique_ptr<render::GlContext> ctx;
  std::unique_ptr<render::RenderTarget> target;
  // One program per floor/wall pattern (plain, tiles, carpet, wood, photo), one world
  // mesh per slot (split_by_pattern); the leader is all plain. A glossy identifier plate
  // has a mesh and a program of its own (the program is built when first needed).
  std::array<Program, kPatterns + 1> colour;
  std::array<GpuMesh, kSlots> world_mesh;
  // Photo textures by file, the most recently used last; at most kTextureCache of them.
  static constexpr std::size_t kTextureCache = 8;
  std::vector<std::pair<std::string, GLuint>> textures;
  GLuint floor_texture = 0, wall_texture = 0;
  Program id;
  Program glossy;
  Program plate;     // a matte plate when the pattern is box-filtered
  Program tag_plate, tag_glossy;  // a fiducial tag's plate, matte and glossy
  GLuint tag_texture = 0;         // the tag's bitmap (0: the checker)
  std::optional<TagLayout> tag;   // the tag drawn (nullopt: the checker)
  Program coverage;  // foreground only: 1 wherever a surface is
  GpuMesh leader_mesh;
  GpuMesh plate_mesh;
  cv::Mat fine;          // CV_32FC3, rw*ss x rh*ss (readback target)
  cv::Mat fine_coverage, undistorted_coverage;  // foreground only, as fine and undistorted
  cv::Mat undistorted;   // CV_32FC3, rw x rh (box-filtered) when ss > 1
  cv::Mat map_x, map_y;  // CV_32FC1, output size: output pixel -> render pixel
  std::vector<unsigned char> id_buf;
  RenderOutput output;

  bool needs_remap() const { return out.distorted(); }
  bool filtered() const { return scene.camera.pattern_filter == "box"; }
  // A render-resolution image to the output: box-filtered by the supersample factor (into
  // `box`), then remapped through the lens distortion where there is one. `dst` shares
  // the source's data where neither applies.
  void to_output(const cv::Mat& fine_img, cv::Mat& box, cv::Mat& dst) const {
    const cv::Mat* src = &fine_img;
    if (ss > 1) {
      cv::resize(fine_img, box, cv::Size(rw, rh), 0, 0, cv::INTER_AREA);
      src = &box;
    }
    if (needs_remap()) {
      dst.create(out.height, out.width, CV_32FC3);
      cv::remap(*src, dst, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
    } else {
      dst = *src;
    }
  }

  void setup_distortion() {
    if (!needs_remap()) {
      rw = out.width;
      rh = out.height;
      return;
    }
    // Undistort every output pixel once: the maps for cv::remap, and the extent of the
    // undistorted view that the render has to cover.
    map_x.create(out.height, out.width, CV_32FC1);
    map_y.create(out.height, out.width, CV_32FC1);
    std::vector<Eigen::Vector2d> und(static_cast<std::size_t>(out.width) * out.height);
    std::vector<bool> ok(und.size(), false);
    double u0 = 0, u1 = out.width - 1.0, v0 = 0, v1 = out.height - 1.0;
    for (int v = 0; v < out.height; ++v) {
      for (int u = 0; u < out.width; ++u) {
        const auto p = undistort_normalised(out.dist, {(u - out.cx) / out.fx, (v - out.cy) / out.fy});
        const std::size_t i = static_cast<std::size_t>(v) * out.width + u;
        if (!p) continue;
        und[i] = {out.fx * p->x() + out.cx, out.fy * p->y() + out.cy};
        ok[i] = true;
        u0 = std::min(u0, und[i].x());
        u1 = std::max(u1, und[i].x());
        v0 = std::min(v0, und[i].y());
        v1 = std::max(v1, und[i].y());
      }
    }
    // At most 2x the output on each side: stronger distortion leaves the rim black.
    u0 = std::max(u0, -0.5 * out.width);
    v0 = std::max(v0, -0.5 * out.height);
    u1 = std::min(u1, 1.5 * out.width);
    v1 = std::min(v1, 1.5 * out.height);
    ou = std::floor(u0) - 2.0;
    ov = std::floor(v0) - 2.0;
    rw = static_cast<int>(std::ceil(u1 - ou)) + 3;
    rh = static_cast<int>(std::ceil(v1 - ov)) + 3;
    for (int v = 0; v < out.height; ++v) {
      for (int u = 0; u < out.width; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * out.width + u;
        map_x.at<float>(v, u) = ok[i] ? static_cast<float>(und[i].x() - ou) : -1e6f;
        map_y.at<float>(v, u) = ok[i] ? static_cast<float>(und[i].y() - ov) : -1e6f;
      }
    }
  }

  // Pixel coordinates in the fine (supersampled) render of an output pinhole coordinate.
  Eigen::Vector2d fine_px(const Eigen::Vector2d& pinhole) const {
    return {ss * (pinhole.x() - ou + 0.5) - 0.5, ss * (pinhole.y() - ov + 0.5) - 0.5};
  }

  void setup_gl() {
    ctx = render::make_context(scene.render.backend);
    target = std::make_unique<render::RenderTarget>(rw * ss, rh * ss, scene.camera.msaa_samples);
    for (int p = 0; p <= kPatterns; ++p) {
      const int define = p < kPatterns ? p : static_cast<int>(Pattern::photo_floor);
      std::string fs = "#version 330 core\n#define PATTERN ";
      fs.append(std::to_string(define)).append("\n#define PATTERN_FILTER ").append(filtered() ? "1\n" : "0\n");
      fs.append(render::kColourFragmentShader);
      colour[static_cast<std::size_t>(p)].build(render::kColourVertexShader, fs.c_str());
    }
    id.build(render::kIdVertexShader, render::kIdFragmentShader);
    if (!surroundings) coverage.build(render::kIdVertexShader, render::kCoverageFragmentShader);
    if (surroundings) bind_textures(scene.world);
    const std::array<Mesh, kSlots> parts = split_by_pattern(build_static(scene, surroundings));
    for (std::size_t p = 0; p < parts.size(); ++p) world_mesh[p].upload(parts[p]);
    Mesh leader, plate_part;
    build_leader(scene.leader, leader, plate_part, filtered());
    leader_mesh.upload(leader);
    plate_mesh.upload(plate_part);
    if (!plate_part.empty()) build_plate_program(scene.leader.identifier);
    set_tag(scene.leader.identifier);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    // Faces that face away from the camera are not drawn. Every mesh is closed and wound
    // counter-clockwise about its outward normal (Mesh::quad, box, cylinder, ellipsoid),
    // the open ones (the floor, the plate, the enclosure) about the normal of the side
    // they are seen from, so such a face is always hidden behind a front one and the
    // pixels are those of drawing it (but for samples exactly on a silhouette edge,
    // docs/rendering.md, "Back faces"). gl_projection flips the image rows, which mirrors
    // the winding on screen: front faces are clockwise there. About a sixth of a
    // default frame's time went to faces behind others (docs/performance.md).
    if (scene.render.cull_back_faces) {
      glEnable(GL_CULL_FACE);
      glFrontFace(GL_CW);
      glCullFace(GL_BACK);
    } else {
      glDisable(GL_CULL_FACE);
    }
    fine.create(rh * ss, rw * ss, CV_32FC3);
  }

  // The program that draws `look`'s plate (built when first needed).
  Program& plate_program(const IdentifierConfig& look) {
    const bool glossy_look = look.material == "glossy";
    if (look.kind != "checker") return glossy_look ? tag_glossy : tag_plate;
    return glossy_look ? glossy : plate;
  }
  void build_plate_program(const IdentifierConfig& look) {
    Program& p = plate_program(look);
    if (p.id != 0) return;
    const bool is_tag = &p == &tag_plate || &p == &tag_glossy;
    std::string fs = "#version 330 core\n#define PATTERN_FILTER ";
    fs.append(filtered() || is_tag ? "1" : "0")
        .append("\n#define GLOSSY ")
        .append(&p == &glossy || &p == &tag_glossy ? "1\n" : "0\n")
        .append("#define TAG ")
        .append(is_tag ? "1\n" : "0\n");
    fs.append(render::kPlateFragmentShader);
    p.build(render::kColourVertexShader, fs.c_str());
  }

  // The tag's layout and texture for `look` (none for the checker). Throws before any
  // change for an unknown family or id.
  void set_tag(const IdentifierConfig& look) {
    std::optional<TagLayout> t = tag_layout(look);
    if (tag_texture != 0) glDeleteTextures(1, &tag_texture);
    tag_texture = t ? upload_tag_texture(t->bitmap) : 0;
    tag = std::move(t);
  }

  // The texture of a photo material (loaded on first use), else 0. Throws
  // std::invalid_argument for a file that cannot be read.
  GLuint texture_for(const Material& mat) {
    if (mat.pattern != "photo") return 0;
    auto it = std::find_if(textures.begin(), textures.end(), [&](const auto& e) { return e.first == mat.texture; });
    if (it != textures.end()) {
      std::rotate(it, it + 1, textures.end());
      return textures.back().second;
    }
    const PhotoTexture t = load_photo_texture(mat.texture);
    if (textures.size() == kTextureCache) {
      // The oldest goes, unless this frame's other surface uses it.
      auto victim = std::find_if(textures.begin(), textures.end(), [&](const auto& e) {
        return e.second != floor_texture && e.second != wall_texture;
      });
      glDeleteTextures(1, &victim->second);
      textures.erase(victim);
    }
    textures.emplace_back(mat.texture, upload_texture(t));
    return textures.back().second;
  }
  void bind_textures(const WorldConfig& w) {
    const GLuint f = texture_for(w.floor);
    floor_texture = f;
    wall_texture = w.walls ? texture_for(w.wall) : 0;
  }

  void set_lights(const Program& prog, double t) {
    const std::vector<LightState> lights = lights_at(scene.lighting, t);
    Eigen::Vector3f ambient = Eigen::Vector3f::Zero();
    std::vector<float> dir, dir_rgb, pos, pos_rgb;
    for (const LightState& l : lights) {
      const Eigen::Vector3f c = l.rgb.cast<float>();
      if (l.type == "ambient") {
        ambient += c;
      } else if (l.type == "directional") {
        dir.insert(dir.end(), {float(l.direction.x()), float(l.direction.y()), float(l.direction.z())});
        dir_rgb.insert(dir_rgb.end(), {c.x(), c.y(), c.z()});
      } else {
        pos.insert(pos.end(), {float(l.position.x()), float(l.position.y()), float(l.position.z())});
        pos_rgb.insert(pos_rgb.end(), {c.x(), c.y(), c.z()});
      }
    }
    glUniform3fv(prog.ambient, 1, ambient.data());
    const auto nd = static_cast<GLsizei>(dir.size() / 3), np = static_cast<GLsizei>(pos.size() / 3);
    glUniform1i(prog.n_dir, nd);
    glUniform1i(prog.n_point, np);
    if (nd > 0) {
      glUniform3fv(prog.dir, nd, dir.data());
      glUniform3fv(prog.dir_rgb, nd, dir_rgb.data());
    }
    if (np > 0) {
      glUniform3fv(prog.point_pos, np, pos.data());
      glUniform3fv(prog.point_rgb, np, pos_rgb.data());
    }
  }

  // Labels, and the checker's sample points in fine-render pixels for the id test.
  // `grid_fine`: the grid points inside the image, (index, fine-render pixel) of the point
  // moved 1/16 of the way to the checker's centre.
  FrameLabels make_labels(const RenderState& st, std::vector<Eigen::Vector2d>* samples_fine,
                          int* n_samples,
                          std::vector<std::pair<std::size_t, Eigen::Vector2d>>* grid_fine = nullptr) const {
    FrameLabels L;
    L.render_backend = ctx->backend();
    L.render_platform = ctx->platform();
    L.t = st.t;
    L.intrinsics = out;
    L.leader = st.leader;
    L.follower = st.follower;
    const Eigen::Isometry3d T_world_camera = camera_pose_world(st.follower, scene.follower);
    const Eigen::Isometry3d T_cw = T_world_camera.inverse();
    L.T_camera_world = T_cw.matrix();
    L.identifier_look = scene.leader.identifier;
    L.leader_colour = scene.leader.colour;
    const IdentifierGeometry g = identifier_geometry(st.leader, scene.leader);
    L.identifier_centre_world = g.centre;
    L.relative = world_to_follower(st.follower, half_length(scene.follower), g.centre.head<2>());
    L.centre_px = project_camera_point(out, T_cw * g.centre);
    if (tag) {
      TagLabels t;
      t.kind = vision::tag_kind_name(tag->kind);
      t.family = tag->family.name;
      t.id = tag->id;
      std::array<Eigen::Vector2d, 4> c;
      bool all_corners = true;
      const std::array<Eigen::Vector3d, 4> cw = tag_corners_world(g, *tag);
      for (std::size_t i = 0; i < 4 && all_corners; ++i) {
        const auto p = project_camera_point(out, T_cw * cw[i]);
        all_corners = p.has_value();
        if (p) c[i] = *p;
      }
      if (all_corners) t.corners_px = c;
      L.tag = std::move(t);
    }
    std::array<Eigen::Vector2d, 9> grid;
    bool all = true;
    for (std::size_t i = 0; i < 9; ++i) {
      const auto p = project_camera_point(out, T_cw * g.grid[i]);
      if (!p) {
        all = false;
        break;
      }
      grid[i] = *p;
    }
    if (all) {
      L.grid_px = grid;
      double sum = 0.0;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
          const std::size_t i = static_cast<std::size_t>(3 * r + c);
          if (c < 2) sum += (grid[i + 1] - grid[i]).norm();
          if (r < 2) sum += (grid[i + 3] - grid[i]).norm();
        }
      }
      L.block_px = sum / 12.0;
    }
    // Sample the checker on a regular grid of cell centres: a sample counts as seen if
    // it is in front of the camera, inside the output image and (when drawn) its pixel
    // shows identifier geometry.
    const bool facing = (T_world_camera.translation() - g.centre).dot(g.normal) > 0.0;
    int inside = 0;
    const int n = kOcclusionGrid;
    if (samples_fine != nullptr) samples_fine->clear();
    for (int r = 0; r < n && facing; ++r) {
      for (int c = 0; c < n; ++c) {
        const double a = (2.0 * (c + 0.5) / n - 1.0) * g.block_w_m, b = (2.0 * (r + 0.5) / n - 1.0) * g.block_m;
        const Eigen::Vector3d pc = T_cw * (g.centre + a * g.right + b * g.up);
        if (pc.z() <= kNear) continue;
        const auto px = project_camera_point(out, pc);
        if (!px || px->x() < -0.5 || px->y() < -0.5 || px->x() > out.width - 0.5 || px->y() > out.height - 0.5)
          continue;
        ++inside;
        if (samples_fine != nullptr) {
          samples_fine->push_back(
              fine_px({out.fx * pc.x() / pc.z() + out.cx, out.fy * pc.y() / pc.z() + out.cy}));
        }
      }
    }
    *n_samples = n * n;
    if (grid_fine != nullptr) grid_fine->clear();
    for (std::size_t i = 0; i < 9 && grid_fine != nullptr && facing && L.grid_px; ++i) {
      const Eigen::Vector2d& px = (*L.grid_px)[i];
      if (px.x() < -0.5 || px.y() < -0.5 || px.x() >= out.width - 0.5 || px.y() >= out.height - 0.5) continue;
      // The point is tested inside the checker, so that an outer corner or edge midpoint is
      // not judged by a pixel whose centre falls just outside the plate: 1/16 of the way to
      // the centre, and at least kInsetPx fine pixels (at most half way, on a tiny plate).
      // The id test takes the nearest pixel (up to 0.5 px off per axis), so the pixel is
      // still at least ~1 px inside each edge it moved away from.
      constexpr double kInsetPx = 1.5;
      const auto fine_of = [&](const Eigen::Vector3d& p_world) -> std::optional<Eigen::Vector2d> {
        const Eigen::Vector3d pc = T_cw * p_world;
        if (pc.z() <= kNear) return std::nullopt;
        return fine_px({out.fx * pc.x() / pc.z() + out.cx, out.fy * pc.y() / pc.z() + out.cy});
      };
      const auto at_point = fine_of(g.grid[i]), at_centre = fine_of(g.centre);
      if (!at_point || !at_centre) continue;
      const double span_px = (*at_centre - *at_point).norm();
      const double t = i == 4 ? 0.0 : std::clamp(kInsetPx / std::max(span_px, 1e-9), 1.0 / 16.0, 0.5);
      if (const auto p = fine_of(g.grid[i] + t * (g.centre - g.grid[i]))) grid_fine->emplace_back(i, *p);
    }
    // A tag's corners are tested the same way, as points 9..12 (the black square lies on
    // the plate, so the inset point is on identifier geometry unless something covers it).
    if (grid_fine != nullptr && facing && L.tag && L.tag->corners_px) {
      const std::array<Eigen::Vector3d, 4> cw = tag_corners_world(g, *tag);
      for (std::size_t i = 0; i < 4; ++i) {
        const Eigen::Vector2d& px = (*L.tag->corners_px)[i];
        if (px.x() < -0.5 || px.y() < -0.5 || px.x() >= out.width - 0.5 || px.y() >= out.height - 0.5) continue;
        constexpr double kInsetPx = 1.5;
        const Eigen::Vector3d pc = T_cw * cw[i], cc = T_cw * g.centre;
        if (pc.z() <= kNear || cc.z() <= kNear) continue;
        const Eigen::Vector2d a = fine_px({out.fx * pc.x() / pc.z() + out.cx, out.fy * pc.y() / pc.z() + out.cy});
        const Eigen::Vector2d b = fine_px({out.fx * cc.x() / cc.z() + out.cx, out.fy * cc.y() / cc.z() + out.cy});
        const double t = std::clamp(kInsetPx / std::max((b - a).norm(), 1e-9), 1.0 / 16.0, 0.5);
        const Eigen::Vector3d q = T_cw * (cw[i] + t * (g.centre - cw[i]));
        if (q.z() <= kNear) continue;
        grid_fine->emplace_back(kGridPoints + i, fine_px({out.fx * q.x() / q.z() + out.cx, out.fy * q.y() / q.z() + out.cy}));
      }
    }
    L.occluded_fraction = 1.0 - static_cast<double>(inside) / (n * n);
    const bool centre_in = L.centre_px && L.centre_px->x() >= -0.5 && L.centre_px->y() >= -0.5 &&
                           L.centre_px->x() <= out.width - 0.5 && L.centre_px->y() <= out.height - 0.5;
    L.visible = facing && centre_in && L.occluded_fraction <= 0.5;
    return L;
  }
};

Renderer::Renderer(const Scene& scene, RenderLayers layers) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.scene = scene;
  m.surroundings = layers == RenderLayers::all;
  m.out = resolve_intrinsics(scene.camera);
  m.ss = scene.camera.supersample;
  m.far = 4.0 * enclosure_half_width(scene.world);
  if (m.ss < 1 || m.ss > 4) throw std::invalid_argument("camera.supersample: must be in 1..4");
  const int ms = scene.camera.msaa_samples;
  if (ms != 1 && ms != 2 && ms != 4) throw std::invalid_argument("camera.msaa_samples: allowed 1, 2, 4");
  int n_dir = 0, n_point = 0;
  for (const Light& l : scene.lighting.lights) {
    n_dir += l.type == "directional";
    n_point += l.type == "point";
  }
  if (n_dir > render::kMaxLights || n_point > render::kMaxLights) {
    throw std::invalid_argument("lighting.lights: at most " + std::to_string(render::kMaxLights) +
                                " directional and " + std::to_string(render::kMaxLights) + " point lights");
  }
  m.setup_distortion();
  m.setup_gl();
}

void Renderer::set_world_dressing(const Material& floor, const std::vector<Distractor>& distractors) {
  set_world_dressing(floor, impl_->scene.world.wall, distractors);
}

void Renderer::set_world_dressing(const Material& floor, const Material& wall,
                                  const std::vector<Distractor>& distractors) {
  Impl& m = *impl_;
  if (floor == m.scene.world.floor && wall == m.scene.world.wall && distractors == m.scene.distractors) return;
  Scene changed = m.scene;
  changed.world.floor = floor;
  changed.world.wall = wall;
  changed.distractors = distractors;
  const std::array<Mesh, kSlots> parts = split_by_pattern(build_static(changed, m.surroundings));  // throws before any change
  m.ctx->make_current();
  if (m.surroundings) m.bind_textures(changed.world);  // throws for a photograph that cannot be read
  for (std::size_t p = 0; p < parts.size(); ++p) m.world_mesh[p].refill(parts[p]);
  m.scene = std::move(changed);
}

void Renderer::set_leader_look(const std::array<double, 3>& colour, const IdentifierConfig& identifier) {
  Impl& m = *impl_;
  if (colour == m.scene.leader.colour && identifier == m.scene.leader.identifier) return;
  RobotConfig changed = m.scene.leader;
  changed.colour = colour;
  changed.identifier = identifier;
  Mesh leader, plate;
  build_leader(changed, leader, plate, m.filtered());  // throws before any change
  m.ctx->make_current();
  if (!plate.empty()) m.build_plate_program(changed.identifier);
  m.set_tag(changed.identifier);
  m.leader_mesh.refill(leader);
  m.plate_mesh.refill(plate);
  m.scene.leader = changed;
}

Renderer::~Renderer() {
  if (impl_ && impl_->ctx) {
    // A context current in another thread cannot be bound here (EGL_BAD_ACCESS, e.g. a
    // Python Simulation collected in another thread): a destructor must not throw, and
    // destroying the context frees its objects anyway (EGL defers that until the other
    // thread lets go of it).
    try {
      impl_->ctx->make_current();
    } catch (const render::BackendUnavailable&) {
      if (impl_->target) impl_->target->abandon();
      return;
    }
    for (GpuMesh& g : impl_->world_mesh) g.release();
    for (const auto& t : impl_->textures) glDeleteTextures(1, &t.second);
    impl_->leader_mesh.release();
    impl_->plate_mesh.release();
    for (const Program& p : impl_->colour) {
      if (p.id != 0) glDeleteProgram(p.id);
    }
    if (impl_->id.id != 0) glDeleteProgram(impl_->id.id);
    if (impl_->glossy.id != 0) glDeleteProgram(impl_->glossy.id);
    if (impl_->plate.id != 0) glDeleteProgram(impl_->plate.id);
    if (impl_->tag_plate.id != 0) glDeleteProgram(impl_->tag_plate.id);
    if (impl_->tag_glossy.id != 0) glDeleteProgram(impl_->tag_glossy.id);
    if (impl_->tag_texture != 0) glDeleteTextures(1, &impl_->tag_texture);
    if (impl_->coverage.id != 0) glDeleteProgram(impl_->coverage.id);
    impl_->target.reset();
  }
}

const Intrinsics& Renderer::intrinsics() const { return impl_->out; }

std::string Renderer::gl_description() const {
  impl_->ctx->make_current();
  const std::string platform = impl_->ctx->platform();
  return impl_->ctx->backend() + (platform.empty() ? "" : " (" + platform + ")") + ": " +
         reinterpret_cast<const char*>(glGetString(GL_RENDERER)) + " | " +
         reinterpret_cast<const char*>(glGetString(GL_VERSION));
}

std::string Renderer::backend() const { return impl_->ctx->backend(); }
std::string Renderer::platform() const { return impl_->ctx->platform(); }

FrameLabels Renderer::labels(const RenderState& state) const {
  int n = 0;
  return impl_->make_labels(state, nullptr, &n);
}

const RenderOutput& Renderer::render(const RenderState& st) {
  Impl& m = *impl_;
  m.ctx->make_current();
  std::vector<Eigen::Vector2d> samples;
  std::vector<std::pair<std::size_t, Eigen::Vector2d>> grid_samples;
  int n_samples = 0;
  FrameLabels labels = m.make_labels(st, &samples, &n_samples, &grid_samples);

  const Eigen::Isometry3d T_world_camera = camera_pose_world(st.follower, m.scene.follower);
  const double s = m.ss;
  const Eigen::Matrix4d P = gl_projection(s * m.out.fx, s * m.out.fy, s * (m.out.cx - m.ou + 0.5) - 0.5,
                                          s * (m.out.cy - m.ov + 0.5) - 0.5, m.rw * m.ss, m.rh * m.ss,
                                          m.far);
  const Eigen::Matrix4f clip = to_gl(P * T_world_camera.inverse().matrix());
  const Eigen::Vector3f cam = T_world_camera.translation().cast<float>();

  const Eigen::Matrix4f identity = Eigen::Matrix4f::Identity();
  const Eigen::Matrix4f model = to_gl(leader_model(st.leader));
  // The leader first: it is nearest, so the floor behind it fails the early depth test.
  auto draw = [&](const Program& prog, const GpuMesh& mesh, const Eigen::Matrix4f& M) {
    if (mesh.count == 0) return;
    glUniformMatrix4fv(prog.clip, 1, GL_FALSE, clip.data());
    glUniformMatrix4fv(prog.model, 1, GL_FALSE, M.data());
    glBindVertexArray(mesh.vao);
    glDrawArrays(GL_TRIANGLES, 0, mesh.count);
  };
  auto use_colour = [&](const Program& prog) {
    glUseProgram(prog.id);
    m.set_lights(prog, st.t);
    glUniform3fv(prog.camera_pos, 1, cam.data());
  };

  m.target->bind_colour();
  if (m.surroundings) {
    glClear(GL_DEPTH_BUFFER_BIT);  // no colour clear: the enclosure covers every pixel
  } else {
    glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  }
  // Front to back, so that the depth test drops hidden fragments before they are shaded:
  // the plate first (the body behind it is not drawn there), then the leader, then the
  // world. Depths never tie between these, so the order changes no pixel.
  if (m.plate_mesh.count > 0) {
    const IdentifierConfig& look = m.scene.leader.identifier;
    const Program& prog = m.plate_program(look);
    use_colour(prog);
    glUniform1f(prog.specular, static_cast<float>(look.specular));
    glUniform1f(prog.shininess, static_cast<float>(look.shininess));
    if (m.tag) {
      const std::optional<Eigen::Vector3d> frame = identifier_frame_albedo(look.frame_colour);
      const Eigen::Vector3f f = frame ? Eigen::Vector3f(frame->cast<float>()) : Eigen::Vector3f::Zero();
      const Eigen::Vector3f dark = kIdBlack.cast<float>(), light = kIdWhite.cast<float>();
      glUniform3fv(prog.frame, 1, f.data());
      glUniform3fv(prog.tag_dark, 1, dark.data());
      glUniform3fv(prog.tag_light, 1, light.data());
      glUniform1i(prog.tag_cells, m.tag->family.cells);
      glUniform1f(prog.tag_cell, static_cast<float>(m.tag->cell_m));
      glActiveTexture(GL_TEXTURE0);
      glBindTexture(GL_TEXTURE_2D, m.tag_texture);
    } else if (m.filtered()) {
      const PlateLook p = plate_look(look);
      glUniform3fv(prog.ink_red, 1, p.red.data());
      glUniform3fv(prog.ink_green, 1, p.green.data());
      glUniform3fv(prog.frame, 1, p.frame.data());
      glUniform2fv(prog.block, 1, p.block.data());
    }
    draw(prog, m.plate_mesh, model);
  }
  use_colour(m.colour[0]);
  draw(m.colour[0], m.leader_mesh, model);
  for (std::size_t p = 0; p < kPatterns; ++p) {
    if (m.world_mesh[p].count == 0) continue;
    if (p != 0) use_colour(m.colour[p]);
    draw(m.colour[p], m.world_mesh[p], identity);
  }
  for (const std::size_t slot : {kFloorSlot, kWallSlot}) {
    if (m.world_mesh[slot].count == 0) continue;
    const Program& photo = m.colour[kPatterns];
    use_colour(photo);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, slot == kFloorSlot ? m.floor_texture : m.wall_texture);
    draw(photo, m.world_mesh[slot], identity);
  }

  // Id pass, only over the rectangle that holds the checker's sample points (GL window
  // rows are image rows here, see gl_projection).
  if (!samples.empty()) {
    double a0 = 1e30, b0 = 1e30, a1 = -1e30, b1 = -1e30;
    for (const Eigen::Vector2d& p : samples) {
      a0 = std::min(a0, p.x());
      b0 = std::min(b0, p.y());
      a1 = std::max(a1, p.x());
      b1 = std::max(b1, p.y());
    }
    for (const auto& [i, p] : grid_samples) {
      a0 = std::min(a0, p.x());
      b0 = std::min(b0, p.y());
      a1 = std::max(a1, p.x());
      b1 = std::max(b1, p.y());
    }
    const int fw = m.target->width(), fh = m.target->height();
    const int x0 = std::clamp(static_cast<int>(std::floor(a0)), 0, fw);
    const int y0 = std::clamp(static_cast<int>(std::floor(b0)), 0, fh);
    const int x1 = std::clamp(static_cast<int>(std::ceil(a1)) + 1, 0, fw);
    const int y1 = std::clamp(static_cast<int>(std::ceil(b1)) + 1, 0, fh);
    int seen = 0;
    if (x1 > x0 && y1 > y0) {
      m.target->bind_id(x0, y0, x1, y1);
      glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
      glUseProgram(m.id.id);
      draw(m.id, m.leader_mesh, model);
      draw(m.id, m.plate_mesh, model);
      for (const GpuMesh& g : m.world_mesh) draw(m.id, g, identity);
      const int w = x1 - x0, h = y1 - y0;
      m.id_buf.resize(static_cast<std::size_t>(w) * h);
      m.target->read_id(x0, y0, w, h, m.id_buf.data());
      for (const Eigen::Vector2d& p : samples) {
        const int px = std::clamp(static_cast<int>(std::lround(p.x())), x0, x1 - 1);
        const int py = std::clamp(static_cast<int>(std::lround(p.y())), y0, y1 - 1);
        seen += m.id_buf[static_cast<std::size_t>(py - y0) * w + (px - x0)] > 127;
      }
      if (!grid_samples.empty()) {
        // Indices 0..8 are the grid points, 9..12 a tag's corners (make_labels).
        std::array<bool, 9> hidden{};
        std::array<bool, 4> corner_hidden{};
        bool grid_tested = false, corner_tested = false;
        for (const auto& [i, p] : grid_samples) {
          const int px = std::clamp(static_cast<int>(std::lround(p.x())), x0, x1 - 1);
          const int py = std::clamp(static_cast<int>(std::lround(p.y())), y0, y1 - 1);
          const bool covered = m.id_buf[static_cast<std::size_t>(py - y0) * w + (px - x0)] <= 127;
          if (i < kGridPoints) {
            hidden[i] = covered;
            grid_tested = true;
          } else {
            corner_hidden[i - kGridPoints] = covered;
            corner_tested = true;
          }
        }
        if (grid_tested) labels.grid_occluded = hidden;
        if (corner_tested && labels.tag) labels.tag->corners_occluded = corner_hidden;
      }
    }
    labels.occluded_fraction = 1.0 - static_cast<double>(seen) / n_samples;
    labels.visible = labels.visible && labels.occluded_fraction <= 0.5;
  }
  m.target->read_rgb(m.fine.ptr<float>());

  m.to_output(m.fine, m.undistorted, m.output.radiance);
  if (!m.surroundings) {
    // Coverage: the same geometry drawn as 1 on 0, filtered and remapped like the
    // radiance, so radiance + (1 - coverage) x background composites exactly.
    m.target->bind_colour();
    glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glUseProgram(m.coverage.id);
    draw(m.coverage, m.leader_mesh, model);
    draw(m.coverage, m.plate_mesh, model);  // a glossy plate's own mesh (empty when matte)
    for (const GpuMesh& g : m.world_mesh) draw(m.coverage, g, identity);
    m.fine_coverage.create(m.fine.rows, m.fine.cols, CV_32FC3);
    m.target->read_rgb(m.fine_coverage.ptr<float>());
    m.to_output(m.fine_coverage, m.undistorted_coverage, m.output.coverage);
  }
  m.output.labels = std::move(labels);
  return m.output;
}

}  // namespace lfsim::sim

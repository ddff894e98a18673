// The off-screen renderer: draws the follower camera's view of a scene as linear
// radiance in floating point, and computes the exact labels of that view.
// Design, projection derivation and label definitions: docs/rendering.md.
#pragma once

#include "lfsim/core/frames.hpp"
#include "lfsim/sim/render/render_config.hpp"
#include "lfsim/sim/scene.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace lfsim::sim {

// Pinhole intrinsics resolved from CameraOptics: fx = fy from hfov_deg when fx <= 0,
// principal point at ((w-1)/2, (h-1)/2) when cx or cy < 0.
struct Intrinsics {
  int width = 0, height = 0;  // px
  double fx = 0, fy = 0, cx = 0, cy = 0;  // px, OpenCV convention
  std::array<double, 5> dist{0, 0, 0, 0, 0};  // k1 k2 p1 p2 k3

  Eigen::Matrix3d K() const;
  bool distorted() const;  // any distortion coefficient non-zero
};
Intrinsics resolve_intrinsics(const CameraOptics& optics);

// Brown distortion on normalised coordinates, exactly as cv::projectPoints applies it
// (k1 k2 p1 p2 k3; no thin-prism or tilt terms).
Eigen::Vector2d distort_normalised(const std::array<double, 5>& dist, const Eigen::Vector2d& xy);
// Inverse of distort_normalised by Newton's method; nullopt where it does not converge
// to 1e-12 (outside the region where the polynomial is invertible).
std::optional<Eigen::Vector2d> undistort_normalised(const std::array<double, 5>& dist,
                                                    const Eigen::Vector2d& xy_distorted);
// Projects a point in the camera frame to distorted pixels (cv::projectPoints math);
// nullopt when it is not in front of the camera (z <= 0).
std::optional<Eigen::Vector2d> project_camera_point(const Intrinsics& in, const Eigen::Vector3d& p_camera);

// Linear-RGB colour of a black body at `kelvin`, normalised so that 6500 K is
// (1, 1, 1) and every colour has Rec. 709 luminance 1 (docs/rendering.md). Clamped
// to [1667, 25000] K, the range of the Planckian-locus fit it uses.
Eigen::Vector3d colour_temperature_rgb(double kelvin);

// The identifier's albedos (linear RGB) by name: the block inks of IdentifierConfig::inks
// and the frame of IdentifierConfig::frame_colour (nullopt for "none"); values and
// sources in docs/rendering.md, "The identifier's look". Throw std::invalid_argument for
// an unknown name.
struct IdentifierInks {
  Eigen::Vector3d red, green;
};
IdentifierInks identifier_inks(const std::string& inks);
std::optional<Eigen::Vector3d> identifier_frame_albedo(const std::string& frame_colour);

// One light's effective state at a time.
struct LightState {
  std::string type;           // ambient | directional | point
  Eigen::Vector3d direction;  // unit, W, direction of travel (directional)
  Eigen::Vector3d position;   // m, W (point)
  Eigen::Vector3d rgb;        // linear radiance scale per channel = intensity x colour
};
// The lights at time t after applying LightingConfig::schedule (events sorted by t;
// each ramps linearly, in RGB, from the state at its start over ramp_s).
std::vector<LightState> lights_at(const LightingConfig& lighting, double t);

// The robots' poses for one frame (from the physics world, or the scene's start poses).
struct RenderState {
  double t = 0.0;  // s, scene time (lighting schedule)
  Pose2 leader;
  Pose2 follower;
};

// A fiducial tag's ground truth (identifier.kind apriltag | aruco; docs/fiducials.md).
// Its centre is FrameLabels::centre_px, its visibility FrameLabels::visible.
struct TagLabels {
  std::string kind;    // apriltag | aruco
  std::string family;  // tag36h11, DICT_4X4_50, ...
  int id = 0;
  // The black border square's outer corners, distorted px, in the library's corner order
  // (lfsim/vision/fiducial.hpp); nullopt when one is behind the camera.
  std::optional<std::array<Eigen::Vector2d, 4>> corners_px;
  // Per corner (as corners_px), from the drawn frame's id pass as FrameLabels::grid_occluded:
  // true where other geometry covers the tag a little inside that corner. nullopt from
  // labels() (nothing drawn) or with no corner in the image.
  std::optional<std::array<bool, 4>> corners_occluded;
};

// Ground truth of one frame (docs/rendering.md, "Labels").
struct FrameLabels {
  double t = 0.0;                       // s
  std::int64_t frame = -1;              // frame index, -1 = not part of a sequence
  Intrinsics intrinsics;
  Eigen::Matrix4d T_camera_world = Eigen::Matrix4d::Identity();  // W -> C (OpenCV)
  Pose2 leader, follower;
  Eigen::Vector3d identifier_centre_world = Eigen::Vector3d::Zero();  // m, W
  std::optional<Eigen::Vector2d> centre_px;  // distorted px; nullopt = behind the camera
  std::optional<std::array<Eigen::Vector2d, 9>> grid_px;  // row by row, top row first
  bool visible = false;
  double occluded_fraction = 1.0;       // 0..1 of the checker area
  // Per grid point (as grid_px), from the drawn frame's id pass: true where other geometry
  // covers the checker at that point (tested a little inside the checker, so that an
  // outer corner is not judged by a pixel straddling its edge: docs/rendering.md,
  // "Labels"). false for a point outside the image or not tested; nullopt from labels()
  // (nothing drawn) or with no point in the image.
  std::optional<std::array<bool, 9>> grid_occluded;
  double block_px = 0.0;                // px, mean distance between adjacent grid points
  Eigen::Vector2d relative = Eigen::Vector2d::Zero();  // m, identifier centre in F (X, Y)
  IdentifierConfig identifier_look;     // the leader's identifier as drawn (frame, inks, aspect, material)
  std::optional<TagLabels> tag;         // the identifier is a fiducial tag (nullopt: the checker)
  std::array<double, 3> leader_colour{0.0, 0.0, 0.0};  // linear RGB, the leader body's albedo
  nlohmann::json camera_effects = nlohmann::json::object();  // CmosCamera::last_parameters()
  std::string render_backend;           // "egl" | "osmesa": the GL back-end that drew it
  std::string render_platform;          // EGL's "device" | "surfaceless"; "" for OSMesa

  nlohmann::json to_json() const;
};

// llvmpipe's rasteriser threads for this process (LP_NUM_THREADS; docs/rendering.md,
// "Threads"). Mesa reads the variable once, when the first context is made.
struct RenderThreads {
  std::string lp_num_threads;  // the value in force; "" = unset: llvmpipe's default, one per core
  std::string chosen_by;       // "user" (set before lfsim started) | "lfsim" (choose_render_threads)
                               // | "" (nobody: llvmpipe's default)
  std::string reason;          // why lfsim chose it, e.g. "4 renderers side by side"
  nlohmann::json to_json() const;
};

// Sets LP_NUM_THREADS for the `side_by_side` renderers that will draw at once (1: one run;
// N: --jobs N), unless the user set it: 0 (each renderer rasterises in its own thread)
// when several renderers share the cores or the machine has at most kFewCores of them,
// llvmpipe's default otherwise. Acts only before the first context of the process (and
// only once); call it before any thread starts, as setenv is not thread-safe. It also
// chooses the camera model's threads for the same use (choose_camera_threads, cmos.hpp).
// Returns what is in force.
inline constexpr unsigned kFewCores = 4;
RenderThreads choose_render_threads(int side_by_side);
// What is in force now.
RenderThreads render_threads();

struct RenderOutput {
  cv::Mat radiance;  // CV_32FC3, linear R,G,B, rows top to bottom (reused between frames)
  FrameLabels labels;
  // RenderLayers::foreground only: the share of each pixel that the drawn geometry covers,
  // in [0, 1] (all three channels equal), filtered like the radiance, which is then
  // premultiplied: radiance + (1 - coverage) x background composites onto a background.
  cv::Mat coverage;
};

// What a Renderer draws: the whole scene, or the foreground alone (the leader, obstacles
// and distractors, without floor, walls and the enclosure) on a transparent black.
enum class RenderLayers { all, foreground };

// Owns its GL context and makes it current on each call: use a Renderer from one
// thread at a time (several Renderers may coexist).
class Renderer {
 public:
  // Builds the static geometry and the GL state for `scene`; throws
  // std::invalid_argument for a scene it cannot render, std::runtime_error when no GL
  // context can be created.
  explicit Renderer(const Scene& scene, RenderLayers layers = RenderLayers::all);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Draws the frame. The returned radiance shares its buffer with the next call's:
  // clone it to keep it.
  const RenderOutput& render(const RenderState& state);

  // Replaces the floor's material and the distractor list (the scene's world.floor and
  // distractors) for the frames that follow, in the same GL context: the static meshes
  // are rebuilt and their vertex buffers refilled. Frames rendered afterwards are
  // byte-identical to those of a Renderer built from the scene with these values.
  // Nothing is rebuilt when both equal the current ones. Throws std::invalid_argument
  // for an unknown pattern or shape, leaving the renderer unchanged.
  void set_world_dressing(const Material& floor, const std::vector<Distractor>& distractors);
  // The same, with the walls' material as well (world.wall); a photo material's
  // texture is read on first use (std::invalid_argument naming the file if it cannot be).
  void set_world_dressing(const Material& floor, const Material& wall, const std::vector<Distractor>& distractors);

  // Replaces the leader body's colour and its identifier (look and size) for the frames
  // that follow, like set_world_dressing: byte-identical to a fresh Renderer of the
  // scene with these values, nothing rebuilt when both are unchanged, and an unknown
  // name throws std::invalid_argument leaving the renderer as it was.
  void set_leader_look(const std::array<double, 3>& colour, const IdentifierConfig& identifier);

  // Labels only, without drawing (occluded_fraction from geometry is not available:
  // it is set to 0 when the checker is fully inside the image, else the fraction outside).
  FrameLabels labels(const RenderState& state) const;

  const Intrinsics& intrinsics() const;
  // "BACKEND: OpenGL renderer string | version" of the context in use.
  std::string gl_description() const;
  // The back-end in use, "egl" or "osmesa" (scene key render.backend; auto resolved).
  std::string backend() const;
  // EGL's platform: "device" (an EGL device: a GPU's, or Mesa's software one under
  // LFSIM_EGL_PLATFORM=device) or "surfaceless"; "" for OSMesa.
  std::string platform() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lfsim::sim

// The domain-randomisation ranges of `lfsim dataset`: a scene's `dataset:` section
// (docs/scenes.md, "dataset"; what each draw does: docs/datasets.md, "Randomisation").
// Every range is [min, max] with min <= max; a range with min == max is a constant.
// The defaults reproduce the datasets made before scenes could declare ranges: the
// paper's working range (0.3..2.5 m ahead, within the field of view), no colour cast,
// no random distractors, no occluders, the scene's own floor.
#pragma once

#include "lfsim/core/config_table.hpp"
#include "lfsim/sim/camera/cmos_config.hpp"

#include <array>
#include <string>
#include <vector>

namespace lfsim::sim {

// Per-channel gains on the camera's output colour, after white balance (they scale the
// rows of the colour-correction matrix), so gray-world white balance does not remove
// them: a cast the detector has to live with. 1 = no cast.
struct ColourCastRandomisation {
  std::array<double, 2> red{1.0, 1.0};    // gain on R; typical [0.8, 1.2]
  std::array<double, 2> green{1.0, 1.0};  // gain on G; typical [0.8, 1.3]
  std::array<double, 2> blue{1.0, 1.0};   // gain on B; typical [0.8, 1.2]
};

// Objects added at random to every sample, besides the scene's own `distractors`. They
// stand on the floor in the visible workspace (the follower-frame sector below), never
// on the leader nor between the camera and the identifier (they would occlude it).
struct DistractorRandomisation {
  std::array<int, 2> count{0, 0};  // objects per sample, drawn uniformly; typical [0, 6]
  std::vector<std::string> shapes{"box", "sphere", "plate"};  // drawn uniformly (repeat a name to weight it)
  // Colour classes drawn uniformly: red = red-ish (R 0.45..0.9, G and B 0.02..0.15),
  // green = green-ish (G 0.3..0.7, R 0.02..0.15, B 0.02..0.2), other = any colour
  // (each channel 0.05..0.9), linear albedo. Red and green ones are the real test for
  // a red/green identifier detector.
  std::vector<std::string> colours{"red", "green", "other"};
  std::array<double, 2> size_m{0.03, 0.15};   // m, each extent (sphere: diameter; plate: its
                                              // two large sides, 1 cm thick, upright); typical [0.03, 0.15]
  std::array<double, 2> range_m{0.3, 3.0};    // m, distance of the centre ahead of the follower's front
  double bearing_max_deg = 30.0;              // deg, |bearing| of the centre; typical half the field of view
};

// The floor's material drawn per sample. With `patterns` empty the floor is the
// scene's world.floor and the other keys are not used.
struct FloorRandomisation {
  std::vector<std::string> patterns;            // of tiles, carpet, wood, plain; drawn uniformly;
                                                // typical all four; empty = world.floor unchanged
  std::array<double, 2> albedo{0.3, 0.7};       // mean linear albedo of the three channels; typical [0.2, 0.8]
  double tint = 0.1;                            // relative per-channel deviation: channel c is
                                                // albedo * (1 + tint * u_c), u_c uniform in [-1, 1]; typical 0.1
  std::array<double, 2> tile_size_m{0.15, 0.6};  // m, pattern period; typical [0.1, 0.8]
};

// The identifier's look drawn per sample (leader.identifier's keys, docs/rendering.md
// "The identifier's look"). An empty list, or block_aspect [0, 0], keeps the scene's own
// value.
struct IdentifierRandomisation {
  std::vector<std::string> frame_colours;        // of white, black, grey, none; drawn uniformly;
                                                 // typical all four; empty = identifier.frame_colour
  std::vector<std::string> inks;                 // of primary, print; empty = identifier.inks
  std::array<double, 2> block_aspect{0.0, 0.0};  // block width / height; typical [0.5, 2];
                                                 // [0, 0] = identifier.block_aspect
  std::vector<std::string> materials;            // of matte, glossy; empty = identifier.material
  std::array<double, 2> specular{0.1, 0.6};      // glossy draws: lobe strength; typical [0.1, 0.6];
                                                 // used only with materials
  std::array<double, 2> border_m{0.0, 0.0};      // m, the frame's width; typical [0.005, 0.03];
                                                 // [0, 0] = identifier.border_m
};

// The leader body's albedo drawn per sample from colour classes (linear, per channel):
// dark (0.02..0.2 each, today's body 0.15, 0.15, 0.18 among them), grey (one level
// 0.2..0.7), and red, green, other as for distractors. A red or green body beside
// the checker is a hard case for a red/green detector.
struct LeaderColourRandomisation {
  std::vector<std::string> classes;  // of dark, grey, red, green, other; drawn uniformly;
                                     // empty = leader.colour unchanged
};

// Photographs drawn per sample: on the walls and the floor (`lfsim dataset`), and as the
// whole background of `lfsim dataset --source composite`. With `photos` empty no sample
// gets a photograph (the composite source then uses `system`).
struct BackgroundRandomisation {
  std::vector<std::string> photos;  // image files or folders (their own .jpg/.jpeg/.png
                                    // files), relative to the scene file; `system` = the
                                    // Debian wallpaper folders; empty = off
  double walls_share = 0.0;         // probability that a sample's walls show a photo; typical 0.5
  double floor_share = 0.0;         // probability that a sample's floor shows a photo; typical 0.3
  std::array<double, 2> texture_size_m{1.0, 4.0};  // m, width one copy of a photo covers (its
                                                   // height by the photo's aspect); typical [1, 4]
};

// The camera's lens and post-tone ISP stages drawn per sample (docs/datasets.md,
// "Camera stages"): each stage is on with probability `share`, its parameters then
// uniform in their ranges. The defaults draw nothing and switch nothing on.
struct DefocusRandomisation {
  double share = 0.0;                          // probability of a defocused sample; typical 0.3
  std::vector<std::string> models{"disc"};     // PSF drawn uniformly (repeat a name to weight it)
  std::array<double, 2> radius_px{0.3, 1.5};   // px, disc radius; typical [0.3, 1.5]
  std::array<double, 2> sigma_px{0.3, 1.0};    // px, gaussian sigma; typical [0.3, 1.0]
};
struct LateralCaRandomisation {
  double share = 0.0;                            // typical 0.3
  std::array<double, 2> scale{-0.002, 0.002};    // k_R and k_B, each drawn here; typical +-0.002
};
struct SharpenRandomisation {
  double share = 0.0;                          // typical 0.5
  std::array<double, 2> amount{0.2, 1.0};      // typical [0.2, 1.0]
  std::array<double, 2> sigma_px{0.7, 1.5};    // px; typical [0.7, 1.5]
};
struct ChromaDenoiseRandomisation {
  double share = 0.0;                          // typical 0.3
  std::array<double, 2> sigma_px{1.0, 2.5};    // px; typical [1, 2.5]
};
struct YuvRandomisation {
  std::vector<std::string> formats{"444"};          // drawn uniformly; 444 = full chroma (stage off)
  std::vector<std::string> upsample{"bilinear"};    // drawn uniformly
};
struct CameraStagesRandomisation {
  DefocusRandomisation defocus;
  LateralCaRandomisation lateral_ca;
  SharpenRandomisation sharpen;
  ChromaDenoiseRandomisation chroma_denoise;
  YuvRandomisation yuv;
  // Whether any stage can be drawn on (else the sample's camera is the preset's alone).
  bool any() const {
    return defocus.share > 0 || lateral_ca.share > 0 || sharpen.share > 0 || chroma_denoise.share > 0 ||
           yuv.formats.size() > 1 || yuv.formats.front() != "444";
  }
};

struct DatasetRandomisation {
  // The identifier centre relative to the follower (polar in the follower frame F:
  // range from the front-edge centre, bearing positive to the left) and the leader's
  // heading relative to the follower's.
  std::array<double, 2> range_m{0.3, 2.5};  // m, identifier distance ahead; typical [0.3, 2.5]
  double bearing_max_deg = 25.0;            // deg, |bearing| of positives; typical just inside half the field of view
  double yaw_max_deg = 30.0;                // deg, |relative heading| of the leader; typical 30
  // Negatives, as shares of all samples (their sum at most 1): the leader turned out of
  // view (bearing beyond the field of view), or in view behind an occluding box placed
  // between the camera and the identifier.
  double out_of_view_share = 0.1;  // typical 0.1
  double occluded_share = 0.0;     // typical 0.1
  // Lighting: every light scaled by one factor and given one colour temperature.
  std::array<double, 2> light_scale{0.3, 3.0};               // multiplier on every light; typical [0.3, 3]
  std::array<double, 2> colour_temperature_k{3000.0, 8000.0};  // K, light colour; typical [3000, 8000]
  ColourCastRandomisation colour_cast;
  // CMOS presets drawn uniformly (cmos_preset_names(); repeat a name to weight it).
  std::vector<std::string> camera_presets{"ideal", "normal", "green-cast", "weak-light", "bright-light"};
  DistractorRandomisation distractors;
  FloorRandomisation floor;
  IdentifierRandomisation identifier;
  LeaderColourRandomisation leader_colour;
  BackgroundRandomisation backgrounds;
  CameraStagesRandomisation camera_stages;
};

// What each key allows (docs/scenes.md): the scene parser and validate() both read these.
namespace dataset_tables {
inline const auto& colour_cast() {
  using C = ColourCastRandomisation;
  // A gain of 0 would black a channel out; beyond 4 nothing is left of the image but clipping.
  constexpr core::Range gain = core::Range::closed(0.05, 4.0);
  static const auto t = core::table<C>(core::interval("red", &C::red, "", gain, "gain on R; typical [0.85, 1.15]"),
                                       core::interval("green", &C::green, "", gain,
                                                      "gain on G; typical [0.85, 1.25] (a green cast)"),
                                       core::interval("blue", &C::blue, "", gain, "gain on B"));
  return t;
}
inline const auto& distractors() {
  using C = DistractorRandomisation;
  using core::Range;
  static const auto t = core::table<C>(
      // A few hundred triangles each: 64 keeps a sample's render time bounded.
      core::interval("count", &C::count, "", Range::closed(0, 64), "objects per sample, drawn uniformly"),
      core::names("shapes", &C::shapes, {"box", "sphere", "plate"}, 1,
                  "sphere: one diameter; plate: upright, 1 cm thick; repeat a name to weight it"),
      core::names("colours", &C::colours, {"red", "green", "other"}, 1,
                  "colour classes drawn uniformly (repeat a name to weight it)"),
      core::interval("size_m", &C::size_m, "m", Range::closed(0.005, 2.0), "each extent drawn in this range"),
      core::interval("range_m", &C::range_m, "m", Range::closed(0.0, 50.0),
                     "distance of the centre ahead of the follower's front"),
      core::number("bearing_max_deg", &C::bearing_max_deg, "deg", Range::closed(0.0, 180.0),
                   "the centre's bearing is drawn in [-b, b]"));
  return t;
}
inline const auto& floor() {
  using C = FloorRandomisation;
  using core::Range;
  static const auto t = core::table<C>(
      core::names("patterns", &C::patterns, {"tiles", "carpet", "wood", "plain"}, 0,
                  "drawn uniformly; empty = world.floor unchanged (then the other keys are not allowed)"),
      core::interval("albedo", &C::albedo, "", Range::closed(0.0, 1.0), "mean linear albedo of the three channels"),
      core::number("tint", &C::tint, "", Range::closed(0.0, 1.0),
                   "channel c = a (1 + tint u_c), u_c uniform in [-1, 1], clipped to [0, 1]"),
      core::interval("tile_size_m", &C::tile_size_m, "m", Range::closed(0.01, 10.0), "pattern period"));
  return t;
}
// An aspect range is [0, 0] (the scene's own) or a range of aspects the scene could hold.
inline void check_identifier(const IdentifierRandomisation& c) {
  if (c.block_aspect[1] > 0.0 && c.block_aspect[0] < 0.25)
    throw core::ConfigError("block_aspect", "min " + format_double(c.block_aspect[0]) +
                                                " < 0.25 (allowed [0, 0] = the scene's own, or [min, max] in [0.25, 4])");
}
inline const auto& identifier() {
  using C = IdentifierRandomisation;
  using core::Range;
  static const auto t = core::table<C>(
      &check_identifier,
      core::names("frame_colours", &C::frame_colours, {"white", "black", "grey", "none"}, 0,
                  "drawn uniformly; empty = leader.identifier.frame_colour"),
      core::names("inks", &C::inks, {"primary", "print"}, 0, "drawn uniformly; empty = leader.identifier.inks"),
      core::interval("block_aspect", &C::block_aspect, "", Range::closed(0.0, 4.0),
                     "block width / height; [0, 0] = leader.identifier.block_aspect, else within [0.25, 4]"),
      core::names("materials", &C::materials, {"matte", "glossy"}, 0,
                  "drawn uniformly; empty = leader.identifier.material (then specular is not allowed)"),
      core::interval("specular", &C::specular, "", Range::closed(0.0, 1.0),
                     "glossy draws: the lobe's strength (shininess stays the scene's)"),
      core::added(core::interval("border_m", &C::border_m, "m", Range::closed(0.0, 1.0),
                                 "the frame's width, drawn uniformly; [0, 0] = leader.identifier.border_m")));
  return t;
}
inline const auto& leader_colour() {
  using C = LeaderColourRandomisation;
  static const auto t = core::table<C>(core::names("classes", &C::classes, {"dark", "grey", "red", "green", "other"}, 0,
                                                   "body colour classes drawn uniformly; empty = leader.colour"));
  return t;
}
// A share of samples without photographs to draw from would silently be none.
inline void check_backgrounds(const BackgroundRandomisation& c) {
  if (c.photos.empty() && (c.walls_share > 0.0 || c.floor_share > 0.0))
    throw core::ConfigError(c.walls_share > 0.0 ? "walls_share" : "floor_share",
                            "photos on walls or floor need backgrounds.photos (files, folders or system)");
}
inline const auto& backgrounds() {
  using C = BackgroundRandomisation;
  using core::Range;
  static const auto t = core::table<C>(
      &check_backgrounds,
      core::number("walls_share", &C::walls_share, "", Range::closed(0.0, 1.0),
                   "probability that a sample's walls show a photo (pattern photo)"),
      core::number("floor_share", &C::floor_share, "", Range::closed(0.0, 1.0),
                   "probability that a sample's floor shows a photo (pattern photo)"),
      core::interval("texture_size_m", &C::texture_size_m, "m", Range::closed(0.01, 1000.0),
                     "width one copy of a photo covers on the floor, drawn log-uniformly (height by its aspect)"));
  return t;
}
inline const auto& camera_stages() {
  using core::interval;
  using core::number;
  using core::table;
  constexpr core::Range share = core::Range::closed(0.0, 1.0);
  static const auto defocus = table<DefocusRandomisation>(
      number("share", &DefocusRandomisation::share, "", share, "probability of a defocused sample"),
      core::names("models", &DefocusRandomisation::models, cmos_limits::defocus_models, 1,
                  "PSF drawn uniformly (repeat a name to weight it)"),
      interval("radius_px", &DefocusRandomisation::radius_px, "px", cmos_limits::defocus_radius_px, "disc radius"),
      interval("sigma_px", &DefocusRandomisation::sigma_px, "px", cmos_limits::defocus_sigma_px, "gaussian sigma"));
  static const auto lateral_ca = table<LateralCaRandomisation>(
      number("share", &LateralCaRandomisation::share, "", share, "probability of lateral chromatic aberration"),
      interval("scale", &LateralCaRandomisation::scale, "", cmos_limits::lateral_ca_scale,
               "red_scale and blue_scale, each drawn in this range"));
  static const auto sharpen = table<SharpenRandomisation>(
      number("share", &SharpenRandomisation::share, "", share, "probability of ISP sharpening"),
      interval("amount", &SharpenRandomisation::amount, "", cmos_limits::sharpen_amount, "unsharp-mask gain"),
      interval("sigma_px", &SharpenRandomisation::sigma_px, "px", cmos_limits::isp_sigma_px, "unsharp-mask Gaussian"));
  static const auto chroma_denoise = table<ChromaDenoiseRandomisation>(
      number("share", &ChromaDenoiseRandomisation::share, "", share, "probability of chroma denoising"),
      interval("sigma_px", &ChromaDenoiseRandomisation::sigma_px, "px", cmos_limits::isp_sigma_px, "chroma blur"));
  static const auto yuv = table<YuvRandomisation>(
      core::names("formats", &YuvRandomisation::formats, cmos_limits::yuv_formats, 1,
                  "output chroma drawn uniformly; 444 = full chroma"),
      core::names("upsample", &YuvRandomisation::upsample, cmos_limits::yuv_upsampling, 1,
                  "the receiver's chroma upsampling, drawn uniformly"));
  using C = CameraStagesRandomisation;
  static const auto t = table<C>(core::section("defocus", &C::defocus, defocus, ""),
                                 core::section("lateral_ca", &C::lateral_ca, lateral_ca, ""),
                                 core::section("sharpen", &C::sharpen, sharpen, ""),
                                 core::section("chroma_denoise", &C::chroma_denoise, chroma_denoise, ""),
                                 core::section("yuv", &C::yuv, yuv, ""));
  return t;
}
// Both negatives are shares of all samples, so together they cannot exceed them all.
inline void check_dataset(const DatasetRandomisation& c) {
  if (c.out_of_view_share + c.occluded_share > 1.0 + 1e-12)
    throw core::ConfigError("occluded_share", "out_of_view_share + occluded_share = " +
                                                  format_double(c.out_of_view_share + c.occluded_share) +
                                                  " > 1 (allowed: shares of all samples, summing to at most 1)");
}
inline const auto& config() {
  using C = DatasetRandomisation;
  using core::interval;
  using core::number;
  using core::Range;
  static const auto t = core::table<C>(
      &check_dataset, interval("range_m", &C::range_m, "m", Range::closed(0.05, 50.0),
                               "identifier centre's distance from the follower's front-edge centre"),
      number("bearing_max_deg", &C::bearing_max_deg, "deg", Range::closed(0.0, 90.0),
             "positives: bearing drawn in [-b, b] (positive = to the left)"),
      number("yaw_max_deg", &C::yaw_max_deg, "deg", Range::closed(0.0, 90.0),
             "leader heading relative to the follower's, drawn in [-y, y]"),
      number("out_of_view_share", &C::out_of_view_share, "", Range::closed(0.0, 1.0),
             "share of samples with the leader turned out of view (negatives)"),
      number("occluded_share", &C::occluded_share, "", Range::closed(0.0, 1.0),
             "share of samples behind an occluder (negatives); out_of_view_share + occluded_share <= 1"),
      interval("light_scale", &C::light_scale, "", Range::closed(0.0, 100.0), "one factor on every light's intensity"),
      // colour_temperature_rgb()'s fit holds over this span.
      interval("colour_temperature_k", &C::colour_temperature_k, "K", Range::closed(1667.0, 25000.0),
               "one colour temperature for every light"),
      core::section("colour_cast", &C::colour_cast, colour_cast(), ""),
      core::names("camera_presets", &C::camera_presets, cmos_preset_names(), 1,
                  "CMOS presets drawn uniformly (repeat a name to weight it)"),
      core::section("distractors", &C::distractors, distractors(), ""), core::section("floor", &C::floor, floor(), ""),
      core::added_section("identifier", &C::identifier, identifier(), "the leader's identifier look"),
      core::added_section("leader_colour", &C::leader_colour, leader_colour(), "the leader body's albedo"),
      core::added_section("backgrounds", &C::backgrounds, backgrounds(),
                    "photographs on walls and floor; the composite source's backgrounds"),
      core::added_section("camera_stages", &C::camera_stages, camera_stages(), ""));
  return t;
}
}  // namespace dataset_tables

// Throws std::invalid_argument "dataset.key: what is wrong (allowed ...)" for the first
// value out of its allowed range (the ranges of docs/scenes.md, the same the scene
// parser enforces with file and line).
void validate(const DatasetRandomisation& config);

}  // namespace lfsim::sim

// The scene sample source: the one place where `lfsim dataset` meets the renderer and the
// CMOS camera. Sample i is a function of (scene, seed, i) alone: every random choice below
// is drawn from a counter-based generator keyed by (seed, i), never from shared state or
// from what the renderer drew before, so that samples can be made in any order, on any
// thread, in any run shard. What is drawn and how: docs/datasets.md, "Randomisation".
//
#include "lfsim/sim/dataset/source.hpp"
#include "lfsim/core/angles.hpp"
#include "lfsim/core/splitmix.hpp"

#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/sim/geometry.hpp"
#include "lfsim/sim/render/photo_texture.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/vision/photo_files.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <optional>
#include <stdexcept>

namespace lfsim::sim::dataset {
namespace {

// Stream k of sample i is splitmix64(key(seed, i) + k) (lfsim/core/splitmix.hpp). The draws of a sample
// come in a fixed order; ranges the scene leaves at their defaults consume the same
// draws as before scenes could declare them, so such datasets keep their images.
class Draw {
 public:
  Draw(std::uint64_t seed, std::uint64_t index) : key_(splitmix64(seed ^ splitmix64(index ^ 0xda7a5e7ULL))) {}
  double uniform(double lo, double hi) { return lo + (hi - lo) * unit(); }
  double uniform(const std::array<double, 2>& r) { return uniform(r[0], r[1]); }
  bool chance(double p) { return unit() < p; }
  std::size_t pick(std::size_t n) { return static_cast<std::size_t>(unit() * static_cast<double>(n)) % n; }
  int integer(const std::array<int, 2>& r) {
    return r[0] + static_cast<int>(pick(static_cast<std::size_t>(r[1] - r[0]) + 1));
  }

 private:
  double unit() { return unit_interval(splitmix64(key_ + counter_++)); }
  std::uint64_t key_;
  std::uint64_t counter_ = 0;
};

// Out-of-view negatives: the bearing lies beyond half the field of view by this margin
// (the identifier is up to ~10 deg wide at the nearest range), and at least kMinDeg.
constexpr double kOutOfViewMarginDeg = 20.0;
constexpr double kOutOfViewMinDeg = 60.0;

// Distractor colour classes (linear albedo per channel, [lo, hi]).
struct ColourClass {
  std::array<double, 2> r, g, b;
};
constexpr ColourClass kRedish{{0.45, 0.9}, {0.02, 0.15}, {0.02, 0.15}};
constexpr ColourClass kGreenish{{0.02, 0.15}, {0.3, 0.7}, {0.02, 0.2}};
constexpr ColourClass kOther{{0.05, 0.9}, {0.05, 0.9}, {0.05, 0.9}};
// Leader body classes besides those: dark (each channel), grey (one level for all three).
constexpr ColourClass kDark{{0.02, 0.2}, {0.02, 0.2}, {0.02, 0.2}};
constexpr std::array<double, 2> kGreyLevel{0.2, 0.7};
// The leader's look is drawn from a stream of its own (the generator keyed by seed ^ this),
// so that declaring it changes no other draw.
constexpr std::uint64_t kLookStream = 0x100c5eedULL;
constexpr double kPlateThicknessM = 0.01;
// A distractor position is redrawn up to this many times when it would be off the
// arena's floor, touch the leader or stand between the camera and the identifier; then
// the distractor is dropped.
constexpr int kPlacementTries = 8;
constexpr double kClearanceM = 0.03;  // m, kept free around the leader and the view corridor

// The occluder: a box standing on the floor at a fraction f of the way from the camera
// to the identifier, wider and taller than the identifier's silhouette by the factor k.
constexpr std::array<double, 2> kOccluderAt{0.35, 0.65};      // f
constexpr std::array<double, 2> kOccluderCover{1.3, 2.0};     // k
constexpr std::array<double, 2> kOccluderGrey{0.1, 0.7};      // linear albedo, all channels

// Photographs: their own stream of sample i (key seed ^ kPhotoStream), so that scenes
// without them draw exactly what they drew before. A composite background is a crop of
// kCropShare of the largest crop of the output's aspect, rescaled to the output.
constexpr std::uint64_t kPhotoStream = 0x9407a5ULL;
constexpr std::array<double, 2> kCropShare{0.45, 1.0};
constexpr std::size_t kPhotoCache = 4;  // decoded photographs kept per source

// One photograph that a sample may draw: the file, and its name relative to the folder
// (or file) of backgrounds.photos it was found through.
struct PhotoFile {
  std::string path, relative;
};

// backgrounds.photos expanded: folders to their files, `system` to the wallpaper folders.
// Throws std::invalid_argument for an entry that is neither a file nor a folder with photos.
std::vector<PhotoFile> photo_files(const std::vector<std::string>& entries, bool composite) {
  namespace fs = std::filesystem;
  std::vector<std::string> list = entries;
  if (list.empty() && composite) list.push_back("system");
  std::vector<PhotoFile> out;
  for (const std::string& e : list) {
    std::error_code ec;
    std::vector<std::string> dirs;
    if (e == "system") {
      dirs = vision::default_photo_dirs();
    } else if (fs::is_directory(e, ec)) {
      dirs = {e};
    } else if (fs::is_regular_file(e, ec)) {
      out.push_back({e, fs::path(e).filename().string()});
      continue;
    } else {
      throw std::invalid_argument("dataset.backgrounds.photos: " + e + ": no such file or folder");
    }
    const std::size_t before = out.size();
    for (const std::string& d : dirs)
      for (const std::string& f : vision::list_photo_files({d})) out.push_back({f, fs::path(f).lexically_relative(d).string()});
    if (out.size() == before)
      throw std::invalid_argument("dataset.backgrounds.photos: " + e +
                                  (e == "system" ? std::string(": no photographs in ") + vision::default_photo_dirs().front() +
                                                       " or " + vision::default_photo_dirs().back() +
                                                       " (install mate-backgrounds and ukui-wallpapers: setup.sh)"
                                                 : std::string(": no .jpg, .jpeg or .png files in this folder")));
  }
  return out;
}

std::string hex64(std::uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

enum class Negative { none, out_of_view, occluded };

const char* to_string(Negative n) {
  switch (n) {
    case Negative::out_of_view: return "out_of_view";
    case Negative::occluded: return "occluded";
    default: return "none";
  }
}

nlohmann::json arr(const std::array<double, 3>& a) { return nlohmann::json::array({a[0], a[1], a[2]}); }

nlohmann::json to_json(const Distractor& d) {
  return {{"shape", d.shape}, {"position", arr(d.position)}, {"size", arr(d.size)}, {"colour", arr(d.colour)}};
}

// Distance from p to the segment a-b (2D).
double segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

class SceneSampleSource final : public SampleSource {
 public:
  SceneSampleSource(const Scene& scene, std::uint64_t seed, SourceKind kind)
      : scene_(without_schedules(scene)),
        r_(validated(scene.dataset)),
        seed_(seed),
        composite_(kind == SourceKind::composite),
        photos_(photo_files(r_.backgrounds.photos, composite_)),
        renderer_(scene_, composite_ ? RenderLayers::foreground : RenderLayers::all) {
    // The identifier centre's offset from the leader's body centre, in the leader frame.
    const Eigen::Vector3d c0 = identifier_centre_world(Pose2{}, scene_.leader);
    id_offset_ = {c0.x(), c0.y()};
    leader_radius_m_ = 0.5 * std::hypot(scene_.leader.footprint[0], scene_.leader.footprint[1]);
    ref_rgb_ = colour_temperature_rgb(scene_.lighting.lights.empty()
                                          ? 5500.0
                                          : scene_.lighting.lights.front().colour_temperature_k);
    const Intrinsics& in = renderer_.intrinsics();
    // Divided by one degree rather than degrees(): the same bits as the datasets made so far.
    const double half_hfov_deg = std::atan(0.5 * in.width / in.fx) / radians(1.0);
    out_of_view_min_deg_ = std::max(kOutOfViewMinDeg, half_hfov_deg + kOutOfViewMarginDeg);
    for (const std::string& p : r_.camera_presets) presets_.push_back(cmos_preset(p));
  }

  Sample make(std::uint64_t index) override {
    Draw d(seed_, index);

    // The identifier centre relative to the follower, in the follower frame F (X right,
    // Y forward; docs/frames.md), and the leader's heading relative to the follower's.
    const double u = d.uniform(0.0, 1.0);
    const Negative negative = u < r_.out_of_view_share                       ? Negative::out_of_view
                              : u < r_.out_of_view_share + r_.occluded_share ? Negative::occluded
                                                                             : Negative::none;
    const double range = d.uniform(r_.range_m);
    const double bearing = negative == Negative::out_of_view
                               ? d.uniform(out_of_view_min_deg_, 180.0) * (d.chance(0.5) ? 1 : -1)
                               : d.uniform(-r_.bearing_max_deg, r_.bearing_max_deg);
    const double yaw = d.uniform(-r_.yaw_max_deg, r_.yaw_max_deg);
    const Pose2 f = scene_.follower.start;
    const Eigen::Vector2d p_follower(-range * std::sin(radians(bearing)), range * std::cos(radians(bearing)));
    const Eigen::Vector2d id_world = follower_to_world(f, half_length(scene_.follower), p_follower);
    Pose2 leader;
    leader.theta = f.theta + radians(yaw);
    const double c = std::cos(leader.theta), sn = std::sin(leader.theta);
    leader.x = id_world.x() - (c * id_offset_.x() - sn * id_offset_.y());
    leader.y = id_world.y() - (sn * id_offset_.x() + c * id_offset_.y());

    // Lighting: the renderer is linear in the lights, so scaling every light by `scale`
    // and giving all of them one colour temperature is exactly a per-channel factor on
    // the rendered radiance (the scene's lights share one temperature).
    const double scale = d.uniform(r_.light_scale);
    const double temperature = d.uniform(r_.colour_temperature_k);
    const Eigen::Vector3d k = scale * colour_temperature_rgb(temperature).cwiseQuotient(ref_rgb_);
    const std::size_t preset = d.pick(presets_.size());
    CmosConfig cmos = presets_[preset];
    const std::array<double, 3> cast{d.uniform(r_.colour_cast.red), d.uniform(r_.colour_cast.green),
                                     d.uniform(r_.colour_cast.blue)};
    apply_cast(cast, cmos);

    // The leader's look first: the occluder and the distractors keep clear of its size.
    Draw look_draw(seed_ ^ kLookStream, index);
    const IdentifierConfig look = draw_identifier(look_draw);
    std::string body_class;
    const std::array<double, 3> body = draw_leader_colour(look_draw, body_class);
    const double id_half = identifier_half_m(look);

    // The occluder before the floor and the distractors, so that it does not depend on
    // how many distractors found a place.
    std::optional<Distractor> occluder;
    if (negative == Negative::occluded) occluder = draw_occluder(d, f, leader, id_half);
    Material floor = draw_floor(d);
    std::vector<Distractor> dressing = scene_.distractors;
    const std::size_t first_random = dressing.size();
    std::vector<std::string> classes;
    draw_distractors(d, f, leader, id_half, dressing, classes);
    if (occluder) dressing.push_back(*occluder);

    // Photographs on the walls and the floor, or the composite's background.
    Draw pd(seed_ ^ kPhotoStream, index);
    Material wall = scene_.world.wall;
    nlohmann::json wall_photo = nullptr, floor_photo = nullptr, background = nullptr;
    if (!composite_ && !photos_.empty()) {
      const bool on_walls = pd.chance(r_.backgrounds.walls_share);
      const std::size_t wall_pick = pd.pick(photos_.size());
      const double wall_offset = pd.uniform(0.0, 1.0);
      const bool on_floor = pd.chance(r_.backgrounds.floor_share);
      const std::size_t floor_pick = pd.pick(photos_.size());
      const double size = std::exp(pd.uniform(std::log(r_.backgrounds.texture_size_m[0]),
                                              std::log(r_.backgrounds.texture_size_m[1])));
      const std::array<double, 2> floor_offset{pd.uniform(0.0, 1.0), pd.uniform(0.0, 1.0)};
      if (on_walls && scene_.world.walls) {
        wall = photo_material(wall_pick, {0.0, 0.0}, {wall_offset, 0.0});
        wall_photo = photo_json(wall_pick, wall);
      }
      if (on_floor) {
        const PhotoTexture& t = photo(floor_pick);
        floor = photo_material(floor_pick, {size, size * t.file_height / t.file_width}, floor_offset);
        floor_photo = photo_json(floor_pick, floor);
      }
    }
    // Last, so that a scene without them draws everything else as before.
    const nlohmann::json stages = draw_camera_stages(d, cmos);
    renderer_.set_world_dressing(floor, wall, dressing);
    renderer_.set_leader_look(body, look);

    const RenderOutput& out = renderer_.render(RenderState{0.0, leader, f});
    cv::multiply(out.radiance, cv::Scalar(k.x(), k.y(), k.z()), radiance_);
    if (composite_) background = composite(pd, out, f, k);
    CmosCamera camera(cmos, splitmix64(seed_ ^ 0xca3e7aULL));
    Sample sample;
    sample.index = index;
    sample.image = camera.capture(radiance_, 0.0, index);
    FrameLabels labels = out.labels;
    labels.frame = static_cast<std::int64_t>(index);
    labels.camera_effects = camera.last_parameters();
    sample.labels = labels.to_json();

    if (composite_) sample.labels["background"] = background;
    nlohmann::json distractors = nlohmann::json::array();
    for (std::size_t i = 0; i < classes.size(); ++i) {
      distractors.push_back(to_json(dressing[first_random + i]));
      distractors.back()["colour_class"] = classes[i];
    }
    sample.labels["randomisation"] = {
        {"negative", negative != Negative::none},
        {"negative_kind", to_string(negative)},
        {"range_m", range},
        {"bearing_deg", bearing},
        {"yaw_deg", yaw},
        {"light_scale", scale},
        {"colour_temperature_k", temperature},
        {"camera_preset", r_.camera_presets[preset]},
        {"colour_cast_gains", arr(cast)},
        {"floor", {{"pattern", floor.pattern}, {"colour", arr(floor.colour)}, {"tile_size_m", floor.tile_size_m}}},
        {"distractors", distractors},
        {"occluder", occluder ? to_json(*occluder) : nlohmann::json(nullptr)},
        {"identifier",
         {{"frame_colour", look.frame_colour},
          {"inks", look.inks},
          {"block_aspect", look.block_aspect},
          {"material", look.material},
          {"specular", look.specular},
          {"border_m", look.border_m}}},
        {"leader_colour",
         {{"colour_class", body_class.empty() ? nlohmann::json(nullptr) : nlohmann::json(body_class)},
          {"colour", arr(body)}}}};
    if (!floor_photo.is_null()) sample.labels["randomisation"]["floor"]["photo"] = floor_photo;
    if (!wall_photo.is_null()) sample.labels["randomisation"]["wall_photo"] = wall_photo;
    if (r_.camera_stages.any()) sample.labels["randomisation"]["camera_stages"] = stages;
    return sample;
  }

 private:
  static const DatasetRandomisation& validated(const DatasetRandomisation& r) {
    validate(r);
    return r;
  }

  static Scene without_schedules(Scene s) {
    s.lighting.schedule.clear();
    s.cmos.schedule.clear();
    for (auto& light : s.lighting.lights) light.colour_temperature_k = s.lighting.lights.front().colour_temperature_k;
    return s;
  }

  // The cast multiplies the rows of the colour-correction matrix: output channel c is
  // scaled by cast[c] after white balance. A camera without a CCM stage gets
  // diag(cast) as one. No cast leaves the preset exactly as it is.
  static void apply_cast(const std::array<double, 3>& cast, CmosConfig& cmos) {
    if (cast[0] == 1.0 && cast[1] == 1.0 && cast[2] == 1.0) return;
    if (!cmos.ccm.enabled) {
      cmos.ccm.enabled = true;
      cmos.ccm.matrix = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    }
    for (std::size_t row = 0; row < 3; ++row)
      for (std::size_t col = 0; col < 3; ++col) cmos.ccm.matrix[3 * row + col] *= cast[row];
  }

  // Photograph i, decoded and linearised (the most recent kPhotoCache are kept).
  const PhotoTexture& photo(std::size_t i) {
    auto it = std::find_if(cache_.begin(), cache_.end(), [&](const auto& e) { return e.first == i; });
    if (it != cache_.end()) return it->second;
    if (cache_.size() == kPhotoCache) cache_.erase(cache_.begin());
    cache_.emplace_back(i, load_photo_texture(photos_[i].path));
    return cache_.back().second;
  }

  Material photo_material(std::size_t i, const std::array<double, 2>& size_m, const std::array<double, 2>& offset) {
    Material m;
    m.pattern = "photo";
    m.texture = photos_[i].path;
    m.texture_hash = photo(i).hash;
    m.texture_size_m = size_m;
    m.texture_offset = offset;
    return m;
  }

  nlohmann::json photo_json(std::size_t i, const Material& m) {
    return {{"photo", photos_[i].relative},
            {"hash", hex64(photo(i).hash)},
            {"texture_size_m", {m.texture_size_m[0], m.texture_size_m[1]}},
            {"offset", {m.texture_offset[0], m.texture_offset[1]}}};
  }

  // The composite: radiance_ (the foreground, light factor k applied) over a crop of a
  // photograph lit like a surface facing the camera, in linear light, before the camera
  // model. Returns the background's labels.
  nlohmann::json composite(Draw& pd, const RenderOutput& out, const Pose2& f, const Eigen::Vector3d& k) {
    const std::size_t i = pd.pick(photos_.size());
    const PhotoTexture& t = photo(i);
    const int W = radiance_.cols, H = radiance_.rows;
    const double aspect = static_cast<double>(W) / H;
    const double max_w = std::min<double>(t.linear.cols, t.linear.rows * aspect);
    const double cw = max_w * pd.uniform(kCropShare), ch = cw / aspect;
    const double cx = pd.uniform(0.0, t.linear.cols - cw), cy = pd.uniform(0.0, t.linear.rows - ch);
    const bool flip = pd.chance(0.5);
    const cv::Rect r(static_cast<int>(cx), static_cast<int>(cy), std::max(1, static_cast<int>(cw)),
                     std::max(1, static_cast<int>(ch)));
    const cv::Rect crop = r & cv::Rect(0, 0, t.linear.cols, t.linear.rows);
    cv::resize(t.linear(crop), background_, cv::Size(W, H), 0, 0, crop.width > W ? cv::INTER_AREA : cv::INTER_LINEAR);
    if (flip) cv::flip(background_, background_, 1);
    // Irradiance of a Lambertian surface facing the camera (ambient and directional
    // lights; point lights are left out), times the sample's light factor.
    const Eigen::Vector3d n = -(camera_pose_world(f, scene_.follower).linear() * Eigen::Vector3d::UnitZ());
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    for (const LightState& l : lights_at(scene_.lighting, 0.0)) {
      if (l.type == "ambient") e += l.rgb;
      else if (l.type == "directional") e += l.rgb * std::max(0.0, -n.dot(l.direction));
    }
    const Eigen::Vector3d g = e.cwiseProduct(k);
    for (int y = 0; y < H; ++y) {
      const cv::Vec3f* b = background_.ptr<cv::Vec3f>(y);
      const cv::Vec3f* a = out.coverage.ptr<cv::Vec3f>(y);
      cv::Vec3f* o = radiance_.ptr<cv::Vec3f>(y);
      for (int x = 0; x < W; ++x)
        for (int c = 0; c < 3; ++c) o[x][c] += (1.0f - a[x][c]) * static_cast<float>(g[c]) * b[x][c];
    }
    const double s = static_cast<double>(t.file_width) / t.linear.cols;
    return {{"photo", photos_[i].relative},
            {"hash", hex64(t.hash)},
            {"crop_px", {crop.x * s, crop.y * s, crop.width * s, crop.height * s}},
            {"flip", flip},
            {"irradiance", {g.x(), g.y(), g.z()}}};
  }

  Material draw_floor(Draw& d) const {
    const FloorRandomisation& fr = r_.floor;
    if (fr.patterns.empty()) return scene_.world.floor;
    Material m;
    m.pattern = fr.patterns[d.pick(fr.patterns.size())];
    const double albedo = d.uniform(fr.albedo);
    for (double& ch : m.colour) ch = std::clamp(albedo * (1.0 + fr.tint * d.uniform(-1.0, 1.0)), 0.0, 1.0);
    m.tile_size_m = d.uniform(fr.tile_size_m);
    return m;
  }

  // Half the plate's larger side: the checker's half-height b or half-width b x aspect,
  // plus the frame.
  static double identifier_half_m(const IdentifierConfig& id) {
    return std::max(1.0, id.block_aspect) * id.block_size_m + (id.frame_colour == "none" ? 0.0 : id.border_m);
  }

  // The scene's identifier with the drawn parts of its look; a part without a list (or
  // with block_aspect [0, 0]) draws nothing and stays the scene's.
  IdentifierConfig draw_identifier(Draw& d) const {
    const IdentifierRandomisation& ir = r_.identifier;
    IdentifierConfig id = scene_.leader.identifier;
    if (!ir.frame_colours.empty()) id.frame_colour = ir.frame_colours[d.pick(ir.frame_colours.size())];
    if (!ir.inks.empty()) id.inks = ir.inks[d.pick(ir.inks.size())];
    if (ir.block_aspect[1] > 0.0) id.block_aspect = d.uniform(ir.block_aspect);
    if (!ir.materials.empty()) {
      id.material = ir.materials[d.pick(ir.materials.size())];
      if (id.material == "glossy") id.specular = d.uniform(ir.specular);
    }
    // Drawn last: datasets that do not draw it keep every other draw.
    if (ir.border_m[1] > 0.0) id.border_m = d.uniform(ir.border_m);
    return id;
  }

  // The leader body's albedo from a drawn colour class (its name in `cls`), or the
  // scene's leader.colour without classes (`cls` empty).
  std::array<double, 3> draw_leader_colour(Draw& d, std::string& cls) const {
    const std::vector<std::string>& classes = r_.leader_colour.classes;
    if (classes.empty()) return scene_.leader.colour;
    cls = classes[d.pick(classes.size())];
    if (cls == "grey") {
      const double level = d.uniform(kGreyLevel);
      return {level, level, level};
    }
    const ColourClass& cc = cls == "dark" ? kDark : cls == "red" ? kRedish : cls == "green" ? kGreenish : kOther;
    return {d.uniform(cc.r), d.uniform(cc.g), d.uniform(cc.b)};
  }

  // The lens and ISP stages of this sample's camera: each stage on with its share, then
  // its parameters; a share of 0 draws nothing. Returns what was drawn, per stage
  // (`{on: false}` for a stage left off).
  nlohmann::json draw_camera_stages(Draw& d, CmosConfig& cmos) const {
    const CameraStagesRandomisation& cs = r_.camera_stages;
    nlohmann::json j;
    const auto on = [&](double share) { return share > 0 && d.chance(share); };
    j["defocus"] = {{"on", false}};
    if (on(cs.defocus.share)) {
      DefocusStage& s = cmos.defocus;
      s.enabled = true;
      s.model = cs.defocus.models[d.pick(cs.defocus.models.size())];
      if (s.model == "disc") {
        s.radius_px = d.uniform(cs.defocus.radius_px);
        j["defocus"] = {{"on", true}, {"model", s.model}, {"radius_px", s.radius_px}};
      } else {
        s.sigma_px = d.uniform(cs.defocus.sigma_px);
        j["defocus"] = {{"on", true}, {"model", s.model}, {"sigma_px", s.sigma_px}};
      }
    }
    j["lateral_ca"] = {{"on", false}};
    if (on(cs.lateral_ca.share)) {
      LateralCaStage& s = cmos.lateral_ca;
      s.enabled = true;
      s.red_scale = d.uniform(cs.lateral_ca.scale);
      s.blue_scale = d.uniform(cs.lateral_ca.scale);
      j["lateral_ca"] = {{"on", true}, {"red_scale", s.red_scale}, {"blue_scale", s.blue_scale}};
    }
    j["sharpen"] = {{"on", false}};
    if (on(cs.sharpen.share)) {
      SharpenStage& s = cmos.sharpen;
      s.enabled = true;
      s.amount = d.uniform(cs.sharpen.amount);
      s.sigma_px = d.uniform(cs.sharpen.sigma_px);
      j["sharpen"] = {{"on", true}, {"amount", s.amount}, {"sigma_px", s.sigma_px}};
    }
    j["chroma_denoise"] = {{"on", false}};
    if (on(cs.chroma_denoise.share)) {
      ChromaDenoiseStage& s = cmos.chroma_denoise;
      s.enabled = true;
      s.sigma_px = d.uniform(cs.chroma_denoise.sigma_px);
      j["chroma_denoise"] = {{"on", true}, {"sigma_px", s.sigma_px}};
    }
    // A list of one name is a choice made, not drawn.
    const auto choose = [&](const std::vector<std::string>& names) {
      return names.size() == 1 ? names.front() : names[d.pick(names.size())];
    };
    const std::string format = choose(cs.yuv.formats);
    j["yuv"] = {{"on", false}, {"format", "444"}};
    if (format != "444") {
      YuvStage& s = cmos.yuv;
      s.enabled = true;
      s.format = format;
      s.upsample = choose(cs.yuv.upsample);
      j["yuv"] = {{"on", true}, {"format", s.format}, {"upsample", s.upsample}};
    }
    return j;
  }

  // Appends the drawn distractors to `out` and their colour classes to `classes`.
  void draw_distractors(Draw& d, const Pose2& f, const Pose2& leader, double id_half_m,
                        std::vector<Distractor>& out, std::vector<std::string>& classes) const {
    const DistractorRandomisation& dr = r_.distractors;
    const int n = d.integer(dr.count);
    const Eigen::Vector2d camera_xy = camera_pose_world(f, scene_.follower).translation().head<2>();
    const Eigen::Vector2d id_xy = identifier_centre_world(leader, scene_.leader).head<2>();
    // Plates face the camera roughly: thin along the world axis nearer the follower's heading.
    const bool thin_in_y = std::abs(std::sin(f.theta)) > std::abs(std::cos(f.theta));
    for (int i = 0; i < n; ++i) {
      Distractor dist;
      dist.shape = dr.shapes[d.pick(dr.shapes.size())];
      const std::string& cls = dr.colours[d.pick(dr.colours.size())];
      const ColourClass& cc = cls == "red" ? kRedish : cls == "green" ? kGreenish : kOther;
      dist.colour = {d.uniform(cc.r), d.uniform(cc.g), d.uniform(cc.b)};
      if (dist.shape == "sphere") {
        const double diameter = d.uniform(dr.size_m);
        dist.size = {diameter, diameter, diameter};
      } else if (dist.shape == "plate") {
        const double wide = d.uniform(dr.size_m), tall = d.uniform(dr.size_m);
        dist.size = thin_in_y ? std::array<double, 3>{wide, kPlateThicknessM, tall}
                              : std::array<double, 3>{kPlateThicknessM, wide, tall};
      } else {
        dist.size = {d.uniform(dr.size_m), d.uniform(dr.size_m), d.uniform(dr.size_m)};
      }
      const double footprint_radius = 0.5 * std::hypot(dist.size[0], dist.size[1]);
      for (int attempt = 0; attempt < kPlacementTries; ++attempt) {
        const double range = d.uniform(dr.range_m);
        const double bearing = radians(d.uniform(-dr.bearing_max_deg, dr.bearing_max_deg));
        const Eigen::Vector2d p_follower(-range * std::sin(bearing), range * std::cos(bearing));
        const Eigen::Vector2d p = follower_to_world(f, half_length(scene_.follower), p_follower);
        const Eigen::Vector2d leader_xy(leader.x, leader.y);
        // On the arena's floor (not in or behind a wall), clear of the leader and of the
        // line of sight to the identifier.
        const bool on_floor = std::abs(p.x()) + footprint_radius < 0.5 * scene_.world.size[0] &&
                              std::abs(p.y()) + footprint_radius < 0.5 * scene_.world.size[1];
        const bool clear = on_floor && p_follower.y() > footprint_radius + kClearanceM &&
                           (p - leader_xy).norm() > leader_radius_m_ + footprint_radius + kClearanceM &&
                           segment_distance(p, camera_xy, id_xy) > id_half_m + footprint_radius + kClearanceM;
        if (!clear) continue;
        dist.position = {p.x(), p.y(), 0.5 * dist.size[2]};
        out.push_back(dist);
        classes.push_back(cls);
        break;
      }
    }
  }

  // A box on the floor that hides the identifier from the camera. Its footprint is a
  // square of half-width w, so across the line of sight it is at least w wide and along
  // it at most e = w sqrt(2) deep, whatever the direction. With horizontal distances
  // from the camera (s to the box centre, D to the identifier) and h the identifier's
  // half-size with border, it covers the identifier widened by the factor k when
  //   across: w / (s + e) >= k h / D, i.e. w = k h s / (D - k h sqrt(2)), and
  //   up: its top is above the sight line to the height z_id + k h at both its near
  //   and its far side (the line falls or rises linearly between camera and identifier).
  // The box stands on the floor, so every lower sight line ends in it as well.
  Distractor draw_occluder(Draw& d, const Pose2& f, const Pose2& leader, double id_half_m) const {
    const double frac = d.uniform(kOccluderAt), cover = d.uniform(kOccluderCover);
    const double grey = d.uniform(kOccluderGrey);
    const Eigen::Vector3d cam = camera_pose_world(f, scene_.follower).translation();
    const Eigen::Vector3d id = identifier_centre_world(leader, scene_.leader);
    const Eigen::Vector2d dir = (id - cam).head<2>();
    const double D = std::max(dir.norm(), 1e-6);
    const double s = frac * D, kh = cover * id_half_m;
    // Very near the camera the formula breaks down (D <= k h sqrt 2); a box of a
    // quarter of D's room still hides a near identifier in most views, and the labels
    // say whether it did.
    double w = kh * s / std::max(D - kh * std::sqrt(2.0), 0.25 * D);
    double e = w * std::sqrt(2.0);
    std::array<double, 2> half{w, w};  // world x, y
    // A plate as wide as a near, wide identifier (k h / D large) needs a square box
    // that reaches the camera or the plate. Then a slab 2 cm thick across the line of
    // sight instead, on the world axis nearer to across: with phi its angle to the
    // across direction, its far end is seen at W cos(phi) / (s + W sin(phi)) >= k h / D
    // when W = a s / (cos(phi) - a sin(phi)), a = k h / D.
    constexpr double kGapM = 0.02, kSlabHalfM = 0.01;
    if (s - e < kGapM || s + e > D - kGapM) {
      const double a = kh / D;
      const bool across_x = std::abs(dir.x()) < std::abs(dir.y());
      const double sin_phi = std::abs(across_x ? dir.x() : dir.y()) / D;
      const double cos_phi = std::sqrt(std::max(0.0, 1.0 - sin_phi * sin_phi));
      w = a * s / std::max(cos_phi - a * sin_phi, 0.1);
      e = w * sin_phi + kSlabHalfM;
      half = across_x ? std::array<double, 2>{w, kSlabHalfM} : std::array<double, 2>{kSlabHalfM, w};
    }
    const double z_target = id.z() + kh;
    auto sight = [&](double x) { return cam.z() + (z_target - cam.z()) * x / D; };
    const double top = std::max(sight(std::max(s - e, 0.0)), sight(s + e));
    const Eigen::Vector2d c = cam.head<2>() + s * dir / D;
    Distractor box;
    box.shape = "box";
    box.position = {c.x(), c.y(), 0.5 * top};
    box.size = {2.0 * half[0], 2.0 * half[1], top};
    box.colour = {grey, grey, grey};
    return box;
  }

  Scene scene_;
  DatasetRandomisation r_;
  std::uint64_t seed_;
  bool composite_ = false;
  std::vector<PhotoFile> photos_;
  std::vector<std::pair<std::size_t, PhotoTexture>> cache_;
  cv::Mat background_;
  Renderer renderer_;
  std::vector<CmosConfig> presets_;
  Eigen::Vector2d id_offset_;
  double leader_radius_m_ = 0.0;
  double out_of_view_min_deg_ = kOutOfViewMinDeg;
  Eigen::Vector3d ref_rgb_;
  cv::Mat radiance_;
};

}  // namespace

std::unique_ptr<SampleSource> make_scene_sample_source(const Scene& scene, std::uint64_t seed, SourceKind kind) {
  return std::make_unique<SceneSampleSource>(scene, seed, kind);
}

SourceKind parse_source_kind(const std::string& name) {
  if (name == "render") return SourceKind::render;
  if (name == "composite") return SourceKind::composite;
  throw std::invalid_argument("--source " + name + ": unknown (allowed render, composite)");
}

}  // namespace lfsim::sim::dataset

// The scene sample source: the one place where `lfsim dataset` meets the renderer and the
// CMOS camera. Sample i is a function of (scene, seed, i) alone: every random choice below
// is drawn from a counter-based generator keyed by (seed, i), never from shared state, so
// that samples can be made in any order, on any thread, in any run shard.
//
#include "lfsim/sim/dataset/source.hpp"
#include "dataset/splitmix.hpp"

#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/sim/geometry.hpp"
#include "lfsim/sim/render/renderer.hpp"

#include <cmath>
#include <numbers>

namespace lfsim::sim::dataset {
namespace {

// Stream k of sample i is mix(key(seed, i) + k) (splitmix.hpp).

class Draw {
 public:
  Draw(std::uint64_t seed, std::uint64_t index) : key_(mix(seed ^ mix(index ^ 0xda7a5e7ULL))) {}
  double uniform(double lo, double hi) { return lo + (hi - lo) * unit(); }
  bool chance(double p) { return unit() < p; }
  std::size_t pick(std::size_t n) { return static_cast<std::size_t>(unit() * static_cast<double>(n)) % n; }

 private:
  double unit() { return static_cast<double>(mix(key_ + counter_++) >> 11) * 0x1.0p-53; }
  std::uint64_t key_;
  std::uint64_t counter_ = 0;
};

// Domain-randomisation ranges. Until scenes declare them (a `dataset:` section), these
// defaults cover the paper's working range: 0.3..2.5 m ahead, within the field of view.
struct Ranges {
  double range_min_m = 0.3, range_max_m = 2.5;     // m, identifier distance ahead of the follower
  double bearing_max_deg = 25.0;                   // deg, |bearing| of the leader seen from the follower
  double yaw_max_deg = 30.0;                       // deg, leader heading relative to the follower's
  double negative_share = 0.1;                     // share of samples with the leader out of view
  double light_scale_min = 0.3, light_scale_max = 3.0;  // multiplier on every light's intensity
  double temperature_min_k = 3000.0, temperature_max_k = 8000.0;  // K, light colour
};

class SceneSampleSource final : public SampleSource {
 public:
  SceneSampleSource(const Scene& scene, std::uint64_t seed)
      : scene_(without_schedules(scene)), seed_(seed), renderer_(scene_) {
    // The identifier centre's offset from the leader's body centre, in the leader frame.
    const Eigen::Vector3d c0 = identifier_centre_world(Pose2{}, scene_.leader);
    id_offset_ = {c0.x(), c0.y()};
    ref_rgb_ = colour_temperature_rgb(scene_.lighting.lights.empty()
                                          ? 5500.0
                                          : scene_.lighting.lights.front().colour_temperature_k);
  }

  Sample make(std::uint64_t index) override {
    Draw d(seed_, index);
    const double deg = std::numbers::pi / 180.0;

    // The identifier centre relative to the follower, in the follower frame F (X right,
    // Y forward; docs/frames.md), and the leader's heading relative to the follower's.
    const bool negative = d.chance(ranges_.negative_share);
    const double range = d.uniform(ranges_.range_min_m, ranges_.range_max_m);
    const double bearing = negative ? d.uniform(60.0, 180.0) * (d.chance(0.5) ? 1 : -1)
                                    : d.uniform(-ranges_.bearing_max_deg, ranges_.bearing_max_deg);
    const double yaw = d.uniform(-ranges_.yaw_max_deg, ranges_.yaw_max_deg);
    const Pose2 f = scene_.follower.start;
    const Eigen::Vector2d p_follower(-range * std::sin(bearing * deg), range * std::cos(bearing * deg));
    const Eigen::Vector2d id_world = follower_to_world(f, half_length(scene_.follower), p_follower);
    Pose2 leader;
    leader.theta = f.theta + yaw * deg;
    const double c = std::cos(leader.theta), sn = std::sin(leader.theta);
    leader.x = id_world.x() - (c * id_offset_.x() - sn * id_offset_.y());
    leader.y = id_world.y() - (sn * id_offset_.x() + c * id_offset_.y());

    // Lighting: the renderer is linear in the lights, so scaling every light by `scale`
    // and giving all of them one colour temperature is exactly a per-channel factor on
    // the rendered radiance (the scene's lights share one temperature).
    const double scale = d.uniform(ranges_.light_scale_min, ranges_.light_scale_max);
    const double temperature = d.uniform(ranges_.temperature_min_k, ranges_.temperature_max_k);
    const Eigen::Vector3d k = scale * colour_temperature_rgb(temperature).cwiseQuotient(ref_rgb_);
    const auto& presets = cmos_preset_names();
    CmosConfig cmos = cmos_preset(presets[d.pick(presets.size())]);

    const RenderOutput& out = renderer_.render(RenderState{0.0, leader, f});
    cv::multiply(out.radiance, cv::Scalar(k.x(), k.y(), k.z()), radiance_);
    CmosCamera camera(cmos, mix(seed_ ^ 0xca3e7aULL));
    Sample sample;
    sample.index = index;
    sample.image = camera.capture(radiance_, 0.0, index);
    FrameLabels labels = out.labels;
    labels.frame = static_cast<std::int64_t>(index);
    labels.camera_effects = camera.last_parameters();
    sample.labels = labels.to_json();
    sample.labels["randomisation"] = {{"negative", negative},       {"range_m", range},
                                      {"bearing_deg", bearing},     {"yaw_deg", yaw},
                                      {"light_scale", scale},       {"colour_temperature_k", temperature},
                                      {"camera_preset", cmos.preset}};
    return sample;
  }

 private:
  static Scene without_schedules(Scene s) {
    s.lighting.schedule.clear();
    s.cmos.schedule.clear();
    for (auto& light : s.lighting.lights) light.colour_temperature_k = s.lighting.lights.front().colour_temperature_k;
    return s;
  }

  Scene scene_;
  std::uint64_t seed_;
  Ranges ranges_;
  Renderer renderer_;
  Eigen::Vector2d id_offset_;
  Eigen::Vector3d ref_rgb_;
  cv::Mat radiance_;
};

}  // namespace

std::unique_ptr<SampleSource> make_scene_sample_source(const Scene& scene, std::uint64_t seed) {
  return std::make_unique<SceneSampleSource>(scene, seed);
}

}  // namespace lfsim::sim::dataset

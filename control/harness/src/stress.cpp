#include "lfsim/harness/stress.hpp"
#include "lfsim/core/angles.hpp"

#include "lfsim/harness/calibrate_sim.hpp"
#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/sim/geometry.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/vision/detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

namespace lfsim::harness {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = kPi / 180.0;

// Uniform in [0, 1) from the top 53 bits: the same sequence on every platform, unlike
// std::uniform_real_distribution.
double uniform(std::uint64_t& state) {
  // splitmix64
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

struct Shot {
  cv::Mat radiance;         // CV_32FC3 linear RGB
  Eigen::Vector2d centre;   // px, true centre (positives)
};

// A camera configuration and image motion for one sweep cell.
struct CellCamera {
  sim::CmosConfig config;
  sim::ImageMotion motion;
  Eigen::Vector3d radiance_scale{1, 1, 1};  // per-channel factor on the radiance
};

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Leader pose with the identifier centre at p (in F) and the plate turned by `yaw`
// (positive = the leader's heading turned left of the follower's).
lfsim::Pose2 leader_at(const sim::Scene& scene, const lfsim::Pose2& follower, const Eigen::Vector2d& p, double yaw) {
  lfsim::Pose2 pose = leader_pose_for(scene, follower, p);
  const Eigen::Vector3d id = sim::identifier_centre_world(pose, scene.leader);
  pose.theta += yaw;
  const Eigen::Vector3d moved = sim::identifier_centre_world(pose, scene.leader);
  pose.x += id.x() - moved.x();
  pose.y += id.y() - moved.y();
  return pose;
}

// The contiguous interval of axis values around index `start` where `ok` holds;
// nullopt if it fails at `start`.
nlohmann::json interval(const std::vector<double>& axis, const std::vector<bool>& ok, std::size_t start) {
  if (start >= axis.size() || !ok[start]) return nullptr;
  std::size_t lo = start, hi = start;
  while (lo > 0 && ok[lo - 1]) --lo;
  while (hi + 1 < axis.size() && ok[hi + 1]) ++hi;
  return nlohmann::json::array({axis[lo], axis[hi]});
}

std::size_t index_of(const std::vector<double>& axis, double v) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < axis.size(); ++i)
    if (std::abs(axis[i] - v) < std::abs(axis[best] - v)) best = i;
  return best;
}

}  // namespace

std::vector<const StressCell*> cells_of(const StressResult& r, const std::string& sweep, const std::string& detector) {
  std::vector<const StressCell*> out;
  for (const StressCell& c : r.cells)
    if (c.sweep == sweep && c.detector == detector) out.push_back(&c);
  return out;
}

StressResult run_stress(const sim::Scene& input, const StressOptions& opts) {
  if (opts.detectors.empty()) throw std::invalid_argument("stress: no detector to run");
  const int n_pos = opts.samples > 0 ? opts.samples : (opts.quick ? 6 : 16);
  const int n_neg = opts.negatives > 0 ? opts.negatives : (opts.quick ? 3 : 6);

  // The stress scene: the input scene plus clutter that a colour detector must reject
  // (a red box, a green box, and a red|green pair of plates that is not a 2x2 checker),
  // placed beyond the farthest sample so it never hides the identifier.
  sim::Scene scene = input;
  const lfsim::Pose2 follower = scene.follower.start;
  const double front = sim::half_length(scene.follower);
  auto world_at = [&](double x, double y) { return lfsim::follower_to_world(follower, front, {x, y}); };
  {
    const Eigen::Vector2d a = world_at(-0.7, 2.3), b = world_at(0.75, 2.4), c = world_at(0.15, 2.6);
    const Eigen::Vector2d d = world_at(0.25, 2.6);
    scene.distractors.push_back({"box", {a.x(), a.y(), 0.08}, {0.16, 0.16, 0.16}, {0.75, 0.06, 0.05}});
    scene.distractors.push_back({"box", {b.x(), b.y(), 0.08}, {0.16, 0.16, 0.16}, {0.06, 0.6, 0.08}});
    scene.distractors.push_back({"plate", {c.x(), c.y(), 0.15}, {0.1, 0.01, 0.1}, {0.75, 0.06, 0.05}});
    scene.distractors.push_back({"plate", {d.x(), d.y(), 0.15}, {0.1, 0.01, 0.1}, {0.06, 0.6, 0.08}});
  }
  scene.cmos.schedule.clear();
  scene.lighting.schedule.clear();
  // Each render is reused by every camera cell, so pixel-area integration (4x MSAA) is
  // cheap here, and without it edges snap to whole pixels and the 1 px criterion would
  // measure the renderer rather than the detectors.
  scene.camera.msaa_samples = std::max(scene.camera.msaa_samples, 4);

  sim::Renderer renderer(scene);
  const sim::Intrinsics& in = renderer.intrinsics();
  const double half_fov = std::atan((in.width / 2.0) / in.fx);
  StressResult result;
  result.width = in.width;
  result.height = in.height;

  auto render = [&](const lfsim::Pose2& leader, const lfsim::Pose2& f, bool positive) -> std::optional<Shot> {
    const sim::RenderOutput& out = renderer.render({0.0, leader, f});
    // The label's occlusion comes from a depth pass whose precision leaves a few percent
    // "hidden" at 3 m and beyond; a tenth is clearly an object in the way.
    if (positive && !(out.labels.visible && out.labels.centre_px && out.labels.occluded_fraction < 0.1))
      return std::nullopt;
    Shot s;
    s.radiance = out.radiance.clone();
    s.centre = out.labels.centre_px ? *out.labels.centre_px : Eigen::Vector2d(kNaN, kNaN);
    return s;
  };

  // Seeded sample poses across the working area.
  std::uint64_t rng = scene.seed * 0x9E3779B97F4A7C15ull + 7;
  auto positives_where = [&](auto&& pose_of, int count) {
    std::vector<Shot> shots;
    for (int tries = 0; static_cast<int>(shots.size()) < count && tries < 20 * count; ++tries) {
      auto [p, yaw] = pose_of();
      if (auto s = render(leader_at(scene, follower, p, yaw), follower, true)) shots.push_back(std::move(*s));
    }
    if (static_cast<int>(shots.size()) < count)
      throw std::runtime_error("stress: the identifier is out of view in most sampled poses; check the camera");
    return shots;
  };
  auto polar = [](double range, double bearing) { return Eigen::Vector2d(-range * std::sin(bearing), range * std::cos(bearing)); };

  const std::vector<Shot> base = positives_where(
      [&] {
        const double range = 0.5 + 0.9 * uniform(rng);
        const double bearing = (2 * uniform(rng) - 1) * 0.5 * half_fov;
        const double yaw = (2 * uniform(rng) - 1) * 15 * kDeg;
        return std::pair{polar(range, bearing), yaw};
      },
      n_pos);
  std::vector<Shot> negatives;
  for (int i = 0; i < n_neg; ++i) {
    lfsim::Pose2 f = follower;
    f.theta += (i - (n_neg - 1) / 2.0) * 6 * kDeg;
    const lfsim::Pose2 leader = leader_at(scene, f, {0.0, -3.0}, 0.0);  // behind the follower
    negatives.push_back(*render(leader, f, false));
  }

  // The reference camera: the scene's CMOS model with a fixed exposure (auto-exposure
  // would undo the illumination sweep) and fixed white-balance gains (gray-world would
  // undo the casts).
  sim::CmosConfig ref = scene.cmos;
  ref.auto_exposure.enabled = false;
  ref.white_balance.mode = "fixed";
  ref.white_balance.gains = sim::CmosConfig{}.white_balance.gains;
  ref.jpeg.enabled = false;
  const double ref_kelvin = scene.lighting.lights.empty() ? 5500.0 : scene.lighting.lights.front().colour_temperature_k;

  std::vector<std::unique_ptr<vision::IdentifierDetector>> detectors;
  for (const std::string& name : opts.detectors) detectors.push_back(vision::make_detector(name));

  auto evaluate = [&](const std::string& sweep, double a, double b, const CellCamera& cam,
                      const std::vector<Shot>& positives, const std::vector<Shot>& negs) {
    std::vector<StressCell> cells(detectors.size());
    std::vector<std::vector<double>> errors(detectors.size());
    for (std::size_t k = 0; k < detectors.size(); ++k) {
      cells[k].sweep = sweep, cells[k].a = a, cells[k].b = b, cells[k].detector = opts.detectors[k];
    }
    sim::CmosCamera camera(cam.config, scene.seed);
    std::uint64_t frame = 0;
    cv::Mat scaled;
    auto shoot = [&](const Shot& s) {
      const cv::Mat* radiance = &s.radiance;
      if (cam.radiance_scale != Eigen::Vector3d(1, 1, 1)) {
        cv::multiply(s.radiance, cv::Scalar(cam.radiance_scale.x(), cam.radiance_scale.y(), cam.radiance_scale.z()),
                     scaled);
        radiance = &scaled;
      }
      return camera.capture(*radiance, 0.0, frame++, cam.motion);
    };
    for (const Shot& s : positives) {
      const cv::Mat image = shoot(s);
      for (std::size_t k = 0; k < detectors.size(); ++k) {
        const vision::Detection d = detectors[k]->detect(image);
        ++cells[k].samples;
        if (!d.found) continue;
        ++cells[k].found;
        const double e = std::hypot(d.u - s.centre.x(), d.v - s.centre.y());
        errors[k].push_back(e);
        if (e <= opts.correct_px) ++cells[k].correct;
      }
    }
    for (const Shot& s : negs) {
      const cv::Mat image = shoot(s);
      for (std::size_t k = 0; k < detectors.size(); ++k) {
        ++cells[k].negatives;
        if (detectors[k]->detect(image).found) ++cells[k].false_positives;
      }
    }
    for (std::size_t k = 0; k < detectors.size(); ++k) {
      cells[k].centre_error_median_px = median(errors[k]);
      result.cells.push_back(cells[k]);
    }
  };

  const bool q = opts.quick;
  result.casts = q ? std::vector<double>{0.7, 1.0, 1.6, 2.5} : std::vector<double>{0.5, 0.7, 0.85, 1.0, 1.25, 1.6, 2.0, 2.5, 3.2};
  result.illuminations = q ? std::vector<double>{0.05, 0.2, 1.0, 3.0, 8.0}
                           : std::vector<double>{0.05, 0.1, 0.2, 0.35, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0, 8.0};
  result.temperatures = q ? std::vector<double>{2700, 4000, ref_kelvin, 8000}
                          : std::vector<double>{2200, 2700, 3200, 4000, 4700, ref_kelvin, 6500, 8000, 10000, 14000};
  std::sort(result.temperatures.begin(), result.temperatures.end());
  result.temperatures.erase(std::unique(result.temperatures.begin(), result.temperatures.end()), result.temperatures.end());
  result.noises = q ? std::vector<double>{ref.noise.read_noise_e, 30, 100}
                    : std::vector<double>{ref.noise.read_noise_e, 10, 20, 40, 80, 160};
  result.blurs = q ? std::vector<double>{0, 4, 12} : std::vector<double>{0, 2, 4, 8, 12, 20};
  result.jpegs = q ? std::vector<double>{100, 50, 20} : std::vector<double>{100, 90, 75, 50, 30, 15};
  result.distances = q ? std::vector<double>{0.4, 1.0, 2.0, 3.0} : std::vector<double>{0.35, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0};
  result.angles = q ? std::vector<double>{0, 30, 60} : std::vector<double>{0, 15, 30, 45, 60, 70};

  // Colour cast x illumination.
  for (double g : result.casts) {
    for (double s : result.illuminations) {
      CellCamera cam{ref, {}, {1, 1, 1}};
      cam.config.white_balance.gains[1] *= g;
      cam.config.exposure.illumination_scale *= s;
      evaluate("cast_illumination", g, s, cam, base, negatives);
    }
  }
  // Colour temperature of every light against the fixed white balance. All lights of
  // the scene share one temperature, so scaling the radiance by the ratio of the two
  // light colours is exactly a re-render under the new temperature.
  const Eigen::Vector3d ref_rgb = sim::colour_temperature_rgb(ref_kelvin);
  for (double k : result.temperatures) {
    CellCamera cam{ref, {}, sim::colour_temperature_rgb(k).cwiseQuotient(ref_rgb)};
    evaluate("temperature", k, 0, cam, base, negatives);
  }
  for (double e : result.noises) {
    CellCamera cam{ref, {}, {1, 1, 1}};
    cam.config.noise.enabled = true;
    cam.config.noise.read_noise_e = e;
    evaluate("noise", e, 0, cam, base, negatives);
  }
  for (double px : result.blurs) {
    CellCamera cam{ref, {px, 0.0}, {1, 1, 1}};
    cam.config.motion_blur.enabled = true;
    evaluate("blur", px, 0, cam, base, negatives);
  }
  for (double quality : result.jpegs) {
    CellCamera cam{ref, {}, {1, 1, 1}};
    cam.config.jpeg.enabled = quality < 100;
    cam.config.jpeg.quality = static_cast<int>(quality);
    evaluate("jpeg", quality, 0, cam, base, negatives);
  }
  for (double d : result.distances) {
    const std::vector<Shot> shots = positives_where(
        [&] { return std::pair{polar(d, (2 * uniform(rng) - 1) * 0.3 * half_fov), (2 * uniform(rng) - 1) * 5 * kDeg}; },
        n_pos);
    evaluate("distance", d, 0, CellCamera{ref, {}, {1, 1, 1}}, shots, {});
  }
  for (double a : result.angles) {
    const std::vector<Shot> shots = positives_where(
        [&] {
          const double sign = uniform(rng) < 0.5 ? -1.0 : 1.0;
          return std::pair{polar(0.8, (2 * uniform(rng) - 1) * 0.3 * half_fov), sign * a * kDeg};
        },
        n_pos);
    evaluate("angle", a, 0, CellCamera{ref, {}, {1, 1, 1}}, shots, {});
  }

  // Envelopes: per sweep, the contiguous range around the nominal value in which the
  // detector keeps envelope_rate correct detections.
  for (const std::string& det : opts.detectors) {
    nlohmann::json env;
    auto ok_1d = [&](const std::string& sweep) {
      std::vector<bool> ok;
      for (const StressCell* c : cells_of(result, sweep, det)) ok.push_back(c->detection_rate() >= opts.envelope_rate);
      return ok;
    };
    const auto grid = cells_of(result, "cast_illumination", det);
    const std::size_t nc = result.casts.size(), ni = result.illuminations.size();
    const std::size_t c0 = index_of(result.casts, 1.0), i0 = index_of(result.illuminations, 1.0);
    std::vector<bool> along_illum(ni), along_cast(nc);
    nlohmann::json passing = nlohmann::json::array();
    int fp = 0, negs = 0;
    for (std::size_t ci = 0; ci < nc; ++ci)
      for (std::size_t ii = 0; ii < ni; ++ii) {
        const StressCell* c = grid[ci * ni + ii];
        const bool ok = c->detection_rate() >= opts.envelope_rate;
        if (ci == c0) along_illum[ii] = ok;
        if (ii == i0) along_cast[ci] = ok;
        if (ok) passing.push_back({c->a, c->b});
        fp += c->false_positives, negs += c->negatives;
      }
    env["illumination_scale"] = interval(result.illuminations, along_illum, i0);
    env["green_gain"] = interval(result.casts, along_cast, c0);
    env["cast_illumination_cells"] = passing;
    env["cast_illumination_cells_total"] = nc * ni;
    env["colour_temperature_k"] = interval(result.temperatures, ok_1d("temperature"), index_of(result.temperatures, ref_kelvin));
    env["read_noise_e"] = interval(result.noises, ok_1d("noise"), 0);
    env["blur_px"] = interval(result.blurs, ok_1d("blur"), 0);
    env["jpeg_quality"] = interval(result.jpegs, ok_1d("jpeg"), 0);
    const std::vector<bool> dist_ok = ok_1d("distance");
    const auto best = std::find(dist_ok.begin(), dist_ok.end(), true);
    env["distance_m"] = interval(result.distances, dist_ok, static_cast<std::size_t>(best - dist_ok.begin()));
    env["angle_deg"] = interval(result.angles, ok_1d("angle"), 0);
    env["false_positive_rate"] = negs ? static_cast<double>(fp) / negs : 0.0;
    result.summary[det] = env;
  }
  return result;
}

}  // namespace lfsim::harness

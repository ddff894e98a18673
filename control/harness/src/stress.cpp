#include "lfsim/harness/stress.hpp"
#include "lfsim/core/angles.hpp"
#include "lfsim/core/splitmix.hpp"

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

// The stress scene: the input scene plus the distractors (placed in the follower frame),
// without schedules, and with at least 4x MSAA. Each render is reused by every camera
// cell, so pixel-area integration is cheap here, and without it edges snap to whole pixels
// and the 1 px criterion would measure the renderer rather than the detectors.
sim::Scene stress_scene(const sim::Scene& input, const std::vector<sim::Distractor>& distractors) {
  sim::Scene scene = input;
  const lfsim::Pose2& follower = scene.follower.start;
  const double front = sim::half_length(scene.follower);
  for (sim::Distractor d : distractors) {
    const Eigen::Vector2d w = lfsim::follower_to_world(follower, front, {d.position[0], d.position[1]});
    d.position = {w.x(), w.y(), d.position[2]};
    scene.distractors.push_back(d);
  }
  scene.cmos.schedule.clear();
  scene.lighting.schedule.clear();
  scene.camera.msaa_samples = std::max(scene.camera.msaa_samples, 4);
  return scene;
}

// The reference camera: the scene's CMOS model with a fixed exposure (auto-exposure would
// undo the illumination sweep) and fixed white-balance gains (gray-world would undo the
// casts), without JPEG.
sim::CmosConfig reference_camera(const sim::CmosConfig& cmos) {
  sim::CmosConfig ref = cmos;
  ref.auto_exposure.enabled = false;
  ref.white_balance.mode = "fixed";
  ref.white_balance.gains = sim::CmosConfig{}.white_balance.gains;
  ref.jpeg.enabled = false;
  return ref;
}

// Renders the leader at seeded poses in front of the fixed follower: the images every
// camera cell shares.
class ShotSampler {
 public:
  explicit ShotSampler(const sim::Scene& scene)
      : scene_(scene), renderer_(scene), follower_(scene.follower.start), rng_(scene.seed * 0x9E3779B97F4A7C15ull + 7) {
    const sim::Intrinsics& in = renderer_.intrinsics();
    half_fov_ = std::atan((in.width / 2.0) / in.fx);
  }
  const sim::Intrinsics& intrinsics() const { return renderer_.intrinsics(); }

  // The identifier 0.5 to 1.4 m ahead, within half the half field of view, the plate
  // turned up to 15 degrees.
  std::vector<Shot> working_area(int count) {
    return positives_where(
        [&] {
          const double range = 0.5 + 0.9 * uniform();
          const double bearing = (2 * uniform() - 1) * 0.5 * half_fov_;
          const double yaw = radians((2 * uniform() - 1) * 15);
          return std::pair{polar(range, bearing), yaw};
        },
        count);
  }
  // The identifier `range` m ahead, within 0.3 of the half field of view, turned up to 5 deg.
  std::vector<Shot> at_distance(double range, int count) {
    return positives_where(
        [&] { return std::pair{polar(range, (2 * uniform() - 1) * 0.3 * half_fov_), radians((2 * uniform() - 1) * 5)}; },
        count);
  }
  // The plate turned by `deg` to the left or right at random, 0.8 m ahead.
  std::vector<Shot> at_angle(double deg, int count) {
    return positives_where(
        [&] {
          const double sign = uniform() < 0.5 ? -1.0 : 1.0;
          return std::pair{polar(0.8, (2 * uniform() - 1) * 0.3 * half_fov_), radians(sign * deg)};
        },
        count);
  }
  // Identifier-free images: the leader behind the follower, the view turned 6 deg apart.
  std::vector<Shot> negatives(int count) {
    std::vector<Shot> shots;
    for (int i = 0; i < count; ++i) {
      lfsim::Pose2 f = follower_;
      f.theta += radians((i - (count - 1) / 2.0) * 6);
      const lfsim::Pose2 leader = leader_at(scene_, f, {0.0, -3.0}, 0.0);
      shots.push_back(*render(leader, f, false));
    }
    return shots;
  }

 private:
  double uniform() { return rng_.uniform(); }
  static Eigen::Vector2d polar(double range, double bearing) {
    return Eigen::Vector2d(-range * std::sin(bearing), range * std::cos(bearing));
  }

  std::optional<Shot> render(const lfsim::Pose2& leader, const lfsim::Pose2& f, bool positive) {
    const sim::RenderOutput& out = renderer_.render({0.0, leader, f});
    // The label's occlusion comes from a depth pass whose precision leaves a few percent
    // "hidden" at 3 m and beyond; a tenth is clearly an object in the way.
    if (positive && !(out.labels.visible && out.labels.centre_px && out.labels.occluded_fraction < 0.1))
      return std::nullopt;
    Shot s;
    s.radiance = out.radiance.clone();
    s.centre = out.labels.centre_px ? *out.labels.centre_px : Eigen::Vector2d(kNaN, kNaN);
    return s;
  }

  template <class PoseOf>
  std::vector<Shot> positives_where(PoseOf&& pose_of, int count) {
    std::vector<Shot> shots;
    for (int tries = 0; static_cast<int>(shots.size()) < count && tries < 20 * count; ++tries) {
      auto [p, yaw] = pose_of();
      if (auto s = render(leader_at(scene_, follower_, p, yaw), follower_, true)) shots.push_back(std::move(*s));
    }
    if (static_cast<int>(shots.size()) < count)
      throw std::runtime_error("stress: the identifier is out of view in most sampled poses; check the camera");
    return shots;
  }

  const sim::Scene& scene_;
  sim::Renderer renderer_;
  lfsim::Pose2 follower_;
  SplitMix64 rng_;
  double half_fov_ = 0.0;
};

// Shows the same camera images to every detector and scores them: one cell per detector.
class CellScorer {
 public:
  CellScorer(const StressOptions& opts, std::uint64_t seed) : opts_(opts), seed_(seed) {
    for (const std::string& name : opts.detectors) detectors_.push_back(vision::make_detector(name));
  }

  std::vector<StressCell> score(const std::string& sweep, double a, double b, const CellCamera& cam,
                                const std::vector<Shot>& positives, const std::vector<Shot>& negs) {
    std::vector<StressCell> cells(detectors_.size());
    std::vector<std::vector<double>> errors(detectors_.size());
    for (std::size_t k = 0; k < detectors_.size(); ++k) {
      cells[k].sweep = sweep, cells[k].a = a, cells[k].b = b, cells[k].detector = opts_.detectors[k];
    }
    sim::CmosCamera camera(cam.config, seed_);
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
      for (std::size_t k = 0; k < detectors_.size(); ++k) {
        const vision::Detection d = detectors_[k]->detect(image);
        ++cells[k].samples;
        if (!d.found) continue;
        ++cells[k].found;
        const double e = std::hypot(d.u - s.centre.x(), d.v - s.centre.y());
        errors[k].push_back(e);
        if (e <= opts_.correct_px) ++cells[k].correct;
      }
    }
    for (const Shot& s : negs) {
      const cv::Mat image = shoot(s);
      for (std::size_t k = 0; k < detectors_.size(); ++k) {
        ++cells[k].negatives;
        if (detectors_[k]->detect(image).found) ++cells[k].false_positives;
      }
    }
    for (std::size_t k = 0; k < detectors_.size(); ++k) cells[k].centre_error_median_px = median(errors[k]);
    return cells;
  }

 private:
  const StressOptions& opts_;
  std::uint64_t seed_;
  std::vector<std::unique_ptr<vision::IdentifierDetector>> detectors_;
};

// The axes of `result` from the options' grid, with the scene's own light temperature and
// read noise added.
void set_axes(StressResult& result, const StressGrid& grid, double ref_kelvin, double ref_read_noise_e) {
  result.casts = grid.casts;
  result.illuminations = grid.illuminations;
  result.temperatures = grid.temperatures;
  result.temperatures.push_back(ref_kelvin);
  std::sort(result.temperatures.begin(), result.temperatures.end());
  result.temperatures.erase(std::unique(result.temperatures.begin(), result.temperatures.end()), result.temperatures.end());
  result.noises = {ref_read_noise_e};
  result.noises.insert(result.noises.end(), grid.noises.begin(), grid.noises.end());
  result.blurs = grid.blurs;
  result.jpegs = grid.jpegs;
  result.distances = grid.distances;
  result.angles = grid.angles;
}

void append(StressResult& result, std::vector<StressCell> cells) {
  result.cells.insert(result.cells.end(), std::make_move_iterator(cells.begin()), std::make_move_iterator(cells.end()));
}

// The camera sweeps on the shared images: cast x illumination, colour temperature, read
// noise, motion blur and JPEG quality.
void run_camera_sweeps(StressResult& result, CellScorer& scorer, const sim::CmosConfig& ref, double ref_kelvin,
                       const std::vector<Shot>& base, const std::vector<Shot>& negatives) {
  for (double g : result.casts) {
    for (double s : result.illuminations) {
      CellCamera cam{ref, {}, {1, 1, 1}};
      cam.config.white_balance.gains[1] *= g;
      cam.config.exposure.illumination_scale *= s;
      append(result, scorer.score("cast_illumination", g, s, cam, base, negatives));
    }
  }
  // Colour temperature of every light against the fixed white balance. All lights of
  // the scene share one temperature, so scaling the radiance by the ratio of the two
  // light colours is exactly a re-render under the new temperature.
  const Eigen::Vector3d ref_rgb = sim::colour_temperature_rgb(ref_kelvin);
  for (double k : result.temperatures) {
    CellCamera cam{ref, {}, sim::colour_temperature_rgb(k).cwiseQuotient(ref_rgb)};
    append(result, scorer.score("temperature", k, 0, cam, base, negatives));
  }
  for (double e : result.noises) {
    CellCamera cam{ref, {}, {1, 1, 1}};
    cam.config.noise.enabled = true;
    cam.config.noise.read_noise_e = e;
    append(result, scorer.score("noise", e, 0, cam, base, negatives));
  }
  for (double px : result.blurs) {
    CellCamera cam{ref, {px, 0.0}, {1, 1, 1}};
    cam.config.motion_blur.enabled = true;
    append(result, scorer.score("blur", px, 0, cam, base, negatives));
  }
  for (double quality : result.jpegs) {
    CellCamera cam{ref, {}, {1, 1, 1}};
    cam.config.jpeg.enabled = quality < 100;
    cam.config.jpeg.quality = static_cast<int>(quality);
    append(result, scorer.score("jpeg", quality, 0, cam, base, negatives));
  }
}

// The geometry sweeps, each cell on images of its own: distance and plate angle.
void run_geometry_sweeps(StressResult& result, CellScorer& scorer, ShotSampler& shots, const sim::CmosConfig& ref,
                         int n_pos) {
  for (double d : result.distances)
    append(result, scorer.score("distance", d, 0, CellCamera{ref, {}, {1, 1, 1}}, shots.at_distance(d, n_pos), {}));
  for (double a : result.angles)
    append(result, scorer.score("angle", a, 0, CellCamera{ref, {}, {1, 1, 1}}, shots.at_angle(a, n_pos), {}));
}

// Envelopes of one detector: per sweep, the contiguous range around the nominal value in
// which it keeps envelope_rate correct detections.
nlohmann::json envelope_of(const StressResult& result, const std::string& det, double envelope_rate,
                           double ref_kelvin) {
  nlohmann::json env;
  auto ok_1d = [&](const std::string& sweep) {
    std::vector<bool> ok;
    for (const StressCell* c : cells_of(result, sweep, det)) ok.push_back(c->detection_rate() >= envelope_rate);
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
      const bool ok = c->detection_rate() >= envelope_rate;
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
  return env;
}

}  // namespace

std::vector<const StressCell*> cells_of(const StressResult& r, const std::string& sweep, const std::string& detector) {
  std::vector<const StressCell*> out;
  for (const StressCell& c : r.cells)
    if (c.sweep == sweep && c.detector == detector) out.push_back(&c);
  return out;
}

StressResult run_stress(const sim::Scene& input, const StressOptions& opts) {
  validate(opts);
  const int n_pos = opts.resolved_samples();
  const sim::Scene scene = stress_scene(input, opts.distractors);
  ShotSampler shots(scene);
  StressResult result;
  result.width = shots.intrinsics().width;
  result.height = shots.intrinsics().height;
  const std::vector<Shot> base = shots.working_area(n_pos);
  const std::vector<Shot> negatives = shots.negatives(opts.resolved_negatives());

  const sim::CmosConfig ref = reference_camera(scene.cmos);
  const double ref_kelvin = scene.lighting.lights.empty() ? 5500.0 : scene.lighting.lights.front().colour_temperature_k;
  set_axes(result, opts.resolved_grid(), ref_kelvin, ref.noise.read_noise_e);

  CellScorer scorer(opts, scene.seed);
  run_camera_sweeps(result, scorer, ref, ref_kelvin, base, negatives);
  run_geometry_sweeps(result, scorer, shots, ref, n_pos);
  for (const std::string& det : opts.detectors)
    result.summary[det] = envelope_of(result, det, opts.envelope_rate, ref_kelvin);
  return result;
}

}  // namespace lfsim::harness

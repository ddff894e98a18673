#include "lfsim/harness/stress.hpp"
#include "lfsim/core/angles.hpp"
#include "lfsim/core/splitmix.hpp"

#include "lfsim/harness/calibrate_sim.hpp"
#include "lfsim/harness/scene_detector.hpp"
#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/sim/dataset/photo_corpus.hpp"
#include "lfsim/sim/render/photo_texture.hpp"
#include "lfsim/sim/geometry.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/vision/detector.hpp"
#include "lfsim/vision/photo_files.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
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

// How one cell's photo composites are drawn (docs/stress.md, "Photo rate"): its camera
// conditions and the identifier's look, and per sample the plate's range (m) and turn (deg),
// drawn as the rendered cell draws its poses.
struct PhotoCell {
  sim::dataset::PhotoConditions conditions;
  std::function<std::pair<double, double>(SplitMix64&)> pose;
  double block_w_m = 0.04;  // m, a block's width (block_aspect x block_size_m)
  bool negatives = true;    // identifier-free photographs too (where the rendered cell has them)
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
  // `backdrop` given: the foreground alone composited over that photograph (background
  // composite), else the whole scene.
  explicit ShotSampler(const sim::Scene& scene, const sim::PhotoTexture* backdrop = nullptr)
      : scene_(scene),
        renderer_(scene, backdrop ? sim::RenderLayers::foreground : sim::RenderLayers::all),
        backdrop_(backdrop),
        follower_(scene.follower.start),
        rng_(scene.seed * 0x9E3779B97F4A7C15ull + 7) {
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
    if (backdrop_) composite(s.radiance, out.coverage, f);
    s.centre = out.labels.centre_px ? *out.labels.centre_px : Eigen::Vector2d(kNaN, kNaN);
    return s;
  }

  // As the dataset's composite source: the premultiplied foreground plus (1 - coverage) x
  // the photograph (the image-aspect crop at its centre) lit like a Lambertian surface
  // facing the camera (ambient and directional lights), in linear light.
  void composite(cv::Mat& radiance, const cv::Mat& coverage, const lfsim::Pose2& f) {
    if (backdrop_resized_.empty()) {
      const cv::Mat& t = backdrop_->linear;
      const double aspect = static_cast<double>(radiance.cols) / radiance.rows;
      const int w = static_cast<int>(std::min<double>(t.cols, t.rows * aspect)), h = static_cast<int>(w / aspect);
      const cv::Rect crop((t.cols - w) / 2, (t.rows - h) / 2, std::max(1, w), std::max(1, h));
      cv::resize(t(crop), backdrop_resized_, radiance.size(), 0, 0,
                 crop.width > radiance.cols ? cv::INTER_AREA : cv::INTER_LINEAR);
    }
    const Eigen::Vector3d n = -(sim::camera_pose_world(f, scene_.follower).linear() * Eigen::Vector3d::UnitZ());
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    for (const sim::LightState& l : sim::lights_at(scene_.lighting, 0.0)) {
      if (l.type == "ambient") e += l.rgb;
      else if (l.type == "directional") e += l.rgb * std::max(0.0, -n.dot(l.direction));
    }
    for (int y = 0; y < radiance.rows; ++y) {
      const cv::Vec3f* b = backdrop_resized_.ptr<cv::Vec3f>(y);
      const cv::Vec3f* a = coverage.ptr<cv::Vec3f>(y);
      cv::Vec3f* o = radiance.ptr<cv::Vec3f>(y);
      for (int x = 0; x < radiance.cols; ++x)
        for (int c = 0; c < 3; ++c) o[x][c] += (1.0f - a[x][c]) * static_cast<float>(e[c]) * b[x][c];
    }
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
  const sim::PhotoTexture* backdrop_;
  cv::Mat backdrop_resized_;  // the crop at the output size, made on first use
  lfsim::Pose2 follower_;
  SplitMix64 rng_;
  double half_fov_ = 0.0;
};

// Shows the same camera images to every detector and scores them: one cell per detector.
class CellScorer {
 public:
  // `corpus` null: no photo rate.
  // A tag detector searches the scene's tag family and id (scene_detector.hpp).
  CellScorer(const StressOptions& opts, const sim::Scene& scene, const sim::dataset::PhotoCorpus* corpus,
             double focal_px, core::Shard shard, std::size_t first_group)
      : opts_(opts), seed_(scene.seed), corpus_(corpus), focal_px_(focal_px), shard_(shard), next_group_(first_group) {
    for (const std::string& name : opts.detectors) detectors_.push_back(make_scene_detector(scene, name));
  }

  // Whether the next sweep cell is this run shard's; a sweep whose cells render images of
  // their own asks first and calls skip() for another shard's cell.
  bool next_is_mine() const { return next_group_ % shard_.count == shard_.index; }
  void skip() { ++next_group_; }
  std::size_t groups() const { return next_group_; }

  // Another shard's cell: counted, not scored (no cells).
  std::vector<StressCell> score(const std::string& sweep, double a, double b, const std::string& variant,
                                const CellCamera& cam, const std::vector<Shot>& positives,
                                const std::vector<Shot>& negs, const PhotoCell& photo) {
    const std::size_t group = next_group_++;
    if (group % shard_.count != shard_.index) return {};
    std::vector<StressCell> cells(detectors_.size());
    std::vector<std::vector<double>> errors(detectors_.size());
    for (std::size_t k = 0; k < detectors_.size(); ++k) {
      cells[k].sweep = sweep, cells[k].a = a, cells[k].b = b, cells[k].variant = variant;
      cells[k].detector = opts_.detectors[k];
      cells[k].group = group;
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
    if (corpus_) score_photos(cells, photo, !negs.empty() && photo.negatives);
    return cells;
  }

 private:
  // The photo rate: composites numbered 0, 1, ... with the same plate draws in every cell
  // (a paired comparison, as the rendered cells share their images), then identifier-free
  // photographs with painted red and green objects.
  void score_photos(std::vector<StressCell>& cells, const PhotoCell& photo, bool negatives) {
    const int n = opts_.resolved_photo_samples();
    for (int i = 0; i < n; ++i) {
      SplitMix64 draw(seed_ * 0x2545F4914F6CDD1Dull + static_cast<std::uint64_t>(i));
      const auto [range, yaw_deg] = photo.pose(draw);
      sim::dataset::PhotoConditions c = photo.conditions;
      c.focal_px = focal_px_;
      c.block_px = focal_px_ * photo.block_w_m / range;
      c.yaw_deg = yaw_deg;
      const sim::dataset::PhotoSample s = corpus_->make(seed_, static_cast<std::uint64_t>(i), c);
      for (std::size_t k = 0; k < detectors_.size(); ++k) {
        const vision::Detection d = detectors_[k]->detect(s.bgr8);
        ++cells[k].photo_samples;
        if (d.found && std::hypot(d.u - s.u, d.v - s.v) <= opts_.correct_px) ++cells[k].photo_correct;
      }
    }
    if (!negatives) return;
    sim::dataset::PhotoConditions c = photo.conditions;
    c.identifier = false;
    for (int i = 0; i < opts_.resolved_negatives(); ++i) {
      const sim::dataset::PhotoSample s = corpus_->make(seed_, kPhotoNegativeIndex + static_cast<std::uint64_t>(i), c);
      for (std::size_t k = 0; k < detectors_.size(); ++k) {
        ++cells[k].photo_negatives;
        if (detectors_[k]->detect(s.bgr8).found) ++cells[k].photo_false_positives;
      }
    }
  }
  static constexpr std::uint64_t kPhotoNegativeIndex = 1'000'000;  // above any photo_samples

  const StressOptions& opts_;
  std::uint64_t seed_;
  const sim::dataset::PhotoCorpus* corpus_;
  double focal_px_;
  core::Shard shard_;
  std::size_t next_group_ = 0;  // sweep cells so far, in run order
  std::vector<std::unique_ptr<vision::IdentifierDetector>> detectors_;
};

// The plate draws of the rendered samplers, for the photo composites: the working area
// (0.5 to 1.4 m, turned up to 15 deg), a fixed range (turned up to 5 deg), a fixed turn.
std::pair<double, double> working_pose(SplitMix64& g) {
  const double range = 0.5 + 0.9 * g.uniform();
  return {range, (2 * g.uniform() - 1) * 15};
}

// The scene's identifier and camera as photo conditions (frame, inks, aspect; the fixed
// white balance, exposure and read noise of the reference camera).
PhotoCell nominal_photo_cell(const sim::IdentifierConfig& id, const sim::CmosConfig& ref) {
  PhotoCell p;
  using sim::dataset::FrameColour;
  p.conditions.frame = id.frame_colour == "white"   ? FrameColour::white
                       : id.frame_colour == "black" ? FrameColour::black
                       : id.frame_colour == "grey"  ? FrameColour::grey
                                                    : FrameColour::none;
  p.conditions.print_inks = id.inks == "print";
  p.conditions.aspect = 1.0 / id.block_aspect;
  p.conditions.read_noise = ref.noise.enabled ? ref.noise.read_noise_e / ref.noise.full_well_e : 0.0;
  p.pose = working_pose;
  p.block_w_m = id.block_size_m * id.block_aspect;
  return p;
}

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
  result.appearances = grid.appearances;
  result.backgrounds = grid.backgrounds;
}

void append(StressResult& result, std::vector<StressCell> cells) {
  result.cells.insert(result.cells.end(), std::make_move_iterator(cells.begin()), std::make_move_iterator(cells.end()));
}

// The camera sweeps on the shared images: cast x illumination, colour temperature, read
// noise, motion blur and JPEG quality.
void run_camera_sweeps(StressResult& result, CellScorer& scorer, const sim::CmosConfig& ref, double ref_kelvin,
                       const std::vector<Shot>& base, const std::vector<Shot>& negatives, const PhotoCell& nominal) {
  for (double g : result.casts) {
    for (double s : result.illuminations) {
      CellCamera cam{ref, {}, {1, 1, 1}};
      cam.config.white_balance.gains[1] *= g;
      cam.config.exposure.illumination_scale *= s;
      PhotoCell photo = nominal;
      photo.conditions.green_gain = g;
      photo.conditions.brightness = s;
      append(result, scorer.score("cast_illumination", g, s, "", cam, base, negatives, photo));
    }
  }
  // Colour temperature of every light against the fixed white balance. All lights of
  // the scene share one temperature, so scaling the radiance by the ratio of the two
  // light colours is exactly a re-render under the new temperature.
  const Eigen::Vector3d ref_rgb = sim::colour_temperature_rgb(ref_kelvin);
  for (double k : result.temperatures) {
    CellCamera cam{ref, {}, sim::colour_temperature_rgb(k).cwiseQuotient(ref_rgb)};
    PhotoCell photo = nominal;
    photo.conditions.rgb_gains = {cam.radiance_scale.x(), cam.radiance_scale.y(), cam.radiance_scale.z()};
    append(result, scorer.score("temperature", k, 0, "", cam, base, negatives, photo));
  }
  for (double e : result.noises) {
    CellCamera cam{ref, {}, {1, 1, 1}};
    cam.config.noise.enabled = true;
    cam.config.noise.read_noise_e = e;
    PhotoCell photo = nominal;
    photo.conditions.read_noise = e / ref.noise.full_well_e;
    append(result, scorer.score("noise", e, 0, "", cam, base, negatives, photo));
  }
  for (double px : result.blurs) {
    CellCamera cam{ref, {px, 0.0}, {1, 1, 1}};
    cam.config.motion_blur.enabled = true;
    PhotoCell photo = nominal;
    photo.conditions.motion_blur_px = px;
    append(result, scorer.score("blur", px, 0, "", cam, base, negatives, photo));
  }
  for (double quality : result.jpegs) {
    CellCamera cam{ref, {}, {1, 1, 1}};
    cam.config.jpeg.enabled = quality < 100;
    cam.config.jpeg.quality = static_cast<int>(quality);
    PhotoCell photo = nominal;
    photo.conditions.jpeg_quality = static_cast<int>(quality);
    append(result, scorer.score("jpeg", quality, 0, "", cam, base, negatives, photo));
  }
}

// The geometry sweeps, each cell on images of its own: distance and plate angle.
void run_geometry_sweeps(StressResult& result, CellScorer& scorer, ShotSampler& shots, const sim::CmosConfig& ref,
                         int n_pos, const PhotoCell& nominal) {
  for (double d : result.distances) {
    PhotoCell photo = nominal;
    photo.pose = [d](SplitMix64& g) { return std::pair{d, (2 * g.uniform() - 1) * 5}; };
    append(result, scorer.score("distance", d, 0, "", CellCamera{ref, {}, {1, 1, 1}}, shots.at_distance(d, n_pos), {},
                                photo));
  }
  for (double a : result.angles) {
    PhotoCell photo = nominal;
    photo.pose = [a](SplitMix64& g) { return std::pair{0.8, g.uniform() < 0.5 ? -a : a}; };
    append(result, scorer.score("angle", a, 0, "", CellCamera{ref, {}, {1, 1, 1}}, shots.at_angle(a, n_pos), {},
                                photo));
  }
}

// The installed photographs; throws std::runtime_error naming the folders when there is none.
std::vector<std::string> background_photos(const std::string& background) {
  const std::vector<std::string> dirs = vision::default_photo_dirs();
  const std::vector<std::string> files = vision::list_photo_files(dirs);
  if (files.empty()) {
    std::string msg = "stress: background '" + background + "' needs photographs under";
    for (const std::string& d : dirs) msg.append(" ").append(d);
    throw std::runtime_error(msg.append(" (install mate-backgrounds and ukui-wallpapers: setup.sh)"));
  }
  return files;
}

// Walls and floor with photographs picked from the seed (background photo-walls,
// photo-floor, photo); enclosure and composite keep the scene's.
sim::Scene with_background(const sim::Scene& scene, const std::string& background) {
  sim::Scene out = scene;
  if (background == "enclosure" || background == "composite") return out;
  const std::vector<std::string> files = background_photos(background);
  SplitMix64 pick(scene.seed * 0xD1B54A32D192ED03ull + 11);
  const auto photo = [&](const std::array<double, 2>& size_m) {
    sim::Material m;
    m.pattern = "photo";
    m.texture = files[static_cast<std::size_t>(pick.next() % files.size())];  // texture_hash: unused, not a scene hash
    m.texture_size_m = size_m;
    return m;
  };
  // A wall photo spans each wall; on the floor one copy covers 2 m x 1.5 m, about a room's
  // floor in a photograph's field of view.
  if (background != "photo-floor") out.world.wall = photo({0.0, 0.0});
  if (background != "photo-walls") out.world.floor = photo({2.0, 1.5});
  return out;
}

// The identifier's look and the surroundings, each cell on images of its own: positives in
// the working area (the same poses as the camera sweeps'), and, for the surroundings,
// negatives in front of the same walls and floor.
void run_look_sweeps(StressResult& result, CellScorer& scorer, const sim::Scene& scene, const sim::CmosConfig& ref,
                     int n_pos, int n_neg, const std::vector<Shot>& negatives, const PhotoCell& nominal) {
  for (std::size_t i = 0; i < result.appearances.size(); ++i) {
    if (!scorer.next_is_mine()) {
      scorer.skip();
      continue;
    }
    const StressLook look = parse_stress_look(result.appearances[i]);
    const sim::Scene s = with_stress_look(scene, look);
    ShotSampler shots(s);
    const PhotoCell photo_look = nominal_photo_cell(s.leader.identifier, ref);
    PhotoCell photo = nominal;
    photo.conditions.frame = photo_look.conditions.frame;
    photo.conditions.print_inks = photo_look.conditions.print_inks;
    photo.conditions.aspect = photo_look.conditions.aspect;
    photo.block_w_m = photo_look.block_w_m;
    append(result, scorer.score("appearance", look.block_aspect, 0, result.appearances[i], CellCamera{ref, {}, {1, 1, 1}},
                                shots.working_area(n_pos), negatives, photo));
  }
  for (std::size_t i = 0; i < result.backgrounds.size(); ++i) {
    if (!scorer.next_is_mine()) {
      scorer.skip();
      continue;
    }
    const sim::Scene s = with_background(scene, result.backgrounds[i]);
    std::optional<sim::PhotoTexture> backdrop;
    if (result.backgrounds[i] == "composite") {
      const std::vector<std::string> files = background_photos("composite");
      SplitMix64 pick(scene.seed * 0xD1B54A32D192ED03ull + 13);
      backdrop = sim::load_photo_texture(files[static_cast<std::size_t>(pick.next() % files.size())]);
    }
    ShotSampler shots(s, backdrop ? &*backdrop : nullptr);
    const std::vector<Shot> pos = shots.working_area(n_pos);
    append(result, scorer.score("background", static_cast<double>(i), 0, result.backgrounds[i],
                                CellCamera{ref, {}, {1, 1, 1}}, pos, shots.negatives(n_neg), nominal));
  }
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
  for (const auto& [sweep, key] : {std::pair{"appearance", "appearances"}, {"background", "backgrounds"}}) {
    nlohmann::json names = nlohmann::json::array();
    for (const StressCell* c : cells_of(result, sweep, det))
      if (c->detection_rate() >= envelope_rate) names.push_back(c->variant);
    env[key] = names;
  }
  env["false_positive_rate"] = negs ? static_cast<double>(fp) / negs : 0.0;
  // The photo composites of every cell: the false positives on painted photographs, and
  // the share of cells whose rendered rate agrees with the photo rate (transfer_of).
  int photo_fp = 0, photo_negs = 0, cells = 0, agree = 0;
  for (const StressCell& c : result.cells) {
    if (c.detector != det) continue;
    photo_fp += c.photo_false_positives, photo_negs += c.photo_negatives;
    if (c.photo_samples == 0) continue;
    ++cells;
    if (transfer_of(c).agrees) ++agree;
  }
  env["photo_false_positive_rate"] = photo_negs ? static_cast<double>(photo_fp) / photo_negs : 0.0;
  env["transfer_cells"] = cells;
  env["transfer_agree"] = agree;
  return env;
}

}  // namespace

sim::Scene with_stress_look(const sim::Scene& scene, const StressLook& look) {
  sim::Scene s = scene;
  s.leader.identifier.frame_colour = look.frame_colour;
  s.leader.identifier.inks = look.inks;
  s.leader.identifier.material = look.material;
  s.leader.identifier.block_aspect = look.block_aspect;
  return s;
}

TransferRow transfer_of(const StressCell& c) {
  TransferRow t;
  t.cell = &c;
  t.rendered = c.detection_rate();
  t.photo = c.photo_rate();
  t.difference = t.rendered - t.photo;
  const double var = (c.samples ? t.rendered * (1 - t.rendered) / c.samples : 0.0) +
                     (c.photo_samples ? t.photo * (1 - t.photo) / c.photo_samples : 0.0);
  t.margin = std::max(kTransferMinMargin, 2 * std::sqrt(var));
  t.agrees = std::abs(t.difference) <= t.margin;
  return t;
}

std::vector<TransferRow> stress_transfer(const StressResult& r) {
  std::vector<TransferRow> rows;
  for (const StressCell& c : r.cells)
    if (c.photo_samples > 0) rows.push_back(transfer_of(c));
  return rows;
}

std::vector<const StressCell*> cells_of(const StressResult& r, const std::string& sweep, const std::string& detector) {
  std::vector<const StressCell*> out;
  for (const StressCell& c : r.cells)
    if (c.sweep == sweep && c.detector == detector) out.push_back(&c);
  return out;
}

void summarise_stress(StressResult& result, const StressOptions& opts) {
  result.summary = nlohmann::json();
  for (const std::string& det : opts.detectors) {
    result.summary[det] = envelope_of(result, det, opts.envelope_rate, result.ref_kelvin);
    if (!opts.kinds.empty()) result.summary[det]["kind"] = stress_detector_kind(det);
  }
}

namespace {

// The sweeps of one marker kind (the scene's), its sweep cells numbered from first_group.
StressResult run_stress_kind(const sim::Scene& input, const StressOptions& options, core::Shard shard,
                             std::size_t first_group) {
  // The photo composites paste the checker: a tag scene has no photo rate.
  StressOptions opts = options;
  if (input.leader.identifier.kind != "checker") opts.photo_samples = 0;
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
  result.ref_kelvin = ref_kelvin;
  set_axes(result, opts.resolved_grid(), ref_kelvin, ref.noise.read_noise_e);

  std::unique_ptr<sim::dataset::PhotoCorpus> corpus;
  if (opts.resolved_photo_samples() > 0) {
    sim::dataset::PhotoCorpusConfig cfg;
    cfg.width = result.width;
    cfg.height = result.height;
    try {
      corpus = std::make_unique<sim::dataset::PhotoCorpus>(vision::default_photo_dirs(), cfg);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(std::string("stress: photo rate: ") + e.what() + "; --photo-samples 0 turns it off");
    }
  }
  const PhotoCell nominal = nominal_photo_cell(scene.leader.identifier, ref);
  CellScorer scorer(opts, scene, corpus.get(), shots.intrinsics().fx, shard, first_group);
  run_camera_sweeps(result, scorer, ref, ref_kelvin, base, negatives, nominal);
  // The geometry sweeps draw their poses from one generator in turn: every shard renders
  // them all, and scores only its own cells.
  run_geometry_sweeps(result, scorer, shots, ref, n_pos, nominal);
  run_look_sweeps(result, scorer, scene, ref, n_pos, opts.resolved_negatives(), negatives, nominal);
  result.groups = scorer.groups();
  return result;
}

}  // namespace

StressResult run_stress(const sim::Scene& input, const StressOptions& options, core::Shard shard) {
  validate(options);
  if (const std::string problem = core::shard_problem(shard.index, shard.count); !problem.empty())
    throw std::invalid_argument("stress: shard " + std::to_string(shard.index) + "/" + std::to_string(shard.count) + ": " +
                                problem);
  if (options.kinds.empty()) {
    StressResult result = run_stress_kind(input, options, shard, 0);
    if (shard.count == 1) summarise_stress(result, options);
    return result;
  }
  // One kind after another, each on renders of its own (the same poses, cameras and
  // clutter: only the plate differs), its sweep cells numbered on from the previous kind's
  // so that the run shards split all of them.
  StressResult result;
  std::size_t groups = 0;
  for (const std::string& kind : options.kinds) {
    sim::Scene scene = input;
    if (scene.leader.identifier.kind != kind) {
      scene.leader.identifier.kind = kind;
      scene.leader.identifier.family = "";  // the kind's default family, id 0
      scene.leader.identifier.tag_id = 0;
    }
    StressOptions opts = options;
    opts.kinds.clear();
    opts.detectors.clear();
    for (const std::string& d : options.detectors)
      if (stress_detector_kind(d) == kind) opts.detectors.push_back(d);
    StressResult r = run_stress_kind(scene, opts, shard, groups);
    groups = r.groups;
    if (kind == options.kinds.front()) {
      result = std::move(r);
    } else {
      result.cells.insert(result.cells.end(), r.cells.begin(), r.cells.end());
    }
  }
  result.groups = groups;
  if (shard.count == 1) summarise_stress(result, options);
  return result;
}

}  // namespace lfsim::harness

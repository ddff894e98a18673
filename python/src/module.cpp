// The `lfsim._lfsim` extension (docs/python.md): bindings only. Every entry point calls the
// C++ function the CLI calls (sim::load_scene, vision::make_detector, harness::run_following),
// so a Python user gets the same scenes, detections, runs and one-line errors.
//
// Errors: std::invalid_argument (the libraries' "bad input") reaches Python as ValueError
// through pybind11's standard translation; anything else the work throws as RuntimeError.
#include "lfsim/control/metrics.hpp"
#include "lfsim/harness/following_run.hpp"
#include "lfsim/harness/simulation.hpp"
#include "lfsim/harness/stress.hpp"
#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/sim/dataset/request.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/sim/scene.hpp"
#include "lfsim/vision/calibration.hpp"
#include "lfsim/vision/detector.hpp"
#include "lfsim/vision/homography.hpp"
#include "lfsim/vision/image_file.hpp"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

namespace py = pybind11;

namespace lfsim::python {
namespace {

// The longest duration `lfsim run --duration` accepts (s): the same bound, the same message.
constexpr double kMaxDurationS = 1e5;

// A Python override value as the text `--set key=VALUE` would carry: the scene reader parses
// it as YAML, so numbers, booleans, strings and (nested) lists mean what they mean there.
std::string override_text(const std::string& key, const py::handle& value) {
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(value) || py::isinstance<py::float_>(value)) return py::str(py::repr(value));
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    std::string text = "[";
    bool first = true;
    for (const py::handle item : value) {
      if (!first) text += ", ";
      first = false;
      text += override_text(key, item);
    }
    return text + "]";
  }
  throw std::invalid_argument("overrides: " + key + ": a value of type " +
                              std::string(py::str(value.get_type().attr("__name__"))) +
                              " (allowed: bool, int, float, str, or a list of them)");
}

std::vector<sim::Override> to_overrides(const py::object& overrides) {
  std::vector<sim::Override> out;
  if (overrides.is_none()) return out;
  if (!py::isinstance<py::dict>(overrides))
    throw std::invalid_argument("overrides: a dict of key.path -> value expected, not " +
                                std::string(py::str(overrides.get_type().attr("__name__"))));
  for (const auto& [k, v] : overrides.cast<py::dict>()) {
    if (!py::isinstance<py::str>(k))
      throw std::invalid_argument("overrides: key " + std::string(py::repr(k)) + ": a str key.path expected");
    const std::string key = k.cast<std::string>();
    out.push_back({key, override_text(key, v)});
  }
  return out;
}

// A view of a numpy image for the vision library, no copy: H x W x 3 uint8 in OpenCV's
// B, G, R order, C-contiguous (rows may not be padded or strided: the detectors index
// rows through cv::Mat's step, but a non-contiguous array usually means a transposed or
// channel-reversed view, whose colours or axes would be silently wrong).
cv::Mat bgr_view(const py::object& image) {
  const auto describe = [&] {
    if (!py::isinstance<py::array>(image)) return "a " + std::string(py::str(image.get_type().attr("__name__")));
    const py::array a = image.cast<py::array>();
    std::string shape = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
    if (a.ndim() == 1) shape += ",";
    shape += ")";
    const bool contiguous = (a.flags() & py::array::c_style) != 0;
    return "shape " + shape + " dtype " + std::string(py::str(a.dtype())) +
           (contiguous ? "" : ", not C-contiguous");
  };
  const auto refuse = [&] {
    return std::invalid_argument("image: an H x W x 3 uint8 array (B, G, R; C-contiguous) expected, got " +
                                 describe());
  };
  if (!py::isinstance<py::array_t<std::uint8_t>>(image)) throw refuse();
  const py::array a = image.cast<py::array>();
  if (a.ndim() != 3 || a.shape(2) != 3 || a.shape(0) < 1 || a.shape(1) < 1 ||
      (a.flags() & py::array::c_style) == 0)
    throw refuse();
  return cv::Mat(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), CV_8UC3,
                 const_cast<void*>(a.data()), static_cast<std::size_t>(a.strides(0)));
}

py::dict detection_dict(const vision::Detection& d) {
  py::dict r;
  r["found"] = d.found;
  r["u"] = d.found ? d.u : std::nan("");
  r["v"] = d.found ? d.v : std::nan("");
  r["marks"] = d.marks;
  r["roi"] = py::make_tuple(d.roi.x, d.roi.y, d.roi.width, d.roi.height);
  r["block_px"] = d.block_px;
  r["score"] = d.score;
  r["candidates"] = d.candidates;
  return r;
}

// An image file as `lfsim detect` reads it, copied into a new H x W x 3 uint8 B,G,R array.
py::array_t<std::uint8_t> read_image(const std::string& path) {
  cv::Mat img;
  {
    py::gil_scoped_release released;
    img = vision::read_image(path);
  }
  py::array_t<std::uint8_t> out({img.rows, img.cols, 3});
  for (int r = 0; r < img.rows; ++r)
    std::memcpy(out.mutable_data(r, 0, 0), img.ptr(r), static_cast<std::size_t>(img.cols) * 3);
  return out;
}

py::dict detect(const py::object& image, const std::string& mode) {
  const cv::Mat bgr = bgr_view(image);  // `image` keeps the buffer alive while the GIL is out
  std::unique_ptr<vision::IdentifierDetector> detector = vision::make_detector(mode);
  vision::Detection d;
  {
    py::gil_scoped_release released;
    d = detector->detect(bgr);
  }
  return detection_dict(d);
}

void check_duration(const std::optional<double>& duration) {
  if (duration && !(*duration > 0.0 && *duration <= kMaxDurationS))
    throw std::invalid_argument("duration " + std::string(py::str(py::float_(*duration))) +
                                ": allowed > 0 .. 1e5 s");
}

// metrics.json's content as `lfsim run` writes it (harness::run_metrics_json).
nlohmann::json metrics_json(const sim::Scene& scene, const harness::FollowingRun& following,
                            const sim::RenderThreads& threads, bool python_source = false) {
  nlohmann::json metrics = harness::run_metrics_json(scene, following, threads);
  if (python_source) metrics["source"] = "python";
  return metrics;
}

// frames.csv's columns (docs/running.md) as numpy arrays of one entry per frame: float64
// (NaN where the CSV cell is empty), bool for found and visible, a list of str for
// controller_state.
py::dict frames_dict(const std::vector<control::FrameRecord>& frames) {
  const auto n = static_cast<py::ssize_t>(frames.size());
  py::dict d;
  const auto column = [&](const char* name, auto get) {
    py::array_t<double> a(n);
    for (py::ssize_t i = 0; i < n; ++i) a.mutable_at(i) = get(frames[static_cast<std::size_t>(i)]);
    d[name] = a;
  };
  const auto flags = [&](const char* name, auto get) {
    py::array_t<bool> a(n);
    for (py::ssize_t i = 0; i < n; ++i) a.mutable_at(i) = get(frames[static_cast<std::size_t>(i)]);
    d[name] = a;
  };
  using R = control::FrameRecord;
  column("t", [](const R& f) { return f.t; });
  column("true_x", [](const R& f) { return f.true_x; });
  column("true_y", [](const R& f) { return f.true_y; });
  column("meas_x", [](const R& f) { return f.meas_x; });
  column("meas_y", [](const R& f) { return f.meas_y; });
  column("det_u", [](const R& f) { return f.det_u; });
  column("det_v", [](const R& f) { return f.det_v; });
  column("true_u", [](const R& f) { return f.true_u; });
  column("true_v", [](const R& f) { return f.true_v; });
  flags("found", [](const R& f) { return f.found; });
  column("cmd_v", [](const R& f) { return f.cmd_v; });
  column("cmd_omega", [](const R& f) { return f.cmd_omega; });
  column("est_x", [](const R& f) { return f.est_x; });
  column("est_y", [](const R& f) { return f.est_y; });
  flags("visible", [](const R& f) { return f.visible; });
  py::list states;
  for (const R& f : frames) states.append(f.controller_state);
  d["controller_state"] = states;
  column("leader_x", [](const R& f) { return f.leader.x; });
  column("leader_y", [](const R& f) { return f.leader.y; });
  column("leader_theta", [](const R& f) { return f.leader.theta; });
  column("follower_x", [](const R& f) { return f.follower.x; });
  column("follower_y", [](const R& f) { return f.follower.y; });
  column("follower_theta", [](const R& f) { return f.follower.theta; });
  return d;
}

py::object to_python(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

// --- The steppable loop -------------------------------------------------------------------

py::tuple xy(const Eigen::Vector2d& p) { return py::make_tuple(p.x(), p.y()); }
py::tuple pose(const lfsim::Pose2& p) { return py::make_tuple(p.x, p.y, p.theta); }
py::tuple twist(const lfsim::Twist2& t) { return py::make_tuple(t.v, t.omega); }

// The camera image as a read-only numpy view of the camera model's buffer, no copy. The
// capsule holds a cv::Mat header sharing the buffer, so the memory outlives the view even
// when the camera reallocates; its content is the camera's until the next step.
py::array image_view(const cv::Mat& image) {
  auto* held = new cv::Mat(image);
  py::capsule owner(held, [](void* p) { delete static_cast<cv::Mat*>(p); });
  py::array view(py::dtype::of<std::uint8_t>(), {image.rows, image.cols, 3},
                 {static_cast<py::ssize_t>(image.step[0]), py::ssize_t{3}, py::ssize_t{1}}, image.data, owner);
  // The camera's auto-exposure meters its previous output: a write would change the run.
  py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return view;
}

py::dict labels_dict(const sim::FrameLabels& l) {
  py::dict d;
  d["visible"] = l.visible;
  d["occluded_fraction"] = l.occluded_fraction;
  d["centre_px"] = l.centre_px ? py::object(xy(*l.centre_px)) : py::object(py::none());
  if (l.grid_px) {
    py::array_t<double> grid({9, 2});
    for (int i = 0; i < 9; ++i) {
      grid.mutable_at(i, 0) = (*l.grid_px)[i].x();
      grid.mutable_at(i, 1) = (*l.grid_px)[i].y();
    }
    d["grid_px"] = grid;
  } else {
    d["grid_px"] = py::none();
  }
  d["block_px"] = l.block_px;
  d["relative"] = xy(l.relative);
  return d;
}

py::dict truth_dict(const lfsim::GroundTruth& g) {
  py::dict d;
  d["leader"] = pose(g.leader);
  d["follower"] = pose(g.follower);
  d["leader_twist"] = twist(g.leader_twist);
  d["follower_twist"] = twist(g.follower_twist);
  d["p_follower"] = xy(g.p_follower());
  return d;
}

py::dict observation_dict(const harness::Observation& o) {
  py::dict d;
  d["frame"] = o.frame;
  d["t"] = o.t;
  d["image"] = image_view(o.image);
  d["labels"] = labels_dict(o.labels);
  d["truth"] = truth_dict(o.truth);
  d["detected_px"] = o.detected_px ? py::object(xy(*o.detected_px)) : py::object(py::none());
  if (o.measurement) {
    py::dict m;
    m["p_follower"] = xy(o.measurement->p_follower);
    const Eigen::Matrix2d& c = o.measurement->covariance;
    m["covariance"] = py::make_tuple(py::make_tuple(c(0, 0), c(0, 1)), py::make_tuple(c(1, 0), c(1, 1)));
    d["measurement"] = m;
  } else {
    d["measurement"] = py::none();
  }
  return d;
}

std::string shape_text(const py::array& a) {
  std::string shape = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
  if (a.ndim() == 1) shape += ",";
  return shape + ")";
}

// `what` as a C-contiguous float64 array (lists, ints and float32 converted), or ValueError.
py::array_t<double> float_array(const py::object& value, const std::string& what) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!a) {
    PyErr_Clear();
    throw std::invalid_argument(what + ": a numeric array expected, got a " +
                                std::string(py::str(value.get_type().attr("__name__"))));
  }
  return a;
}

// --- Python callbacks in the loop ----------------------------------------------------------
// The loop runs with the GIL released; a callback takes it for its call. A Python exception
// raised in a callback ends the run and reaches the caller as itself. The callable's
// reference is dropped with the GIL held, wherever the C++ object dies.

std::string type_name(const py::handle& h) { return py::str(h.get_type().attr("__name__")); }

// A pair of finite numbers from a callback's return value, or std::invalid_argument naming
// the callback and what it returned.
std::pair<double, double> finite_pair(const py::handle& r, const std::string& what) {
  const auto refuse = [&] {
    return std::invalid_argument(what + " returned " + std::string(py::str(py::repr(r))) + ": " +
                                 (what.find("detector") != std::string::npos ? "None or " : "") +
                                 "a pair of finite numbers expected");
  };
  if (!py::isinstance<py::sequence>(r) || py::isinstance<py::str>(r) || py::len(r) != 2) throw refuse();
  const py::sequence seq = py::reinterpret_borrow<py::sequence>(r);
  double a = 0, b = 0;
  try {
    a = seq[0].cast<double>();
    b = seq[1].cast<double>();
  } catch (const py::cast_error&) {
    throw refuse();
  }
  if (!std::isfinite(a) || !std::isfinite(b)) throw refuse();
  return {a, b};
}

class CallbackHolder {
 public:
  explicit CallbackHolder(py::object fn) : fn_(std::move(fn)) {}
  ~CallbackHolder() {
    py::gil_scoped_acquire gil;
    fn_ = py::object();
  }
  CallbackHolder(const CallbackHolder&) = delete;
  CallbackHolder& operator=(const CallbackHolder&) = delete;

 protected:
  py::object fn_;
};

// detector(image) -> None | (u, v): image is the frame as Simulation's observations give it,
// a read-only view valid during the call.
class PythonDetector : public vision::IdentifierDetector, CallbackHolder {
 public:
  using CallbackHolder::CallbackHolder;
  vision::Detection detect(const cv::Mat& bgr8) override {
    py::gil_scoped_acquire gil;
    const py::object r = fn_(image_view(bgr8));
    vision::Detection d;
    if (r.is_none()) return d;
    std::tie(d.u, d.v) = finite_pair(r, "the detector callback");
    d.found = true;
    return d;
  }
  std::string name() const override { return "python"; }
};

// controller(t, measurement, odometry) -> (v, omega): measurement None or the observation's
// {"p_follower", "covariance"}, odometry (v, omega) since the last call.
class PythonController : public control::Controller, CallbackHolder {
 public:
  using CallbackHolder::CallbackHolder;
  lfsim::Twist2 step(double t, const std::optional<control::RelativeMeasurement>& m,
                     const lfsim::Twist2& odometry) override {
    py::gil_scoped_acquire gil;
    py::object measurement = py::none();
    if (m) {
      py::dict d;
      d["p_follower"] = xy(m->p_follower);
      const Eigen::Matrix2d& c = m->covariance;
      d["covariance"] = py::make_tuple(py::make_tuple(c(0, 0), c(0, 1)), py::make_tuple(c(1, 0), c(1, 1)));
      measurement = d;
    }
    const py::object r = fn_(t, measurement, twist(odometry));
    const auto [v, omega] = finite_pair(r, "the controller callback");
    return {v, omega};
  }
  void reset() override {}
  std::string name() const override { return "python"; }
  control::ControllerStatus status() const override { return {"python", std::nullopt}; }
};

// source(t, image) -> None | (x, y) | (x, y, covariance): the leader's identifier centre in
// F (m), with its 2 x 2 covariance (m^2, symmetric positive definite) or the loop's default.
class PythonSource : public control::MeasurementSource, CallbackHolder {
 public:
  using CallbackHolder::CallbackHolder;
  std::optional<control::RelativeMeasurement> measure(const control::CameraFrame& frame) override {
    py::gil_scoped_acquire gil;
    const py::object r = fn_(frame.t, image_view(frame.image));
    if (r.is_none()) return std::nullopt;
    const auto refuse = [&](const std::string& why) {
      return std::invalid_argument("the source callback returned " + std::string(py::str(py::repr(r))) +
                                   ": None, (x, y) or (x, y, covariance) expected" + why);
    };
    if (!py::isinstance<py::sequence>(r) || py::isinstance<py::str>(r) || (py::len(r) != 2 && py::len(r) != 3))
      throw refuse("");
    const py::sequence seq = py::reinterpret_borrow<py::sequence>(r);
    control::RelativeMeasurement m;
    m.t = frame.t;
    const auto [x, y] = finite_pair(py::make_tuple(seq[0], seq[1]), "the source callback's (x, y)");
    m.p_follower = {x, y};
    if (py::len(r) == 3) {
      const py::array_t<double> c = float_array(seq[2], "the source callback's covariance");
      if (c.ndim() != 2 || c.shape(0) != 2 || c.shape(1) != 2) throw refuse(" (covariance: 2 x 2)");
      const double a = c.at(0, 0), b = c.at(0, 1), b2 = c.at(1, 0), d = c.at(1, 1);
      if (!(std::isfinite(a) && std::isfinite(b) && std::isfinite(d) && b == b2 && a > 0.0 && a * d - b * b > 0.0))
        throw refuse(" (covariance: finite, symmetric, positive definite)");
      m.covariance << a, b, b2, d;
    }
    return m;
  }
  void reset() override {}
  std::string name() const override { return "python"; }
};

// What a run or Simulation plugs in: a detector by name or a callable, a callable controller.
struct PlugIns {
  std::string detector_name = "refined";
  py::object detector_fn, controller_fn, source_fn;  // none = the built-in one

  PlugIns(const py::object& detector, const py::object& controller, const py::object& source) {
    if (py::isinstance<py::str>(detector)) {
      detector_name = detector.cast<std::string>();
      vision::make_detector(detector_name);  // an unknown name is bad input before any work starts
    } else if (PyCallable_Check(detector.ptr())) {
      detector_fn = detector;
    } else {
      throw std::invalid_argument("detector: a name (paper | refined | opencv_baseline) or a callable expected, "
                                  "got a " + type_name(detector));
    }
    if (!controller.is_none()) {
      if (!PyCallable_Check(controller.ptr()))
        throw std::invalid_argument("controller: None or a callable expected, got a " + type_name(controller));
      controller_fn = controller;
    }
    if (!source.is_none()) {
      if (!PyCallable_Check(source.ptr()))
        throw std::invalid_argument("source: None or a callable expected, got a " + type_name(source));
      if (detector_fn)
        throw std::invalid_argument("detector and source: a callable source replaces the detector; give one of them");
      source_fn = source;
    }
  }
  ~PlugIns() {
    py::gil_scoped_acquire gil;
    detector_fn = controller_fn = source_fn = py::object();
  }
  PlugIns(const PlugIns&) = delete;
  PlugIns& operator=(const PlugIns&) = delete;

  // Prepares `sim` as run_following does, then plugs the callables in. Needs no GIL.
  nlohmann::json configure(harness::Simulation& sim) const {
    if (source_fn) {  // replaces the scene's source: nothing to calibrate
      py::gil_scoped_acquire gil;
      sim.set_source(std::make_unique<PythonSource>(source_fn));
      if (controller_fn) sim.set_controller(std::make_unique<PythonController>(controller_fn));
      return nullptr;
    }
    // A callable gives a centre; the pnp source solves from a tag's four corners.
    if (detector_fn && sim.scene().controller.source == "pnp")
      throw std::invalid_argument("detector: a callable gives a centre, and controller.source pnp needs the "
                                  "tag's corners (allowed: detector=None or a tag detector's name)");
    // A callable detector measures in the loop; the calibration in the sim keeps the
    // shipped detector, as it does for a named one.
    nlohmann::json calibration = harness::configure_following(sim, detector_fn ? "refined" : detector_name);
    py::gil_scoped_acquire gil;
    if (detector_fn) sim.set_detector(std::make_unique<PythonDetector>(detector_fn));
    if (controller_fn) sim.set_controller(std::make_unique<PythonController>(controller_fn));
    return calibration;
  }
};

// `lfsim run`'s metrics.json, from the same functions cmd_run.cpp calls.
py::object run(sim::Scene scene, const std::optional<std::uint64_t>& seed, const std::optional<double>& duration,
               const py::object& detector, const py::object& controller, const py::object& source, bool frames) {
  check_duration(duration);
  if (seed) scene.seed = *seed;
  const PlugIns plug_ins(detector, controller, source);
  std::vector<control::FrameRecord> records;
  const sim::RenderThreads threads = sim::choose_render_threads(1);
  harness::RunOptions options;
  options.duration_s = duration.value_or(0.0);
  nlohmann::json metrics;
  {
    py::gil_scoped_release released;
    harness::Simulation simulation(scene);
    harness::FollowingRun following;
    following.calibration = plug_ins.configure(simulation);
    following.result = simulation.run(options);
    metrics = metrics_json(scene, following, threads, static_cast<bool>(plug_ins.source_fn));
    if (frames) records = std::move(following.result.frames);
  }
  if (frames) return py::make_tuple(to_python(metrics), frames_dict(records));
  return to_python(metrics);
}

// `lfsim dataset`: the same configuration, checks and writer as cmd_dataset.cpp, the
// keyword arguments standing for its flags.
py::dict dataset(const sim::Scene& scene, const std::string& out, std::uint64_t count, const std::string& format,
                 const std::string& source, const std::optional<std::uint64_t>& seed, unsigned jobs,
                 const std::string& image, int jpeg_quality, const std::string& shard, std::uint64_t shard_size,
                 std::uint64_t shard_samples, const std::string& shard_name, const std::string& missing_points,
                 bool fsync) {
  namespace ds = sim::dataset;
  if (out.empty()) throw std::invalid_argument("out: an output directory expected");
  ds::DatasetRequest request;
  request.out = out;
  request.count = count;
  request.format = format;
  request.source = source;
  request.shard = shard;
  request.seed = seed;
  request.jobs = jobs;
  request.image = image;
  request.jpeg_quality = jpeg_quality;
  request.shard_size = shard_size;
  request.shard_samples = shard_samples;
  request.shard_name = shard_name;
  request.missing_points = missing_points;
  request.fsync = fsync;
  ds::DatasetConfig config = ds::parse_request(request);
  ds::DatasetRunStats stats;
  {
    py::gil_scoped_release released;
    ds::bind_scene(config, request, scene);
    stats = ds::write_scene_dataset(config, scene);
  }
  py::dict d;
  d["written"] = stats.written;
  d["skipped"] = stats.skipped;
  d["seconds"] = stats.seconds;
  return d;
}

// `lfsim stress`'s outputs, from the functions cmd_stress.cpp calls. The options are the
// grid file's keys (docs/stress.md), read by its parser: the same names, ranges and errors.
py::dict stress(const sim::Scene& scene, const py::kwargs& options) {
  harness::StressOptions opts;
  if (py::len(options) > 0) {
    const std::string text = py::module_::import("json").attr("dumps")(options).cast<std::string>();
    harness::parse_stress_grid(text, "stress options", opts);
  }
  harness::StressResult r;
  nlohmann::json summary;
  std::string results, transfer, report;
  double seconds = 0.0;
  {
    py::gil_scoped_release released;
    sim::choose_render_threads(1);  // one renderer at a time, as the CLI
    const auto t0 = std::chrono::steady_clock::now();
    r = harness::run_stress(scene, opts);
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    summary = harness::stress_summary(r, opts, seconds);
    results = harness::stress_results_csv(r);
    transfer = harness::stress_transfer_csv(r);
    report = harness::stress_report(r, opts, seconds);
  }
  py::dict d;
  d["summary"] = to_python(summary);
  d["results_csv"] = results;
  d["transfer_csv"] = transfer;
  d["report"] = report;
  return d;
}

// lfsim.Simulation: harness::Simulation prepared as `lfsim run` prepares it (calibration in
// the sim, the chosen detector), stepped one camera frame at a time.
class PySimulation {
 public:
  PySimulation(sim::Scene scene, const std::optional<std::uint64_t>& seed, const std::optional<double>& duration,
               const py::object& detector, const py::object& controller, const py::object& source)
      : scene_(std::move(scene)), plug_ins_(std::make_unique<PlugIns>(detector, controller, source)) {
    check_duration(duration);
    if (seed) scene_.seed = *seed;
    options_.duration_s = duration.value_or(0.0);
    threads_ = sim::choose_render_threads(1);
    py::gil_scoped_release released;
    build();
  }

  py::object reset(const std::optional<std::uint64_t>& seed) {
    const harness::Observation* obs = nullptr;
    {
      const InUse in_use(*this, "reset");
      py::gil_scoped_release released;
      if (seed && *seed != scene_.seed) {
        // A new seed is a new scene: its calibration in the sim is made again.
        scene_.seed = *seed;
        build();
      }
      obs = sim_->reset(options_);
    }
    thread_ = std::this_thread::get_id();
    return wrap(obs);
  }

  py::object step(const std::optional<double>& v, const std::optional<double>& omega) {
    if (v.has_value() != omega.has_value())
      throw std::invalid_argument("step: v and omega go together (both for the caller's command, "
                                  "neither for the built-in controller)");
    if (sim_->done() && !started_) throw std::invalid_argument("step: call reset() first");
    // The run's GL context is current in the thread that made it (EGL and OSMesa bind a
    // context to one thread).
    if (std::this_thread::get_id() != thread_)
      throw std::runtime_error("step: this Simulation was reset in another thread, where its renderer's GL "
                               "context is current; reset() it in this thread first");
    const harness::Observation* obs = nullptr;
    {
      const InUse in_use(*this, "step");
      py::gil_scoped_release released;
      obs = v ? sim_->step(lfsim::Twist2{*v, *omega}) : sim_->step();
    }
    return wrap(obs);
  }

  bool done() const {
    const InUse in_use(*this, "done");
    return sim_->done();
  }
  const sim::Scene& scene() const { return scene_; }

  // metrics.json of the run so far, as lfsim.run returns it.
  py::object result() const {
    if (!started_) throw std::invalid_argument("result: call reset() first");
    nlohmann::json metrics;
    {
      const InUse in_use(*this, "result");
      py::gil_scoped_release released;
      harness::FollowingRun following{sim_->result(), calibration_};
      metrics = metrics_json(scene_, following, threads_, static_cast<bool>(plug_ins_->source_fn));
    }
    return to_python(metrics);
  }

  py::dict frames() const {
    if (!started_) throw std::invalid_argument("frames: call reset() first");
    const InUse in_use(*this, "frames");
    return frames_dict(sim_->result().frames);
  }

  std::string frames_csv() const {
    if (!started_) throw std::invalid_argument("frames_csv: call reset() first");
    const InUse in_use(*this, "frames_csv");
    return control::frames_csv(sim_->result().frames);
  }

 private:
  // The loop runs with the GIL released: a second thread, or a callback of this run, calling
  // into the same Simulation meanwhile is refused rather than let race. Checked and set with
  // the GIL held.
  class InUse {
   public:
    InUse(const PySimulation& s, const char* what) : s_(s) {
      if (s_.busy_) throw std::runtime_error(std::string(what) + ": this Simulation is running a step in another call");
      s_.busy_ = true;
    }
    ~InUse() { s_.busy_ = false; }
    InUse(const InUse&) = delete;
    InUse& operator=(const InUse&) = delete;

   private:
    const PySimulation& s_;
  };

  void build() {
    sim_ = std::make_unique<harness::Simulation>(scene_);
    calibration_ = plug_ins_->configure(*sim_);
    started_ = false;
  }
  py::object wrap(const harness::Observation* obs) {
    started_ = true;
    return obs ? py::object(observation_dict(*obs)) : py::object(py::none());
  }

  sim::Scene scene_;
  std::unique_ptr<PlugIns> plug_ins_;
  harness::RunOptions options_;
  sim::RenderThreads threads_;
  std::unique_ptr<harness::Simulation> sim_;
  nlohmann::json calibration_;
  bool started_ = false;
  mutable bool busy_ = false;
  std::thread::id thread_;  // the thread of the last reset()
};

// --- Calibration and measurement (vision/include/lfsim/vision/calibration.hpp) -------------

vision::RefineObjective objective_named(const std::string& name) {
  if (name == "joint") return vision::RefineObjective::kJoint;
  if (name == "plane") return vision::RefineObjective::kPlaneError;
  if (name == "image") return vision::RefineObjective::kReprojectionError;
  throw std::invalid_argument("objective '" + name + "': allowed joint | plane | image");
}

py::array_t<double> to_array(const std::array<double, 8>& m) {
  py::array_t<double> a(8);
  for (int i = 0; i < 8; ++i) a.mutable_at(i) = m[static_cast<std::size_t>(i)];
  return a;
}

py::dict calibrate(const py::object& points, const std::string& objective, double sigma_px, double sigma_m,
                   bool refine) {
  const py::array_t<double> a = float_array(points, "points");
  if (a.ndim() != 2 || a.shape(1) != 4)
    throw std::invalid_argument("points: an N x 4 array of (x m, y m, u px, v px) rows expected, got shape " +
                                shape_text(a));
  vision::CalibrationOptions opts;
  opts.objective = objective_named(objective);
  opts.sigma = {sigma_px, sigma_m};
  opts.refine = refine;
  std::vector<vision::Correspondence> c(static_cast<std::size_t>(a.shape(0)));
  for (std::size_t i = 0; i < c.size(); ++i) {
    const auto r = static_cast<py::ssize_t>(i);
    c[i] = {a.at(r, 0), a.at(r, 1), a.at(r, 2), a.at(r, 3)};
  }
  vision::CalibrationResult r;
  {
    py::gil_scoped_release released;
    // The library refuses too few, non-finite, duplicate and collinear points and bad sigmas
    // with std::invalid_argument (ValueError).
    r = vision::calibrate(c, opts);
  }
  py::dict d;
  d["homography"] = r.lm;
  d["homography_ls"] = r.ls;
  d["rms_world_ls_m"] = r.rms_world_ls_m;
  d["rms_world_lm_m"] = r.rms_world_lm_m;
  d["rms_px"] = r.rms_px;
  d["objective_ls"] = r.objective_ls;
  d["objective_lm"] = r.objective_lm;
  d["iterations"] = r.iterations;
  d["stop_reason"] = r.stop_reason;
  d["condition_number"] = r.condition_number;
  py::array_t<double> world(static_cast<py::ssize_t>(c.size())), pixel(static_cast<py::ssize_t>(c.size()));
  for (std::size_t i = 0; i < c.size(); ++i) {
    world.mutable_at(static_cast<py::ssize_t>(i)) = r.residuals[i].world_m;
    pixel.mutable_at(static_cast<py::ssize_t>(i)) = r.residuals[i].pixel_px;
  }
  d["residual_world_m"] = world;
  d["residual_px"] = pixel;
  return d;
}

// Eq. (8) on each pixel: one (u, v) gives scalars, N x 2 gives arrays of N.
py::dict measure(const vision::PlaneHomography& h, const py::object& pixels, double sigma_px) {
  const py::array_t<double> a = float_array(pixels, "pixels");
  const bool one = a.ndim() == 1;
  if (!(one && a.shape(0) == 2) && !(a.ndim() == 2 && a.shape(1) == 2))
    throw std::invalid_argument("pixels: a (u, v) pair or an N x 2 array of them expected (px), got shape " +
                                shape_text(a));
  if (!(std::isfinite(sigma_px) && sigma_px >= 0.0))
    throw std::invalid_argument("sigma_px " + std::string(py::str(py::float_(sigma_px))) + ": allowed finite >= 0 px");
  const py::ssize_t n = one ? 1 : a.shape(0);
  const double* uv = a.data();
  for (py::ssize_t i = 0; i < n; ++i)
    if (!std::isfinite(uv[2 * i]) || !std::isfinite(uv[2 * i + 1]))
      throw std::invalid_argument("pixels: row " + std::to_string(i) + " is not finite");
  py::array_t<bool> ok(n);
  py::array_t<double> p({n, py::ssize_t{2}}), cov({n, py::ssize_t{2}, py::ssize_t{2}});
  py::list reasons;
  for (py::ssize_t i = 0; i < n; ++i) {
    const vision::PlaneMeasurement m = vision::measure(h, uv[2 * i], uv[2 * i + 1], sigma_px);
    ok.mutable_at(i) = m.ok;
    p.mutable_at(i, 0) = m.ok ? m.p_follower.x() : std::nan("");
    p.mutable_at(i, 1) = m.ok ? m.p_follower.y() : std::nan("");
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 2; ++c) cov.mutable_at(i, r, c) = m.ok ? m.covariance(r, c) : std::nan("");
    reasons.append(m.reason);
  }
  py::dict d;
  if (one) {
    d["ok"] = py::bool_(ok.at(0));
    d["p_follower"] = p.attr("reshape")(2);
    d["covariance"] = cov.attr("reshape")(2, 2);
    d["reason"] = reasons[0];
  } else {
    d["ok"] = ok;
    d["p_follower"] = p;
    d["covariance"] = cov;
    d["reason"] = reasons;
  }
  return d;
}

vision::PlaneHomography homography_from(const py::object& m, int depth_sign) {
  const py::array_t<double> a = float_array(m, "m");
  if (a.ndim() != 1 || a.shape(0) != 8)
    throw std::invalid_argument("m: the 8 entries m1..m8 expected, got shape " + shape_text(a));
  if (depth_sign != 1 && depth_sign != -1)
    throw std::invalid_argument("depth_sign " + std::to_string(depth_sign) + ": allowed +1 | -1");
  vision::PlaneHomography h;
  for (int i = 0; i < 8; ++i) {
    const double v = a.at(i);
    if (!(std::isfinite(v) && std::abs(v) <= vision::kMaxHomographyEntry))
      throw std::invalid_argument("m" + std::to_string(i + 1) + " " + std::string(py::str(py::float_(v))) +
                                  ": allowed finite, |m| <= 1e100");
    h.m[static_cast<std::size_t>(i)] = v;
  }
  h.depth_sign = depth_sign;
  return h;
}

}  // namespace
}  // namespace lfsim::python

PYBIND11_MODULE(_lfsim, m) {
  using namespace lfsim;
  using namespace lfsim::python;
  m.doc() = "lfsim's C++ libraries from Python (docs/python.md)";
  m.attr("__version__") = LFSIM_VERSION;

  py::class_<sim::Scene>(m, "Scene", "A validated scene (docs/scenes.md); build one with load, from_yaml or default.")
      .def_static(
          "load",
          [](const std::string& path, const py::object& overrides) {
            return sim::load_scene(path, to_overrides(overrides));
          },
          py::arg("path"), py::arg("overrides") = py::none(),
          "Loads a scene file; overrides = {'camera.width': 320, ...} as `--set` would. ValueError on bad input.")
      .def_static(
          "from_yaml",
          [](const std::string& text, const py::object& overrides, const std::string& source) {
            return sim::parse_scene(text, source, to_overrides(overrides));
          },
          py::arg("text"), py::arg("overrides") = py::none(), py::arg("source") = "<string>",
          "Parses scene YAML; `source` names it in error messages.")
      .def_static(
          "default", [](const py::object& overrides) { return sim::default_scene(to_overrides(overrides)); },
          py::arg("overrides") = py::none(), "The built-in default scene.")
      .def_property_readonly("name", [](const sim::Scene& s) { return s.name; })
      .def_property_readonly("source", [](const sim::Scene& s) { return s.source; })
      .def_property_readonly("seed", [](const sim::Scene& s) { return s.seed; })
      .def_property_readonly("duration_s", [](const sim::Scene& s) { return s.duration_s; })
      .def_property_readonly("camera_width", [](const sim::Scene& s) { return s.camera.width; })
      .def_property_readonly("camera_height", [](const sim::Scene& s) { return s.camera.height; })
      .def_property_readonly("camera_rate_hz", [](const sim::Scene& s) { return s.camera.rate_hz; })
      .def_property_readonly(
          "controller",
          [](const sim::Scene& s) {
            const sim::ControllerSetup& c = s.controller;
            py::dict d;
            d["type"] = c.type;
            d["source"] = c.source;
            d["rate_hz"] = c.rate_hz;
            d["desired_range_m"] = c.desired_range_m;
            d["desired_bearing_deg"] = c.desired_bearing_deg;
            d["max_v"] = c.max_v;
            d["max_reverse_v"] = c.max_reverse_v;
            d["max_omega"] = c.max_omega;
            d["lost_after_s"] = c.lost_after_s;
            return d;
          },
          "The controller section's main keys (docs/scenes.md): type, source, rate_hz, desired_range_m, "
          "desired_bearing_deg, max_v, max_reverse_v, max_omega, lost_after_s.")
      .def("canonical_text", &sim::canonical_scene_text,
           "The scene as canonical YAML: equal for equal scenes (docs/scenes.md).")
      .def("hash", &sim::scene_hash, "FNV-1a 64 of canonical_text(), 16 hex digits (as lfsim dataset records).")
      .def("__repr__", [](const sim::Scene& s) { return "<lfsim.Scene '" + s.name + "' from " + s.source + ">"; });

  m.def("detect", &detect, py::arg("image"), py::arg("mode") = "refined",
        "Finds the identifier's centre in an H x W x 3 uint8 B,G,R image; mode: paper | refined | "
        "opencv_baseline. Returns a dict: found, u, v (px; NaN when not found), marks, roi, block_px, score, "
        "candidates. The GIL is released while it runs.");
  m.def("read_image", &read_image, py::arg("path"),
        "Reads a PNG, JPEG or PPM file as `lfsim detect` does: a new H x W x 3 uint8 B,G,R array. "
        "ValueError naming the file when it cannot be read or decoded.");
  py::class_<vision::PlaneHomography>(
      m, "Homography",
      "The paper's plane homography, eqs. (1)-(3): u = (m1 x + m2 y + m3) / (m7 x + m8 y + 1), "
      "v = (m4 x + m5 y + m6) / (m7 x + m8 y + 1); (x, y) m in the follower frame, (u, v) px.")
      .def(py::init(&homography_from), py::arg("m"), py::arg("depth_sign") = 1)
      .def_property_readonly("m", [](const vision::PlaneHomography& h) { return to_array(h.m); })
      .def_readonly("depth_sign", &vision::PlaneHomography::depth_sign)
      .def("matrix",
           [](const vision::PlaneHomography& h) {
             const Eigen::Matrix3d M = h.matrix();
             py::array_t<double> a({3, 3});
             for (int r = 0; r < 3; ++r)
               for (int c = 0; c < 3; ++c) a.mutable_at(r, c) = M(r, c);
             return a;
           },
           "[m1 m2 m3; m4 m5 m6; m7 m8 1]")
      .def("project",
           [](const vision::PlaneHomography& h, double x, double y) { return xy(h.project(x, y)); },
           py::arg("x"), py::arg("y"), "Eq. (3): the pixel (u, v) of plane point (x, y).")
      .def("__repr__", [](const vision::PlaneHomography& h) {
        std::string s = "<lfsim.Homography m=[";
        for (std::size_t i = 0; i < 8; ++i) s += (i ? ", " : "") + std::string(py::str(py::repr(py::float_(h.m[i]))));
        return s + "] depth_sign=" + std::to_string(h.depth_sign) + ">";
      });

  m.def("calibrate", &calibrate, py::arg("points"), py::kw_only(), py::arg("objective") = "joint",
        py::arg("sigma_px") = 0.5, py::arg("sigma_m") = 0.004, py::arg("refine") = true,
        "Calibrates the plane homography from an N x 4 array of (x m, y m, u px, v px) rows (N >= 4): "
        "linear least squares, then Levenberg-Marquardt on `objective` (joint | plane | image, as "
        "`lfsim calibrate --objective`). Returns a dict: homography (refined), homography_ls, rms_world_ls_m, "
        "rms_world_lm_m, rms_px, objective_ls, objective_lm, iterations, stop_reason, condition_number, "
        "residual_world_m, residual_px. ValueError on degenerate input.");
  m.def("measure", &measure, py::arg("homography"), py::arg("pixels"), py::kw_only(), py::arg("sigma_px") = 0.5,
        "Eq. (8): the plane point (m, follower frame) seen at each pixel, with its covariance for pixel noise "
        "sigma_px. pixels: (u, v) or N x 2. Returns a dict: ok, p_follower (NaN when not ok), covariance, "
        "reason (why no position: at or beyond the horizon, behind the camera).");

  py::class_<PySimulation>(m, "Simulation",
                           "The closed loop one camera frame at a time, prepared as `lfsim run` prepares it.")
      .def(py::init<sim::Scene, const std::optional<std::uint64_t>&, const std::optional<double>&,
                    const py::object&, const py::object&, const py::object&>(),
           py::arg("scene"), py::kw_only(), py::arg("seed") = py::none(), py::arg("duration") = py::none(),
           py::arg("detector") = "refined", py::arg("controller") = py::none(), py::arg("source") = py::none())
      .def("reset", &PySimulation::reset, py::arg("seed") = py::none(),
           "Starts the run from the scene's start; returns the first frame's observation.")
      .def("step", &PySimulation::step, py::arg("v") = py::none(), py::arg("omega") = py::none(),
           "Advances one camera frame: with the built-in controller, or with the command (v m/s, omega rad/s) "
           "from this frame's control tick on. Returns the next observation, or None when the run is over.")
      .def_property_readonly("done", &PySimulation::done)
      .def_property_readonly("scene", &PySimulation::scene)
      .def("result", &PySimulation::result, "metrics.json's content for the run so far, as lfsim.run returns it.")
      .def("frames", &PySimulation::frames,
           "frames.csv's columns for the run so far as numpy arrays (NaN for empty cells).")
      .def("frames_csv", &PySimulation::frames_csv, "frames.csv of the run so far, as `lfsim run` writes it.");

  m.def("dataset", &dataset, py::arg("scene"), py::arg("out"), py::arg("count"), py::kw_only(),
        py::arg("format") = "folder", py::arg("source") = "render", py::arg("seed") = py::none(),
        py::arg("jobs") = 0, py::arg("image") = "png", py::arg("jpeg_quality") = 95, py::arg("shard") = "0/1",
        py::arg("shard_size") = std::uint64_t{1'000'000'000}, py::arg("shard_samples") = 0,
        py::arg("shard_name") = "shard", py::arg("missing_points") = "null", py::arg("fsync") = false,
        "A labelled dataset as `lfsim dataset SCENE --count COUNT --out OUT` writes it (docs/datasets.md); "
        "the keywords are its flags (format folder | coco | webdataset | yolo, source render | composite, "
        "shard 'K/N', jobs 0 = all cores, ...). A rerun resumes. Returns {written, skipped, seconds}; bad "
        "arguments raise ValueError. The GIL is released while it runs.");
  m.def("stress", &stress, py::arg("scene"),
        "The stress sweeps of `lfsim stress` on the scene's camera, light and identifier; options are the "
        "grid file's keys (docs/stress.md) as keyword arguments, e.g. quick=True, samples=4, "
        "detectors=['refined'], distances=[0.5, 1.0]. Returns a dict: summary (summary.json), results_csv, "
        "transfer_csv, report (report.md). Bad options raise ValueError naming the key. The GIL is released "
        "while it runs.");
  m.def("run", &run, py::arg("scene"), py::kw_only(), py::arg("seed") = py::none(),
        py::arg("duration") = py::none(), py::arg("detector") = "refined", py::arg("controller") = py::none(),
        py::arg("source") = py::none(), py::arg("frames") = false,
        "One closed-loop run as `lfsim run` makes it (calibration in the sim, then the loop); returns "
        "metrics.json's content as a dict. detector: a name or a callable image -> None | (u, v); "
        "controller: None (the built-in one) or a callable (t, measurement, odometry) -> (v, omega); "
        "source: None (the scene's) or a callable (t, image) -> None | (x, y) | (x, y, covariance). "
        "frames=True returns (metrics, frames): frames.csv's columns as numpy arrays. "
        "The GIL is released while it runs, taken by each callback call.");
}

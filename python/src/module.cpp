// The `lfsim._lfsim` extension (docs/python.md): bindings only. Every entry point calls the
// C++ function the CLI calls (sim::load_scene, vision::make_detector, harness::run_following),
// so a Python user gets the same scenes, detections, runs and one-line errors.
//
// Errors: std::invalid_argument (the libraries' "bad input") reaches Python as ValueError
// through pybind11's standard translation; anything else the work throws as RuntimeError.
#include "lfsim/harness/following_run.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/sim/scene.hpp"
#include "lfsim/vision/detector.hpp"
#include "lfsim/vision/image_file.hpp"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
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

// `lfsim run`'s metrics.json, from the same functions cmd_run.cpp calls.
py::object run(sim::Scene scene, const std::optional<std::uint64_t>& seed, const std::optional<double>& duration,
               const std::string& detector) {
  if (duration && !(*duration > 0.0 && *duration <= kMaxDurationS))
    throw std::invalid_argument("duration " + std::string(py::str(py::float_(*duration))) +
                                ": allowed > 0 .. 1e5 s");
  if (seed) scene.seed = *seed;
  vision::make_detector(detector);  // an unknown name is bad input before any work starts
  const sim::RenderThreads threads = sim::choose_render_threads(1);
  harness::RunOptions options;
  options.duration_s = duration.value_or(0.0);
  nlohmann::json metrics;
  {
    py::gil_scoped_release released;
    const harness::FollowingRun following = harness::run_following(scene, options, detector);
    const harness::RunResult& result = following.result;
    metrics = harness::following_metrics_json(scene, following);
    metrics["stage_seconds"] = {{"physics", result.times.physics}, {"render", result.times.render},
                                {"camera", result.times.camera},   {"vision", result.times.vision},
                                {"control", result.times.control}};
    metrics["render"] = {{"backend", result.render_backend}, {"threads", threads.to_json()}};
  }
  return py::module_::import("json").attr("loads")(metrics.dump());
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
  m.def("run", &run, py::arg("scene"), py::kw_only(), py::arg("seed") = py::none(),
        py::arg("duration") = py::none(), py::arg("detector") = "refined",
        "One closed-loop run as `lfsim run` makes it (calibration in the sim, then the loop); returns "
        "metrics.json's content as a dict. The GIL is released while it runs.");
}

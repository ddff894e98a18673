#include "lfsim/sim/dataset/label_schema.hpp"

#include <algorithm>
#include <cmath>

namespace lfsim::sim::dataset {
namespace {

using nlohmann::json;

class Validator {
 public:
  explicit Validator(std::vector<std::string>& problems) : problems_(problems) {}

  // Returns the member if present (and reports it missing otherwise).
  const json* member(const json& obj, const std::string& path, const std::string& key) {
    const std::string full = path.empty() ? key : path + "." + key;
    if (!obj.is_object()) return nullptr;
    auto it = obj.find(key);
    if (it == obj.end()) {
      fail(full, "missing");
      return nullptr;
    }
    return &*it;
  }
  const json* object(const json& obj, const std::string& path, const std::string& key) {
    const json* m = member(obj, path, key);
    if (m && !m->is_object()) {
      fail(join(path, key), "must be an object, got " + type(*m));
      return nullptr;
    }
    return m;
  }
  void unsigned_integer(const json& obj, const std::string& path, const std::string& key) {
    const json* m = member(obj, path, key);
    if (m && !m->is_number_unsigned() && !(m->is_number_integer() && m->get<long long>() >= 0))
      fail(join(path, key), "must be a non-negative integer, got " + m->dump());
  }
  void positive_integer(const json& obj, const std::string& path, const std::string& key) {
    const json* m = member(obj, path, key);
    if (m && !(m->is_number_integer() && m->get<long long>() > 0))
      fail(join(path, key), "must be a positive integer, got " + m->dump());
  }
  void boolean(const json& obj, const std::string& path, const std::string& key) {
    const json* m = member(obj, path, key);
    if (m && !m->is_boolean()) fail(join(path, key), "must be true or false, got " + m->dump());
  }
  void number(const json& obj, const std::string& path, const std::string& key, double lo = -INFINITY,
              double hi = INFINITY) {
    const json* m = member(obj, path, key);
    if (!m) return;
    if (!m->is_number()) {
      fail(join(path, key), "must be a number, got " + m->dump());
      return;
    }
    const double v = m->get<double>();
    if (!(v >= lo && v <= hi))
      fail(join(path, key), "value " + m->dump() + " out of range [" + num(lo) + ", " + num(hi) + "]");
  }
  // A string, one of `allowed` unless that is empty; returns it ("" if absent or wrong).
  std::string name(const json& obj, const std::string& path, const std::string& key,
                   const std::vector<std::string>& allowed = {}) {
    const json* m = member(obj, path, key);
    if (!m) return "";
    if (!m->is_string()) {
      fail(join(path, key), "must be a string, got " + m->dump());
      return "";
    }
    const std::string v = m->get<std::string>();
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(join(path, key), "unknown value " + m->dump() + " (expected one of " + list + ")");
      return "";
    }
    return v;
  }
  void vector(const json& obj, const std::string& path, const std::string& key, std::size_t n) {
    const json* m = member(obj, path, key);
    if (m && !is_vector(*m, n)) fail(join(path, key), "must be an array of " + std::to_string(n) + " numbers");
  }
  void matrix(const json& obj, const std::string& path, const std::string& key, std::size_t r, std::size_t c) {
    const json* m = member(obj, path, key);
    std::vector<double> v;
    if (m && !read_matrix(*m, r, c, v))
      fail(join(path, key), "must be a " + std::to_string(r) + "x" + std::to_string(c) +
                                " matrix (" + std::to_string(r) + " rows of " + std::to_string(c) +
                                " numbers, or " + std::to_string(r * c) + " numbers row-major)");
  }
  void points(const json& obj, const std::string& path, const std::string& key, std::size_t n) {
    const json* m = member(obj, path, key);
    if (!m) return;
    bool ok = m->is_array() && m->size() == n;
    if (ok)
      for (const auto& p : *m) ok = ok && is_vector(p, 2);
    if (!ok) fail(join(path, key), "must be an array of " + std::to_string(n) + " [u, v] points");
  }
  void fail(const std::string& path, const std::string& what) { problems_.push_back(path + ": " + what); }

  // An object placed by the randomisation (a distractor or the occluder): shape, and
  // position, size (m, > 0) and colour (linear albedo, 0..1) as 3 numbers each.
  void placed_object(const json& o, const std::string& path) {
    if (!o.is_object()) {
      fail(path, "must be an object, got " + std::string(o.type_name()));
      return;
    }
    name(o, path, "shape", {"box", "sphere", "plate"});
    vector(o, path, "position", 3);
    positive_vector(o, path, "size");
    unit_vector(o, path, "colour");
  }
  // The identifier's look (FrameLabels' appearance.identifier, or the randomisation's
  // draw of it): names from leader.identifier's tables, numbers in their ranges.
  void identifier_look(const json& o, const std::string& path, bool sizes) {
    name(o, path, "frame_colour", {"white", "black", "grey", "none"});
    name(o, path, "inks", {"primary", "print"});
    number(o, path, "block_aspect", 0.25, 4.0);
    name(o, path, "material", {"matte", "glossy"});
    number(o, path, "specular", 0.0, 1.0);
    if (!sizes) {
      // The randomisation's draw: labels written before the frame's width was drawn lack it.
      if (o.contains("border_m")) number(o, path, "border_m", 0.0, 1.0);
      return;
    }
    number(o, path, "block_size_m", 0.0);
    number(o, path, "border_m", 0.0);
    number(o, path, "shininess", 1.0);
  }
  void positive_vector(const json& obj, const std::string& path, const std::string& key) {
    const json* m = member(obj, path, key);
    if (!m) return;
    bool ok = is_vector(*m, 3);
    if (ok)
      for (const auto& e : *m) ok = ok && e.get<double>() > 0.0;
    if (!ok) fail(join(path, key), "must be an array of 3 numbers > 0");
  }
  void unit_vector(const json& obj, const std::string& path, const std::string& key) {
    const json* m = member(obj, path, key);
    if (!m) return;
    bool ok = is_vector(*m, 3);
    if (ok)
      for (const auto& e : *m) ok = ok && e.get<double>() >= 0.0 && e.get<double>() <= 1.0;
    if (!ok) fail(join(path, key), "must be an array of 3 numbers in [0, 1]");
  }

  static bool is_vector(const json& j, std::size_t n) {
    if (!j.is_array() || j.size() != n) return false;
    for (const auto& e : j)
      if (!e.is_number()) return false;
    return true;
  }

 private:
  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  static std::string type(const json& j) { return j.type_name(); }
  static std::string num(double v) {
    return std::isinf(v) ? (v < 0 ? "-inf" : "inf") : json(v).dump();
  }
  std::vector<std::string>& problems_;
};

void validate_randomisation(Validator& v, const json& r, int version) {
  const std::string p = "randomisation";
  v.boolean(r, p, "negative");
  v.number(r, p, "range_m", 0.0);
  v.number(r, p, "bearing_deg", -180.0, 180.0);
  v.number(r, p, "yaw_deg", -180.0, 180.0);
  v.number(r, p, "light_scale", 0.0);
  v.number(r, p, "colour_temperature_k", 0.0);
  v.name(r, p, "camera_preset");
  if (version < 2) return;  // the keys below came with the dataset: section
  const std::string kind = v.name(r, p, "negative_kind", {"none", "out_of_view", "occluded"});
  if (!kind.empty() && r.contains("negative") && r["negative"].is_boolean() &&
      r["negative"].get<bool>() != (kind != "none"))
    v.fail(p + ".negative", "disagrees with negative_kind \"" + kind + "\"");
  v.positive_vector(r, p, "colour_cast_gains");
  if (const json* floor = v.object(r, p, "floor")) {
    v.name(*floor, p + ".floor", "pattern", {"tiles", "carpet", "wood", "plain", "photo"});
    v.unit_vector(*floor, p + ".floor", "colour");
    v.number(*floor, p + ".floor", "tile_size_m", 0.0);
  }
  if (const json* d = v.member(r, p, "distractors")) {
    if (!d->is_array()) {
      v.fail(p + ".distractors", "must be an array, got " + std::string(d->type_name()));
    } else {
      for (std::size_t i = 0; i < d->size(); ++i) {
        const std::string path = p + ".distractors[" + std::to_string(i) + "]";
        v.placed_object((*d)[i], path);
        if ((*d)[i].is_object()) v.name((*d)[i], path, "colour_class", {"red", "green", "other"});
      }
    }
  }
  // The leader's look came later within version 2: checked when present.
  if (r.contains("identifier")) {
    if (const json* id = v.object(r, p, "identifier")) v.identifier_look(*id, p + ".identifier", false);
  }
  if (r.contains("leader_colour")) {
    if (const json* c = v.object(r, p, "leader_colour")) {
      v.unit_vector(*c, p + ".leader_colour", "colour");
      if (const json* cls = v.member(*c, p + ".leader_colour", "colour_class"); cls && !cls->is_null())
        v.name(*c, p + ".leader_colour", "colour_class", {"dark", "grey", "red", "green", "other"});
    }
  }
  // Optional: present when the scene's dataset.camera_stages can switch a stage on.
  if (r.contains("camera_stages")) {
    if (const json* cs = v.object(r, p, "camera_stages")) {
      const std::string q = p + ".camera_stages";
      for (const char* stage : {"defocus", "lateral_ca", "sharpen", "chroma_denoise", "yuv"}) {
        const json* st = v.object(*cs, q, stage);
        if (!st) continue;
        const std::string path = q + "." + stage;
        v.boolean(*st, path, "on");
        if (!st->contains("on") || !(*st)["on"].is_boolean() || !(*st)["on"].get<bool>()) continue;
        const std::string s(stage);
        if (s == "defocus") {
          const std::string model = v.name(*st, path, "model", {"disc", "gaussian"});
          if (!model.empty()) v.number(*st, path, model == "disc" ? "radius_px" : "sigma_px", 0.0);
        } else if (s == "lateral_ca") {
          v.number(*st, path, "red_scale", -1.0, 1.0);
          v.number(*st, path, "blue_scale", -1.0, 1.0);
        } else if (s == "sharpen") {
          v.number(*st, path, "amount", 0.0);
          v.number(*st, path, "sigma_px", 0.0);
        } else if (s == "chroma_denoise") {
          v.number(*st, path, "sigma_px", 0.0);
        } else {
          v.name(*st, path, "format", {"422", "420"});
          v.name(*st, path, "upsample", {"nearest", "bilinear"});
        }
      }
    }
  }
  if (const json* o = v.member(r, p, "occluder")) {
    if (!o->is_null()) v.placed_object(*o, p + ".occluder");
    if (!kind.empty() && o->is_null() != (kind != "occluded"))
      v.fail(p + ".occluder", kind == "occluded" ? "missing (null) for an occluded negative"
                                                 : "given, but negative_kind is \"" + kind + "\"");
  }
}

}  // namespace

bool read_matrix(const nlohmann::json& j, std::size_t rows, std::size_t cols, std::vector<double>& out) {
  out.clear();
  if (!j.is_array()) return false;
  if (j.size() == rows * cols && Validator::is_vector(j, rows * cols)) {
    for (const auto& e : j) out.push_back(e.get<double>());
    return true;
  }
  if (j.size() != rows) return false;
  for (const auto& row : j) {
    if (!Validator::is_vector(row, cols)) return false;
    for (const auto& e : row) out.push_back(e.get<double>());
  }
  return true;
}

std::vector<std::string> validate_labels(const nlohmann::json& labels, int version) {
  std::vector<std::string> problems;
  Validator v(problems);
  if (version < 1 || version > kDatasetVersion) {
    v.fail("(labels)", "dataset format version " + std::to_string(version) + " unknown (expected 1.." +
                           std::to_string(kDatasetVersion) + ")");
    return problems;
  }
  if (!labels.is_object()) {
    v.fail("(labels)", "must be a JSON object, got " + std::string(labels.type_name()));
    return problems;
  }
  v.unsigned_integer(labels, "", "index");
  v.unsigned_integer(labels, "", "seed");
  if (labels.contains("dataset_identity")) {
    const json& d = labels["dataset_identity"];
    if (!d.is_string() || d.get<std::string>().size() != 16 ||
        d.get<std::string>().find_first_not_of("0123456789abcdef") != std::string::npos)
      v.fail("dataset_identity", "must be 16 lower-case hex digits");
  }
  if (const json* cam = v.object(labels, "", "camera")) {
    v.matrix(*cam, "camera", "K", 3, 3);
    v.vector(*cam, "camera", "dist", 5);
    v.matrix(*cam, "camera", "T_camera_world", 4, 4);
    v.positive_integer(*cam, "camera", "width");
    v.positive_integer(*cam, "camera", "height");
  }
  if (const json* id = v.object(labels, "", "identifier")) {
    v.vector(*id, "identifier", "centre_world", 3);
    // Image points are null when they lie behind the camera (negatives).
    if (!(id->contains("centre_px") && (*id)["centre_px"].is_null())) v.vector(*id, "identifier", "centre_px", 2);
    if (!(id->contains("grid_px") && (*id)["grid_px"].is_null())) v.points(*id, "identifier", "grid_px", 9);
    v.boolean(*id, "identifier", "visible");
    v.number(*id, "identifier", "occluded_fraction", 0.0, 1.0);
    v.number(*id, "identifier", "block_px", 0.0);
    if (id->contains("grid_occluded")) {
      const json& g = (*id)["grid_occluded"];
      bool ok = g.is_array() && g.size() == 9;
      if (ok)
        for (const auto& e : g) ok = ok && e.is_boolean();
      if (!ok) v.fail("identifier.grid_occluded", "must be an array of 9 booleans");
    }
    if (id->contains("grid_visibility")) {
      const json& g = (*id)["grid_visibility"];
      bool ok = g.is_array() && g.size() == 9;
      if (ok)
        for (const auto& e : g) ok = ok && e.is_number_integer() && e.get<long long>() >= 0 && e.get<long long>() <= 2;
      if (!ok) v.fail("identifier.grid_visibility", "must be an array of 9 integers 0, 1 or 2");
    }
    // A fiducial tag in place of the checker (docs/fiducials.md, "Labels").
    if (id->contains("tag")) {
      if (const json* t = v.object(*id, "identifier", "tag")) {
        const json* kind = v.member(*t, "identifier.tag", "kind");
        if (kind && !(kind->is_string() && (*kind == "apriltag" || *kind == "aruco")))
          v.fail("identifier.tag.kind", "must be \"apriltag\" or \"aruco\"");
        const json* family = v.member(*t, "identifier.tag", "family");
        if (family && !family->is_string()) v.fail("identifier.tag.family", "must be a string");
        v.unsigned_integer(*t, "identifier.tag", "id");
        if (!(t->contains("corners_px") && (*t)["corners_px"].is_null())) v.points(*t, "identifier.tag", "corners_px", 4);
        for (const char* key : {"corners_occluded", "corners_visibility"}) {
          if (!t->contains(key)) continue;
          const json& g = (*t)[key];
          const bool flags = key == std::string("corners_occluded");
          bool ok = g.is_array() && g.size() == 4;
          if (ok)
            for (const auto& e : g)
              ok = ok && (flags ? e.is_boolean()
                                : e.is_number_integer() && e.get<long long>() >= 0 && e.get<long long>() <= 2);
          if (!ok)
            v.fail(std::string("identifier.tag.") + key,
                   flags ? "must be an array of 4 booleans" : "must be an array of 4 integers 0, 1 or 2");
        }
      }
    }
  }
  // Labels written before the identifier's look could change have no appearance.
  if (labels.contains("appearance")) {
    if (const json* a = v.object(labels, "", "appearance")) {
      v.unit_vector(*a, "appearance", "leader_colour");
      if (const json* id = v.object(*a, "appearance", "identifier")) v.identifier_look(*id, "appearance.identifier", true);
    }
  }
  if (const json* rel = v.object(labels, "", "relative")) {
    v.number(*rel, "relative", "x");
    v.number(*rel, "relative", "y");
  }
  // The scene sample source's draws (docs/datasets.md, "Randomisation").
  if (labels.contains("randomisation")) {
    if (const json* r = v.object(labels, "", "randomisation")) validate_randomisation(v, *r, version);
  }
  return problems;
}

}  // namespace lfsim::sim::dataset

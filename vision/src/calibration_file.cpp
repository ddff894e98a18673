#include "lfsim/vision/calibration_file.hpp"

#include "lfsim/io/input_file.hpp"
#include "lfsim/io/atomic_file.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace lfsim::vision {
namespace {

using nlohmann::json;

[[noreturn]] void bad(const std::string& name, const std::string& what) {
  throw std::invalid_argument(name + ": " + what);
}

// A calibration file nests two levels; anything much deeper is not one, and a bound keeps
// every later walk over the value (messages, destruction) shallow.
constexpr int kMaxJsonDepth = 32;

// The deepest nesting of arrays and objects in JSON text (strings skipped), counted
// without parsing so that a hostile file costs one pass and no recursion.
int json_depth(const std::string& text) {
  int depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

// A value as a message may show it: scalars as JSON (ASCII only, so raw bytes are never
// echoed), at most 40 characters; arrays and objects by their size alone.
std::string shown(const json& j) {
  if (j.is_array()) return "an array of " + std::to_string(j.size()) + " elements";
  if (j.is_object()) return "an object of " + std::to_string(j.size()) + " keys";
  const json v = j.is_string() ? json(j.get_ref<const std::string&>().substr(0, 40)) : j;
  std::string s = v.dump(-1, ' ', true, json::error_handler_t::replace);
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

double finite_number(const json& j, const std::string& name, const std::string& key) {
  if (!j.is_number()) bad(name, "key '" + key + "': expected a number, got " + shown(j));
  const double d = j.get<double>();
  if (!std::isfinite(d)) bad(name, "key '" + key + "': expected a finite number, got " + shown(j));
  return d;
}

std::optional<double> optional_number(const json& root, const char* key, const std::string& name) {
  const auto it = root.find(key);
  if (it == root.end() || it->is_null()) return std::nullopt;
  return finite_number(*it, name, key);
}

std::optional<int> optional_size(const json& root, const char* key, const std::string& name,
                                 int min_value) {
  const auto it = root.find(key);
  if (it == root.end() || it->is_null()) return std::nullopt;
  if (!it->is_number_integer() || it->get<long long>() < min_value || it->get<long long>() > 1000000) {
    bad(name, std::string("key '") + key + "': expected an integer >= " + std::to_string(min_value) +
                  " (or null), got " + shown(*it));
  }
  return static_cast<int>(it->get<long long>());
}

json residual_to_json(const PointResidual& r) {
  return json{{"world_m", r.world_m}, {"pixel_px", r.pixel_px}, {"dx_m", r.dx_m},
              {"dy_m", r.dy_m},       {"du_px", r.du_px},       {"dv_px", r.dv_px}};
}

template <typename T>
json or_null(const std::optional<T>& v) {
  return v ? json(*v) : json(nullptr);
}

std::string trim(std::string_view s) {
  const char* ws = " \t\r\n";
  const auto b = s.find_first_not_of(ws);
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(ws);
  return std::string(s.substr(b, e - b + 1));
}

std::vector<std::string> split_commas(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(trim(std::string_view(line).substr(start, comma == std::string::npos ? std::string::npos
                                                                                        : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

// Input limits (docs/errors.md): a calibration file is under a kilobyte and a
// correspondence CSV of a million points about 40 MB.
constexpr std::uint64_t kMaxCalibrationFileBytes = 16ull << 20;
constexpr std::uint64_t kMaxCorrespondenceFileBytes = 64ull << 20;

}  // namespace

CalibrationFile make_calibration_file(const CalibrationResult& result) {
  CalibrationFile f;
  f.homography = result.lm;
  f.tool_version = LFSIM_VERSION;
  f.residuals = result.residuals;
  f.rms_world_ls_m = result.rms_world_ls_m;
  f.rms_world_lm_m = result.rms_world_lm_m;
  f.rms_px = result.rms_px;
  f.iterations = result.iterations;
  return f;
}

std::string calibration_to_json(const CalibrationFile& f) {
  json j;
  j["format"] = kCalibrationFormat;
  j["version"] = kCalibrationFormatVersion;
  j["tool_version"] = f.tool_version.empty() ? std::string(LFSIM_VERSION) : f.tool_version;
  j["m"] = f.homography.m;
  j["depth_sign"] = f.homography.depth_sign;
  j["image_width"] = or_null(f.image_width);
  j["image_height"] = or_null(f.image_height);
  j["plane_height_m"] = or_null(f.plane_height_m);
  json res = json::array();
  for (const PointResidual& r : f.residuals) res.push_back(residual_to_json(r));
  j["residuals"] = res;
  j["rms_world_ls_m"] = or_null(f.rms_world_ls_m);
  j["rms_world_lm_m"] = or_null(f.rms_world_lm_m);
  j["rms_px"] = or_null(f.rms_px);
  j["iterations"] = or_null(f.iterations);
  return j.dump(2) + "\n";
}

void save_calibration(const std::string& path, const CalibrationFile& file) {
  const std::string text = calibration_to_json(file);
  const io::OutputTarget target = io::resolve_output(path);
  if (target.kind == io::OutputKind::refused) bad(path, "cannot write: " + target.problem);
  try {
    io::write_file_atomic(path, text, {.tmp = {}, .fsync = true});
  } catch (const std::system_error& e) {
    std::string what = path;
    what.append(": cannot write: ").append(e.code().message());
    throw std::runtime_error(what);
  }
}

CalibrationFile parse_calibration(const std::string& text, const std::string& name) {
  if (json_depth(text) > kMaxJsonDepth)
    bad(name, "not a calibration file: arrays and objects nested deeper than " + std::to_string(kMaxJsonDepth) +
                  " levels");
  json root;
  // nlohmann::json keeps the last of a repeated key without a word: the parser callback
  // sees every key, one set of names per open object.
  std::vector<std::set<std::string>> keys;
  std::string duplicate;
  const json::parser_callback_t callback = [&](int, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) keys.emplace_back();
    else if (event == json::parse_event_t::object_end && !keys.empty()) keys.pop_back();
    else if (event == json::parse_event_t::key && !keys.empty() && !keys.back().insert(parsed.get<std::string>()).second &&
             duplicate.empty())
      duplicate = parsed.get<std::string>();
    return true;
  };
  try {
    root = json::parse(text, callback);
  } catch (const json::exception& e) {
    // A syntax error, or a number beyond a double (out_of_range 406, "1e999"). The parser
    // quotes what it last read: keep the message one printable line of bounded length.
    constexpr std::size_t kMaxShown = 200;
    std::string what = e.what();
    if (what.size() > kMaxShown) {
      what.resize(kMaxShown);
      what.append("...");
    }
    for (char& c : what)
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
    bad(name, "not valid JSON: " + what);
  }
  if (!duplicate.empty()) bad(name, "key " + shown(json(duplicate)) + " given twice (a key may appear once per object)");
  if (!root.is_object()) bad(name, "expected a JSON object at the top level, got " + shown(root));

  const auto format = root.find("format");
  if (format == root.end()) bad(name, std::string("missing key 'format' (expected \"") + kCalibrationFormat + "\")");
  if (!format->is_string() || format->get<std::string>() != kCalibrationFormat) {
    bad(name, std::string("key 'format': expected \"") + kCalibrationFormat + "\", got " + shown(*format));
  }
  const auto version = root.find("version");
  if (version == root.end()) bad(name, "missing key 'version'");
  if (!version->is_number_integer() || version->get<long long>() != kCalibrationFormatVersion) {
    bad(name, "key 'version': expected " + std::to_string(kCalibrationFormatVersion) + ", got " + shown(*version));
  }

  CalibrationFile f;
  const auto m = root.find("m");
  if (m == root.end()) bad(name, "missing key 'm' (the 8 homography parameters m1..m8)");
  if (!m->is_array()) bad(name, "key 'm': expected an array of 8 numbers, got " + shown(*m));
  if (m->size() != 8) {
    bad(name, "key 'm': expected an array of 8 numbers, got " + std::to_string(m->size()) + " elements");
  }
  for (std::size_t i = 0; i < 8; ++i) {
    f.homography.m[i] = finite_number((*m)[i], name, "m[" + std::to_string(i) + "]");
    if (!(std::abs(f.homography.m[i]) <= kMaxHomographyEntry))
      bad(name, "key 'm[" + std::to_string(i) + "]': " + shown((*m)[i]) + " out of range (allowed |m| <= 1e100)");
  }
  const auto ds = root.find("depth_sign");
  if (ds == root.end()) bad(name, "missing key 'depth_sign' (+1 or -1)");
  if (!ds->is_number_integer() || (ds->get<long long>() != 1 && ds->get<long long>() != -1)) {
    bad(name, "key 'depth_sign': expected 1 or -1, got " + shown(*ds));
  }
  f.homography.depth_sign = static_cast<int>(ds->get<long long>());
  if (f.homography.matrix().determinant() == 0.0) bad(name, "key 'm': the homography is singular");
  {
    const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::Matrix3d>(f.homography.matrix()).singularValues();
    if (!(s(2) > 0.0 && s(0) / s(2) <= kMaxHomographyCondition))
      bad(name, "key 'm': the homography is not invertible in double precision (condition number " +
                    shown(json(s(2) > 0.0 ? s(0) / s(2) : INFINITY)) + ", allowed <= 1e14)");
  }

  f.image_width = optional_size(root, "image_width", name, 1);
  f.image_height = optional_size(root, "image_height", name, 1);
  f.plane_height_m = optional_number(root, "plane_height_m", name);
  if (f.plane_height_m && !(*f.plane_height_m >= 0.0 && *f.plane_height_m <= kMaxPlaneHeightM))
    bad(name, "key 'plane_height_m': " + shown(json(*f.plane_height_m)) + " out of range (allowed 0 .. 10 m)");
  if (const auto tv = root.find("tool_version"); tv != root.end() && !tv->is_null()) {
    if (!tv->is_string()) bad(name, "key 'tool_version': expected a string, got " + shown(*tv));
    f.tool_version = tv->get<std::string>();
  }
  if (const auto res = root.find("residuals"); res != root.end() && !res->is_null()) {
    if (!res->is_array()) bad(name, "key 'residuals': expected an array, got " + shown(*res));
    for (std::size_t i = 0; i < res->size(); ++i) {
      const json& r = (*res)[i];
      const std::string key = "residuals[" + std::to_string(i) + "]";
      if (!r.is_object()) bad(name, "key '" + key + "': expected an object, got " + shown(r));
      PointResidual pr;
      const std::pair<const char*, double*> fields[] = {{"world_m", &pr.world_m}, {"pixel_px", &pr.pixel_px},
                                                        {"dx_m", &pr.dx_m},       {"dy_m", &pr.dy_m},
                                                        {"du_px", &pr.du_px},     {"dv_px", &pr.dv_px}};
      for (const auto& [field, dst] : fields) {
        const auto it = r.find(field);
        if (it == r.end()) bad(name, "key '" + key + "': missing '" + field + "'");
        *dst = finite_number(*it, name, key + "." + field);
      }
      f.residuals.push_back(pr);
    }
  }
  f.rms_world_ls_m = optional_number(root, "rms_world_ls_m", name);
  f.rms_world_lm_m = optional_number(root, "rms_world_lm_m", name);
  f.rms_px = optional_number(root, "rms_px", name);
  f.iterations = optional_size(root, "iterations", name, 0);
  return f;
}

CalibrationFile load_calibration(const std::string& path) { return parse_calibration(read_input_file(path, kMaxCalibrationFileBytes, "calibration file"), path); }

CorrespondenceTable parse_correspondence_table(const std::string& text, const std::string& name) {
  static const char* const kColumns[6] = {"x", "y", "u", "v", "sigma_px", "sigma_m"};
  CorrespondenceTable out;
  std::istringstream in(text);
  std::string line;
  long line_no = 0;
  std::size_t columns = 0;  // 4, or 6 with the sigma columns
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // UTF-8 BOM
    const std::string where = name + ":" + std::to_string(line_no);
    if (columns == 0) {
      const auto cols = split_commas(line);
      bool header = cols.size() == 4 || cols.size() == 6;
      for (std::size_t k = 0; header && k < cols.size(); ++k) header = cols[k] == kColumns[k];
      if (!header) bad(where, "header must be 'x,y,u,v' or 'x,y,u,v,sigma_px,sigma_m', got " + shown(json(trim(line))));
      columns = cols.size();
      continue;
    }
    if (trim(line).empty()) continue;
    const auto cols = split_commas(line);
    if (cols.size() != columns) {
      bad(where, "expected " + std::to_string(columns) + " columns (" +
                     (columns == 4 ? "x,y,u,v" : "x,y,u,v,sigma_px,sigma_m") + "), got " + std::to_string(cols.size()));
    }
    double vals[6];
    for (std::size_t k = 0; k < columns; ++k) {
      const std::string& s = cols[k];
      double d = 0.0;
      const char* first = s.data();
      if (!s.empty() && s[0] == '+') ++first;
      const auto [ptr, ec] = std::from_chars(first, s.data() + s.size(), d);
      if (s.empty() || ec != std::errc() || ptr != s.data() + s.size()) {
        bad(where, std::string("column '") + kColumns[k] + "': " + shown(json(s)) + " is not a number");
      }
      if (!std::isfinite(d)) {
        bad(where, std::string("column '") + kColumns[k] + "': " + shown(json(s)) + " is not a finite number");
      }
      if (!(std::abs(d) <= kMaxCorrespondenceCoordinate)) {
        bad(where, std::string("column '") + kColumns[k] + "': " + shown(json(s)) +
                       " out of range (allowed |value| <= 1e6, m or px)");
      }
      if (k >= 4 && d < 0.0) bad(where, std::string("column '") + kColumns[k] + "': " + s + " is negative");
      vals[k] = d;
    }
    if (columns == 6 && vals[4] == 0.0 && vals[5] == 0.0) {
      bad(where, "sigma_px and sigma_m are both 0 (at most one side of a point can be exact)");
    }
    out.points.push_back({vals[0], vals[1], vals[2], vals[3]});
    if (columns == 6) out.sigmas.push_back({vals[4], vals[5]});
  }
  if (columns == 0) bad(name, "empty file; expected the header 'x,y,u,v'");
  if (out.points.empty()) bad(name, "no data rows after the header");
  return out;
}

CorrespondenceTable read_correspondence_table(const std::string& path) {
  return parse_correspondence_table(read_input_file(path, kMaxCorrespondenceFileBytes, "correspondence file"), path);
}

std::vector<Correspondence> parse_correspondences_csv(const std::string& text, const std::string& name) {
  return parse_correspondence_table(text, name).points;
}

std::vector<Correspondence> read_correspondences_csv(const std::string& path) {
  return read_correspondence_table(path).points;
}

}  // namespace lfsim::vision

#include "lfsim/sim/dataset/writer.hpp"

#include "fs_util.hpp"
#include "lfsim/core/hash.hpp"
#include "lfsim/io/atomic_file.hpp"
#include "lfsim/io/progress.hpp"
#include "lfsim/io/temporaries.hpp"
#include "lfsim/sim/dataset/coco.hpp"
#include "lfsim/sim/dataset/label_schema.hpp"
#include "lfsim/sim/dataset/tar.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

namespace lfsim::sim::dataset {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The bytes of a string or a byte vector, for lfsim::io.
template <class Bytes>
std::string_view as_bytes(const Bytes& b) {
  return {reinterpret_cast<const char*>(b.data()), b.size()};
}

constexpr std::uint64_t kMaxCount = 1'000'000'000;  // keys are 9 digits

// "huffman/up": the encoder (literal-only DEFLATE) and its scanline filter.
std::string png_encoder_name(const PngOptions& o) {
  const char* filter = o.filter == PngFilter::none ? "none" : o.filter == PngFilter::sub ? "sub" : "up";
  return std::string("huffman/") + filter;
}

// Everything that determines the bytes of the samples and the layout, less the
// provenance and the identity hashed from it.
json identity_keys(const DatasetConfig& c, std::uint64_t samples_per_shard) {
  json m = {{"lfsim_dataset", kDatasetVersion},
            {"format", to_string(c.format)},
            {"count", c.count},
            {"seed", c.seed},
            {"image_format", image_extension(c.encoding.codec)},
            {"scene_hash", c.source_hash},
            {"lfsim_version", LFSIM_VERSION}};
  if (!c.source_kind.empty()) m["source"] = c.source_kind;
  if (c.encoding.codec == ImageCodec::jpeg)
    m["jpeg_quality"] = c.encoding.jpeg_quality;
  else
    m["png_encoder"] = png_encoder_name(c.encoding.png);
  if (c.missing_points_as_zeros) m["missing_points"] = "zeros";
  if (c.format == DatasetFormat::webdataset) {
    m["shard_name"] = c.shard_name;
    m["samples_per_shard"] = samples_per_shard;
    m["max_shard_bytes"] = c.max_shard_bytes;
  }
  return m;
}

// A run into a directory that holds a dataset with another manifest would mix two datasets.
json manifest(const DatasetConfig& c, std::uint64_t samples_per_shard) {
  json m = identity_keys(c, samples_per_shard);
  m["provenance"] = c.provenance;
  m["identity"] = dataset_identity(c, samples_per_shard);
  return m;
}

// "identity 0123456789abcdef (scene fedcba9876543210, lfsim 0.1.0)"
std::string describe_identity(const json& m) {
  auto text = [&](const char* key) {
    return m.contains(key) && m[key].is_string() ? m[key].get<std::string>() : std::string("(none recorded)");
  };
  return "identity " + text("identity") + " (scene " + text("scene_hash") + ", lfsim " + text("lfsim_version") + ")";
}

std::optional<json> read_manifest(const fs::path& dir) {
  const fs::path p = dir / "dataset.json";
  if (!fs::exists(p)) return std::nullopt;
  const auto bytes = detail::read_file(p);
  try {
    return json::parse(bytes.begin(), bytes.end());
  } catch (const json::exception& e) {
    throw std::invalid_argument(p.string() + ": not valid JSON (" + e.what() + ")");
  }
}

void write_json_atomic(const fs::path& path, const json& j, const std::string& tmp_tag, bool fsync_file) {
  const std::string text = j.dump(1) + "\n";
  io::write_file_atomic(path, as_bytes(text), {path.string() + "." + tmp_tag + ".tmp", fsync_file});
}

bool mine(std::uint64_t unit, const core::Shard& shard) { return shard.owns(unit); }

// The dataset's directory, created with its parents. A path that is, or runs through,
// something other than a directory is bad usage; anything else that fails is failed work.
void make_output_directory(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!ec && fs::is_directory(dir)) return;
  if (ec == std::errc::not_a_directory || ec == std::errc::file_exists || !ec) {
    for (fs::path q = dir; !q.empty(); q = q.parent_path()) {
      if (fs::exists(q, ec) && !fs::is_directory(q, ec))
        throw std::invalid_argument("--out " + dir.string() + ": '" + q.string() +
                                    "' is not a directory (--out names the dataset's directory)");
      if (q == q.parent_path()) break;
    }
  }
  throw std::runtime_error(dir.string() + ": cannot create the dataset directory: " + ec.message());
}

void remove_if_exists(const fs::path& p) {
  std::error_code ec;
  fs::remove(p, ec);
}

// ---- folder and coco ---------------------------------------------------------------

class FolderWriter final : public DatasetWriter {
 public:
  FolderWriter(const DatasetConfig& c, const RunHooks& hooks)
      : c_(c), hooks_(hooks), ext_(image_extension(c.encoding.codec)) {
    fs::create_directories(c_.out_dir / "images");
    fs::create_directories(c_.out_dir / "labels");
  }

  std::vector<std::uint64_t> pending() override {
    std::set<std::uint64_t> images, labels;
    scan(c_.out_dir / "images", ext_, images);
    scan(c_.out_dir / "labels", "json", labels);
    if (c_.format == DatasetFormat::yolo) {
      std::set<std::uint64_t> texts;  // only for the temporaries: the JSON label marks a complete sample
      scan(c_.out_dir / "labels", "txt", texts);
    }
    std::vector<std::uint64_t> todo;
    for (std::uint64_t i = c_.shard.index; i < c_.count; i += c_.shard.count)
      if (!images.count(i) || !labels.count(i)) todo.push_back(i);
    return todo;
  }

  void write(const EncodedSample& s) override {
    const std::string key = sample_key(s.index);
    const fs::path image = c_.out_dir / "images" / (key + "." + ext_);
    const fs::path label = c_.out_dir / "labels" / (key + ".json");
    io::write_file_atomic(image, as_bytes(s.image), {image.string() + ".tmp", c_.fsync});
    if (c_.format == DatasetFormat::yolo) {
      // Ultralytics finds a label by replacing images/ with labels/ and the extension with .txt.
      const fs::path text = c_.out_dir / "labels" / (key + ".txt");
      const std::string line = yolo_label_text(json::parse(s.labels));
      io::write_file_atomic(text, as_bytes(line), {text.string() + ".tmp", c_.fsync});
    }
    // The label file is written last: a sample is complete when both files exist.
    if (written_++ == hooks_.abandon_after) {
      io::write_file(label.string() + ".tmp", s.labels.data(), s.labels.size() / 2, false);
      throw RunAbandoned("run abandoned at sample " + std::to_string(s.index) + " (test hook)");
    }
    io::write_file_atomic(label, as_bytes(s.labels), {label.string() + ".tmp", c_.fsync});
  }

  void finish() override {
    // Rebuilt from the per-sample files, so that it is whole after a resume and after
    // several run shards wrote into one directory.
    std::set<std::uint64_t> images, labels;
    scan(c_.out_dir / "images", ext_, images, false);
    scan(c_.out_dir / "labels", "json", labels, false);
    std::vector<std::pair<std::string, json>> samples;
    std::vector<std::pair<std::uint64_t, MarkerKind>> kinds;
    std::string index_text;
    for (std::uint64_t i : labels) {
      if (!images.count(i)) continue;
      const std::string key = sample_key(i);
      const auto bytes = detail::read_file(c_.out_dir / "labels" / (key + ".json"));
      json l = json::parse(bytes.begin(), bytes.end());
      if (c_.format == DatasetFormat::folder || c_.format == DatasetFormat::yolo) {
        json line = {{"index", i}, {"image", "images/" + key + "." + ext_}, {"labels", "labels/" + key + ".json"}};
        index_text += line.dump() + "\n";
        if (c_.format == DatasetFormat::yolo) kinds.emplace_back(i, marker_kind(l));
      } else {
        samples.emplace_back(key + "." + ext_, std::move(l));
      }
    }
    const std::string tag = std::to_string(c_.shard.index);
    if (c_.format == DatasetFormat::folder || c_.format == DatasetFormat::yolo) {
      const fs::path p = c_.out_dir / "index.jsonl";
      io::write_file_atomic(p, as_bytes(index_text), {p.string() + "." + tag + ".tmp", c_.fsync});
      if (c_.format == DatasetFormat::yolo) {
        const fs::path y = c_.out_dir / "dataset.yaml";
        io::write_file_atomic(y, as_bytes(yolo_dataset_yaml(yolo_kind(kinds))), {y.string() + "." + tag + ".tmp", c_.fsync});
      }
    } else {
      write_json_atomic(c_.out_dir / "annotations.json", build_coco(samples), tag, c_.fsync);
    }
  }

 private:
  // Collects the indices of complete files "%09d.EXT"; with `clean`, deletes this run's
  // leftover "%09d.EXT.tmp" files (a crash between write and rename).
  void scan(const fs::path& dir, const std::string& ext, std::set<std::uint64_t>& found, bool clean = true) {
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      if (auto i = detail::parse_sample_name(name, ext)) {
        found.insert(*i);
      } else if (clean && name.size() > 4 && name.ends_with(".tmp")) {
        if (auto j = detail::parse_sample_name(name.substr(0, name.size() - 4), ext); j && mine(*j, c_.shard))
          remove_if_exists(entry.path());
      }
    }
  }

  DatasetConfig c_;
  RunHooks hooks_;
  std::string ext_;
  std::uint64_t written_ = 0;
};

// ---- webdataset --------------------------------------------------------------------

// NAME-%06d.tar: tar shard j of a webdataset.
std::string tar_name(const std::string& shard_name, std::uint64_t j) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "-%06llu.tar", static_cast<unsigned long long>(j));
  return shard_name + buf;
}

class WebDatasetWriter final : public DatasetWriter {
 public:
  WebDatasetWriter(const DatasetConfig& c, std::uint64_t samples_per_shard, const RunHooks& hooks)
      : c_(c), per_shard_(samples_per_shard), hooks_(hooks), ext_(image_extension(c.encoding.codec)) {
    fs::create_directories(c_.out_dir);
  }

  std::vector<std::uint64_t> pending() override {
    std::vector<std::uint64_t> todo;
    const std::uint64_t shards = (c_.count + per_shard_ - 1) / per_shard_;
    for (std::uint64_t j = c_.shard.index; j < shards; j += c_.shard.count) {
      remove_if_exists(part_path(j));  // an interrupted shard is made again from its first sample
      if (fs::exists(final_path(j))) continue;
      for (std::uint64_t i = j * per_shard_; i < std::min(c_.count, (j + 1) * per_shard_); ++i) todo.push_back(i);
    }
    return todo;
  }

  // A run that failed or stopped deletes the shard it was writing (a kill leaves it for
  // pending() of the next run).
  ~WebDatasetWriter() override {
    if (!tar_) return;
    tar_.reset();
    remove_if_exists(part_path(open_shard_));
  }

  void write(const EncodedSample& s) override {
    const std::uint64_t j = s.index / per_shard_;
    if (!tar_ || j != open_shard_) {
      if (tar_) {
        tar_.reset();
        remove_if_exists(part_path(open_shard_));
      }
      part_listed_ = io::TemporaryRegistration(part_path(j));
      tar_ = std::make_unique<TarWriter>(part_path(j));
      open_shard_ = j;
    }
    const std::string key = sample_key(s.index);
    // Members of one sample are adjacent and share the key (webdataset's grouping rule).
    tar_->add(key + "." + ext_, s.image);
    if (written_++ == hooks_.abandon_after) {
      tar_.reset();  // the partial .part stays behind, as after a kill
      part_listed_.release();
      throw RunAbandoned("run abandoned at sample " + std::to_string(s.index) + " (test hook)");
    }
    tar_->add(key + ".json", reinterpret_cast<const std::uint8_t*>(s.labels.data()), s.labels.size());
    if (tar_->bytes() + 2 * kTarBlock > c_.max_shard_bytes)
      throw std::runtime_error(final_path(j).string() + ": shard exceeds --shard-size of " +
                               std::to_string(c_.max_shard_bytes) + " bytes at sample " +
                               std::to_string(s.index) + "; set fewer samples per shard");
    const std::uint64_t last = std::min(c_.count, (j + 1) * per_shard_) - 1;
    if (s.index == last) {
      tar_->finish(c_.fsync);
      tar_.reset();
      fs::rename(part_path(j), final_path(j));
      part_listed_.release();
    }
  }

  void finish() override {}

 private:
  fs::path final_path(std::uint64_t j) const { return c_.out_dir / tar_name(c_.shard_name, j); }
  fs::path part_path(std::uint64_t j) const { return final_path(j).string() + ".part"; }

  DatasetConfig c_;
  std::uint64_t per_shard_;
  RunHooks hooks_;
  std::string ext_;
  io::TemporaryRegistration part_listed_;  // the open shard's .part, for signal cleanup
  std::unique_ptr<TarWriter> tar_;
  std::uint64_t open_shard_ = 0;
  std::uint64_t written_ = 0;
};

std::unique_ptr<DatasetWriter> make_writer(const DatasetConfig& c, std::uint64_t per_shard, const RunHooks& hooks) {
  if (c.format == DatasetFormat::webdataset) {
    if (per_shard == 0) throw std::invalid_argument("webdataset writer: samples_per_shard must be > 0");
    return std::make_unique<WebDatasetWriter>(c, per_shard, hooks);
  }
  return std::make_unique<FolderWriter>(c, hooks);
}

}  // namespace

void validate_config(const DatasetConfig& c) {
  if (c.out_dir.empty()) throw std::invalid_argument("--out: output directory not given");
  if (c.count == 0 || c.count > kMaxCount)
    throw std::invalid_argument("--count " + std::to_string(c.count) + " out of range (allowed 1..1000000000)");
  if (const std::string problem = core::shard_problem(c.shard.index, c.shard.count); !problem.empty())
    throw std::invalid_argument("--shard " + std::to_string(c.shard.index) + "/" + std::to_string(c.shard.count) + ": " +
                                problem);
  if (c.shard_name.empty() || c.shard_name.size() > 80 ||
      c.shard_name.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-") !=
          std::string::npos)
    throw std::invalid_argument("shard name '" + c.shard_name + "' must be 1..80 characters of [A-Za-z0-9_-]");
  // A ustar member's size is 11 octal digits, at most 8 GiB - 1: a tar within that bound
  // can hold no member too large for its header, whatever one sample weighs.
  if (c.max_shard_bytes < 1'000'000 || c.max_shard_bytes > kMaxTarMemberBytes)
    throw std::invalid_argument("--shard-size " + std::to_string(c.max_shard_bytes) +
                                " out of range (allowed 1000000..8589934591 bytes: a ustar member holds at most "
                                "8 GiB - 1)");
  if (c.jobs > core::kMaxJobs)
    throw std::invalid_argument("--jobs " + std::to_string(c.jobs) + " out of range (allowed 1.." +
                                std::to_string(core::kMaxJobs) + ", 0 = all cores)");
  if (c.encoding.codec == ImageCodec::jpeg && (c.encoding.jpeg_quality < 1 || c.encoding.jpeg_quality > 100))
    throw std::invalid_argument("--jpeg-quality " + std::to_string(c.encoding.jpeg_quality) + " out of range (allowed 1..100)");
}

namespace {

// Default collation (torch's, for one) stacks a field only when every sample has the same
// shape: a null centre_px or grid_px (identifier behind the camera) breaks it. Written as
// zeros instead, with identifier.grid_visibility (COCO's v per grid point: 0 outside the
// image or behind the camera, 1 hidden by geometry, 2 visible) and grid_occluded in every
// label, so that every identifier object has the same keys and shapes.
void write_missing_points_as_zeros(json& labels) {
  json& id = labels["identifier"];
  const int w = labels["camera"]["width"].get<int>(), h = labels["camera"]["height"].get<int>();
  json v = json::array();
  for (std::size_t k = 0; k < 9; ++k) {
    if (!id["grid_px"].is_array()) {
      v.push_back(0);
      continue;
    }
    const double x = id["grid_px"][k][0].get<double>() + 0.5, y = id["grid_px"][k][1].get<double>() + 0.5;
    const bool hidden = id.contains("grid_occluded") && id["grid_occluded"][k].get<bool>();
    v.push_back(x >= 0.0 && x < w && y >= 0.0 && y < h ? (hidden ? 1 : 2) : 0);
  }
  id["grid_visibility"] = v;
  // The renderer writes grid_occluded only when it tested a point: here every label has it.
  if (!id.contains("grid_occluded")) id["grid_occluded"] = json(9, false);
  if (id["centre_px"].is_null()) id["centre_px"] = {0.0, 0.0};
  if (id["grid_px"].is_null()) id["grid_px"] = json(9, json{0.0, 0.0});
  // A tag's corners the same way: corners_visibility, corners_occluded in every label.
  if (id.contains("tag")) {
    json& tag = id["tag"];
    json tv = json::array();
    for (std::size_t k = 0; k < 4; ++k) {
      if (!tag["corners_px"].is_array()) {
        tv.push_back(0);
        continue;
      }
      const double x = tag["corners_px"][k][0].get<double>() + 0.5, y = tag["corners_px"][k][1].get<double>() + 0.5;
      const bool hidden = tag.contains("corners_occluded") && tag["corners_occluded"][k].get<bool>();
      tv.push_back(x >= 0.0 && x < w && y >= 0.0 && y < h ? (hidden ? 1 : 2) : 0);
    }
    tag["corners_visibility"] = tv;
    if (!tag.contains("corners_occluded")) tag["corners_occluded"] = json(4, false);
    if (tag["corners_px"].is_null()) tag["corners_px"] = json(4, json{0.0, 0.0});
  }
}

EncodedSample encode_sample(SampleSource& source, std::uint64_t index, const DatasetConfig& c,
                            const std::string& identity) {
  Sample s = source.make(index);
  const std::string where = "sample " + std::to_string(index) + ": ";
  if (s.index != index)
    throw std::runtime_error(where + "source returned sample " + std::to_string(s.index));
  if (s.image.empty() || s.image.type() != CV_8UC3)
    throw std::runtime_error(where + "source image must be a non-empty CV_8UC3 image");
  s.labels["index"] = index;
  s.labels["seed"] = c.seed;
  s.labels["dataset_identity"] = identity;
  const auto problems = validate_labels(s.labels);
  if (!problems.empty()) throw std::runtime_error(where + "labels: " + problems.front());
  if (c.missing_points_as_zeros) write_missing_points_as_zeros(s.labels);
  const auto& cam = s.labels["camera"];
  if (cam["width"].get<int>() != s.image.cols || cam["height"].get<int>() != s.image.rows)
    throw std::runtime_error(where + "labels camera.width/height " + cam["width"].dump() + "x" +
                             cam["height"].dump() + " differ from the image's " + std::to_string(s.image.cols) +
                             "x" + std::to_string(s.image.rows));
  EncodedSample e;
  e.index = index;
  e.image = encode_image(s.image, c.encoding);
  e.labels = s.labels.dump() + "\n";
  return e;
}

// The largest sample count per tar that surely stays within max_shard_bytes: literal-only
// PNG costs at most ~8 bits per filtered byte plus block headers (an optimal prefix code
// never loses to the 8/9-bit one), so 1% over the raw size bounds it; labels are allowed
// twice sample 0's size.
std::uint64_t derive_samples_per_shard(const DatasetConfig& c, const SourceFactory& factory) {
  auto source = factory();
  // The identity is not known yet (it holds samples_per_shard): a placeholder as long.
  const EncodedSample probe = encode_sample(*source, 0, c, std::string(16, '0'));
  const json camera = json::parse(probe.labels).at("camera");  // validated to match the image
  const auto raw = camera.at("height").get<std::uint64_t>() * (3 * camera.at("width").get<std::uint64_t>() + 1);
  const std::uint64_t image_bound = std::max<std::uint64_t>(raw + raw / 100 + 4096, probe.image.size());
  const std::uint64_t per_sample =
      tar_member_bytes(image_bound) + tar_member_bytes(2 * probe.labels.size() + 1024);
  const std::uint64_t usable = c.max_shard_bytes - 2 * kTarRecord;
  return std::max<std::uint64_t>(1, usable / per_sample);
}

}  // namespace

std::string dataset_identity(const DatasetConfig& config, std::uint64_t samples_per_shard) {
  return core::fnv1a64_hex(identity_keys(config, samples_per_shard).dump());
}

std::string sample_key(std::uint64_t index) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%09llu", static_cast<unsigned long long>(index));
  return buf;
}

DatasetFormat parse_dataset_format(const std::string& text) {
  if (text == "folder") return DatasetFormat::folder;
  if (text == "coco") return DatasetFormat::coco;
  if (text == "webdataset") return DatasetFormat::webdataset;
  if (text == "yolo") return DatasetFormat::yolo;
  throw std::invalid_argument("--format '" + text + "' unknown (allowed folder, coco, webdataset, yolo)");
}

bool parse_missing_points(const std::string& text) {
  if (text == "null") return false;
  if (text == "zeros") return true;
  throw std::invalid_argument("--missing-points '" + text + "' unknown (allowed null, zeros)");
}

std::string to_string(DatasetFormat format) {
  switch (format) {
    case DatasetFormat::folder: return "folder";
    case DatasetFormat::coco: return "coco";
    case DatasetFormat::webdataset: return "webdataset";
    case DatasetFormat::yolo: return "yolo";
  }
  return "?";
}

std::unique_ptr<DatasetWriter> make_dataset_writer(const DatasetConfig& config, std::uint64_t samples_per_shard) {
  return make_writer(config, samples_per_shard, {});
}

DatasetRunStats write_dataset(const DatasetConfig& config, const SourceFactory& factory, const RunHooks& hooks) {
  validate_config(config);
  const auto start = std::chrono::steady_clock::now();
  make_output_directory(config.out_dir);

  const std::optional<json> existing = read_manifest(config.out_dir);
  std::uint64_t per_shard = config.samples_per_shard;
  if (config.format == DatasetFormat::webdataset && per_shard == 0) {
    if (existing && existing->contains("samples_per_shard") && (*existing)["samples_per_shard"].is_number_unsigned())
      per_shard = (*existing)["samples_per_shard"].get<std::uint64_t>();
    else
      per_shard = derive_samples_per_shard(config, factory);
  }
  const json wanted = manifest(config, per_shard);
  if (existing) {
    const std::string where = (config.out_dir / "dataset.json").string();
    // An argument that differs is named; a scene or version that differs, by both identities.
    const auto first_difference = [&](bool arguments) -> std::string {
      for (const auto& [key, value] : wanted.items()) {
        const bool identity = key == "identity" || key == "scene_hash" || key == "lfsim_version";
        if (arguments == (identity || key == "provenance")) continue;
        if (!existing->contains(key) || (*existing)[key] != value)
          return key + " = " + (existing->contains(key) ? (*existing)[key].dump() : "(absent)") + ", this run " +
                 value.dump();
      }
      return "";
    };
    const auto refuse = [&](const std::string& diff) {
      throw std::invalid_argument(where + ": directory holds a dataset made with other arguments (" + diff +
                                  "); use the same arguments to resume, or another --out");
    };
    if (const std::string diff = first_difference(true); !diff.empty()) refuse(diff);
    if (!existing->contains("identity") || (*existing)["identity"] != wanted["identity"])
      throw std::invalid_argument(where + ": directory holds dataset " + describe_identity(*existing) +
                                  ", this run makes " + describe_identity(wanted) +
                                  " (another scene, --set or lfsim version); use the same ones to resume, or "
                                  "another --out");
    if (const std::string diff = first_difference(false); !diff.empty()) refuse(diff);
  } else {
    write_json_atomic(config.out_dir / "dataset.json", wanted, std::to_string(config.shard.index), config.fsync);
  }

  const std::string identity = wanted["identity"].get<std::string>();
  auto writer = make_writer(config, per_shard, hooks);
  const std::vector<std::uint64_t> todo = writer->pending();
  DatasetRunStats stats;
  {
    std::uint64_t mine_total = 0;
    if (config.format == DatasetFormat::webdataset) {
      for (std::uint64_t i = 0; i < config.count; ++i) mine_total += mine(i / per_shard, config.shard);
    } else {
      mine_total = (config.count - config.shard.index + config.shard.count - 1) / config.shard.count;
    }
    stats.skipped = mine_total - todo.size();
  }

  const unsigned jobs = config.jobs ? config.jobs : std::max(1u, std::thread::hardware_concurrency());
  const std::size_t window = 4 * static_cast<std::size_t>(jobs) + 4;  // samples in flight, bounds memory
  std::vector<std::optional<EncodedSample>> ring(window);
  std::mutex mutex;
  std::condition_variable ready_cv, space_cv;
  std::size_t next = 0, written = 0;
  bool stop = false;
  std::exception_ptr error;

  auto worker = [&] {
    try {
      auto source = factory();
      for (;;) {
        std::size_t p;
        {
          std::unique_lock lock(mutex);
          space_cv.wait(lock, [&] { return stop || next >= todo.size() || next < written + window; });
          if (stop || next >= todo.size()) return;
          p = next++;
        }
        EncodedSample e = encode_sample(*source, todo[p], config, identity);
        std::lock_guard lock(mutex);
        ring[p % window] = std::move(e);
        ready_cv.notify_all();
      }
    } catch (...) {
      std::lock_guard lock(mutex);
      if (!error) error = std::current_exception();
      stop = true;
      ready_cv.notify_all();
      space_cv.notify_all();
    }
  };

  io::ProgressBar bar(config.progress, todo.size());
  std::vector<std::thread> threads;
  if (!todo.empty())
    for (unsigned t = 0; t < std::min<std::size_t>(jobs, todo.size()); ++t) threads.emplace_back(worker);
  auto stop_all = [&] {
    {
      std::lock_guard lock(mutex);
      stop = true;
    }
    space_cv.notify_all();
    for (auto& t : threads) t.join();
  };
  try {
    for (std::size_t p = 0; p < todo.size(); ++p) {
      EncodedSample e;
      {
        std::unique_lock lock(mutex);
        ready_cv.wait(lock, [&] { return error || ring[p % window].has_value(); });
        if (error) break;
        e = std::move(*ring[p % window]);
        ring[p % window].reset();
      }
      writer->write(e);
      {
        std::lock_guard lock(mutex);
        ++written;
      }
      space_cv.notify_all();
      bar.update(p + 1);
    }
  } catch (...) {
    stop_all();
    throw;
  }
  stop_all();
  if (error) std::rethrow_exception(error);
  writer->finish();
  bar.finish();
  stats.written = todo.size();
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

DatasetMergeReport merge_dataset(const fs::path& dir, std::uint64_t run_shards) {
  if (run_shards < 1 || run_shards > core::kMaxShards)
    throw std::invalid_argument("--shards " + std::to_string(run_shards) + " out of range (allowed 1.." +
                                std::to_string(core::kMaxShards) + ")");
  const std::optional<json> m = read_manifest(dir);
  if (!m) throw std::invalid_argument(dir.string() + ": no dataset.json (not a dataset, or no run shard has started)");
  const std::string where = (dir / "dataset.json").string();
  DatasetConfig c;
  c.out_dir = dir;
  std::uint64_t per_shard = 0;
  try {
    c.format = parse_dataset_format(m->at("format").get<std::string>());
    c.count = m->at("count").get<std::uint64_t>();
    c.encoding.codec = parse_image_codec(m->at("image_format").get<std::string>());
    if (c.format == DatasetFormat::webdataset) {
      c.shard_name = m->at("shard_name").get<std::string>();
      per_shard = m->at("samples_per_shard").get<std::uint64_t>();
    }
  } catch (const json::exception& e) {
    throw std::invalid_argument(where + ": " + e.what());
  }
  if (c.count == 0 || c.count > kMaxCount || (c.format == DatasetFormat::webdataset && per_shard == 0))
    throw std::invalid_argument(where + ": count or samples_per_shard out of range");

  DatasetMergeReport report;
  std::map<std::uint64_t, std::vector<std::uint64_t>> missing;
  const std::string ext = image_extension(c.encoding.codec);
  if (c.format == DatasetFormat::webdataset) {
    report.unit = "tar shard";
    for (std::uint64_t j = 0; j * per_shard < c.count; ++j)
      if (!fs::exists(dir / tar_name(c.shard_name, j))) missing[j % run_shards].push_back(j);
  } else {
    report.unit = "sample";
    const auto complete = [&](const char* sub, const std::string& e) {
      std::set<std::uint64_t> found;
      std::error_code ec;
      for (fs::directory_iterator it(dir / sub, ec), end; !ec && it != end; it.increment(ec))
        if (auto i = detail::parse_sample_name(it->path().filename().string(), e)) found.insert(*i);
      return found;
    };
    const std::set<std::uint64_t> images = complete("images", ext), labels = complete("labels", "json");
    for (std::uint64_t i = 0; i < c.count; ++i)
      if (!images.count(i) || !labels.count(i)) missing[i % run_shards].push_back(i);
  }
  report.missing.assign(missing.begin(), missing.end());
  if (report.missing.empty()) make_writer(c, per_shard, {})->finish();
  return report;
}

}  // namespace lfsim::sim::dataset

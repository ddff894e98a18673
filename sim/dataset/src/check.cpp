#include "lfsim/sim/dataset/check.hpp"

#include "fs_util.hpp"
#include "lfsim/sim/dataset/coco.hpp"
#include "lfsim/sim/dataset/label_schema.hpp"
#include "lfsim/sim/dataset/tar.hpp"
#include "lfsim/vision/image_file.hpp"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <system_error>

namespace lfsim::sim::dataset {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The container that a file's first bytes announce: "png", "jpg", or "" for neither.
const char* image_container(const std::vector<std::uint8_t>& b) {
  static constexpr std::uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (b.size() >= 8 && std::equal(kPng, kPng + 8, b.begin())) return "png";
  if (b.size() >= 3 && b[0] == 0xff && b[1] == 0xd8 && b[2] == 0xff) return "jpg";
  return "";
}

constexpr std::size_t kMaxMissingListed = 20;  // then one summary line

class Checker {
 public:
  Checker(const fs::path& dir, const SampleVisitor& visit) : dir_(dir), visit_(visit) {}

  CheckReport run() {
    if (!fs::is_directory(dir_)) throw std::invalid_argument(dir_.string() + ": not a directory");
    read_manifest();
    detect_format();
    find_leftovers();
    if (report_.format == DatasetFormat::webdataset)
      check_webdataset();
    else
      check_folder();
    return std::move(report_);
  }

 private:
  std::string rel(const fs::path& p) const { return fs::relative(p, dir_).string(); }
  void problem(const fs::path& p, const std::string& what) { report_.problems.push_back(p.string() + ": " + what); }

  void read_manifest() {
    const fs::path p = dir_ / "dataset.json";
    if (!fs::exists(p)) {
      problem(p, "missing (lfsim dataset writes it first; count and seed cannot be checked)");
      return;
    }
    try {
      const auto bytes = detail::read_file(p);
      manifest_ = json::parse(bytes.begin(), bytes.end());
    } catch (const std::exception& e) {
      problem(p, std::string("not valid JSON: ") + e.what());
      return;
    }
    auto need = [&](const char* key, auto pred, const char* what) {
      if (!manifest_->contains(key) || !pred((*manifest_)[key])) {
        problem(p, std::string(key) + ": missing or not " + what);
        return false;
      }
      return true;
    };
    auto is_uint = [](const json& j) { return j.is_number_unsigned(); };
    auto is_str = [](const json& j) { return j.is_string(); };
    if (need("lfsim_dataset", is_uint, "a format version")) {
      const std::uint64_t v = (*manifest_)["lfsim_dataset"].get<std::uint64_t>();
      if (v < 1 || v > static_cast<std::uint64_t>(kDatasetVersion)) {
        problem(p, "lfsim_dataset: format version " + std::to_string(v) + " unknown (this lfsim reads 1.." +
                       std::to_string(kDatasetVersion) + ")");
      } else {
        version_ = static_cast<int>(v);
      }
    }
    if (need("count", is_uint, "a non-negative integer")) count_ = (*manifest_)["count"].get<std::uint64_t>();
    if (need("seed", is_uint, "a non-negative integer")) seed_ = (*manifest_)["seed"].get<std::uint64_t>();
    // Datasets written before identities were recorded have none; nothing to compare then.
    if (manifest_->contains("identity") && need("identity", is_str, "a string"))
      identity_ = (*manifest_)["identity"].get<std::string>();
    if (need("format", is_str, "a string")) {
      try {
        format_ = parse_dataset_format((*manifest_)["format"].get<std::string>());
      } catch (const std::invalid_argument& e) {
        problem(p, e.what());
      }
    }
    if (need("image_format", is_str, "a string")) {
      const std::string f = (*manifest_)["image_format"].get<std::string>();
      if (f == "png" || f == "jpg")
        image_ext_ = f;
      else
        problem(p, "image_format '" + f + "' unknown (allowed png, jpg)");
    }
    if (format_ == DatasetFormat::webdataset) {
      if (need("shard_name", is_str, "a string")) shard_name_ = (*manifest_)["shard_name"].get<std::string>();
      if (need("samples_per_shard", is_uint, "a positive integer"))
        per_shard_ = (*manifest_)["samples_per_shard"].get<std::uint64_t>();
      if (per_shard_ && *per_shard_ == 0) problem(p, "samples_per_shard: must be positive");
    }
  }

  void detect_format() {
    if (format_) {
      report_.format = *format_;
      return;
    }
    bool tars = false;
    for (const auto& e : fs::directory_iterator(dir_)) {
      const std::string n = e.path().filename().string();
      tars = tars || n.ends_with(".tar") || n.ends_with(".tar.part");
    }
    if (tars)
      report_.format = DatasetFormat::webdataset;
    else if (fs::exists(dir_ / "dataset.yaml"))
      report_.format = DatasetFormat::yolo;
    else if (fs::exists(dir_ / "annotations.json"))
      report_.format = DatasetFormat::coco;
    else if (fs::exists(dir_ / "index.jsonl") || fs::is_directory(dir_ / "labels"))
      report_.format = DatasetFormat::folder;
    else
      throw std::invalid_argument(dir_.string() + ": no dataset found (no dataset.json, *.tar, annotations.json or labels/)");
  }

  void find_leftovers() {
    for (const auto& e : fs::recursive_directory_iterator(dir_)) {
      const std::string n = e.path().filename().string();
      if (n.ends_with(".tmp") || n.ends_with(".part"))
        problem(e.path(), "leftover temporary file of an interrupted run (rerun lfsim dataset with the same arguments)");
    }
  }

  // Decodes and validates one sample; `key` is its index from the file or member name.
  void check_sample(std::uint64_t key, const std::vector<std::uint8_t>& image, const std::string& image_where,
                    const std::vector<std::uint8_t>& label_bytes, const std::string& label_where,
                    json* labels_out = nullptr) {
    const std::size_t problems_before = report_.problems.size();
    // The bytes must be what the name says (a decoder would read JPEG bytes in a .png).
    const std::string named = image_where.substr(image_where.rfind('.') + 1);
    const char* actual = image_container(image);
    if (named != actual)
      report_.problems.push_back(image_where + ": the bytes are " +
                                 (*actual ? std::string(*actual == 'p' ? "PNG" : "JPEG") : "neither PNG nor JPEG") +
                                 ", the name says " + named);
    cv::Mat decoded;
    try {
      decoded = vision::decode_image(image, image_where);  // silent, unlike cv::imdecode
    } catch (const std::invalid_argument& e) {
      report_.problems.push_back(image_where + ": image does not decode (" +
                                 std::string(e.what()).substr(image_where.size() + 2) + ")");
    }
    if (!decoded.empty() && !vision::is_8bit_rgb(image))
      report_.problems.push_back(image_where + ": image is not 8-bit with 3 channels");

    json labels;
    try {
      labels = json::parse(label_bytes.begin(), label_bytes.end());
    } catch (const json::exception& e) {
      report_.problems.push_back(label_where + ": not valid JSON (" + e.what() + ")");
      return;
    }
    const auto problems = validate_labels(labels, version_);
    for (const auto& p : problems) report_.problems.push_back(label_where + ": " + p);
    if (!problems.empty()) return;
    if (labels["index"].get<std::uint64_t>() != key)
      report_.problems.push_back(label_where + ": index " + labels["index"].dump() + " differs from its name (" +
                                 sample_key(key) + ")");
    if (seed_ && labels["seed"].get<std::uint64_t>() != *seed_)
      report_.problems.push_back(label_where + ": seed " + labels["seed"].dump() + " differs from dataset.json's " +
                                 std::to_string(*seed_));
    if (identity_) {
      // Each run shard stamps its own identity: a mismatch is a part made from another
      // scene, option or version (a resume or shard that the writer would have refused, or
      // files copied in from another dataset).
      if (!labels.contains("dataset_identity"))
        report_.problems.push_back(label_where + ": no dataset_identity (dataset.json's is " + *identity_ +
                                   "): a sample of another dataset");
      else if (labels["dataset_identity"] != *identity_)
        report_.problems.push_back(label_where + ": dataset_identity " + labels["dataset_identity"].get<std::string>() +
                                   " differs from dataset.json's " + *identity_ +
                                   ": made from another scene, option or lfsim version (a mixed dataset)");
    }
    const int w = labels["camera"]["width"].get<int>(), h = labels["camera"]["height"].get<int>();
    if (!decoded.empty() && (decoded.cols != w || decoded.rows != h))
      report_.problems.push_back(image_where + ": image is " + std::to_string(decoded.cols) + "x" +
                                 std::to_string(decoded.rows) + ", labels say " + std::to_string(w) + "x" +
                                 std::to_string(h));
    if (visit_ && !decoded.empty() && report_.problems.size() == problems_before)
      visit_(key, decoded, labels, label_where);
    if (labels_out) *labels_out = std::move(labels);
  }

  void check_count(const std::set<std::uint64_t>& found, const std::string& what) {
    report_.samples = found.size();
    if (!count_) return;
    std::size_t missing = 0;
    for (std::uint64_t i = 0; i < *count_; ++i) {
      if (found.count(i)) continue;
      if (missing++ < kMaxMissingListed) problem(dir_, what + " " + sample_key(i) + " missing");
    }
    if (missing > kMaxMissingListed)
      problem(dir_, std::to_string(missing - kMaxMissingListed) + " more samples missing");
    if (missing) problem(dir_, std::to_string(found.size()) + " samples found, dataset.json says " + std::to_string(*count_));
    for (std::uint64_t i : found)
      if (i >= *count_) problem(dir_, what + " " + sample_key(i) + " beyond dataset.json's count " + std::to_string(*count_));
  }

  // ---- folder and coco -----------------------------------------------------------

  void check_folder() {
    const fs::path images_dir = dir_ / "images", labels_dir = dir_ / "labels";
    std::map<std::uint64_t, fs::path> images, labels, texts;
    if (!fs::is_directory(images_dir)) problem(images_dir, "missing");
    if (!fs::is_directory(labels_dir)) problem(labels_dir, "missing");
    if (fs::is_directory(images_dir))
      for (const auto& e : fs::directory_iterator(images_dir)) {
        const std::string n = e.path().filename().string();
        if (n.ends_with(".tmp")) continue;
        std::optional<std::uint64_t> i = detail::parse_sample_name(n, "png");
        if (!i) i = detail::parse_sample_name(n, "jpg");
        if (!i) {
          problem(e.path(), "unexpected file (images are %09d.png or %09d.jpg)");
          continue;
        }
        if (image_ext_ && !n.ends_with("." + *image_ext_))
          problem(e.path(), "image format differs from dataset.json's " + *image_ext_);
        if (auto [it, fresh] = images.emplace(*i, e.path()); !fresh)
          problem(e.path(), "duplicate sample " + sample_key(*i) + " (also " + rel(it->second) + ")");
      }
    if (fs::is_directory(labels_dir))
      for (const auto& e : fs::directory_iterator(labels_dir)) {
        const std::string n = e.path().filename().string();
        if (n.ends_with(".tmp")) continue;
        const auto i = detail::parse_sample_name(n, "json");
        if (!i && report_.format == DatasetFormat::yolo) {
          if (const auto t = detail::parse_sample_name(n, "txt")) {
            texts.emplace(*t, e.path());
            continue;
          }
        }
        if (!i) {
          problem(e.path(), "unexpected file (labels are %09d.json)");
          continue;
        }
        labels.emplace(*i, e.path());
      }

    std::set<std::uint64_t> complete;
    std::vector<std::pair<std::string, json>> coco_samples;
    for (const auto& [i, image] : images) {
      auto l = labels.find(i);
      if (l == labels.end()) {
        problem(image, "has no label file labels/" + sample_key(i) + ".json");
        continue;
      }
      complete.insert(i);
      json parsed;
      std::vector<std::uint8_t> image_bytes, label_bytes;
      // Either file may be unreadable (a directory in its place, a permission): name the one.
      const std::filesystem::path* reading = &image;
      try {
        image_bytes = detail::read_file(image);
        reading = &l->second;
        label_bytes = detail::read_file(l->second);
      } catch (const std::system_error& e) {
        problem(*reading, "cannot read: " + e.code().message());
        continue;
      } catch (const std::exception& e) {
        problem(*reading, e.what());
        continue;
      }
      check_sample(i, image_bytes, image.string(), label_bytes, l->second.string(), &parsed);
      if (report_.format == DatasetFormat::yolo && !parsed.is_null()) check_yolo_label(i, texts, parsed);
      if (!parsed.is_null()) coco_samples.emplace_back(image.filename().string(), std::move(parsed));
    }
    for (const auto& [i, text] : texts)
      if (!images.count(i)) problem(text, "has no image images/" + sample_key(i) + ".*");
    for (const auto& [i, label] : labels)
      if (!images.count(i)) problem(label, "has no image images/" + sample_key(i) + ".*");
    check_count(complete, "sample");

    if (report_.format == DatasetFormat::coco) {
      check_annotations(complete, coco_samples);
    } else {
      check_index(complete);
      if (report_.format == DatasetFormat::yolo) check_yolo_yaml(coco_samples);
    }
  }

  // The YOLO label file must be what the JSON label gives (a stale or foreign file differs).
  void check_yolo_label(std::uint64_t i, const std::map<std::uint64_t, fs::path>& texts, const json& labels) {
    const auto t = texts.find(i);
    if (t == texts.end()) {
      problem(dir_ / "labels" / (sample_key(i) + ".txt"), "missing (yolo label of sample " + sample_key(i) + ")");
      return;
    }
    try {
      const auto bytes = detail::read_file(t->second);
      if (std::string(bytes.begin(), bytes.end()) != yolo_label_text(labels))
        problem(t->second, "differs from what labels/" + sample_key(i) + ".json gives");
    } catch (const std::exception& e) {
      problem(t->second, std::string("cannot read: ") + e.what());
    }
  }

  // The YAML of the samples' one kind (kpt_shape, names).
  void check_yolo_yaml(const std::vector<std::pair<std::string, json>>& samples) {
    const fs::path p = dir_ / "dataset.yaml";
    if (!fs::exists(p)) {
      problem(p, "missing");
      return;
    }
    std::vector<std::pair<std::uint64_t, MarkerKind>> kinds;
    for (const auto& [file, labels] : samples) kinds.emplace_back(labels["index"].get<std::uint64_t>(), marker_kind(labels));
    MarkerKind kind = MarkerKind::checker;
    try {
      kind = yolo_kind(kinds);
    } catch (const std::runtime_error& e) {
      problem(p, e.what());
      return;
    }
    const auto bytes = detail::read_file(p);
    if (std::string(bytes.begin(), bytes.end()) != yolo_dataset_yaml(kind))
      problem(p, "differs from the YOLO dataset YAML lfsim writes (rerun lfsim dataset)");
  }

  void check_index(const std::set<std::uint64_t>& complete) {
    const fs::path p = dir_ / "index.jsonl";
    if (!fs::exists(p)) {
      problem(p, "missing");
      return;
    }
    const auto bytes = detail::read_file(p);
    std::set<std::uint64_t> listed;
    std::size_t line_no = 0, begin = 0;
    std::optional<std::uint64_t> prev;
    const std::string text(bytes.begin(), bytes.end());
    while (begin < text.size()) {
      std::size_t end = text.find('\n', begin);
      if (end == std::string::npos) end = text.size();
      ++line_no;
      const std::string where = p.string() + ":" + std::to_string(line_no);
      const std::string line = text.substr(begin, end - begin);
      begin = end + 1;
      json j;
      try {
        j = json::parse(line);
      } catch (const json::exception&) {
        report_.problems.push_back(where + ": not valid JSON");
        continue;
      }
      if (!j.is_object() || !j.contains("index") || !j["index"].is_number_unsigned() || !j.contains("image") ||
          !j["image"].is_string() || !j.contains("labels") || !j["labels"].is_string()) {
        report_.problems.push_back(where + ": needs index (integer), image and labels (paths)");
        continue;
      }
      const auto i = j["index"].get<std::uint64_t>();
      const std::string key = sample_key(i);
      if (!listed.insert(i).second) report_.problems.push_back(where + ": duplicate index " + key);
      if (prev && i <= *prev) report_.problems.push_back(where + ": index " + key + " out of order");
      prev = i;
      if (!complete.count(i)) report_.problems.push_back(where + ": sample " + key + " is not on disk");
      if (j["labels"] != "labels/" + key + ".json" || !j["image"].get<std::string>().starts_with("images/" + key + "."))
        report_.problems.push_back(where + ": paths do not match index " + key);
    }
    for (std::uint64_t i : complete)
      if (!listed.count(i)) problem(p, "does not list sample " + sample_key(i) + " (stale: rerun lfsim dataset)");
  }

  void check_annotations(const std::set<std::uint64_t>& complete,
                         const std::vector<std::pair<std::string, json>>& samples) {
    const fs::path p = dir_ / "annotations.json";
    if (!fs::exists(p)) {
      problem(p, "missing");
      return;
    }
    json coco;
    try {
      const auto bytes = detail::read_file(p);
      coco = json::parse(bytes.begin(), bytes.end());
    } catch (const std::exception& e) {
      problem(p, std::string("not valid JSON: ") + e.what());
      return;
    }
    for (const char* key : {"images", "annotations", "categories"})
      if (!coco.contains(key) || !coco[key].is_array()) {
        problem(p, std::string(key) + ": missing or not an array");
        return;
      }
    std::set<std::uint64_t> image_ids, ann_ids;
    for (const auto& im : coco["images"]) {
      if (!im.is_object() || !im.contains("id") || !im["id"].is_number_unsigned() || !im.contains("file_name") ||
          !im["file_name"].is_string()) {
        problem(p, "images: entry without id or file_name: " + im.dump().substr(0, 80));
        continue;
      }
      const auto id = im["id"].get<std::uint64_t>();
      if (!image_ids.insert(id).second) problem(p, "images: duplicate id " + std::to_string(id));
      if (!complete.count(id)) problem(p, "images: id " + std::to_string(id) + " has no sample on disk");
      if (!fs::exists(dir_ / "images" / im["file_name"].get<std::string>()))
        problem(p, "images: file_name " + im["file_name"].get<std::string>() + " not in images/");
    }
    for (std::uint64_t i : complete)
      if (!image_ids.count(i)) problem(p, "images: no entry for sample " + sample_key(i) + " (stale: rerun lfsim dataset)");
    for (const auto& a : coco["annotations"]) {
      if (!a.is_object() || !a.contains("id") || !a["id"].is_number_unsigned() || !a.contains("image_id") ||
          !a["image_id"].is_number_unsigned() || !a.contains("keypoints") || !a["keypoints"].is_array() ||
          !(a["keypoints"].size() == 3 * kKeypoints || a["keypoints"].size() == 3 * kTagKeypoints) ||
          !a.contains("bbox") || !Validator4(a["bbox"])) {
        problem(p, "annotations: malformed entry (needs id, image_id, bbox [4], keypoints [27] or [15]): " +
                       a.dump().substr(0, 80));
        continue;
      }
      const auto id = a["id"].get<std::uint64_t>();
      if (!ann_ids.insert(id).second) problem(p, "annotations: duplicate id " + std::to_string(id));
      if (!image_ids.count(a["image_id"].get<std::uint64_t>()))
        problem(p, "annotations: id " + std::to_string(id) + " refers to unknown image_id " + a["image_id"].dump());
    }
    if (report_.problems.empty() && coco != build_coco(samples))
      problem(p, "does not match the label files (stale or edited: rerun lfsim dataset)");
  }

  static bool Validator4(const json& b) {
    if (!b.is_array() || b.size() != 4) return false;
    for (const auto& e : b)
      if (!e.is_number()) return false;
    return true;
  }

  // ---- webdataset ----------------------------------------------------------------

  void check_webdataset() {
    struct Found {
      fs::path shard;
      std::uint64_t shard_no;
    };
    std::map<std::uint64_t, Found> keys;  // sample index -> where
    std::vector<std::pair<std::uint64_t, fs::path>> shards;
    for (const auto& e : fs::directory_iterator(dir_)) {
      const std::string n = e.path().filename().string();
      if (!n.ends_with(".tar")) continue;
      // NAME-%06d.tar
      const auto dash = n.rfind('-');
      const std::string digits = dash == std::string::npos ? "" : n.substr(dash + 1, n.size() - dash - 5);
      if (dash == std::string::npos || digits.size() != 6 || digits.find_first_not_of("0123456789") != std::string::npos ||
          (shard_name_ && n.substr(0, dash) != *shard_name_)) {
        problem(e.path(), "unexpected file (shards are " + shard_name_.value_or("NAME") + "-%06d.tar)");
        continue;
      }
      shards.emplace_back(std::stoull(digits), e.path());
    }
    std::sort(shards.begin(), shards.end());
    if (shards.empty()) problem(dir_, "no tar shards");

    for (const auto& [shard_no, path] : shards) {
      std::vector<std::string> tar_problems;
      const auto members = read_tar_index(path, tar_problems);
      for (const auto& tp : tar_problems) problem(path, tp);
      std::set<std::string> closed;  // keys whose members ended (adjacency)
      std::size_t m = 0;
      while (m < members.size()) {
        const std::string& name = members[m].name;
        const auto dot = name.find('.');
        const std::string key = name.substr(0, dot);
        const std::string where = path.string() + ":" + name;
        std::size_t end = m;
        while (end < members.size() && members[end].name.substr(0, members[end].name.find('.')) == key) ++end;
        if (!closed.insert(key).second) report_.problems.push_back(where + ": members of key " + key + " not adjacent");
        std::optional<std::uint64_t> index;
        if (dot == 9 && key.find_first_not_of("0123456789") == std::string::npos) index = std::stoull(key);
        if (!index) {
          report_.problems.push_back(where + ": key '" + key + "' is not a 9-digit sample index");
          m = end;
          continue;
        }
        const TarMember *image = nullptr, *label = nullptr;
        for (std::size_t k = m; k < end; ++k) {
          const TarMember& mem = members[k];
          const std::string ext = mem.name.substr(mem.name.find('.') + 1);
          const std::string mw = path.string() + ":" + mem.name;
          if (mem.type != '0') report_.problems.push_back(mw + ": not a regular file");
          if (ext == "json") {
            if (label) report_.problems.push_back(mw + ": second label member for key " + key);
            label = &mem;
          } else if (ext == "png" || ext == "jpg") {
            if (image) report_.problems.push_back(mw + ": second image member for key " + key);
            if (image_ext_ && ext != *image_ext_)
              report_.problems.push_back(mw + ": image format differs from dataset.json's " + *image_ext_);
            image = &mem;
          } else {
            report_.problems.push_back(mw + ": unexpected member (samples have .png or .jpg and .json)");
          }
        }
        m = end;
        if (!image || !label) {
          report_.problems.push_back(where + ": sample " + key + " lacks its " + (image ? ".json" : "image") + " member");
          continue;
        }
        if (auto [it, fresh] = keys.emplace(*index, Found{path, shard_no}); !fresh) {
          report_.problems.push_back(where + ": duplicate key " + key + " (also in " + rel(it->second.shard) + ")");
          continue;
        }
        if (per_shard_ && *per_shard_ > 0 && *index / *per_shard_ != shard_no)
          report_.problems.push_back(where + ": sample " + key + " belongs in shard " +
                                     std::to_string(*index / *per_shard_) + " (" + std::to_string(*per_shard_) +
                                     " samples per shard)");
        try {
          check_sample(*index, read_tar_member(path, *image), path.string() + ":" + image->name,
                       read_tar_member(path, *label), path.string() + ":" + label->name);
        } catch (const std::exception& e) {
          report_.problems.push_back(where + ": " + e.what());
        }
      }
    }
    std::set<std::uint64_t> found;
    for (const auto& [i, f] : keys) found.insert(i);
    check_count(found, "sample");
  }

  fs::path dir_;
  const SampleVisitor& visit_;
  CheckReport report_;
  std::optional<json> manifest_;
  int version_ = kDatasetVersion;  // of the labels: the manifest's lfsim_dataset
  std::optional<DatasetFormat> format_;
  std::optional<std::uint64_t> count_, seed_, per_shard_;
  std::optional<std::string> identity_;  // dataset.json's identity
  std::optional<std::string> image_ext_, shard_name_;
};

}  // namespace

CheckReport check_dataset(const std::filesystem::path& dir) { return Checker(dir, SampleVisitor{}).run(); }

CheckReport check_dataset(const std::filesystem::path& dir, const SampleVisitor& visit) {
  return Checker(dir, visit).run();
}

}  // namespace lfsim::sim::dataset

// Dataset writers: layout and contents of each format, determinism, run sharding,
// resume after an interrupted run, and readability of the tar shards by the system tar.
#include "dataset_test_util.hpp"

#include "lfsim/sim/dataset/check.hpp"
#include "lfsim/sim/dataset/coco.hpp"
#include "lfsim/sim/dataset/label_schema.hpp"
#include "lfsim/sim/dataset/tar.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <sstream>
#include <thread>

namespace {

using namespace lfsim::test;
using nlohmann::json;
using ds::DatasetFormat;

constexpr std::uint64_t kCount = 10;  // with 4 samples per tar: shards of 4, 4, 2

json read_json(const fs::path& p) { return json::parse(read_text(p)); }

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST(DatasetWriter, FolderLayoutHoldsEverySampleLosslesslyWithIndexAndSeed) {
  ScratchDir dir;
  auto c = config_for(dir.path(), DatasetFormat::folder, kCount);
  const auto stats = ds::write_dataset(c, synthetic_factory(c.seed));
  EXPECT_EQ(stats.written, kCount);
  EXPECT_EQ(stats.skipped, 0u);

  ds::SyntheticSampleSource reference(small_frames(), c.seed);
  const auto index = lines(read_text(dir / "index.jsonl"));
  ASSERT_EQ(index.size(), kCount);
  for (std::uint64_t i = 0; i < kCount; ++i) {
    SCOPED_TRACE(i);
    const std::string key = ds::sample_key(i);
    const json line = json::parse(index[i]);
    EXPECT_EQ(line["index"], i);
    EXPECT_EQ(line["image"], "images/" + key + ".png");
    EXPECT_EQ(line["labels"], "labels/" + key + ".json");
    const json labels = read_json(dir / ("labels/" + key + ".json"));
    EXPECT_TRUE(ds::validate_labels(labels).empty());
    EXPECT_EQ(labels["index"], i);
    EXPECT_EQ(labels["seed"], c.seed);
    const ds::Sample expected = reference.make(i);
    EXPECT_EQ(labels["identifier"], expected.labels["identifier"]);
    const cv::Mat image = cv::imread((dir / ("images/" + key + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(image.empty());
    EXPECT_EQ(cv::norm(image, expected.image, cv::NORM_INF), 0.0);
  }
  const json manifest = read_json(dir / "dataset.json");
  EXPECT_EQ(manifest["format"], "folder");
  EXPECT_EQ(manifest["count"], kCount);
  EXPECT_EQ(manifest["seed"], c.seed);
  EXPECT_TRUE(ds::check_dataset(dir.path()).problems.empty());
}

TEST(DatasetWriter, JpegOptionWritesJpgFiles) {
  ScratchDir dir;
  auto c = config_for(dir.path(), DatasetFormat::folder, 3);
  c.encoding.codec = ds::ImageCodec::jpeg;
  c.encoding.jpeg_quality = 80;
  ds::write_dataset(c, synthetic_factory(c.seed));
  for (std::uint64_t i = 0; i < 3; ++i) {
    const cv::Mat m = cv::imread((dir / ("images/" + ds::sample_key(i) + ".jpg")).string());
    EXPECT_EQ(m.size(), cv::Size(96, 72));
  }
  EXPECT_TRUE(ds::check_dataset(dir.path()).problems.empty());
}

TEST(DatasetWriter, CocoHasKeypointsBboxAndNegatives) {
  ScratchDir dir;
  auto c = config_for(dir.path(), DatasetFormat::coco, kCount);
  ds::write_dataset(c, synthetic_factory(c.seed));
  const json coco = read_json(dir / "annotations.json");

  ASSERT_EQ(coco["categories"].size(), 1u);
  const json& cat = coco["categories"][0];
  EXPECT_EQ(cat["name"], "identifier");
  EXPECT_EQ(cat["keypoints"], json({"centre", "g00", "g01", "g02", "g10", "g11", "g12", "g20", "g21", "g22"}));
  EXPECT_EQ(cat["skeleton"].size(), 12u);  // 3 rows + 3 columns of 2 grid lines each
  for (const auto& edge : cat["skeleton"])
    for (const auto& k : edge) EXPECT_TRUE(k.get<int>() >= 2 && k.get<int>() <= 10);

  ASSERT_EQ(coco["images"].size(), kCount);
  ds::SyntheticSampleSource reference(small_frames(), c.seed);
  std::size_t visible = 0;
  std::map<std::uint64_t, json> by_image;
  for (const auto& a : coco["annotations"]) by_image[a["image_id"].get<std::uint64_t>()] = a;
  for (std::uint64_t i = 0; i < kCount; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(coco["images"][i]["id"], i);
    EXPECT_EQ(coco["images"][i]["file_name"], ds::sample_key(i) + ".png");
    EXPECT_TRUE(fs::exists(dir / ("images/" + ds::sample_key(i) + ".png")));
    const json id = reference.make(i).labels["identifier"];
    if (!id["visible"].get<bool>()) {
      EXPECT_EQ(by_image.count(i), 0u) << "negative sample must have no annotation";
      continue;
    }
    ++visible;
    ASSERT_EQ(by_image.count(i), 1u);
    const json& a = by_image[i];
    EXPECT_EQ(a["category_id"], 1);
    EXPECT_EQ(a["id"], i + 1);
    ASSERT_EQ(a["keypoints"].size(), 30u);
    // COCO measures from the pixel corner: x = u + 0.5 (docs/frames.md, coco.hpp).
    EXPECT_DOUBLE_EQ(a["keypoints"][0].get<double>(), id["centre_px"][0].get<double>() + 0.5);
    EXPECT_DOUBLE_EQ(a["keypoints"][1].get<double>(), id["centre_px"][1].get<double>() + 0.5);
    EXPECT_EQ(a["keypoints"][2], 2);
    EXPECT_EQ(a["num_keypoints"], 10);  // the synthetic checker lies wholly inside the image
    const double g00u = id["grid_px"][0][0].get<double>() + 0.5, g22v = id["grid_px"][8][1].get<double>() + 0.5;
    EXPECT_DOUBLE_EQ(a["bbox"][0].get<double>(), g00u);
    EXPECT_DOUBLE_EQ(a["bbox"][1].get<double>() + a["bbox"][3].get<double>(), g22v);
  }
  EXPECT_EQ(coco["annotations"].size(), visible);
  EXPECT_GT(visible, 0u);
  EXPECT_LT(visible, kCount);  // every 5th synthetic sample is a negative
  EXPECT_TRUE(ds::check_dataset(dir.path()).problems.empty());
}

TEST(DatasetWriter, CocoKeypointOutsideImageIsUnlabelledAndOccludedIsOne) {
  json labels = ds::SyntheticSampleSource(small_frames(), 1).make(0).labels;
  labels["index"] = 0;
  labels["seed"] = 1;
  labels["identifier"]["grid_px"][0] = {-3.0, 10.0};  // g00 left of the image
  labels["identifier"]["grid_occluded"] = {false, false, false, false, true, false, false, false, false};  // g11
  const json coco = ds::build_coco({{"000000000.png", labels}});
  const json& kp = coco["annotations"][0]["keypoints"];
  EXPECT_EQ(kp[3 * 1 + 2], 0);  // g00
  EXPECT_EQ(kp[3 * 1 + 0], 0.0);
  EXPECT_EQ(kp[3 * 5 + 2], 1);  // g11 occluded
  EXPECT_EQ(kp[3 * 0 + 2], 1);  // the centre is g11
  EXPECT_EQ(coco["annotations"][0]["num_keypoints"], 9);
  EXPECT_EQ(coco["annotations"][0]["bbox"][0], 0.0);  // clipped to the image
}

TEST(DatasetWriter, WebDatasetShardsHoldAdjacentMembersInIndexOrder) {
  ScratchDir dir;
  auto c = config_for(dir.path(), DatasetFormat::webdataset, kCount);
  ds::write_dataset(c, synthetic_factory(c.seed));
  std::vector<std::string> names;
  for (int j = 0; j < 3; ++j) {
    const fs::path tar = dir / ("shard-00000" + std::to_string(j) + ".tar");
    ASSERT_TRUE(fs::exists(tar));
    EXPECT_EQ(fs::file_size(tar) % ds::kTarRecord, 0u);
    std::vector<std::string> problems;
    for (const auto& m : ds::read_tar_index(tar, problems)) names.push_back(m.name);
    EXPECT_TRUE(problems.empty());
  }
  ASSERT_EQ(names.size(), 2 * kCount);
  for (std::uint64_t i = 0; i < kCount; ++i) {
    EXPECT_EQ(names[2 * i], ds::sample_key(i) + ".png");
    EXPECT_EQ(names[2 * i + 1], ds::sample_key(i) + ".json");
  }
  EXPECT_TRUE(ds::check_dataset(dir.path()).problems.empty());
}

TEST(DatasetWriter, WebDatasetShardIsReadableBySystemTar) {
  if (std::system("tar --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "no tar on PATH";
  ScratchDir dir;
  auto c = config_for(dir.path(), DatasetFormat::webdataset, 5);
  ds::write_dataset(c, synthetic_factory(c.seed));
  const fs::path tar = dir / "shard-000000.tar";
  const std::string list = (dir / "list.txt").string();
  ASSERT_EQ(std::system(("tar tf " + tar.string() + " > " + list).c_str()), 0);
  const auto listed = lines(read_text(list));
  ASSERT_EQ(listed.size(), 8u);
  EXPECT_EQ(listed[0], "000000000.png");
  EXPECT_EQ(listed[7], "000000003.json");

  const fs::path x = dir / "x";
  fs::create_directories(x);
  ASSERT_EQ(std::system(("tar xf " + tar.string() + " -C " + x.string()).c_str()), 0);
  std::vector<std::string> problems;
  for (const auto& m : ds::read_tar_index(tar, problems)) {
    const auto data = ds::read_tar_member(tar, m);
    EXPECT_EQ(read_text(x / m.name), std::string(data.begin(), data.end())) << m.name;
    EXPECT_EQ(fs::status(x / m.name).permissions() & fs::perms::all,
              fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read | fs::perms::others_read);
  }
}

TEST(DatasetWriter, SameArgumentsGiveIdenticalBytesWhateverTheJobCount) {
  for (auto format : {DatasetFormat::folder, DatasetFormat::coco, DatasetFormat::webdataset}) {
    SCOPED_TRACE(ds::to_string(format));
    ScratchDir a, b;
    auto ca = config_for(a / "d", format, kCount);
    auto cb = config_for(b / "d", format, kCount);
    ca.jobs = 1;
    cb.jobs = 3;
    ds::write_dataset(ca, synthetic_factory(ca.seed));
    ds::write_dataset(cb, synthetic_factory(cb.seed));
    EXPECT_EQ(tree(a / "d"), tree(b / "d"));
  }
}

TEST(DatasetWriter, RunShardsTogetherEqualTheUnshardedRun) {
  for (auto format : {DatasetFormat::folder, DatasetFormat::coco, DatasetFormat::webdataset}) {
    SCOPED_TRACE(ds::to_string(format));
    ScratchDir whole, split, same;
    auto c = config_for(whole / "d", format, kCount);
    ds::write_dataset(c, synthetic_factory(c.seed));
    const auto expected = tree(whole / "d");

    // Into separate directories: every per-sample file (or tar shard) appears in exactly
    // one of them, with the unsharded run's bytes.
    std::map<std::string, std::string> merged;
    for (std::uint64_t k = 0; k < 2; ++k) {
      auto ck = config_for(split / std::to_string(k), format, kCount);
      ck.shard = {k, 2};
      ds::write_dataset(ck, synthetic_factory(ck.seed));
      for (auto& [name, bytes] : tree(split / std::to_string(k))) {
        if (name == "dataset.json" || name == "index.jsonl" || name == "annotations.json") continue;
        EXPECT_TRUE(merged.emplace(name, bytes).second) << name << " made by both run shards";
      }
    }
    for (const auto& [name, bytes] : expected) {
      if (name == "dataset.json" || name == "index.jsonl" || name == "annotations.json") continue;
      ASSERT_TRUE(merged.count(name)) << name;
      EXPECT_TRUE(merged[name] == bytes) << name;
    }
    EXPECT_EQ(merged.size() + 1 + (format == DatasetFormat::webdataset ? 0 : 1), expected.size());

    // Into one directory: the whole dataset, index and annotations included.
    for (std::uint64_t k : {1u, 0u}) {
      auto ck = config_for(same / "d", format, kCount);
      ck.shard = {k, 2};
      ds::write_dataset(ck, synthetic_factory(ck.seed));
    }
    EXPECT_EQ(tree(same / "d"), expected);
  }
}

bool has_temporaries(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.ends_with(".tmp") || n.ends_with(".part")) return true;
  }
  return false;
}

TEST(DatasetWriter, InterruptedRunResumesToTheUninterruptedBytes) {
  for (auto format : {DatasetFormat::folder, DatasetFormat::coco, DatasetFormat::webdataset}) {
    for (std::uint64_t stop_at : {0u, 5u, 9u}) {
      SCOPED_TRACE(ds::to_string(format) + " stopped in sample " + std::to_string(stop_at));
      ScratchDir whole, resumed;
      auto c = config_for(whole / "d", format, kCount);
      ds::write_dataset(c, synthetic_factory(c.seed));

      auto cr = config_for(resumed / "d", format, kCount);
      ds::RunHooks hooks;
      hooks.abandon_after = stop_at;
      EXPECT_THROW(ds::write_dataset(cr, synthetic_factory(cr.seed), hooks), ds::RunAbandoned);
      EXPECT_TRUE(has_temporaries(resumed / "d"));
      EXPECT_FALSE(ds::check_dataset(resumed / "d").problems.empty());

      const auto stats = ds::write_dataset(cr, synthetic_factory(cr.seed));
      // Resume granularity: a sample (folder, coco) or a whole tar shard (webdataset).
      const std::uint64_t done_before = format == DatasetFormat::webdataset ? stop_at / 4 * 4 : stop_at;
      EXPECT_EQ(stats.skipped, done_before);
      EXPECT_EQ(stats.written, kCount - done_before);
      EXPECT_FALSE(has_temporaries(resumed / "d"));
      EXPECT_EQ(tree(resumed / "d"), tree(whole / "d"));
      EXPECT_TRUE(ds::check_dataset(resumed / "d").problems.empty());
    }
  }
}

TEST(DatasetWriter, RerunOfACompleteDatasetWritesNothing) {
  ScratchDir dir;
  auto c = config_for(dir.path(), DatasetFormat::webdataset, kCount);
  ds::write_dataset(c, synthetic_factory(c.seed));
  const auto before = tree(dir.path());
  const auto stats = ds::write_dataset(c, synthetic_factory(c.seed));
  EXPECT_EQ(stats.written, 0u);
  EXPECT_EQ(stats.skipped, kCount);
  EXPECT_EQ(tree(dir.path()), before);
}

TEST(DatasetWriter, RefusesToMixDatasetsMadeWithOtherArguments) {
  ScratchDir dir;
  auto c = config_for(dir.path(), DatasetFormat::folder, kCount);
  ds::write_dataset(c, synthetic_factory(c.seed));
  auto other = c;
  other.seed = 12;
  try {
    ds::write_dataset(other, synthetic_factory(other.seed));
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("seed"), std::string::npos) << e.what();
  }
  other = c;
  other.format = DatasetFormat::webdataset;
  EXPECT_THROW(ds::write_dataset(other, synthetic_factory(other.seed)), std::invalid_argument);
}

TEST(DatasetWriter, DerivedSamplesPerShardKeepsEveryTarWithinTheLimit) {
  ScratchDir dir;
  auto c = config_for(dir.path(), DatasetFormat::webdataset, 40);
  c.samples_per_shard = 0;
  c.max_shard_bytes = 1'000'000;  // a 96x72 sample is at most ~22 KB + labels
  ds::write_dataset(c, synthetic_factory(c.seed));
  const json manifest = read_json(dir / "dataset.json");
  const auto per_shard = manifest["samples_per_shard"].get<std::uint64_t>();
  EXPECT_GT(per_shard, 10u);
  EXPECT_LT(per_shard, 40u);
  std::uint64_t tars = 0;
  for (const auto& e : fs::directory_iterator(dir.path()))
    if (e.path().extension() == ".tar") {
      ++tars;
      EXPECT_LE(fs::file_size(e.path()), c.max_shard_bytes);
    }
  EXPECT_EQ(tars, (40 + per_shard - 1) / per_shard);
  EXPECT_TRUE(ds::check_dataset(dir.path()).problems.empty());
}

TEST(DatasetWriter, ShardOverTheSizeLimitFailsInsteadOfGrowing) {
  ScratchDir dir;
  auto c = config_for(dir.path(), DatasetFormat::webdataset, 100);
  c.samples_per_shard = 100;
  c.max_shard_bytes = 1'000'000;
  EXPECT_THROW(ds::write_dataset(c, synthetic_factory(c.seed)), std::runtime_error);
  EXPECT_FALSE(fs::exists(dir / "shard-000000.tar"));
}

class BadLabelsSource final : public ds::SampleSource {
 public:
  ds::Sample make(std::uint64_t index) override {
    ds::Sample s = ds::SyntheticSampleSource(small_frames(), 1).make(index);
    if (index == 3) s.labels["identifier"].erase("grid_px");
    return s;
  }
};

TEST(DatasetWriter, SourceWithBadLabelsFailsTheRunNamingSampleAndKey) {
  ScratchDir dir;
  auto c = config_for(dir.path(), DatasetFormat::folder, 6);
  try {
    ds::write_dataset(c, [] { return std::make_unique<BadLabelsSource>(); });
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("sample 3"), std::string::npos) << what;
    EXPECT_NE(what.find("identifier.grid_px"), std::string::npos) << what;
  }
  EXPECT_FALSE(fs::exists(dir / "labels/000000003.json"));
}

TEST(DatasetWriter, RejectsBadConfiguration) {
  ScratchDir dir;
  auto c = config_for(dir.path(), DatasetFormat::folder, 0);
  EXPECT_THROW(ds::write_dataset(c, synthetic_factory(1)), std::invalid_argument);
  c.count = 5;
  c.shard = {2, 2};
  EXPECT_THROW(ds::write_dataset(c, synthetic_factory(1)), std::invalid_argument);
  c.shard = {};
  c.shard_name = "a/b";
  EXPECT_THROW(ds::write_dataset(c, synthetic_factory(1)), std::invalid_argument);
  c.shard = {0, 10001};
  EXPECT_THROW(ds::write_dataset(c, synthetic_factory(1)), std::invalid_argument);
  c.shard = {};
  EXPECT_THROW(ds::parse_dataset_format("zip"), std::invalid_argument);
}

}  // namespace

namespace {

// A source slow enough that a kill lands in the middle of the run.
class SlowSource final : public ds::SampleSource {
 public:
  explicit SlowSource(std::uint64_t seed) : inner_(small_frames(), seed) {}
  ds::Sample make(std::uint64_t index) override {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    return inner_.make(index);
  }

 private:
  ds::SyntheticSampleSource inner_;
};

TEST(DatasetWriter, RunKilledWithSigkillResumesToTheUninterruptedBytes) {
  for (auto format : {DatasetFormat::folder, DatasetFormat::webdataset}) {
    SCOPED_TRACE(ds::to_string(format));
    constexpr std::uint64_t kSlowCount = 24;
    ScratchDir whole, killed;
    auto c = config_for(whole / "d", format, kSlowCount);
    ds::write_dataset(c, synthetic_factory(c.seed));

    auto ck = config_for(killed / "d", format, kSlowCount);
    const fs::path first_done = format == DatasetFormat::folder ? killed / "d/labels/000000004.json"
                                                                : killed / "d/shard-000000.tar";
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      ds::write_dataset(ck, [seed = ck.seed] { return std::make_unique<SlowSource>(seed); });
      ::_exit(0);
    }
    // Kill as soon as some samples are complete: the run is then part-way through.
    for (int i = 0; i < 2000 && !fs::exists(first_done); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the run finished before the kill; make SlowSource slower";

    const auto stats = ds::write_dataset(ck, synthetic_factory(ck.seed));
    EXPECT_GT(stats.skipped, 0u);
    EXPECT_GT(stats.written, 0u);
    EXPECT_EQ(tree(killed / "d"), tree(whole / "d"));
    EXPECT_TRUE(ds::check_dataset(killed / "d").problems.empty());
  }
}

}  // namespace

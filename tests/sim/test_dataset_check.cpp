// `lfsim dataset-check`: accepts sound datasets of each format and names each kind of
// damage with its file and exit code 1; bad usage exits 2.
#include "dataset_test_util.hpp"

#include "lfsim/sim/dataset/check.hpp"
#include "lfsim/sim/dataset/label_schema.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

namespace {

using namespace lfsim::test;
using nlohmann::json;
using ds::DatasetFormat;

constexpr std::uint64_t kCount = 6;

fs::path make(const ScratchDir& dir, DatasetFormat format) {
  const fs::path out = dir / "d";
  auto c = config_for(out, format, kCount);
  c.samples_per_shard = 3;
  ds::write_dataset(c, synthetic_factory(c.seed));
  return out;
}

CliResult check(const fs::path& dir) { return run_cli("dataset-check " + dir.string()); }

bool mentions(const CliResult& r, const std::string& text) { return r.out.find(text) != std::string::npos; }

TEST(DatasetCheck, AcceptsSoundDatasetsOfEveryFormat) {
  for (auto format : {DatasetFormat::folder, DatasetFormat::coco, DatasetFormat::webdataset}) {
    SCOPED_TRACE(ds::to_string(format));
    ScratchDir dir;
    const auto r = check(make(dir, format));
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(mentions(r, ds::to_string(format) + ", 6 samples, sound")) << r.out;
  }
}

TEST(DatasetCheck, DetectsTheFormatWithoutAManifestButReportsItMissing) {
  ScratchDir dir;
  const fs::path d = make(dir, DatasetFormat::coco);
  fs::remove(d / "dataset.json");
  const auto report = ds::check_dataset(d);
  EXPECT_EQ(report.format, DatasetFormat::coco);
  ASSERT_EQ(report.problems.size(), 1u);
  EXPECT_NE(report.problems[0].find("dataset.json"), std::string::npos);
}

TEST(DatasetCheck, FindsACorruptImage) {
  for (auto format : {DatasetFormat::folder, DatasetFormat::webdataset}) {
    SCOPED_TRACE(ds::to_string(format));
    ScratchDir dir;
    const fs::path d = make(dir, format);
    if (format == DatasetFormat::folder) {
      const fs::path image = d / "images/000000002.png";
      fs::resize_file(image, fs::file_size(image) / 2);
    } else {
      // Damage the PNG data of the first member in place (tar headers stay intact).
      std::string tar = read_text(d / "shard-000000.tar");
      for (std::size_t i = 512 + 200; i < 512 + 400; ++i) tar[i] = static_cast<char>(tar[i] ^ 0x5a);
      write_text(d / "shard-000000.tar", tar);
    }
    const auto r = check(d);
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_TRUE(mentions(r, format == DatasetFormat::folder ? "images/000000002.png: image does not decode"
                                                            : "shard-000000.tar:000000000.png: image does not decode"))
        << r.out;
  }
}

// JPEG bytes under a .png name decode fine, so only the container's magic bytes tell.
TEST(DatasetCheck, FindsImageBytesOfAnotherFormat) {
  ScratchDir dir;
  const fs::path d = make(dir, DatasetFormat::folder);
  const fs::path image = d / "images/000000001.png";
  std::vector<std::uint8_t> jpeg;
  cv::imencode(".jpg", cv::imread(image.string(), cv::IMREAD_COLOR), jpeg);
  write_text(image, std::string(jpeg.begin(), jpeg.end()));
  const auto r = check(d);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_TRUE(mentions(r, "images/000000001.png: the bytes are JPEG, the name says png")) << r.out;
}

TEST(DatasetCheck, FindsAMissingLabel) {
  ScratchDir dir;
  const fs::path d = make(dir, DatasetFormat::folder);
  fs::remove(d / "labels/000000004.json");
  const auto r = check(d);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(mentions(r, "images/000000004.png: has no label file labels/000000004.json")) << r.out;
  EXPECT_TRUE(mentions(r, "sample 000000004 missing")) << r.out;
  EXPECT_TRUE(mentions(r, "index.jsonl:5: sample 000000004 is not on disk")) << r.out;
}

TEST(DatasetCheck, FindsABadLabelField) {
  ScratchDir dir;
  const fs::path d = make(dir, DatasetFormat::coco);
  const fs::path label = d / "labels/000000001.json";
  json l = json::parse(read_text(label));
  l["identifier"]["visible"] = "yes";
  l["camera"]["K"] = {1, 2, 3};
  write_text(label, l.dump());
  const auto r = check(d);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(mentions(r, "labels/000000001.json: identifier.visible: must be true or false")) << r.out;
  EXPECT_TRUE(mentions(r, "labels/000000001.json: camera.K: must be a 3x3 matrix")) << r.out;
}

TEST(DatasetCheck, FindsAStaleCocoFile) {
  ScratchDir dir;
  const fs::path d = make(dir, DatasetFormat::coco);
  json coco = json::parse(read_text(d / "annotations.json"));
  coco["annotations"][0]["bbox"][0] = 1234.0;
  write_text(d / "annotations.json", coco.dump());
  const auto r = check(d);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(mentions(r, "annotations.json: does not match the label files")) << r.out;
}

TEST(DatasetCheck, FindsDuplicates) {
  {
    SCOPED_TRACE("folder: one index as .png and .jpg");
    ScratchDir dir;
    const fs::path d = make(dir, DatasetFormat::folder);
    fs::copy_file(d / "images/000000001.png", d / "images/000000001.jpg");
    const auto r = check(d);
    EXPECT_EQ(r.code, 1);
    EXPECT_TRUE(mentions(r, "duplicate sample 000000001")) << r.out;
  }
  {
    SCOPED_TRACE("webdataset: one shard copied under another number");
    ScratchDir dir;
    const fs::path d = make(dir, DatasetFormat::webdataset);
    fs::copy_file(d / "shard-000000.tar", d / "shard-000007.tar");
    const auto r = check(d);
    EXPECT_EQ(r.code, 1);
    EXPECT_TRUE(mentions(r, "shard-000007.tar:000000000.png: duplicate key 000000000 (also in shard-000000.tar)"))
        << r.out;
  }
  {
    SCOPED_TRACE("folder: index.jsonl lists a sample twice");
    ScratchDir dir;
    const fs::path d = make(dir, DatasetFormat::folder);
    std::string index = read_text(d / "index.jsonl");
    index += index.substr(0, index.find('\n') + 1);
    write_text(d / "index.jsonl", index);
    const auto r = check(d);
    EXPECT_EQ(r.code, 1);
    EXPECT_TRUE(mentions(r, "index.jsonl:7: duplicate index 000000000")) << r.out;
  }
}

TEST(DatasetCheck, FindsLeftoverTemporariesAndTruncatedShards) {
  ScratchDir dir;
  const fs::path d = make(dir, DatasetFormat::webdataset);
  write_text(d / "shard-000001.tar.part", "partial");
  auto r = check(d);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(mentions(r, "shard-000001.tar.part: leftover temporary file")) << r.out;

  fs::remove(d / "shard-000001.tar.part");
  fs::resize_file(d / "shard-000001.tar", 1024 + 100);
  r = check(d);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(mentions(r, "shard-000001.tar: member 000000003.png: data runs past the end of the file")) << r.out;
  EXPECT_TRUE(mentions(r, "sample 000000005 missing")) << r.out;
}

TEST(DatasetCheck, FindsABadTarHeader) {
  ScratchDir dir;
  const fs::path d = make(dir, DatasetFormat::webdataset);
  std::string tar = read_text(d / "shard-000000.tar");
  tar[3] = 'X';  // inside the first member's name: the checksum no longer matches
  write_text(d / "shard-000000.tar", tar);
  const auto r = check(d);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(mentions(r, "shard-000000.tar: header at byte 0: bad checksum")) << r.out;
}

TEST(DatasetCheck, BadUsageExitsTwo) {
  EXPECT_EQ(run_cli("dataset-check").code, 2);
  const auto r = run_cli("dataset-check /nonexistent/lfsim-dataset");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(mentions(r, "not a directory")) << r.out;
  ScratchDir empty;
  EXPECT_EQ(check(empty.path()).code, 2);
}

TEST(DatasetCheck, DatasetCommandRejectsBadArgumentsWithExitTwo) {
  ScratchDir dir;
  const std::string out = " --out " + (dir / "d").string();
  for (const std::string& args : {"--count 0" + out, "--count 5 --format zip" + out, "--count 5 --shard 2/2" + out}) {
    SCOPED_TRACE(args);
    EXPECT_EQ(run_cli("dataset " + args).code, 2);
  }
}

}  // namespace

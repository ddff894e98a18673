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
#include <map>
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

TEST(DatasetWriter, CocoHasKeypointsSegmentationBboxAndNegatives) {
  ScratchDir dir;
  auto c = config_for(dir.path(), DatasetFormat::coco, kCount);
  ds::write_dataset(c, synthetic_factory(c.seed));
  const json coco = read_json(dir / "annotations.json");

  ASSERT_EQ(coco["categories"].size(), 1u);
  const json& cat = coco["categories"][0];
  EXPECT_EQ(cat["name"], "identifier");
  // The centre is g11: no keypoint of its own, so that OKS counts it once.
  EXPECT_EQ(cat["keypoints"], json({"g00", "g01", "g02", "g10", "g11", "g12", "g20", "g21", "g22"}));
  EXPECT_EQ(cat["skeleton"].size(), 12u);  // 3 rows + 3 columns of 2 grid lines each
  for (const auto& edge : cat["skeleton"])
    for (const auto& k : edge) EXPECT_TRUE(k.get<int>() >= 1 && k.get<int>() <= 9);
  // One sigma per keypoint (COCOeval's params.kpt_oks_sigmas must match the keypoint count).
  ASSERT_EQ(cat["kpt_oks_sigmas"].size(), 9u);
  for (const auto& s : cat["kpt_oks_sigmas"]) EXPECT_GT(s.get<double>(), 0.0);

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
    ASSERT_EQ(a["keypoints"].size(), 27u);
    // COCO measures from the pixel corner: x = u + 0.5 (docs/frames.md, coco.hpp).
    for (std::size_t k = 0; k < 9; ++k) {
      EXPECT_DOUBLE_EQ(a["keypoints"][3 * k].get<double>(), id["grid_px"][k][0].get<double>() + 0.5);
      EXPECT_DOUBLE_EQ(a["keypoints"][3 * k + 1].get<double>(), id["grid_px"][k][1].get<double>() + 0.5);
      EXPECT_EQ(a["keypoints"][3 * k + 2], 2);
    }
    EXPECT_DOUBLE_EQ(a["keypoints"][3 * 4].get<double>(), id["centre_px"][0].get<double>() + 0.5);  // g11
    EXPECT_EQ(a["num_keypoints"], 9);  // the synthetic checker lies wholly inside the image
    // The synthetic plate has no frame: its outline is the checker, a square through the
    // outer grid points, 16 vertices; area and bbox follow from it.
    // cv::findHomography's refinement stops about 2e-6 px from exact points.
    constexpr double kTolPx = 1e-4;
    const double g00u = id["grid_px"][0][0].get<double>() + 0.5, g00v = id["grid_px"][0][1].get<double>() + 0.5;
    const double side = 2.0 * id["block_px"].get<double>();
    ASSERT_EQ(a["segmentation"].size(), 1u);
    ASSERT_EQ(a["segmentation"][0].size(), 32u);
    EXPECT_NEAR(a["segmentation"][0][0].get<double>(), g00u, kTolPx);
    EXPECT_NEAR(a["segmentation"][0][1].get<double>(), g00v, kTolPx);
    EXPECT_NEAR(a["area"].get<double>(), side * side, 4.0 * side * kTolPx);
    EXPECT_NEAR(a["bbox"][0].get<double>(), g00u, kTolPx);
    EXPECT_NEAR(a["bbox"][1].get<double>(), g00v, kTolPx);
    EXPECT_NEAR(a["bbox"][2].get<double>(), side, kTolPx);
    EXPECT_NEAR(a["bbox"][3].get<double>(), side, kTolPx);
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
  EXPECT_EQ(kp[3 * 0 + 2], 0);  // g00
  EXPECT_EQ(kp[3 * 0 + 0], 0.0);
  EXPECT_EQ(kp[3 * 4 + 2], 1);  // g11 occluded
  EXPECT_EQ(kp[3 * 1 + 2], 2);
  EXPECT_EQ(coco["annotations"][0]["num_keypoints"], 8);
  EXPECT_EQ(coco["annotations"][0]["bbox"][0], 0.0);  // clipped to the image
}

namespace {

// A tag's labels: its black square's corners in the library's order, one corner hidden.
json tag_labels(const char* kind, std::uint64_t index) {
  json labels = ds::SyntheticSampleSource(small_frames(), 1).make(index).labels;
  labels["index"] = index;
  labels["seed"] = 1;
  labels["identifier"]["visible"] = true;
  const double u = labels["identifier"]["centre_px"][0].get<double>(), v = labels["identifier"]["centre_px"][1].get<double>();
  const double r = 10.0;  // px, half the square's side
  // Printed top-left, top-right, bottom-right, bottom-left (image v down) ...
  const json printed = {{u - r, v - r}, {u + r, v - r}, {u + r, v + r}, {u - r, v + r}};
  // ... in each library's order: apriltag from the bottom-left, counter-clockwise on screen.
  const bool april = std::string(kind) == "apriltag";
  json corners = april ? json{printed[3], printed[2], printed[1], printed[0]} : printed;
  json hidden = {false, false, false, false};
  hidden[april ? 1 : 2] = true;  // the bottom-right corner
  labels["identifier"]["tag"] = {{"kind", kind}, {"family", april ? "tag36h11" : "DICT_4X4_50"}, {"id", 0},
                                 {"corners_px", corners}, {"corners_occluded", hidden}};
  EXPECT_TRUE(ds::validate_labels(labels).empty());
  return labels;
}

}  // namespace

TEST(DatasetWriter, TagAnnotationIsItsCornersAsPrintedThenItsCentre) {
  for (const char* kind : {"apriltag", "aruco"}) {
    SCOPED_TRACE(kind);
    const json labels = tag_labels(kind, 0);
    const json coco = ds::build_coco({{"000000000.png", labels}});
    ASSERT_EQ(coco["categories"].size(), 1u);
    const json& cat = coco["categories"][0];
    EXPECT_EQ(cat["name"], kind);
    EXPECT_EQ(cat["id"], std::string(kind) == "apriltag" ? 2 : 3);
    EXPECT_EQ(cat["keypoints"], json({"top_left", "top_right", "bottom_right", "bottom_left", "centre"}));
    EXPECT_EQ(cat["kpt_oks_sigmas"].size(), 5u);
    ASSERT_EQ(coco["annotations"].size(), 1u);
    const json& a = coco["annotations"][0];
    EXPECT_EQ(a["category_id"], cat["id"]);
    const json& kp = a["keypoints"];
    ASSERT_EQ(kp.size(), 15u);
    const double u = labels["identifier"]["centre_px"][0].get<double>(), v = labels["identifier"]["centre_px"][1].get<double>();
    const double expected[5][3] = {{u - 10, v - 10, 2}, {u + 10, v - 10, 2}, {u + 10, v + 10, 1}, {u - 10, v + 10, 2}, {u, v, 2}};
    constexpr double kTolPx = 1e-9;  // the labels' values plus COCO's half pixel, nothing computed
    for (int k = 0; k < 5; ++k) {
      SCOPED_TRACE(k);
      EXPECT_NEAR(kp[3 * k].get<double>(), expected[k][0] + 0.5, kTolPx);
      EXPECT_NEAR(kp[3 * k + 1].get<double>(), expected[k][1] + 0.5, kTolPx);
      EXPECT_EQ(kp[3 * k + 2].get<int>(), static_cast<int>(expected[k][2]));
    }
    EXPECT_EQ(a["num_keypoints"], 5);
    // The segmentation is the square itself (the synthetic camera has no distortion).
    constexpr double kOutlineTolPx = 1e-4;  // undistortPoints' iteration and the homography's round trip
    EXPECT_NEAR(a["area"].get<double>(), 400.0, 4.0 * 20.0 * kOutlineTolPx);
    EXPECT_NEAR(a["bbox"][2].get<double>(), 20.0, kOutlineTolPx);
    EXPECT_EQ(a["segmentation"][0].size(), 32u);
    // YOLO: class 0, the same 5 points normalised, and the YAML of the kind.
    const std::string line = ds::yolo_label_text(labels);
    std::istringstream in(line);
    std::vector<double> f;
    for (double x; in >> x;) f.push_back(x);
    ASSERT_EQ(f.size(), 5u + 15u);
    const double W = labels["camera"]["width"].get<double>();
    EXPECT_NEAR(f[5], (u - 10 + 0.5) / W, 1e-6);
    EXPECT_EQ(f[5 + 3 * 2 + 2], 1.0);
    const std::string yaml = ds::yolo_dataset_yaml(ds::marker_kind(labels));
    EXPECT_NE(yaml.find("kpt_shape: [5, 3]\n"), std::string::npos);
    EXPECT_NE(yaml.find("flip_idx: [1, 0, 3, 2, 4]\n"), std::string::npos);
    EXPECT_NE(yaml.find(std::string("  0: ") + kind + "\n"), std::string::npos);
  }
}

TEST(DatasetWriter, MixedKindsAreOneCocoCategoryEachAndNoYoloDataset) {
  json checker = ds::SyntheticSampleSource(small_frames(), 1).make(0).labels;
  checker["index"] = 0;
  checker["seed"] = 1;
  checker["identifier"]["visible"] = true;
  const json april = tag_labels("apriltag", 1), aruco = tag_labels("aruco", 2);
  const json coco = ds::build_coco({{"000000000.png", checker}, {"000000001.png", april}, {"000000002.png", aruco}});
  ASSERT_EQ(coco["categories"].size(), 3u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(coco["categories"][k]["id"], k + 1);
  std::map<std::uint64_t, int> category;
  for (const json& a : coco["annotations"]) category[a["image_id"].get<std::uint64_t>()] = a["category_id"].get<int>();
  EXPECT_EQ(category[1], 2);
  EXPECT_EQ(category[2], 3);
  EXPECT_EQ(category[0], 1);
  // A negative tag sample still names its kind's category.
  json hidden = april;
  hidden["identifier"]["visible"] = false;
  const json negative = ds::build_coco({{"000000001.png", hidden}});
  EXPECT_TRUE(negative["annotations"].empty());
  EXPECT_EQ(negative["categories"][0]["name"], "apriltag");
  // YOLO pose has one kpt_shape per dataset.
  EXPECT_EQ(ds::yolo_kind({{1, ds::MarkerKind::aruco}, {2, ds::MarkerKind::aruco}}), ds::MarkerKind::aruco);
  EXPECT_EQ(ds::yolo_kind({}), ds::MarkerKind::checker);
  try {
    ds::yolo_kind({{0, ds::MarkerKind::checker}, {1, ds::MarkerKind::apriltag}});
    ADD_FAILURE() << "mixed kinds accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("sample 0 shows identifier, sample 1 apriltag"), std::string::npos) << e.what();
  }
}

TEST(DatasetWriter, TagLabelsAreChecked) {
  json labels = tag_labels("aruco", 0);
  labels["identifier"]["tag"]["corners_px"] = json{{1.0, 2.0}};
  EXPECT_FALSE(ds::validate_labels(labels).empty());
  labels = tag_labels("aruco", 0);
  labels["identifier"]["tag"]["kind"] = "qr";
  const auto problems = ds::validate_labels(labels);
  ASSERT_FALSE(problems.empty());
  EXPECT_NE(problems[0].find("identifier.tag.kind"), std::string::npos) << problems[0];
}

TEST(DatasetWriter, YoloLabelFilesSitBesideTheJsonLabelsWithTheDatasetYaml) {
  ScratchDir dir;
  auto c = config_for(dir.path(), DatasetFormat::yolo, kCount);
  ds::write_dataset(c, synthetic_factory(c.seed));
  const std::string yaml = read_text(dir / "dataset.yaml");
  EXPECT_NE(yaml.find("kpt_shape: [9, 3]\n"), std::string::npos);
  EXPECT_NE(yaml.find("flip_idx: [2, 1, 0, 5, 4, 3, 8, 7, 6]\n"), std::string::npos);
  EXPECT_NE(yaml.find("train: images\n"), std::string::npos);
  EXPECT_EQ(yaml.find("path:"), std::string::npos) << "no path: the YAML's folder is the root";
  for (std::uint64_t i = 0; i < kCount; ++i) {
    SCOPED_TRACE(i);
    const std::string key = ds::sample_key(i);
    const json labels = read_json(dir / ("labels/" + key + ".json"));
    const std::string text = read_text(dir / ("labels/" + key + ".txt"));
    if (!labels["identifier"]["visible"].get<bool>()) {
      EXPECT_EQ(text, "") << "a negative is an image with an empty label file";
      continue;
    }
    // class, box, then x y v per keypoint, normalised by the image's size.
    std::istringstream in(text);
    int cls = -1;
    double cx, cy, w, h;
    in >> cls >> cx >> cy >> w >> h;
    EXPECT_EQ(cls, 0);
    const double W = labels["camera"]["width"].get<double>(), H = labels["camera"]["height"].get<double>();
    constexpr double kTol = 1e-6;  // six decimals
    const double side = 2.0 * labels["identifier"]["block_px"].get<double>();
    EXPECT_NEAR(w, side / W, kTol);
    EXPECT_NEAR(h, side / H, kTol);
    for (std::size_t k = 0; k < 9; ++k) {
      double x, y;
      int v;
      in >> x >> y >> v;
      EXPECT_NEAR(x, (labels["identifier"]["grid_px"][k][0].get<double>() + 0.5) / W, kTol);
      EXPECT_NEAR(y, (labels["identifier"]["grid_px"][k][1].get<double>() + 0.5) / H, kTol);
      EXPECT_EQ(v, 2);
    }
    EXPECT_TRUE(in.good() || in.eof());
    std::string rest;
    in >> rest;
    EXPECT_EQ(rest, "");
  }
  EXPECT_TRUE(ds::check_dataset(dir.path()).problems.empty());
  // A stale label file is found.
  write_text(dir / "labels/000000001.txt", "0 0.5 0.5 0.1 0.1\n");
  const auto problems = ds::check_dataset(dir.path()).problems;
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("000000001.txt: differs from"), std::string::npos) << problems[0];
}

// A source whose negatives lie behind the camera: null image points, as the renderer
// labels them.
class BehindTheCameraSource final : public ds::SampleSource {
 public:
  explicit BehindTheCameraSource(std::uint64_t seed) : inner_(small_frames(), seed) {}
  ds::Sample make(std::uint64_t index) override {
    ds::Sample s = inner_.make(index);
    json& id = s.labels["identifier"];
    if (!id["visible"].get<bool>()) {
      id["centre_px"] = nullptr;
      id["grid_px"] = nullptr;
    }
    return s;
  }

 private:
  ds::SyntheticSampleSource inner_;
};

TEST(DatasetWriter, MissingPointsAsZerosGiveEveryLabelTheSameShape) {
  ScratchDir nulls, zeros;
  auto cn = config_for(nulls.path(), DatasetFormat::folder, kCount);
  auto cz = config_for(zeros.path(), DatasetFormat::folder, kCount);
  cz.missing_points_as_zeros = true;
  const auto factory = [seed = cn.seed] { return std::make_unique<BehindTheCameraSource>(seed); };
  ds::write_dataset(cn, factory);
  ds::write_dataset(cz, factory);
  EXPECT_NE(read_json(nulls / "dataset.json")["identity"], read_json(zeros / "dataset.json")["identity"]);
  EXPECT_EQ(read_json(zeros / "dataset.json")["missing_points"], "zeros");
  EXPECT_FALSE(read_json(nulls / "dataset.json").contains("missing_points"));
  std::size_t behind = 0;
  for (std::uint64_t i = 0; i < kCount; ++i) {
    SCOPED_TRACE(i);
    const std::string key = ds::sample_key(i);
    const json n = read_json(nulls / ("labels/" + key + ".json"))["identifier"];
    const json z = read_json(zeros / ("labels/" + key + ".json"))["identifier"];
    EXPECT_FALSE(n.contains("grid_visibility"));
    EXPECT_FALSE(n.contains("grid_occluded"));  // the synthetic source tests no occlusion
    EXPECT_EQ(z["grid_occluded"], json(9, false));
    ASSERT_TRUE(z["centre_px"].is_array());
    ASSERT_EQ(z["grid_px"].size(), 9u);
    ASSERT_EQ(z["grid_visibility"].size(), 9u);
    if (n["grid_px"].is_null()) {
      ++behind;
      EXPECT_EQ(z["centre_px"], json({0.0, 0.0}));
      for (std::size_t k = 0; k < 9; ++k) {
        EXPECT_EQ(z["grid_px"][k], json({0.0, 0.0}));
        EXPECT_EQ(z["grid_visibility"][k], 0);
      }
    } else {
      EXPECT_EQ(z["grid_px"], n["grid_px"]);
      for (std::size_t k = 0; k < 9; ++k) EXPECT_EQ(z["grid_visibility"][k], 2);  // inside, nothing hides it
    }
  }
  EXPECT_GT(behind, 0u);
  EXPECT_TRUE(ds::check_dataset(zeros.path()).problems.empty());
  EXPECT_TRUE(ds::check_dataset(nulls.path()).problems.empty());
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
  for (auto format : {DatasetFormat::folder, DatasetFormat::coco, DatasetFormat::webdataset, DatasetFormat::yolo}) {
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
  for (auto format : {DatasetFormat::folder, DatasetFormat::coco, DatasetFormat::webdataset, DatasetFormat::yolo}) {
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
        if (name == "dataset.json" || name == "index.jsonl" || name == "annotations.json" || name == "dataset.yaml")
          continue;
        EXPECT_TRUE(merged.emplace(name, bytes).second) << name << " made by both run shards";
      }
    }
    for (const auto& [name, bytes] : expected) {
      if (name == "dataset.json" || name == "index.jsonl" || name == "annotations.json" || name == "dataset.yaml")
        continue;
      ASSERT_TRUE(merged.count(name)) << name;
      EXPECT_TRUE(merged[name] == bytes) << name;
    }
    // Besides the per-sample files: dataset.json, and index.jsonl or annotations.json
    // (folder, coco), index.jsonl and dataset.yaml (yolo).
    const std::size_t dataset_files = format == DatasetFormat::webdataset ? 1 : format == DatasetFormat::yolo ? 3 : 2;
    EXPECT_EQ(merged.size() + dataset_files, expected.size());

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
  for (auto format : {DatasetFormat::folder, DatasetFormat::coco, DatasetFormat::webdataset, DatasetFormat::yolo}) {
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

// The calibration file (JSON) and the correspondence CSV: round trips and every
// load error, each naming the file and the key, line or value at fault.
#include "calib_test_camera.hpp"

#include "lfsim/vision/calibration_file.hpp"

#include "lfsim/test/files.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace lfsim::vision {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

// A scratch directory that also writes files into itself.
class TempDir : public lfsim::test::ScratchDir {
 public:
  TempDir() : ScratchDir("lfsim-calib") {}
  std::string file(const std::string& name) const { return (path() / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    lfsim::test::write_text(path() / name, text);
    return file(name);
  }
};

CalibrationResult sample_result() {
  return calibrate(testing::make_points(testing::true_homography(), 15, 0.5, 11));
}

std::string load_error(const std::string& text) {
  try {
    parse_calibration(text, "calib.json");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

std::string csv_error(const std::string& text) {
  try {
    parse_correspondences_csv(text, "pts.csv");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(CalibrationFile, RoundTripIsExactAndDeterministic) {
  const TempDir dir;
  const CalibrationResult r = sample_result();
  CalibrationFile f = make_calibration_file(r);
  f.image_width = 640;
  f.image_height = 480;
  f.plane_height_m = 0.15;
  const std::string path = dir.file("calib.json");
  save_calibration(path, f);
  const CalibrationFile g = load_calibration(path);
  EXPECT_EQ(g.homography.m, r.lm.m);  // bit for bit: JSON numbers are written round-trip
  EXPECT_EQ(g.homography.depth_sign, r.lm.depth_sign);
  EXPECT_EQ(g.image_width, 640);
  EXPECT_EQ(g.image_height, 480);
  EXPECT_EQ(g.plane_height_m, 0.15);
  EXPECT_FALSE(f.tool_version.empty());
  EXPECT_EQ(g.tool_version, f.tool_version);
  ASSERT_EQ(g.residuals.size(), r.residuals.size());
  EXPECT_EQ(g.residuals[3].world_m, r.residuals[3].world_m);
  EXPECT_EQ(g.residuals[3].dv_px, r.residuals[3].dv_px);
  EXPECT_EQ(g.rms_world_ls_m, r.rms_world_ls_m);
  EXPECT_EQ(g.rms_world_lm_m, r.rms_world_lm_m);
  EXPECT_EQ(g.rms_px, r.rms_px);
  EXPECT_EQ(g.iterations, r.iterations);

  // Same content, same bytes; a saved-and-loaded file saves to the same bytes.
  const std::string first = lfsim::test::read_text(path);
  save_calibration(dir.file("again.json"), g);
  EXPECT_EQ(lfsim::test::read_text(dir.file("again.json")), first);
  // Only the two files: no temporary left behind.
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.path())) ++entries;
  EXPECT_EQ(entries, 2);

  const nlohmann::json j = nlohmann::json::parse(first);
  for (const char* key : {"format", "version", "tool_version", "m", "depth_sign", "image_width", "image_height",
                          "plane_height_m", "residuals", "rms_world_ls_m", "rms_world_lm_m", "rms_px",
                          "iterations"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
}

TEST(CalibrationFile, UnknownFieldsAreNullAndMinimalFileLoads) {
  CalibrationFile f;
  f.homography = testing::true_homography();
  const CalibrationFile g = parse_calibration(calibration_to_json(f), "x.json");
  EXPECT_FALSE(g.image_width.has_value());
  EXPECT_FALSE(g.plane_height_m.has_value());
  EXPECT_FALSE(g.rms_px.has_value());
  const CalibrationFile minimal = parse_calibration(
      R"({"format": "lfsim-calibration", "version": 1, "m": [500, 0, 320, 0, -500, 400, 0, 0.5], "depth_sign": 1})",
      "min.json");
  EXPECT_EQ(minimal.homography.m[7], 0.5);
}

TEST(CalibrationFile, SaveToMissingDirectoryFailsCleanly) {
  const TempDir dir;
  const std::string path = dir.file("no/such/dir/calib.json");
  try {
    save_calibration(path, make_calibration_file(sample_result()));
    FAIL() << "saved into a missing directory";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
  }
}

TEST(CalibrationFile, EachLoadErrorNamesFileAndKey) {
  const std::string good_m = R"("m": [500, 0, 320, 0, -500, 400, 0, 0.5])";
  const auto with = [&](const std::string& body) {
    return "{\"format\": \"lfsim-calibration\", \"version\": 1, " + body + "}";
  };
  const struct {
    std::string text, expect;
  } cases[] = {
      {"{not json", "calib.json: not valid JSON"},
      {"[1, 2]", "calib.json: expected a JSON object"},
      {R"({"version": 1, "m": [], "depth_sign": 1})", "calib.json: missing key 'format'"},
      {R"({"format": "other", "version": 1})", "calib.json: key 'format': expected \"lfsim-calibration\""},
      {R"({"format": "lfsim-calibration"})", "calib.json: missing key 'version'"},
      {R"({"format": "lfsim-calibration", "version": 2})", "calib.json: key 'version': expected 1, got 2"},
      {with(R"("depth_sign": 1)"), "calib.json: missing key 'm'"},
      {with(R"("m": 3, "depth_sign": 1)"), "calib.json: key 'm': expected an array of 8 numbers, got 3"},
      {with(R"("m": [1, 2, 3, 4, 5, 6, 7], "depth_sign": 1)"), "key 'm': expected an array of 8 numbers, got 7 elements"},
      {with(R"("m": [1, 2, 3, "4", 5, 6, 7, 8], "depth_sign": 1)"), "calib.json: key 'm[3]': expected a number, got \"4\""},
      {with(R"("m": [1, 2, 3, null, 5, 6, 7, 8], "depth_sign": 1)"), "key 'm[3]': expected a number, got null"},
      {with(R"("m": [1, 2, 3, 2, 4, 6, 0, 0], "depth_sign": 1)"), "key 'm': the homography is singular"},
      {with(good_m), "calib.json: missing key 'depth_sign'"},
      {with(good_m + R"(, "depth_sign": 0)"), "key 'depth_sign': expected 1 or -1, got 0"},
      {with(good_m + R"(, "depth_sign": "1")"), "key 'depth_sign': expected 1 or -1, got \"1\""},
      {with(good_m + R"(, "depth_sign": 1, "image_width": -640)"), "key 'image_width': expected an integer >= 1"},
      {with(good_m + R"(, "depth_sign": 1, "image_height": 480.5)"), "key 'image_height': expected an integer >= 1"},
      {with(good_m + R"(, "depth_sign": 1, "plane_height_m": "high")"), "key 'plane_height_m': expected a number"},
      {with(good_m + R"(, "depth_sign": 1, "tool_version": 3)"), "key 'tool_version': expected a string"},
      {with(good_m + R"(, "depth_sign": 1, "residuals": {})"), "key 'residuals': expected an array"},
      {with(good_m + R"(, "depth_sign": 1, "residuals": [{"world_m": 1}])"), "key 'residuals[0]': missing 'pixel_px'"},
      {with(good_m + R"(, "depth_sign": 1, "rms_px": [1])"), "key 'rms_px': expected a number"},
      {with(good_m + R"(, "depth_sign": 1, "iterations": -1)"), "key 'iterations': expected an integer >= 0"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    EXPECT_THAT(load_error(c.text), HasSubstr(c.expect));
  }
  try {
    load_calibration("/nonexistent/calib.json");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/calib.json: cannot open"));
  }
}

// Hostile files: a value nested 100,000 deep (once a crash, while its text was put into
// the message), and raw bytes, which must never reach the one-line message.
TEST(CalibrationFile, HostileInputGivesOnePrintableLine) {
  const auto printable_line = [](const std::string& m) {
    for (const char c : m)
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) return false;
    return true;
  };
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  const std::string deep_message = load_error(deep);
  EXPECT_THAT(deep_message, HasSubstr("calib.json: not a calibration file: arrays and objects nested deeper than"));
  EXPECT_LT(deep_message.size(), 200u);
  // Brackets inside strings do not count as nesting.
  EXPECT_THAT(load_error(R"({"format": ")" + std::string(1000, '[') + R"("})"),
              HasSubstr("key 'format': expected \"lfsim-calibration\""));
  const struct {
    std::string text, expect;
  } cases[] = {
      {std::string("{\"format\": \"\xff\xfe\x01\x02") + std::string(5000, 'x') + "\"}", "not valid JSON"},
      {std::string("{\"format\": \"") + std::string(5000, 'x') + "\u00e9\\u0007\"}", "key 'format'"},
      {std::string("\x7f\x45\x4c\x46\x02\x01\x01\x00garbage"), "not valid JSON"},
      {R"({"format": "lfsim-calibration", "version": [[[[1]]]]})", "got an array of 1 elements"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.expect);
    const std::string m = load_error(c.text);
    EXPECT_THAT(m, HasSubstr(c.expect));
    EXPECT_TRUE(printable_line(m)) << m;
    EXPECT_LT(m.size(), 400u);
  }
}

TEST(CorrespondenceCsv, ParsesWithWhitespaceBlankLinesAndCrlf) {
  const auto pts = parse_correspondences_csv(" x , y ,u, v \r\n0.1, 1.5, 320.25, 200\r\n\r\n  \n-0.2,0.5,+100,3e2\n",
                                             "pts.csv");
  ASSERT_EQ(pts.size(), 2u);
  EXPECT_EQ(pts[0].x, 0.1);
  EXPECT_EQ(pts[0].u, 320.25);
  EXPECT_EQ(pts[1].u, 100.0);
  EXPECT_EQ(pts[1].v, 300.0);
  const TempDir dir;
  const std::string path = dir.write("p.csv", "x,y,u,v\n1,2,3,4\n");
  EXPECT_EQ(read_correspondences_csv(path).size(), 1u);
}

TEST(CorrespondenceCsv, ReadsEachPointsStatedSigmas) {
  const CorrespondenceTable t =
      parse_correspondence_table("x,y,u,v,sigma_px,sigma_m\n0.1,1.5,320,200,0.3,0.004\n0,1,300,250,0,0.01\n", "pts.csv");
  ASSERT_EQ(t.points.size(), 2u);
  ASSERT_EQ(t.sigmas.size(), 2u);
  EXPECT_EQ(t.points[1].v, 250.0);
  EXPECT_EQ(t.sigmas[0].px, 0.3);
  EXPECT_EQ(t.sigmas[0].m, 0.004);
  EXPECT_EQ(t.sigmas[1].px, 0.0);
  EXPECT_TRUE(parse_correspondence_table("x,y,u,v\n1,2,3,4\n", "pts.csv").sigmas.empty());
}

TEST(CorrespondenceCsv, EachErrorNamesFileLineAndColumn) {
  const struct {
    std::string text, expect;
  } cases[] = {
      {"", "pts.csv: empty file; expected the header 'x,y,u,v'"},
      {"x,y,u,v\n", "pts.csv: no data rows after the header"},
      {"x,y,u\n1,2,3\n", "pts.csv:1: header must be 'x,y,u,v' or 'x,y,u,v,sigma_px,sigma_m', got \"x,y,u\""},
      {"u,v,x,y\n1,2,3,4\n", "pts.csv:1: header must be 'x,y,u,v' or 'x,y,u,v,sigma_px,sigma_m', got \"u,v,x,y\""},
      {"x,y,u,v,w\n", "pts.csv:1: header must be 'x,y,u,v'"},
      {"x,y,u,v\n1,2,3,4\n\n1,2,3\n", "pts.csv:4: expected 4 columns (x,y,u,v), got 3"},
      {"x,y,u,v\n1,2,3,4,5\n", "pts.csv:2: expected 4 columns (x,y,u,v), got 5"},
      {"x,y,u,v\n1,2,abc,4\n", "pts.csv:2: column 'u': \"abc\" is not a number"},
      {"x,y,u,v\n1,2,3,4.5x\n", "pts.csv:2: column 'v': \"4.5x\" is not a number"},
      {"x,y,u,v\n,2,3,4\n", "pts.csv:2: column 'x': \"\" is not a number"},
      {"x,y,u,v\n1,nan,3,4\n", "pts.csv:2: column 'y': \"nan\" is not a finite number"},
      {"x,y,u,v\n1,2,inf,4\n", "pts.csv:2: column 'u': \"inf\" is not a finite number"},
      {"x,y,u,v\n1,2,1e999,4\n", "pts.csv:2: column 'u': \"1e999\" is not a number"},
      {"x,y,u,v,sigma_m,sigma_px\n", "pts.csv:1: header must be"},
      {"x,y,u,v,sigma_px,sigma_m\n1,2,3,4\n", "pts.csv:2: expected 6 columns (x,y,u,v,sigma_px,sigma_m), got 4"},
      {"x,y,u,v,sigma_px,sigma_m\n1,2,3,4,-0.5,0.004\n", "pts.csv:2: column 'sigma_px': -0.5 is negative"},
      {"x,y,u,v,sigma_px,sigma_m\n1,2,3,4,0.5,nan\n", "pts.csv:2: column 'sigma_m': \"nan\" is not a finite number"},
      {"x,y,u,v,sigma_px,sigma_m\n1,2,3,4,0,0\n", "pts.csv:2: sigma_px and sigma_m are both 0"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    EXPECT_THAT(csv_error(c.text), HasSubstr(c.expect));
  }
  try {
    read_correspondences_csv("/nonexistent/pts.csv");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/pts.csv: cannot open"));
  }
}

}  // namespace
}  // namespace lfsim::vision

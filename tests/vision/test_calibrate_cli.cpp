// `lfsim calibrate` and `lfsim measure` run as a user would: exit codes, output, files.
#include "calib_test_camera.hpp"

#include "lfsim/core/format.hpp"
#include "lfsim/vision/calibration.hpp"
#include "lfsim/vision/calibration_file.hpp"

#include "lfsim/test/cli.hpp"
#include "lfsim/test/files.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace lfsim::vision {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

using lfsim::test::CliResult;

class CalibrateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    std::ofstream csv(file("pts.csv"));
    csv << "x,y,u,v\n";
    csv.precision(17);
    for (const Correspondence& c : testing::make_points(testing::true_homography(), 20, 0.0, 21)) {
      csv << c.x << ',' << c.y << ',' << c.u << ',' << c.v << '\n';
    }
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  // Shell-quoted path (appended piecewise: GCC 12 warns falsely on "'" + s + "'").
  std::string q(const std::string& name) const {
    std::string out = "'";
    out += file(name);
    out += '\'';
    return out;
  }
  void write(const std::string& name, const std::string& text) const { std::ofstream(file(name)) << text; }
  // stdout in `out`, stderr in `err`.
  CliResult run(const std::string& args) const {
    return lfsim::test::run_cli(args, lfsim::test::Stderr::kSeparate);
  }

  const lfsim::test::ScratchDir dir_{"lfsim-calibrate-cli"};
};

TEST_F(CalibrateCli, JsonOutputHasTheDocumentedKeys) {
  const CliResult r = run("calibrate " + q("pts.csv") + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.at("m").size(), 8u);
  ASSERT_EQ(j.at("ls").at("m").size(), 8u);
  EXPECT_LT(j.at("ls").at("rms_world_m").get<double>(), 1e-9);
  EXPECT_LT(j.at("lm").at("rms_world_m").get<double>(), 1e-9);
  // The file holds the points to 17 digits, so the CLI fits exactly the points the library
  // fits here: the same LM run, iteration for iteration.
  const CalibrationResult in_process =
      calibrate(testing::make_points(testing::true_homography(), 20, 0.0, 21), CalibrationOptions{});
  EXPECT_EQ(j.at("lm").at("iterations").get<int>(), in_process.iterations);
  EXPECT_LT(j.at("rms_px").get<double>(), 1e-6);
  const PlaneHomography truth = testing::true_homography();
  EXPECT_NEAR(j.at("m")[0].get<double>(), truth.m[0], 1e-6 * truth.m[0]);
  EXPECT_EQ(j.at("lm").at("objective").get<std::string>(), "joint");

  for (const char* objective : {"image", "plane", "joint"}) {
    const CliResult other = run("calibrate " + q("pts.csv") + " --json --objective " + objective);
    ASSERT_EQ(other.code, 0) << other.err;
    EXPECT_EQ(nlohmann::json::parse(other.out).at("lm").at("objective").get<std::string>(), objective);
  }
  EXPECT_EQ(run("calibrate " + q("pts.csv") + " --objective sky").code, 2);
}

TEST_F(CalibrateCli, StatedSigmasComeFromTheFileOrTheFlags) {
  // The same points with noise on both sides: each way of stating the sigmas gives the
  // fit the library gives with them.
  std::vector<Correspondence> pts = testing::make_points(testing::true_homography(), 12, 0.5, 5);
  for (std::size_t i = 0; i < pts.size(); ++i) pts[i].y += (i % 2 ? 0.004 : -0.003);
  std::string flat = "x,y,u,v\n", with = "x,y,u,v,sigma_px,sigma_m\n";
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Correspondence& c = pts[i];
    const std::string row = format_double(c.x) + "," + format_double(c.y) + "," + format_double(c.u) + "," + format_double(c.v);
    flat += row + "\n";
    with += row + (i == 0 ? ",0.5,0.05\n" : ",0.5,0.004\n");
  }
  write("flat.csv", flat);
  write("with.csv", with);
  CalibrationOptions o;
  o.objective = RefineObjective::kJoint;
  o.sigma = {0.8, 0.002};
  const CalibrationResult by_flags = calibrate(pts, o);
  o.sigma = {0.5, 0.004};
  o.point_sigmas.assign(pts.size(), o.sigma);
  o.point_sigmas[0].m = 0.05;
  const CalibrationResult by_file = calibrate(pts, o);
  const auto m_of = [&](const std::string& args) {
    const CliResult r = run("calibrate " + args + " --json");
    EXPECT_EQ(r.code, 0) << r.err;
    return nlohmann::json::parse(r.out).at("m").get<std::vector<double>>();
  };
  const std::vector<double> flags = m_of(q("flat.csv") + " --sigma-px 0.8 --sigma-m 0.002");
  const std::vector<double> file = m_of(q("with.csv") + " --sigma-px 0.8 --sigma-m 0.002");  // the file's win
  for (std::size_t k = 0; k < 8; ++k) {
    EXPECT_DOUBLE_EQ(flags[k], by_flags.lm.m[k]);
    EXPECT_DOUBLE_EQ(file[k], by_file.lm.m[k]);
  }
  EXPECT_NE(flags, file);
  EXPECT_EQ(run("calibrate " + q("flat.csv") + " --sigma-px 0 --sigma-m 0").code, 2);
  EXPECT_EQ(run("calibrate " + q("flat.csv") + " --sigma-m -1").code, 2);
}

TEST_F(CalibrateCli, WritesAFileThatMeasureUses) {
  const CliResult r = run("calibrate " + q("pts.csv") + " --out " + q("calib.json") +
                    " --width 640 --height 480 --plane-height 0.15");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("RMS plane error"));
  const CalibrationFile f = load_calibration(file("calib.json"));
  EXPECT_EQ(f.image_width, 640);
  EXPECT_EQ(f.image_height, 480);
  EXPECT_EQ(f.plane_height_m, 0.15);
  EXPECT_EQ(f.residuals.size(), 20u);

  const PlaneHomography truth = testing::true_homography();
  const Eigen::Vector2d uv = truth.project(0.2, 1.1);
  char args[256];
  std::snprintf(args, sizeof args, " %.17g %.17g", uv.x(), uv.y());
  const CliResult m = run("measure --calibration " + q("calib.json") + args);
  ASSERT_EQ(m.code, 0) << m.err;
  double x = 0, y = 0;
  ASSERT_EQ(std::sscanf(m.out.c_str(), "%lf %lf", &x, &y), 2) << m.out;
  EXPECT_NEAR(x, 0.2, 1e-6);  // printed to the micrometre
  EXPECT_NEAR(y, 1.1, 1e-6);

  const CliResult mj = run("measure --json --sigma-px 1 --calibration " + q("calib.json") + args);
  ASSERT_EQ(mj.code, 0) << mj.err;
  const nlohmann::json j = nlohmann::json::parse(mj.out);
  EXPECT_TRUE(j.at("ok").get<bool>());
  EXPECT_NEAR(j.at("x_m").get<double>(), 0.2, 1e-9);
  EXPECT_NEAR(j.at("y_m").get<double>(), 1.1, 1e-9);
  ASSERT_EQ(j.at("covariance").size(), 2u);
  EXPECT_GT(j.at("covariance")[1][1].get<double>(), 0.0);
  EXPECT_EQ(j.at("sigma_px").get<double>(), 1.0);

  // Negative pixel coordinates are values, not flags.
  EXPECT_EQ(run("measure --calibration " + q("calib.json") + " -5 300").code, 0);
}

TEST_F(CalibrateCli, NoPositionExitsOneWithTheReason) {
  ASSERT_EQ(run("calibrate " + q("pts.csv") + " --out " + q("calib.json")).code, 0);
  const CliResult r = run("measure --calibration " + q("calib.json") + " 320 20");
  EXPECT_EQ(r.code, 1);
  EXPECT_THAT(r.err, HasSubstr("no position"));
  EXPECT_THAT(r.err, HasSubstr(kNoPositionBehind));
  EXPECT_TRUE(r.out.empty());
  const CliResult h = run("measure --json --calibration " + q("calib.json") + " 320 151.3");
  EXPECT_EQ(h.code, 1);
  const nlohmann::json j = nlohmann::json::parse(h.out);
  EXPECT_FALSE(j.at("ok").get<bool>());
  EXPECT_EQ(j.at("reason").get<std::string>(), kNoPositionHorizon);
  EXPECT_FALSE(j.contains("x_m"));
}

TEST_F(CalibrateCli, BadInputExitsTwoWithOneLine) {
  write("bad.csv", "x,y,u,v\n1,2,three,4\n");
  write("few.csv", "x,y,u,v\n0,1,300,300\n0.1,1,310,300\n0,1.2,300,290\n");
  write("bad.json", R"({"format": "lfsim-calibration", "version": 1, "m": [1, 2], "depth_sign": 1})");
  const struct {
    std::string args, expect;
  } cases[] = {
      {"calibrate " + q("missing.csv"), "missing.csv: cannot open"},
      {"calibrate " + q("bad.csv"), "bad.csv:2: column 'u': \"three\" is not a number"},
      {"calibrate " + q("few.csv"), "few.csv: need at least 4 correspondences, got 3"},
      {"calibrate " + q("pts.csv") + " --width 640", "--width and --height go together"},
      {"calibrate " + q("pts.csv") + " --out " + q("no/dir/c.json"), "no/dir/c.json: no such directory"},
      {"calibrate", "POINTS.csv"},
      {"measure --calibration " + q("bad.json") + " 1 2", "key 'm': expected an array of 8 numbers, got 2"},
      {"measure --calibration " + q("missing.json") + " 1 2", "missing.json: cannot open"},
      {"measure 1 2", "--calibration"},
      {"measure --calibration " + q("bad.json") + " abc 2", "abc"},
      {"measure --calibration " + q("bad.json") + " 1", "V"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const CliResult r = run(c.args);
    EXPECT_EQ(r.code, 2);
    EXPECT_THAT(r.err, HasSubstr(c.expect));
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  EXPECT_FALSE(fs::exists(file("no/dir/c.json")));
}

}  // namespace
}  // namespace lfsim::vision

// The `cmos:` scene section (sim/src/scene/parse_cmos.cpp), through the strict YAML
// reader the scene loader uses.
#include "lfsim/sim/camera/cmos.hpp"
#include "scene/sections.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <memory>
#include <string>

namespace lfsim::sim {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

CmosConfig parse(const std::string& text, const std::vector<std::pair<std::string, std::string>>& sets = {}) {
  YAML::Node root = YAML::Load(text);
  for (const auto& [path, value] : sets) yaml::apply_override(root, path, value);
  const yaml::Reader doc(root, std::make_shared<const std::string>("scene.yaml"), "");
  CmosConfig out;
  scene_parse::parse_cmos(doc.child("cmos"), out);
  validate(out);  // whatever the parser accepts, the camera accepts
  return out;
}

std::string error_of(const std::string& text, const std::vector<std::pair<std::string, std::string>>& sets = {}) {
  try {
    parse(text, sets);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ParseCmos, EmptySectionIsTheNormalPreset) {
  EXPECT_EQ(to_json(parse("cmos: {}\n")), to_json(cmos_preset("normal")));
  EXPECT_EQ(to_json(parse("other: 1\n")), to_json(cmos_preset("normal")));
}

TEST(ParseCmos, PresetFirstThenOverridesWhateverTheKeyOrder) {
  const CmosConfig c = parse(
      "cmos:\n"
      "  noise: {read_noise_e: 7.5}\n"
      "  preset: weak-light\n"
      "  white_balance: {mode: fixed, gains: [1.2, 1.0, 1.4]}\n"
      "  jpeg: {enabled: true, quality: 60}\n"
      "  vignetting: {model: poly, poly: [-0.4, 0.1, 0]}\n");
  EXPECT_EQ(c.preset, "weak-light");
  EXPECT_DOUBLE_EQ(c.exposure.illumination_scale, cmos_preset("weak-light").exposure.illumination_scale);
  EXPECT_DOUBLE_EQ(c.noise.read_noise_e, 7.5);
  EXPECT_EQ(c.white_balance.mode, "fixed");
  EXPECT_DOUBLE_EQ(c.white_balance.gains[2], 1.4);
  EXPECT_TRUE(c.jpeg.enabled);
  EXPECT_EQ(c.jpeg.quality, 60);
  EXPECT_EQ(c.vignetting.model, "poly");
  EXPECT_DOUBLE_EQ(c.vignetting.poly[0], -0.4);
  EXPECT_DOUBLE_EQ(c.auto_exposure.target, CmosConfig{}.auto_exposure.target) << "untouched keys keep the preset's";
}

TEST(ParseCmos, EveryStageCanBeSwitchedOff) {
  const CmosConfig c = parse(
      "cmos:\n"
      "  exposure: {enabled: false}\n  auto_exposure: {enabled: false}\n  vignetting: {enabled: false}\n"
      "  motion_blur: {enabled: false}\n  colour_response: {enabled: false}\n  bayer: {enabled: false}\n"
      "  noise: {enabled: false}\n  saturation: {enabled: false}\n  adc: {enabled: false}\n"
      "  white_balance: {enabled: false}\n  ccm: {enabled: false}\n  tone: {enabled: false}\n"
      "  jpeg: {enabled: false}\n");
  EXPECT_FALSE(c.exposure.enabled || c.auto_exposure.enabled || c.vignetting.enabled || c.motion_blur.enabled ||
               c.colour_response.enabled || c.bayer.enabled || c.noise.enabled || c.saturation.enabled ||
               c.adc.enabled || c.white_balance.enabled || c.ccm.enabled || c.tone.enabled || c.jpeg.enabled);
}

TEST(ParseCmos, ScheduleOfTimedChanges) {
  const CmosConfig c = parse(
      "cmos:\n"
      "  schedule:\n"
      "    - {t: 12, ramp_s: 2, white_balance_gains: [1.15, 1.0, 1.35]}\n"
      "    - {t: 20, colour_matrix: [0.5, 0.1, 0, 0.1, 0.9, 0.1, 0, 0.1, 0.4], illumination_scale: 0.5}\n");
  ASSERT_EQ(c.schedule.size(), 2u);
  EXPECT_DOUBLE_EQ(c.schedule[0].t, 12.0);
  EXPECT_DOUBLE_EQ(c.schedule[0].ramp_s, 2.0);
  EXPECT_TRUE(c.schedule[0].set_white_balance_gains);
  EXPECT_FALSE(c.schedule[0].set_colour_matrix);
  EXPECT_DOUBLE_EQ(c.schedule[0].white_balance_gains[2], 1.35);
  EXPECT_TRUE(c.schedule[1].set_colour_matrix);
  EXPECT_TRUE(c.schedule[1].set_illumination_scale);
  EXPECT_DOUBLE_EQ(c.schedule[1].colour_matrix[4], 0.9);
  EXPECT_DOUBLE_EQ(c.schedule[1].illumination_scale, 0.5);
}

TEST(ParseCmos, SetOverridesApply) {
  const CmosConfig c = parse("cmos: {preset: green-cast}\n", {{"cmos.noise.read_noise_e", "9"}, {"cmos.adc.bits", "12"}});
  EXPECT_DOUBLE_EQ(c.noise.read_noise_e, 9.0);
  EXPECT_EQ(c.adc.bits, 12);
  EXPECT_EQ(c.white_balance.mode, "fixed");
}

struct BadCase {
  const char* name;
  const char* yaml;
  std::vector<std::string> expect;  // substrings of the one-line error
};

class ParseCmosErrors : public ::testing::TestWithParam<BadCase> {};

TEST_P(ParseCmosErrors, NameFileLineKeyAndProblem) {
  const BadCase& b = GetParam();
  const std::string err = error_of(b.yaml);
  for (const std::string& s : b.expect) EXPECT_THAT(err, HasSubstr(s));
  EXPECT_EQ(err.find('\n'), std::string::npos) << "one line";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, ParseCmosErrors,
    ::testing::Values(
        BadCase{"unknown_key", "cmos:\n  preset: normal\n  bogus: 1\n", {"scene.yaml:3", "cmos.bogus", "unknown key"}},
        BadCase{"unknown_stage_key", "cmos:\n  noise:\n    fullwell: 5\n", {"scene.yaml:3", "cmos.noise.fullwell", "unknown key"}},
        BadCase{"out_of_range", "cmos:\n  adc: {bits: 3}\n", {"scene.yaml:2", "cmos.adc.bits", "out of range", "[4, 16]"}},
        BadCase{"negative_gain", "cmos:\n  exposure:\n    gain: -1\n", {"scene.yaml:3", "cmos.exposure.gain", "out of range"}},
        BadCase{"unknown_preset", "cmos:\n  preset: sepia\n", {"scene.yaml:2", "cmos.preset", "'sepia'", "green-cast"}},
        BadCase{"unknown_curve", "cmos:\n  tone: {curve: log}\n", {"cmos.tone.curve", "'log'", "srgb, gamma"}},
        BadCase{"wrong_type", "cmos:\n  noise: {full_well_e: lots}\n", {"cmos.noise.full_well_e", "expected a number"}},
        BadCase{"wrong_length", "cmos:\n  white_balance: {gains: [1, 2]}\n", {"cmos.white_balance.gains", "expected 3 numbers"}},
        BadCase{"stage_not_a_map", "cmos:\n  jpeg: 90\n", {"cmos.jpeg", "expected a map"}},
        BadCase{"ae_range_inverted", "cmos:\n  auto_exposure: {min_time_scale: 0.5, max_time_scale: 0.1}\n",
                {"cmos.auto_exposure.max_time_scale", "allowed >= min_time_scale"}},
        BadCase{"event_unsorted", "cmos:\n  schedule:\n    - {t: 5, illumination_scale: 2}\n    - {t: 3, illumination_scale: 1}\n",
                {"scene.yaml:4", "cmos.schedule[1].t", "increasing time"}},
        BadCase{"event_without_t", "cmos:\n  schedule:\n    - {illumination_scale: 2}\n", {"cmos.schedule[0].t", "missing"}},
        BadCase{"event_without_change", "cmos:\n  schedule:\n    - {t: 4, ramp_s: 1}\n", {"cmos.schedule[0]", "changes nothing"}},
        BadCase{"event_unknown_key", "cmos:\n  schedule:\n    - {t: 4, gain: 2}\n", {"cmos.schedule[0].gain", "unknown key"}}),
    [](const ::testing::TestParamInfo<BadCase>& i) { return std::string(i.param.name); });

TEST(ParseCmos, SetErrorsSaySet) {
  const std::string err = error_of("cmos: {}\n", {{"cmos.jpeg.quality", "101"}});
  EXPECT_THAT(err, AllOf(HasSubstr("--set"), HasSubstr("cmos.jpeg.quality"), HasSubstr("out of range")));
}

}  // namespace
}  // namespace lfsim::sim

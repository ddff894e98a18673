// The fiducial tag keys of leader.identifier (kind, family, tag_id, tag_size_m): read
// through the identifier's key table, each bad value rejected at its file:line by the
// parser and by validate() under the same key, with the allowed values listed.
#include "lfsim/sim/geometry.hpp"
#include "lfsim/sim/scene.hpp"

#include "sim_test_util.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace lfsim::sim {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;
using test::error_of;

TEST(TagScene, DefaultsAreTag36h11AndDict4x4_50Id0) {
  const Scene a = parse_scene("leader:\n  identifier: {kind: apriltag}\n", "a.yaml");
  const std::optional<TagLayout> ta = tag_layout(a.leader.identifier);
  ASSERT_TRUE(ta.has_value());
  EXPECT_EQ(ta->family.name, "tag36h11");
  EXPECT_EQ(ta->id, 0);
  // tag_size_m 0: the bitmap (10 cells) fills the checker's 2 x 0.04 m square.
  EXPECT_DOUBLE_EQ(ta->half_side_m, a.leader.identifier.block_size_m);
  EXPECT_DOUBLE_EQ(2 * ta->black_half_m, 0.08 * 8 / 10);
  const Scene b = parse_scene("leader:\n  identifier: {kind: aruco, tag_id: 49, tag_size_m: 0.12}\n", "b.yaml");
  const std::optional<TagLayout> tb = tag_layout(b.leader.identifier);
  ASSERT_TRUE(tb.has_value());
  EXPECT_EQ(tb->family.name, "DICT_4X4_50");
  EXPECT_EQ(tb->id, 49);
  EXPECT_DOUBLE_EQ(2 * tb->black_half_m, 0.12);
  EXPECT_FALSE(tag_layout(parse_scene("name: c\n", "c.yaml").leader.identifier).has_value());
}

TEST(TagScene, CheckerSceneHashUnchanged) {
  // The tag keys are left out of the canonical text at their defaults.
  EXPECT_EQ(scene_hash(parse_scene("leader:\n  identifier: {kind: checker, tag_id: 0}\n", "a.yaml")),
            scene_hash(parse_scene("name: a\n", "a.yaml")));
}

struct TagCase {
  const char* name;
  const char* yaml;
  const char* where;    // the parser's "file:line: key:"
  const char* message;  // part of the message, both ways in
  const char* key;      // what validate() names
  void (*set)(IdentifierConfig&);
};

class TagLimits : public ::testing::TestWithParam<TagCase> {};

TEST_P(TagLimits, ParserAndValidateRejectTheSameKey) {
  const TagCase& c = GetParam();
  const std::string parsed = error_of([&] { parse_scene(c.yaml, "scene.yaml"); });
  EXPECT_THAT(parsed, StartsWith(c.where));
  EXPECT_THAT(parsed, HasSubstr(c.message));
  Scene s;
  c.set(s.leader.identifier);
  const std::string validated = error_of([&] { validate(s); });
  EXPECT_THAT(validated, StartsWith(std::string(c.key) + ": "));
  EXPECT_THAT(validated, HasSubstr(c.message));
}

INSTANTIATE_TEST_SUITE_P(
    Keys, TagLimits,
    ::testing::Values(
        TagCase{"kind", "leader:\n  identifier:\n    kind: qr\n", "scene.yaml:3: leader.identifier.kind: ",
                "unknown value 'qr' (allowed: checker, apriltag, aruco)", "leader.identifier.kind",
                [](IdentifierConfig& i) { i.kind = "qr"; }},
        TagCase{"family_unknown", "leader:\n  identifier:\n    kind: apriltag\n    family: tag99h1\n",
                "scene.yaml:4: leader.identifier.family: ", "unknown value 'tag99h1'", "leader.identifier.family",
                [](IdentifierConfig& i) {
                  i.kind = "apriltag";
                  i.family = "tag99h1";
                }},
        TagCase{"family_of_other_kind", "leader:\n  identifier:\n    kind: aruco\n    family: tag36h11\n",
                "scene.yaml:", "'tag36h11' for kind aruco (allowed: DICT_4X4_50, DICT_4X4_100",
                "leader.identifier.family",
                [](IdentifierConfig& i) {
                  i.kind = "aruco";
                  i.family = "tag36h11";
                }},
        TagCase{"family_on_checker", "leader:\n  identifier:\n    family: tag36h11\n", "scene.yaml:",
                "given for kind checker", "leader.identifier.family",
                [](IdentifierConfig& i) { i.family = "tag36h11"; }},
        TagCase{"id_beyond_family", "leader:\n  identifier:\n    kind: aruco\n    tag_id: 50\n", "scene.yaml:",
                "value 50 out of range for DICT_4X4_50 (allowed 0..49)", "leader.identifier.tag_id",
                [](IdentifierConfig& i) {
                  i.kind = "aruco";
                  i.tag_id = 50;
                }},
        TagCase{"id_negative", "leader:\n  identifier:\n    kind: apriltag\n    tag_id: -1\n",
                "scene.yaml:4: leader.identifier.tag_id: ", "out of range", "leader.identifier.tag_id",
                [](IdentifierConfig& i) {
                  i.kind = "apriltag";
                  i.tag_id = -1;
                }},
        TagCase{"size", "leader:\n  identifier:\n    tag_size_m: -0.1\n", "scene.yaml:3: leader.identifier.tag_size_m: ",
                "out of range", "leader.identifier.tag_size_m",
                [](IdentifierConfig& i) { i.tag_size_m = -0.1; }}),
    [](const ::testing::TestParamInfo<TagCase>& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace lfsim::sim

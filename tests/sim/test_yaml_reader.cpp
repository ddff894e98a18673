// Unit tests of the strict scene reader (sim/src/scene/yaml_reader.hpp).
#include "scene/yaml_reader.hpp"
#include "sim_test_util.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace lfsim::sim::yaml {
namespace {

using ::testing::HasSubstr;

Reader reader(const std::string& text, YAML::Node* keep = nullptr) {
  YAML::Node n = YAML::Load(text);
  if (keep) *keep = n;
  return Reader(n, std::make_shared<const std::string>("f.yaml"), "");
}

using test::error_of;

TEST(Range, ContainsAndDescribe) {
  EXPECT_TRUE(Range::positive().contains(1e-9));
  EXPECT_FALSE(Range::positive().contains(0.0));
  EXPECT_TRUE(Range::non_negative().contains(0.0));
  EXPECT_FALSE(Range::closed(0, 1).contains(1.0000001));
  EXPECT_FALSE(Range{}.contains(std::numeric_limits<double>::infinity()));
  EXPECT_FALSE(Range{}.contains(std::nan("")));
  EXPECT_EQ(Range::positive().describe(), "> 0");
  EXPECT_EQ(Range::closed(1, 179).describe(), "in [1, 179]");
  EXPECT_EQ(Range{}.describe(), "a finite number");
}

TEST(Reader, ReadsValuesAndDefaults) {
  Reader r = reader("a: 1.5\nb: 3\nc: true\nd: hello\ne: [1, 2, 3]\nf: [[0, 1], [2, 3]]\n");
  EXPECT_DOUBLE_EQ(r.get("a", 0.0), 1.5);
  EXPECT_EQ(r.get_int("b", 0), 3);
  EXPECT_TRUE(r.get_bool("c", false));
  EXPECT_EQ(r.get_string("d", ""), "hello");
  EXPECT_EQ(r.get_vector("e", {}), (std::vector<double>{1, 2, 3}));
  const auto pairs = r.get_pairs("f");
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[1][0], 2.0);
  EXPECT_DOUBLE_EQ(r.get("missing", 7.0), 7.0);
  EXPECT_NO_THROW(r.finish());
}

TEST(Reader, ErrorsNameFileLineAndKeyPath) {
  const std::string text = "outer:\n  inner:\n    x: abc\n    n: 1.5\n    u: -1\n    r: 5\n    e: blue\n";
  Reader root = reader(text);
  Reader in = root.child("outer").child("inner");
  EXPECT_THAT(error_of([&] { in.get("x", 0.0); }), HasSubstr("f.yaml:3: outer.inner.x: expected a number"));
  EXPECT_THAT(error_of([&] { in.get_int("n", 0); }), HasSubstr("f.yaml:4: outer.inner.n: expected an integer"));
  EXPECT_THAT(error_of([&] { in.get_u64("u", 0); }), HasSubstr("f.yaml:5: outer.inner.u: expected a non-negative"));
  EXPECT_THAT(error_of([&] { in.get("r", 0.0, Range::closed(0, 1)); }),
              HasSubstr("f.yaml:6: outer.inner.r: value 5 out of range (allowed in [0, 1])"));
  EXPECT_THAT(error_of([&] { in.get_enum("e", "red", {"red", "green"}); }),
              HasSubstr("f.yaml:7: outer.inner.e: unknown value 'blue' (allowed: red, green)"));
}

TEST(Reader, FinishReportsTheFirstUnreadKey) {
  Reader r = reader("a: 1\nbogus: 2\n");
  r.get("a", 0.0);
  EXPECT_THAT(error_of([&] { r.finish(); }), HasSubstr("f.yaml:2: bogus: unknown key"));
}

// yaml-cpp keeps a repeated key and returns the first value: the second one was
// silently ignored.
TEST(Reader, DuplicateKeysAreErrors) {
  EXPECT_THAT(error_of([] { reader("a: 1\nb: 2\na: 3\n"); }),
              HasSubstr("f.yaml:3: a: duplicate key (first given at line 1)"));
  Reader r = reader("outer:\n  x: 1\n  x: 2\n");
  EXPECT_THAT(error_of([&] { r.child("outer"); }), HasSubstr("f.yaml:3: outer.x: duplicate key"));
}

TEST(Reader, ListElementsCarryTheirIndex) {
  Reader r = reader("items:\n  - {a: 1}\n  - {a: 2, b: 3}\n");
  auto items = r.list("items");
  ASSERT_EQ(items.size(), 2u);
  items[1].get("a", 0.0);
  EXPECT_THAT(error_of([&] { items[1].finish(); }), HasSubstr("f.yaml:3: items[1].b: unknown key"));
  Reader bad = reader("items: 3\n");
  EXPECT_THAT(error_of([&] { bad.list("items"); }), HasSubstr("items: expected a list"));
  Reader scalar_child = reader("c: 3\n");
  EXPECT_THAT(error_of([&] { scalar_child.child("c"); }), HasSubstr("c: expected a map of keys"));
}

TEST(Reader, VectorsCheckSizeAndElements) {
  Reader r = reader("v: [1, 2]\nw: [1, x]\np: [[1, 2], [3]]\n");
  EXPECT_THAT(error_of([&] { r.get_array<3>("v", {0, 0, 0}); }), HasSubstr("v: expected 3 numbers, got 2"));
  EXPECT_THAT(error_of([&] { r.get_vector("w", {}); }), HasSubstr("w: element 1 is not a number"));
  EXPECT_THAT(error_of([&] { r.get_pairs("p"); }), HasSubstr("p: element 1 is not an [x, y] pair"));
}

TEST(ApplyOverride, SetsNestedKeysAndListElements) {
  YAML::Node root = YAML::Load("a:\n  b: 1\nl:\n  - {x: 1}\n  - {x: 2}\n");
  apply_override(root, "a.b", "5");
  apply_override(root, "a.c.d", "[1, 2]");
  apply_override(root, "l[1].x", "9");
  apply_override(root, "l.0.x", "8");
  EXPECT_EQ(root["a"]["b"].as<int>(), 5);
  EXPECT_EQ(root["a"]["c"]["d"][1].as<int>(), 2);
  EXPECT_EQ(root["l"][1]["x"].as<int>(), 9);
  EXPECT_EQ(root["l"][0]["x"].as<int>(), 8);
}

TEST(ApplyOverride, OverrideValuesAreReportedAsSet) {
  YAML::Node root = YAML::Load("a:\n  b: 1\n");
  apply_override(root, "a.b", "xyz");
  Reader r(root, std::make_shared<const std::string>("f.yaml"), "");
  EXPECT_THAT(error_of([&] { r.child("a").get("b", 0.0); }), HasSubstr("--set: a.b: expected a number"));
}

TEST(ApplyOverride, BadPathsAreErrors) {
  YAML::Node root = YAML::Load("a: 1\nl: [1, 2]\n");
  EXPECT_THAT(error_of([&] { apply_override(root, "a.b", "1"); }), HasSubstr("'b' is under a scalar value"));
  EXPECT_THAT(error_of([&] { apply_override(root, "l[5]", "1"); }), HasSubstr("index 5 out of range: l has 2 entries"));
  EXPECT_THAT(error_of([&] { apply_override(root, "l.x", "1"); }), HasSubstr("'x' is not a list index"));
  EXPECT_THAT(error_of([&] { apply_override(root, "", "1"); }), HasSubstr("empty key path"));
  EXPECT_THAT(error_of([&] { apply_override(root, "a", "[1, 2"); }), HasSubstr("cannot parse value"));
  EXPECT_THAT(error_of([&] { apply_override(root, "l]", "1"); }), HasSubstr("--set l]: ']' without '[' at character 2"));
  EXPECT_THAT(error_of([&] { apply_override(root, "l[x]", "1"); }), HasSubstr("list index 'x' is not a non-negative integer"));
  EXPECT_THAT(error_of([&] { apply_override(root, "[0]", "1"); }), HasSubstr("an index needs a key before it"));
  EXPECT_THAT(error_of([&] { apply_override(root, "l[0]x", "1"); }), HasSubstr("expected '.' or '[' after ']'"));
}

// An empty value once parsed as YAML null, which every getter reads as "missing": the
// override then silently restored the default instead of failing.
TEST(ApplyOverride, EmptyValueIsAnError) {
  YAML::Node root = YAML::Load("a: 1\n");
  EXPECT_THAT(error_of([&] { apply_override(root, "a", ""); }), HasSubstr("--set a: empty value"));
  EXPECT_THAT(error_of([&] { apply_override(root, "a", "  "); }), HasSubstr("--set a: empty value"));
  EXPECT_EQ(root["a"].as<int>(), 1);
}

}  // namespace
}  // namespace lfsim::sim::yaml

// The dataset's identifier look and leader colour (dataset.identifier, dataset.leader_colour):
// every declared value is drawn and recorded, the look has a generator of its own (it
// changes no other draw), and the label schema checks what is recorded.
#include "lfsim/sim/dataset/label_schema.hpp"
#include "lfsim/sim/dataset/source.hpp"
#include "lfsim/sim/scene.hpp"

#include "sim_test_util.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>

namespace lfsim::sim {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;
using ::testing::StartsWith;
using nlohmann::json;

// The shipped randomised scene (it declares every look), in small frames, without
// distractors (not needed here; they only cost render time).
Scene looks_scene(std::vector<Override> overrides = {}) {
  overrides.insert(overrides.begin(), {{"camera.width", "64"}, {"camera.height", "48"},
                                       {"dataset.distractors.count", "[0, 0]"}});
  return load_scene(test::scene_path("dataset-randomised.yaml"), overrides);
}

std::vector<json> labels_of(const Scene& scene, std::uint64_t seed, std::uint64_t n) {
  auto source = dataset::make_scene_sample_source(scene, seed);
  std::vector<json> out;
  for (std::uint64_t i = 0; i < n; ++i) {
    json l = source->make(i).labels;
    l["index"] = i;  // the writer's to add
    l["seed"] = seed;
    out.push_back(std::move(l));
  }
  return out;
}

bool within(double x, const std::array<double, 2>& r) { return x >= r[0] && x <= r[1]; }

TEST(DatasetLook, EveryDeclaredValueIsDrawnAndRecorded) {
  const Scene scene = looks_scene();
  const IdentifierRandomisation& r = scene.dataset.identifier;
  ASSERT_EQ(r.frame_colours.size(), 4u);
  ASSERT_EQ(scene.dataset.leader_colour.classes.size(), 5u);
  std::map<std::string, int> frames, inks, materials, classes;
  for (const json& l : labels_of(scene, 5, 50)) {
    SCOPED_TRACE(::testing::Message() << "sample " << l["index"]);
    EXPECT_THAT(dataset::validate_labels(l), IsEmpty());
    const json& drawn = l["randomisation"]["identifier"];
    const json& drawn_body = l["randomisation"]["leader_colour"];
    const json& look = l["appearance"]["identifier"];
    ++frames[drawn["frame_colour"]];
    ++inks[drawn["inks"]];
    ++materials[drawn["material"]];
    ++classes[drawn_body["colour_class"]];
    // What was drawn is what was rendered.
    for (const char* key : {"frame_colour", "inks", "block_aspect", "material", "specular", "border_m"}) {
      EXPECT_EQ(drawn[key], look[key]) << key;
    }
    EXPECT_EQ(drawn_body["colour"], l["appearance"]["leader_colour"]);
    EXPECT_TRUE(within(drawn["block_aspect"].get<double>(), r.block_aspect));
    EXPECT_TRUE(within(drawn["border_m"].get<double>(), r.border_m));
    EXPECT_NE(drawn["border_m"], scene.leader.identifier.border_m);
    if (drawn["material"] == "glossy") {
      EXPECT_TRUE(within(drawn["specular"].get<double>(), r.specular));
    } else {
      EXPECT_EQ(drawn["specular"], scene.leader.identifier.specular);
    }
    EXPECT_EQ(look["shininess"], scene.leader.identifier.shininess);
    // The body's colour in its class (scene_source.cpp's ranges).
    const std::string cls = drawn_body["colour_class"];
    const double red = drawn_body["colour"][0], green = drawn_body["colour"][1], blue = drawn_body["colour"][2];
    if (cls == "red") {
      EXPECT_TRUE(within(red, {0.45, 0.9}) && within(green, {0.02, 0.15}) && within(blue, {0.02, 0.15}));
    } else if (cls == "green") {
      EXPECT_TRUE(within(green, {0.3, 0.7}) && within(red, {0.02, 0.15}) && within(blue, {0.02, 0.2}));
    } else if (cls == "grey") {
      EXPECT_TRUE(red == green && green == blue && within(red, {0.2, 0.7}));
    } else if (cls == "dark") {
      EXPECT_TRUE(within(red, {0.02, 0.2}) && within(green, {0.02, 0.2}) && within(blue, {0.02, 0.2}));
    }
  }
  // Each of 5 equally likely classes occurs in 50 draws but with probability
  // 5 (4/5)^50 = 7e-5; the frames (4), inks and materials (2) miss less often.
  EXPECT_EQ(frames.size(), 4u);
  EXPECT_EQ(inks.size(), 2u);
  EXPECT_EQ(materials.size(), 2u);
  EXPECT_EQ(classes.size(), 5u);
}

TEST(DatasetLook, OwnGeneratorSoEveryOtherDrawKeepsItsValue) {
  const Scene with = looks_scene();
  const Scene without = looks_scene({{"dataset.identifier", "{}"}, {"dataset.leader_colour", "{}"}});
  ASSERT_TRUE(without.dataset.identifier.frame_colours.empty());
  const std::vector<json> a = labels_of(with, 9, 12), b = labels_of(without, 9, 12);
  for (std::size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE(i);
    json ra = a[i]["randomisation"], rb = b[i]["randomisation"];
    // Without a look section the sample is the scene's own look.
    EXPECT_EQ(rb["identifier"]["frame_colour"], without.leader.identifier.frame_colour);
    EXPECT_EQ(rb["identifier"]["block_aspect"], without.leader.identifier.block_aspect);
    EXPECT_EQ(rb["identifier"]["border_m"], without.leader.identifier.border_m);
    EXPECT_TRUE(rb["leader_colour"]["colour_class"].is_null());
    EXPECT_EQ(rb["leader_colour"]["colour"], without.leader.colour);
    // The occluder's size follows the plate's (its presence does not).
    EXPECT_EQ(ra["occluder"].is_null(), rb["occluder"].is_null());
    for (json* r : {&ra, &rb}) {
      r->erase("identifier");
      r->erase("leader_colour");
      r->erase("occluder");
    }
    EXPECT_EQ(ra, rb);
    EXPECT_EQ(a[i]["identifier"]["centre_world"], b[i]["identifier"]["centre_world"]);
  }
}

TEST(DatasetLook, LabelSchemaChecksTheLook) {
  const std::vector<json> samples = labels_of(looks_scene(), 2, 1);
  const json good = samples[0];
  ASSERT_THAT(dataset::validate_labels(good), IsEmpty());
  auto problems = [&](auto change) {
    json j = good;
    change(j);
    return dataset::validate_labels(j);
  };
  EXPECT_THAT(problems([](json& j) { j["appearance"]["identifier"]["frame_colour"] = "pink"; }),
              ElementsAre(StartsWith("appearance.identifier.frame_colour: unknown value \"pink\"")));
  EXPECT_THAT(problems([](json& j) { j["randomisation"]["identifier"]["block_aspect"] = 9; }),
              ElementsAre(StartsWith("randomisation.identifier.block_aspect: value 9 out of range")));
  EXPECT_THAT(problems([](json& j) { j["randomisation"]["leader_colour"]["colour_class"] = "blue"; }),
              ElementsAre(StartsWith("randomisation.leader_colour.colour_class: unknown value \"blue\"")));
  // Labels written before the look was recorded still pass.
  EXPECT_THAT(problems([](json& j) {
                j.erase("appearance");
                j["randomisation"].erase("identifier");
                j["randomisation"].erase("leader_colour");
              }),
              IsEmpty());
}

}  // namespace
}  // namespace lfsim::sim

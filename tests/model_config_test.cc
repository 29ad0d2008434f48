#include "config/model_config.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "engine/model/structure.h"
#include "proto/model_json.h"

namespace vida::config {
namespace {

namespace fs = std::filesystem;

std::string WriteYaml(const std::string& name, const std::string& text) {
  const fs::path p =
      fs::temp_directory_path() / ("vida-cfg-" + std::to_string(::getpid()) + "-" + name);
  std::ofstream(p) << text;
  return p.string();
}

const char* kModel = R"(model:
  pipe: {outer_diameter: 0.2731, inner_diameter: 0.2639, inertia: 3.4977e-5,
         youngs_modulus: 200.0e9, density: 7800, span: 12.0, elements: 8}
  supports:
    - {node: 1, stiffness: 8.95e6, mass: 11440}
    - {node: 9, stiffness: 8.95e6, mass: 11440}
  damping: {rayleigh: {ratio: 0.02, modes: [1, 3]}}
  bumper: {node: 5, v_min: 1.0e-4}
)";

TEST(ModelConfig, PaperConfigLoads) {
  auto s = LoadModelConfig(std::string(VIDA_SOURCE_DIR) + "/configs/paper.yaml");
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ(s->supports.size(), 2u);
  EXPECT_EQ(s->supports[1].mass, 11440);
  ASSERT_EQ(s->bumpers.size(), 1u);
  EXPECT_EQ(s->bumpers[0].node, 5);
  auto st = model::Structure::Build(*s);
  ASSERT_TRUE(st);
  EXPECT_NEAR(st->t1(), 0.2296, 5e-4);
}

TEST(ModelConfig, SpringsOnlyByOmittingMass) {
  std::string text = kModel;
  for (auto p = text.find(", mass: 11440"); p != std::string::npos; p = text.find(", mass: 11440"))
    text.erase(p, std::string(", mass: 11440").size());
  auto s = LoadModelConfig(WriteYaml("springs.yaml", text));
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ(s->supports[0].mass, 0.0);
  EXPECT_NEAR(model::Structure::Build(*s)->t1(), 0.19, 0.01);
}

struct Bad {
  std::string name, from, to, expect;
  friend void PrintTo(const Bad& b, std::ostream* os) { *os << b.name; }
};
class BadModel : public ::testing::TestWithParam<Bad> {};

TEST_P(BadModel, NamesKeyAndLine) {
  std::string text = kModel;
  const Bad& b = GetParam();
  const auto p = text.find(b.from);
  ASSERT_NE(p, std::string::npos);
  text.replace(p, b.from.size(), b.to);
  const std::string path = WriteYaml(b.name + ".yaml", text);
  auto s = LoadModelConfig(path);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find(path), std::string::npos) << s.error();
  EXPECT_NE(s.error().find(b.expect), std::string::npos) << s.error();
}

INSTANTIATE_TEST_SUITE_P(
    Faults, BadModel,
    ::testing::Values(
        Bad{"unknown", "span: 12.0", "span: 12.0, colour: red",
            ":3: model.pipe.colour: unknown key"},
        Bad{"type", "span: 12.0", "span: twelve", "model.pipe.span: must be a number"},
        Bad{"negative", "span: 12.0", "span: -12.0", ":3: model.pipe.span: must be > 0"},
        Bad{"bumper", "node: 5,", "node: 12,", ":8: model.bumper.node: 12 does not exist"},
        Bad{"support", "node: 9,", "node: 10,", ":6: model.supports[1].node: 10 does not exist"},
        Bad{"ratio", "ratio: 0.02", "ratio: 1.5",
            "model.damping.rayleigh.ratio: must be in [0, 1)"},
        Bad{"modes", "modes: [1, 3]", "modes: [1, 30]", "model.damping.rayleigh.modes"},
        Bad{"missing", "youngs_modulus: 200.0e9,", "", "model.pipe.youngs_modulus: is required"},
        Bad{"yaml", "bumper: {node: 5", "bumper: {node: [5", "invalid YAML"},
        Bad{"infinite", "span: 12.0", "span: .inf",
            ":3: model.pipe.span: must be finite, not '.inf'"},
        Bad{"misspelt", "span: 12.0", "spn: 12.0",
            ":3: model.pipe.spn: unknown key, did you mean `span`?"},
        Bad{"mode_fraction", "modes: [1, 3]", "modes: [1, 2.5]",
            "model.damping.rayleigh.modes: mode numbers are integers"},
        Bad{"mode_inf", "modes: [1, 3]", "modes: [1, .inf]",
            "model.damping.rayleigh.modes[1]: must be finite"},
        Bad{"both_forms", "bumper: {node: 5, v_min: 1.0e-4}",
            "bumper: {node: 5, v_min: 1.0e-4}\n  bumpers: [{node: 3}]",
            "model.bumpers: give either bumper (one bumper) or bumpers (a list), not both"},
        Bad{"duplicate", "bumper: {node: 5, v_min: 1.0e-4}", "bumpers: [{node: 3}, {node: 3}]",
            ":8: model.bumpers[1].node: 3 has a bumper already (bumpers[0])"},
        Bad{"out_of_range", "bumper: {node: 5, v_min: 1.0e-4}", "bumpers: [{node: 3}, {node: 12}]",
            ":8: model.bumpers[1].node: 12 does not exist (nodes are 1..9)"},
        Bad{"own_cor", "bumper: {node: 5, v_min: 1.0e-4}", "bumpers: [{node: 3, cor: 1.5}]",
            "model.bumpers[0].cor: must be in [0, 1]"},
        Bad{"bumper_key", "bumper: {node: 5, v_min: 1.0e-4}", "bumpers: [{node: 3, gapp: 0.1}]",
            "model.bumpers[0].gapp: unknown key, did you mean `gap`?"},
        Bad{"count_below_v_min", "bumper: {node: 5, v_min: 1.0e-4}",
            "bumper: {node: 5, v_min: 1.0e-2}", ":8: model.bumper.count_speed: must be >= v_min"},
        Bad{"episode_gap", "bumper: {node: 5, v_min: 1.0e-4}", "bumper: {node: 5, episode_gap: -1}",
            "model.bumper.episode_gap: must be > 0"}),
    [](const auto& i) { return i.param.name; });

TEST(ModelConfig, BumpersListWithOwnGapAndCor) {
  std::string text = kModel;
  const std::string one = "bumper: {node: 5, v_min: 1.0e-4}";
  text.replace(text.find(one), one.size(),
               "bumpers: [{node: 3}, {node: 7, v_min: 2.0e-4, gap: 0.05, cor: 0.3}]");
  auto s = LoadModelConfig(WriteYaml("two.yaml", text));
  ASSERT_TRUE(s) << s.error();
  ASSERT_EQ(s->bumpers.size(), 2u);
  EXPECT_EQ(s->bumpers[0].node, 3);
  EXPECT_EQ(s->bumpers[0].v_min, 1.0e-4);
  EXPECT_FALSE(s->bumpers[0].gap);
  EXPECT_FALSE(s->bumpers[0].cor);
  EXPECT_EQ(s->bumpers[1].node, 7);
  EXPECT_EQ(s->bumpers[1].v_min, 2.0e-4);
  EXPECT_EQ(s->bumpers[1].gap, 0.05);
  EXPECT_EQ(s->bumpers[1].cor, 0.3);
  // Several bumpers travel as a list and come back the same.
  const nlohmann::json j = proto::ModelToJson(*s);
  EXPECT_FALSE(j.contains("bumper"));
  EXPECT_EQ(j.at("bumpers").dump(),
            R"([{"count_speed":0.001,"node":3,"v_min":0.0001},)"
            R"({"cor":0.3,"count_speed":0.001,"gap":0.05,"node":7,"v_min":0.0002}])");
  const auto back = proto::ModelFromJson(j);
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(proto::ModelToJson(*back), j);
}

TEST(ModelConfig, OneBumperSerialisesAsItAlwaysDid) {
  // The campaign identity and the job ids hash this text: existing databases must resume. (Its
  // one change, count_speed, came with vida-engine 0.2.0, whose identity differs anyway.)
  auto s = LoadModelConfig(std::string(VIDA_SOURCE_DIR) + "/configs/paper.yaml");
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ(
      proto::ModelToJson(*s).dump(),
      R"({"bumper":{"count_speed":0.001,"node":5,"v_min":0.0001},"damping":{"alpha":0.0,"beta":0.0,)"
      R"("frequency_a_hz":0.0,"frequency_b_hz":0.0,"kind":0,"mode_a":1,"mode_b":3,)"
      R"("ratio":0.02},"pipe":{"added_mass_per_length":0.0,"area":0.0,"density":7800.0,)"
      R"("elements":8,"inertia":3.4977e-05,"inner_diameter":0.2639,"outer_diameter":0.2731,)"
      R"("span":12.0,"youngs_modulus":200000000000.0},"supports":[{"fix_rotation":false,)"
      R"("fix_translation":false,"mass":11440.0,"node":1,"rotational_stiffness":0.0,)"
      R"("stiffness":8950000.0},{"fix_rotation":false,"fix_translation":false,"mass":11440.0,)"
      R"("node":9,"rotational_stiffness":0.0,"stiffness":8950000.0}]})");
  // The same one bumper written as a list is the same model, and the same text.
  std::string text = kModel;
  const std::string one = "bumper: {node: 5, v_min: 1.0e-4}";
  text.replace(text.find(one), one.size(), "bumpers: [{node: 5}]");
  auto list = LoadModelConfig(WriteYaml("list.yaml", text));
  ASSERT_TRUE(list) << list.error();
  EXPECT_EQ(proto::ModelToJson(*list), proto::ModelToJson(*s));
}

TEST(ModelConfig, CountingKeys) {
  std::string text = kModel;
  const std::string one = "bumper: {node: 5, v_min: 1.0e-4}";
  text.replace(text.find(one), one.size(),
               "bumper: {node: 5, v_min: 1.0e-5, count_speed: 2.0e-3, episode_gap: 0.1}");
  auto s = LoadModelConfig(WriteYaml("counting.yaml", text));
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ(s->bumpers[0].count_speed, 2.0e-3);
  EXPECT_EQ(s->bumpers[0].episode_gap, 0.1);
  const nlohmann::json j = proto::ModelToJson(*s);
  EXPECT_EQ(j.at("bumper").dump(),
            R"({"count_speed":0.002,"episode_gap":0.1,"node":5,"v_min":1e-05})");
  // A model stored by vida-engine 0.1 had no count_speed: it counted every rebound above v_min.
  nlohmann::json old = j;
  old["bumper"].erase("count_speed");
  old["bumper"].erase("episode_gap");
  const auto back = proto::ModelFromJson(old);
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->bumpers[0].count_speed, 1.0e-5);
  EXPECT_FALSE(back->bumpers[0].episode_gap);
}

TEST(ModelConfig, MissingFile) {
  auto s = LoadModelConfig("/nonexistent/model.yaml");
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("no such file"), std::string::npos);
}

}  // namespace
}  // namespace vida::config

// The config history of a campaign database (store/config_history.h): run 1 seeded from a
// database made before it, each run appended, the campaign row following the latest config.
#include "store/config_history.h"

#include <gtest/gtest.h>

namespace vida::store {
namespace {

std::unique_ptr<Store> WithCampaign(const std::string& text) {
  auto s = Store::Open(":memory:");
  EXPECT_TRUE(s) << s.error();
  CampaignRow c;
  c.name = "t";
  c.config_path = "first.yaml";
  c.config_text = text;
  c.config_hash = "hash-1";
  c.model_hash = "m";
  c.model_json = c.integrator_json = "{}";
  c.engine_version = "v";
  c.t1_s = c.period_s = 0.23;
  EXPECT_TRUE((*s)->CreateCampaign(c));
  EXPECT_TRUE((*s)->Flush());
  return std::move(s).value();
}

TEST(ConfigHistory, AnOlderDatabasesConfigBecomesRunOneOnce) {
  auto st = WithCampaign("stages: {}\n");
  ASSERT_TRUE(SeedConfigHistory(*st));
  ASSERT_TRUE(SeedConfigHistory(*st));  // not again: the history is no longer empty
  ASSERT_TRUE(st->Flush());
  auto h = ConfigHistory(*st);
  ASSERT_TRUE(h) << h.error();
  ASSERT_EQ(h->size(), 1u);
  EXPECT_EQ((*h)[0].run, 1);
  EXPECT_EQ((*h)[0].config_path, "first.yaml");
  EXPECT_EQ((*h)[0].config_hash, "hash-1");
  EXPECT_EQ((*h)[0].config_text, "stages: {}\n");
  EXPECT_FALSE((*h)[0].changed);  // NULL: nothing before it
  EXPECT_FALSE((*h)[0].warnings);
  EXPECT_GT((*h)[0].run_at_s, 1.6e9);  // the campaign's creation time, s since the epoch
}

TEST(ConfigHistory, EachRunIsAppendedAndTheCampaignFollowsTheLatest) {
  auto st = WithCampaign("a: 1\n");
  ASSERT_TRUE(SeedConfigHistory(*st));
  ConfigRun r;
  r.config_path = "second.yaml";
  r.config_hash = "hash-2";
  r.config_text = "a: 1\nstages: {ida: {}}\n";
  r.changed = "stages";
  r.warnings = "w1\nw2";
  ASSERT_TRUE(AppendConfigRun(*st, r));
  ASSERT_TRUE(st->Flush());
  auto h = ConfigHistory(*st);
  ASSERT_TRUE(h) << h.error();
  ASSERT_EQ(h->size(), 2u);
  EXPECT_EQ((*h)[1].run, 2);
  EXPECT_EQ((*h)[1].changed.value_or("NULL"), "stages");
  EXPECT_EQ((*h)[1].warnings.value_or("NULL"), "w1\nw2");
  EXPECT_GE((*h)[1].run_at_s, (*h)[0].run_at_s);
  // What the stages, the report and `vida status` read: the latest config.
  auto c = st->Campaign();
  ASSERT_TRUE(c && *c);
  EXPECT_EQ((*c)->config_text, r.config_text);
  EXPECT_EQ((*c)->config_hash, "hash-2");
  EXPECT_EQ((*c)->config_path, "second.yaml");
}

TEST(ConfigHistory, NoCampaignNoRun) {
  auto s = Store::Open(":memory:");
  ASSERT_TRUE(s);
  ASSERT_TRUE(SeedConfigHistory(**s));  // nothing to seed from
  auto h = ConfigHistory(**s);
  ASSERT_TRUE(h);
  EXPECT_TRUE(h->empty());
  ConfigRun r;
  r.config_path = "x.yaml";
  EXPECT_FALSE(AppendConfigRun(**s, r));  // a history needs its campaign
}

}  // namespace
}  // namespace vida::store

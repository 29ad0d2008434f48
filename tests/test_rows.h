// Rows for tests that make a campaign database by hand (store_test, report_data_test): a
// campaign of no real model, enough for the store to hold jobs and results.
#pragma once

#include "store/store.h"

namespace vida::testing {

// Named "t" (t.yaml, config "x"), model and integrator "{}", T1 = period = 0.23 s.
inline store::CampaignRow SmallCampaignRow() {
  store::CampaignRow c;
  c.name = "t";
  c.config_path = "t.yaml";
  c.config_text = "x";
  c.config_hash = c.model_hash = "h";
  c.model_json = c.integrator_json = "{}";
  c.engine_version = "v";
  c.t1_s = c.period_s = 0.23;
  return c;
}

}  // namespace vida::testing

// A campaign database in memory for the tests of the analysis stages: two records, campaign
// jobs, and results computed from made-up functions of the design point.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "store/store.h"

namespace vida::testing {

// Two records (ha: Sa(period) 0.5 g, hb: 0.25 g) and no jobs.
inline std::unique_ptr<store::Store> StageCampaign() {
  auto s = store::Store::Open(":memory:");
  EXPECT_TRUE(s) << s.error();
  store::CampaignRow c;
  c.name = "stages";
  c.model_json = c.integrator_json = "{}";
  c.t1_s = c.period_s = 0.23;
  EXPECT_TRUE((*s)->CreateCampaign(c));
  EXPECT_TRUE((*s)->PutRecord({"ha", "a.AT2", "a.txt", "", 0.01, 3, 0.02, 0.3, 0.5}, {1, 2, 3}));
  EXPECT_TRUE((*s)->PutRecord({"hb", "b.AT2", "b.txt", "", 0.01, 3, 0.02, 0.3, 0.25}, {1, 2, 3}));
  EXPECT_TRUE((*s)->Flush());
  return std::move(s).value();
}

// The outputs a test gives a job: O1 and n_imp of its design point and record.
struct Outcome {
  double o1 = 0;
  long n_imp = 0;
};
using OutcomeOf = std::function<Outcome(const store::JobRow&)>;

// Stores the job's result.
inline void StoreResult(store::Store& st, const store::JobRow& j, const OutcomeOf& f) {
  const Outcome o = f(j);
  store::ResultRow r;
  r.job_seq = *st.JobSeq(j.id);
  r.job_id = j.id;
  r.o1 = o.o1;
  r.n_imp = r.n_imp_all = o.n_imp;
  r.worker = "w";
  r.attempts = 1;
  EXPECT_TRUE(*st.Complete(r));
}

// The pending jobs of one stage.
inline std::vector<store::JobRow> PendingOf(store::Store& st, const std::string& stage) {
  auto pending = st.PendingJobs(0, 1000000);
  EXPECT_TRUE(pending) << pending.error();
  std::vector<store::JobRow> out;
  for (const store::JobRow& j : *pending)
    if (j.stage == stage) out.push_back(j);
  return out;
}

// Campaign jobs at `points` (gap, COR, Sa) under both records, each with its result.
inline void CampaignResults(store::Store& st, const std::vector<std::array<double, 3>>& points,
                            const OutcomeOf& f) {
  std::vector<store::JobRow> jobs;
  for (size_t p = 0; p < points.size(); ++p)
    for (const char* rec : {"ha", "hb"}) {
      store::JobRow j;
      j.id = "campaign-" + std::to_string(p) + rec;
      j.stage = "campaign";
      j.design_point = static_cast<long>(p);
      j.point_kind = "factorial";
      j.record_hash = rec;
      j.gap_m = points[p][0];
      j.cor = points[p][1];
      j.sa_g = points[p][2];
      jobs.push_back(j);
    }
  EXPECT_EQ(*st.InsertJobs(jobs), static_cast<long>(jobs.size()));
  for (const store::JobRow& j : jobs) StoreResult(st, j, f);
  EXPECT_TRUE(st.Flush());
}

}  // namespace vida::testing

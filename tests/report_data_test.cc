// The report's data is made at the time of the clock it is given: status.timing.now is that
// clock's wall time, in the live status and in the whole report alike. Its throughput is that of
// the results between the first and the last.
#include "report/report_data.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "engine/common/clock.h"
#include "engine/testing/test_models.h"
#include "proto/model_json.h"
#include "store/store.h"
#include "tests/raw_sql.h"
#include "tests/test_rows.h"

namespace vida::report {
namespace {

// A campaign database on disk with one record and four jobs, three of them done, received at
// 1000, 1004 and 1010 s.
std::string SmallCampaign() {
  const std::string d = ::testing::TempDir() + "/report-clock";
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  const std::string p = d + "/c.db";
  auto s = store::Store::Open(p);
  EXPECT_TRUE(s) << s.error();
  EXPECT_TRUE((*s)->CreateCampaign(testing::SmallCampaignRow()));
  store::RecordRow r;
  r.hash = "rec";
  r.name = "r.AT2";
  r.dt_s = 0.01;
  r.npts = 3;
  EXPECT_TRUE((*s)->PutRecord(r, {1.0, 2.0, 3.0}));
  std::vector<store::JobRow> jobs(4);
  for (int i = 0; i < 4; ++i) {
    jobs[i].id = "job" + std::to_string(i);
    jobs[i].design_point = i;
    jobs[i].record_hash = "rec";
    jobs[i].gap_m = 0.05;
    jobs[i].cor = 0.5;
    jobs[i].sa_g = 1.0;
  }
  EXPECT_EQ(*(*s)->InsertJobs(jobs), 4);
  for (int i = 0; i < 3; ++i) {
    store::ResultRow res;
    res.job_seq = i + 1;
    res.job_id = jobs[i].id;
    res.worker = "w";
    res.attempts = 1;
    EXPECT_TRUE((*s)->Complete(res));
  }
  EXPECT_TRUE((*s)->Flush());
  s = Error{"closed"};
  EXPECT_EQ(testing::RawSql(p,
                            "UPDATE results SET received_at = CASE job_seq WHEN 1 THEN 1000"
                            " WHEN 2 THEN 1004 ELSE 1010 END"),
            "");
  return p;
}

TEST(ReportData, StatusIsMadeAtTheTimeOfItsClock) {
  const std::string db = SmallCampaign();
  const FakeClock clock(1000.0, 1.7e9);
  auto status = BuildStatus(db, clock);
  ASSERT_TRUE(status) << status.error();
  EXPECT_EQ((*status)["timing"]["now"].get<double>(), 1.7e9);
  EXPECT_EQ((*status)["jobs"]["done"].get<long>(), 3);
  // 3 results in 10 s: 2 intervals between them, 0.2 results/s.
  EXPECT_DOUBLE_EQ((*status)["timing"]["jobs_per_s"].get<double>(), 0.2);
  EXPECT_EQ((*status)["timing"]["first_result"].get<double>(), 1000.0);
  EXPECT_EQ((*status)["timing"]["last_result"].get<double>(), 1010.0);
  ReportOptions o;
  o.waves = false;
  o.clock = &clock;
  auto report = BuildReport(db, o);
  ASSERT_TRUE(report) << report.error();
  EXPECT_EQ((*report)["status"]["timing"]["now"].get<double>(), 1.7e9);
}

// A campaign of `model` whose one record has the metadata source `source` ("generator" for a
// synthesised record), with no IDA.
std::string CampaignOf(const model::ModelSpec& model, const std::string& source) {
  const std::string d = ::testing::TempDir() + "/report-paper";
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  const std::string p = d + "/c.db";
  auto s = store::Store::Open(p);
  EXPECT_TRUE(s) << s.error();
  store::CampaignRow c = testing::SmallCampaignRow();
  c.model_json = proto::ModelToJson(model).dump();
  EXPECT_TRUE((*s)->CreateCampaign(c));
  store::RecordRow r;
  r.hash = "rec";
  r.name = "r.AT2";
  r.dt_s = 0.01;
  r.npts = 3;
  r.metadata_source = source;
  EXPECT_TRUE((*s)->PutRecord(r, {1.0, 2.0, 3.0}));
  EXPECT_TRUE((*s)->Flush());
  return p;
}

// The paper comparison is for the paper's span under real records; the time histories need
// the IDA, and say so without it.
TEST(ReportData, ThePaperComparisonIsForThePapersSpanUnderRealRecords) {
  ReportOptions o;
  o.waves = false;
  auto real = BuildReport(CampaignOf(testing::PaperModel(), "AT2 header"), o);
  ASSERT_TRUE(real) << real.error();
  EXPECT_TRUE((*real)["campaign"]["paper"].get<bool>());
  EXPECT_EQ((*real)["histories"]["empty"], "no IDA results: the ida stage has not run");
  auto synthetic = BuildReport(CampaignOf(testing::PaperModel(), "generator"), o);
  ASSERT_TRUE(synthetic) << synthetic.error();
  EXPECT_FALSE((*synthetic)["campaign"]["paper"].get<bool>());
  model::ModelSpec longer = testing::PaperModel();
  longer.pipe.span = 15.0;
  auto other = BuildReport(CampaignOf(longer, "AT2 header"), o);
  ASSERT_TRUE(other) << other.error();
  EXPECT_FALSE((*other)["campaign"]["paper"].get<bool>());
}

}  // namespace
}  // namespace vida::report

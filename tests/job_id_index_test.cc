// The unique index of the job ids (schema version 6, docs/performance.md "Inserts that do not
// slow with the table"): a fresh expansion builds it after its rows, an expansion interrupted
// while it was deferred gets it when the database is next opened, and a database made before
// version 6 keeps its column UNIQUE and resumes as it did. In every case a job id is stored once,
// the first job of an id keeps its place (seq), and the ids are the content hashes they were.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "scheduler/campaign.h"
#include "store/store.h"
#include "tests/raw_sql.h"
#include "tests/test_rows.h"

namespace vida::store {
namespace {

std::string Path(const std::string& name) {
  const std::string p = ::testing::TempDir() + "/job_id_index_" + name + ".db";
  for (const char* side : {"", "-wal", "-shm"}) std::filesystem::remove(p + side);
  return p;
}

// A grid campaign of `points` points under two records: point 1 repeats point 0 (same levels,
// so the same two ids), as a CCD's repeated centre point does.
scheduler::PreparedCampaign Campaign(int points) {
  scheduler::PreparedCampaign c;
  c.spec.path = "grid.yaml";
  c.row.name = "grid";
  c.row.engine_version = scheduler::kEngineVersion;
  c.row.period_s = c.row.t1_s = 0.23;
  c.model_json = {{"bumper", {{"node", 5}}}};
  c.integrator_json = {{"integrator", "exact"}};
  c.row.model_json = c.model_json.dump();
  c.row.integrator_json = c.integrator_json.dump();
  for (const char* hash : {"aaaaaaaaaaaaaaaa", "bbbbbbbbbbbbbbbb"}) {
    scheduler::LoadedRecord r;
    r.row.hash = hash;
    r.row.name = std::string(hash, 1) + ".AT2";
    r.row.sa_period_g = 0.5;
    r.record.dt = 0.01;
    r.record.accel = {0.0, 1.0, 0.0};
    c.records.push_back(r);
  }
  for (int p = 0; p < points; ++p)
    c.points.push_back({p == 1 ? 0.04 : 0.04 + 0.01 * p, 0.5, 1.0, "grid"});
  return c;
}

// The ids of a campaign's expansion, first occurrences only, in expansion order.
std::vector<std::string> Ids(const scheduler::PreparedCampaign& c) {
  std::vector<std::string> ids;
  scheduler::ForEachJobChunk(c, 3, [&](std::vector<JobRow>& chunk) {
    for (const JobRow& j : chunk)
      if (std::find(ids.begin(), ids.end(), j.id) == ids.end()) ids.push_back(j.id);
  });
  return ids;
}

std::vector<std::vector<std::string>> Rows(const std::string& path, const std::string& sql) {
  std::string error;
  auto rows = testing::RawRows(path, sql, &error);
  EXPECT_EQ(error, "") << sql;
  return rows;
}

// The stored ids by seq.
std::vector<std::string> StoredIds(const std::string& path) {
  std::vector<std::string> ids;
  for (const auto& r : Rows(path, "SELECT id FROM jobs ORDER BY seq")) ids.push_back(r[0]);
  return ids;
}

// The unique indexes of jobs and their columns: "jobs_id(id)", "sqlite_autoindex_jobs_1(id)".
std::vector<std::vector<std::string>> UniqueIndexes(const std::string& path) {
  return Rows(path,
              "SELECT l.name, (SELECT group_concat(name) FROM pragma_index_info(l.name))"
              " FROM pragma_index_list('jobs') l WHERE l.\"unique\" = 1 ORDER BY l.name");
}

const std::vector<std::vector<std::string>> kJobsId = {{"jobs_id", "id"}};

TEST(JobIdIndex, AFreshExpansionStoresEachIdOnceAndIndexesThem) {
  const std::string p = Path("fresh");
  const auto c = Campaign(4);  // 8 jobs, 2 of them repeats
  {
    auto s = Store::Open(p);
    ASSERT_TRUE(s) << s.error();
    EXPECT_EQ(UniqueIndexes(p), kJobsId);  // a new database has the index from the start
    auto added = scheduler::Install(**s, c);
    ASSERT_TRUE(added) << added.error();
    EXPECT_EQ(*added, 6);
    auto again = scheduler::Install(**s, c);  // a re-run: nothing new
    ASSERT_TRUE(again) << again.error();
    EXPECT_EQ(*again, 0);
  }
  EXPECT_EQ(UniqueIndexes(p), kJobsId);
  EXPECT_EQ(StoredIds(p), Ids(c));  // in expansion order: the first job of an id stays
  // Point 1's jobs were point 0's: none is stored under design point 1.
  EXPECT_EQ(Rows(p, "SELECT DISTINCT design_point FROM jobs ORDER BY 1"),
            (std::vector<std::vector<std::string>>{{"0"}, {"2"}, {"3"}}));
  // A grown design into the indexed table: only its new jobs.
  auto s = Store::Open(p);
  ASSERT_TRUE(s) << s.error();
  auto deferred = (*s)->DeferJobIdIndex();
  ASSERT_TRUE(deferred) << deferred.error();
  EXPECT_FALSE(*deferred);  // the table has jobs: the index stays
  auto grown = scheduler::Install(**s, Campaign(5));
  ASSERT_TRUE(grown) << grown.error();
  EXPECT_EQ(*grown, 2);
  s->reset();
  EXPECT_EQ(StoredIds(p), Ids(Campaign(5)));
}

// The state a kill -9 leaves when it comes after a commit of a fresh expansion and before the
// index is built: rows, repeats among them, no index. The next open builds it and removes the
// repeats (with the excitation of a repeated harmonic job); nothing is inserted twice after.
TEST(JobIdIndex, AnInterruptedExpansionIsIndexedWhenTheDatabaseIsNextOpened) {
  const std::string p = Path("interrupted");
  std::vector<JobRow> jobs;
  for (const char* id : {"a", "b", "a", "c", "b", "h", "h"}) {
    JobRow j;
    j.id = id;
    j.design_point = static_cast<long>(jobs.size());
    if (j.id == "h") {
      j.kind = "harmonic";
      j.harmonic = HarmonicJob{1.0, 2.0 + static_cast<double>(jobs.size()), 128, 3, 2};
    }
    jobs.push_back(j);
  }
  {
    auto s = Store::Open(p);
    ASSERT_TRUE(s) << s.error();
    ASSERT_TRUE((*s)->CreateCampaign(testing::SmallCampaignRow()));
    auto deferred = (*s)->DeferJobIdIndex();
    ASSERT_TRUE(deferred) << deferred.error();
    EXPECT_TRUE(*deferred);
    auto n = (*s)->InsertJobs(jobs);
    ASSERT_TRUE(n) << n.error();
    EXPECT_EQ(*n, 7);  // without the index every row goes in
    ASSERT_TRUE((*s)->Flush());
  }
  EXPECT_TRUE(UniqueIndexes(p).empty());
  {
    auto s = Store::Open(p);
    ASSERT_TRUE(s) << s.error();
    auto n = (*s)->InsertJobs(jobs);
    ASSERT_TRUE(n) << n.error();
    EXPECT_EQ(*n, 0);
    ASSERT_TRUE((*s)->Flush());
  }
  EXPECT_EQ(UniqueIndexes(p), kJobsId);
  EXPECT_EQ(Rows(p, "SELECT seq, id, design_point FROM jobs ORDER BY seq"),
            (std::vector<std::vector<std::string>>{
                {"1", "a", "0"}, {"2", "b", "1"}, {"4", "c", "3"}, {"6", "h", "5"}}));
  EXPECT_EQ(Rows(p, "SELECT job_seq, frequency_hz FROM harmonic_jobs"),
            (std::vector<std::vector<std::string>>{{"6", "7.0"}}));
}

// A database made before schema version 6: the jobs table of version 5 (id TEXT NOT NULL
// UNIQUE), as an older vida left it with part of a campaign expanded. Opened, it is version 6
// with its column UNIQUE as the only index of the ids (no second one to keep up), and the
// campaign resumes: the expansion adds the jobs it lacks, under the ids a fresh database gives.
TEST(JobIdIndex, ADatabaseOfVersion5KeepsItsUniqueColumnAndResumes) {
  const std::string p = Path("version5");
  {
    auto s = Store::Open(p);
    ASSERT_TRUE(s) << s.error();
    ASSERT_TRUE(scheduler::Install(**s, Campaign(2)));
  }
  ASSERT_EQ(testing::RawSql(p, R"SQL(
PRAGMA legacy_alter_table = ON;
BEGIN;
CREATE TABLE jobs_v5 (
  seq            INTEGER PRIMARY KEY,
  id             TEXT NOT NULL UNIQUE,
  stage          TEXT NOT NULL,
  kind           TEXT NOT NULL,
  design_point   INTEGER NOT NULL,
  point_kind     TEXT NOT NULL,
  record_hash    TEXT REFERENCES records(hash),
  gap_m          REAL NOT NULL,
  cor            REAL NOT NULL,
  sa_g           REAL NOT NULL,
  scale_factor   REAL NOT NULL,
  status         TEXT NOT NULL DEFAULT 'pending'
                 CHECK (status = 'pending' OR status = 'leased' OR status = 'done'
                        OR status = 'failed'),
  attempts       INTEGER NOT NULL DEFAULT 0,
  worker         TEXT,
  lease_deadline REAL,
  error          TEXT,
  updated_at     REAL
, im REAL);
INSERT INTO jobs_v5 SELECT * FROM jobs;
DROP TABLE jobs;
ALTER TABLE jobs_v5 RENAME TO jobs;
CREATE INDEX jobs_status ON jobs(status);
CREATE INDEX jobs_point ON jobs(stage, design_point);
UPDATE meta SET value = '5' WHERE key = 'schema_version';
COMMIT;)SQL"),
            "");
  const std::vector<std::vector<std::string>> kColumnUnique = {{"sqlite_autoindex_jobs_1", "id"}};
  ASSERT_EQ(UniqueIndexes(p), kColumnUnique);
  ASSERT_EQ(StoredIds(p).size(), 2u);  // point 1 repeats point 0
  {
    auto s = Store::Open(p);
    ASSERT_TRUE(s) << s.error();
    EXPECT_EQ((*s)->schema_version(), kSchemaVersion);
    auto resumed = scheduler::Install(**s, Campaign(2));
    ASSERT_TRUE(resumed) << resumed.error();
    EXPECT_EQ(*resumed, 0);
    auto grown = scheduler::Install(**s, Campaign(4));
    ASSERT_TRUE(grown) << grown.error();
    EXPECT_EQ(*grown, 4);
  }
  EXPECT_EQ(UniqueIndexes(p), kColumnUnique);
  EXPECT_EQ(Rows(p, "SELECT value FROM meta WHERE key = 'schema_version'"),
            (std::vector<std::vector<std::string>>{{std::to_string(kSchemaVersion)}}));
  // The same ids, in the same order, as the campaign expanded into a new database.
  const std::string fresh = Path("version5_fresh");
  {
    auto s = Store::Open(fresh);
    ASSERT_TRUE(s) << s.error();
    ASSERT_TRUE(scheduler::Install(**s, Campaign(4)));
  }
  EXPECT_EQ(StoredIds(p), StoredIds(fresh));
  EXPECT_EQ(StoredIds(p), Ids(Campaign(4)));
}

}  // namespace
}  // namespace vida::store

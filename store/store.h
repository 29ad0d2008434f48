// The campaign database (SQLite, WAL): one file per campaign, written only by the scheduler,
// read by anyone. docs/schema.md documents every table and column.
//
// Writes go into an open transaction that Flush() commits (the scheduler flushes every
// batch_size writes or every few tens of milliseconds), so persisting a result costs a few
// prepared-statement steps. Not thread-safe: one owner thread.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/common/expected.h"
#include "engine/dynamics/result_schema.h"
#include "store/result_totals.h"

struct sqlite3;
struct sqlite3_stmt;

namespace vida::store {

// 2: the demand columns of the results table (n_imp_all ... e_gain) and n_imp counted at
// count_speed; a version-1 database is migrated when opened (store/results_table.h).
// 3: the intensity measure (docs/intensity.md): campaign.im_measure, im_unit, im_periods_json,
// records.im and jobs.im, NULL in the rows of a version-2 database (which measured Sa at
// campaign.period_s, in g).
// 4: result_totals (store/result_totals.h), which every writer keeps with the results: a vida
// that does not know it must not write results beside it, and refuses a version-4 database.
// 5: results.n_contact_steps (engine/dynamics/demands.h), NULL in the rows of an older engine.
// 6: the job ids' uniqueness is the index jobs_id, which a fresh campaign's expansion builds
// after its rows (Store::DeferJobIdIndex); an older database keeps its column UNIQUE. A vida of
// version 5 would not build the index again after an interrupted expansion, so it must not write
// a version-6 database.
inline constexpr int kSchemaVersion = 6;
// The first version whose every writer keeps result_totals: the table of an older database is
// not trusted (it is summed anew when a writer opens it).
inline constexpr int kResultTotalsSchemaVersion = 4;

struct CampaignRow {
  std::string name;
  std::string config_path;
  std::string config_text;
  std::string config_hash;
  std::string model_hash;
  std::string model_json;
  std::string integrator_json;
  std::string engine_version;
  double t1_s = 0;
  double period_s = 0;  // s: where Sa is measured (sa_t1, sa), T1 for the other measures
  // The intensity measure of the levels (jobs.sa_g): sa_t1 | sa | sa_avg | pga | pgv, its unit
  // (g or m/s) and its periods as a JSON list (s). Empty in a version-2 database: Sa(period_s)
  // in g.
  std::optional<std::string> im_measure, im_unit, im_periods_json;
};

struct RecordRow {
  std::string hash;
  std::string name;
  std::string source;  // file path or generator
  std::string description;
  double dt_s = 0;
  long npts = 0;
  double duration_s = 0;
  double pga_g = 0;
  double sa_period_g = 0;  // Sa(period) of the unscaled record, 5 %
  // The unscaled record's intensity in the campaign's measure and unit; empty in a version-2
  // database (where it is sa_period_g).
  std::optional<double> im = std::nullopt;
  // What is known of the earthquake and station (config::RecordMetadata): none when unknown.
  std::optional<std::string> event = std::nullopt;
  std::optional<std::string> event_date = std::nullopt;  // yyyy-mm-dd, or as written
  std::optional<long> event_year = std::nullopt;
  std::optional<std::string> station = std::nullopt;
  std::optional<std::string> component = std::nullopt;
  std::optional<double> magnitude = std::nullopt;  // moment magnitude
  // "AT2 header", "index.json", "AT2 header + index.json", "generator"; none: nothing known.
  std::optional<std::string> metadata_source = std::nullopt;
};

// The excitation of a harmonic (bifurcation) job.
struct HarmonicJob {
  double amplitude_ms2 = 0, frequency_hz = 0;
  int samples_per_period = 256, transient_periods = 0, kept_periods = 0;
};

// What a harmonic job returns beyond the common result.
struct HarmonicOutcome {
  int orbit_period = 0;          // in forcing periods; 0: not periodic
  long n_imp_kept = 0;           // impacts during the kept periods
  std::vector<double> poincare;  // disp_m, vel_ms, disp_m, vel_ms, ... one pair per kept period
};

struct JobRow {
  std::string id;
  std::string stage = "campaign";
  std::string kind = "simulation";  // simulation | harmonic | benchmark
  long design_point = 0;            // index in the stage's design
  std::string point_kind;           // factorial, axial, center, grid, benchmark
  std::string record_hash;          // empty for benchmark jobs
  // sa_g: the intensity level in the campaign's measure and unit (g, or m/s for pgv).
  double gap_m = 0, cor = 0, sa_g = 0, scale_factor = 1;
  // The intensity of the scaled record it runs (scale_factor x records.im): the level, to
  // rounding. Empty for harmonic and benchmark jobs, and in a version-2 database.
  std::optional<double> im;
  std::string status = "pending";
  int attempts = 0;
  long seq = 0;                         // the job's row number (filled by reads)
  std::optional<HarmonicJob> harmonic;  // harmonic jobs
};

// One row of the results table: the engine's outputs (engine/dynamics/result_schema.h, one
// column each) and the job's bookkeeping.
struct ResultRow : dynamics::Outputs {
  long job_seq = 0;
  std::string job_id;
  double cpu_s = 0;  // s, the worker's time on the job
  std::string worker;
  int attempts = 0;
  std::optional<HarmonicOutcome> harmonic;  // harmonic jobs
};

struct StatusCounts {
  long total = 0, pending = 0, leased = 0, done = 0, failed = 0, duplicates = 0;
};

// Why opening a database failed: the file is not a usable campaign database, or somebody
// else writes it (bad input: exit 2), or the system failed (disk full, I/O error, no
// permission: a runtime failure, exit 1).
enum class OpenFailure { kBadInput, kSystem };

class Store {
 public:
  // Opens (creating when absent) a campaign database. ":memory:" for tests. On failure
  // `*failure` (when given) says which kind it was.
  static Expected<std::unique_ptr<Store>> Open(const std::string& path,
                                               OpenFailure* failure = nullptr);
  // Opens an existing database read-only (vida status, vida report): it never writes, and it
  // works where the folder is read-only. A WAL database read-only needs DB-shm, which SQLite
  // cannot create there; then, when DB-wal is absent or empty (the main file is the whole
  // database), the file is opened immutable (file:DB?immutable=1). A DB-wal with content in
  // such a folder is an error that says to copy the files to a writable folder.
  static Expected<std::unique_ptr<Store>> OpenReadOnly(const std::string& path);
  // Moves a campaign database out of the way, results intact: its WAL checkpointed into it
  // first, then DB renamed to the first free DB-stem.N.ext (paper.db -> paper.1.db). Returns the
  // new name; an empty -wal and the -shm that a reader kept open go with it. REQUIRES: the
  // caller holds the database's lock (no writer has it open).
  static Expected<std::string> Archive(const std::string& path);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  const std::string& path() const { return path_; }
  // The schema version of the database: kSchemaVersion once Open() has migrated it; an older
  // database opened read-only keeps its own (its results and views lack the later columns).
  int schema_version() const { return schema_version_; }
  // Whether the database has the table `name`: a database made by an older vida and opened
  // read-only lacks the tables of later stages.
  Expected<bool> HasTable(const std::string& name);

  Expected<std::optional<CampaignRow>> Campaign();
  // Creates the campaign, marked as storing its generated design levels as decimals.
  Status CreateCampaign(const CampaignRow& c);
  // Whether the campaign's generated design levels are stored as the decimals they stand for
  // (design::DecimalLevel): true for a campaign this vida created, and for a database without
  // one yet; false for a campaign created before (meta.design_levels absent), whose levels and
  // job ids stay as they were computed.
  Expected<bool> DecimalDesignLevels();

  Status PutRecord(const RecordRow& r, const std::vector<double>& samples);
  Expected<bool> RecordSamples(const std::string& hash, double* dt, std::vector<double>* samples,
                               std::string* name);

  // Inserts the jobs that are not there yet (by id); returns how many were new. While the id
  // index is deferred (DeferJobIdIndex) every job is inserted, and BuildJobIdIndex removes the
  // repeats.
  Expected<long> InsertJobs(const std::vector<JobRow>& jobs);
  // For a fresh campaign's expansion (scheduler::Install): drops the unique index of the job
  // ids, jobs_id, in the open transaction, when the jobs table is empty and the index is
  // jobs_id; returns whether it did. The rows then append in seq order and BuildJobIdIndex sorts
  // the ids once, instead of each id going to a random place of a growing index (at 10^7 jobs
  // nearly every insert would read and write an index page that is not cached:
  // docs/performance.md). False for a table with jobs, and for a database made before schema
  // version 6, whose uniqueness is the column's own UNIQUE (sqlite_autoindex_jobs_1).
  Expected<bool> DeferJobIdIndex();
  // Creates jobs_id in the open transaction (committed by Flush), first removing every job whose
  // id a job of lower seq has, with its harmonic_jobs row: the first one stays, as with
  // InsertJobs' INSERT OR IGNORE. Returns how many it removed. Open() calls it (and commits) for a
  // database whose expansion was interrupted while the index was deferred.
  Expected<long> BuildJobIdIndex();
  // After a scheduler restart: leases held by the previous run are void.
  Expected<long> ResetLeases();
  // Up to `limit` pending jobs with seq > after, by seq.
  Expected<std::vector<JobRow>> PendingJobs(long after, int limit);
  // The seq of a job id, or -1.
  Expected<long> JobSeq(const std::string& id);

  // Batched writes (committed by Flush). Jobs are addressed by seq (an integer key keeps the
  // writes local in the table; the content-hash ids are random).
  Status Lease(long job, const std::string& worker, double deadline, int attempts);
  // Lease of the jobs first..last (seq), every one of them leased to `worker` with `attempts`:
  // one statement for a batch of consecutive jobs (batched leases).
  Status LeaseRange(long first, long last, const std::string& worker, double deadline,
                    int attempts);
  Status Requeue(long job, int attempts, const std::string& reason);
  // Stores a result exactly once: returns false (and counts a duplicate) when the job has one.
  Expected<bool> Complete(const ResultRow& r);
  // Complete() for each row, in order, as one batch (a RESULTS message): element i is true when
  // row i was stored, false when it was a duplicate (counted; the stored result is kept) -- of a
  // result already stored or of an earlier row of the same batch. The jobs of the stored rows
  // are marked done by one statement per run of consecutive seqs with the same attempts and
  // worker.
  Expected<std::vector<bool>> CompleteBatch(const std::vector<ResultRow>& rows);
  Status Fail(long job, int attempts, const std::string& reason);
  // Every stored result of `worker` (one found to lie, docs/reliability.md) is withdrawn: its
  // rows deleted, their jobs pending again with `reason` as their error, result_totals summed
  // anew; returns those jobs (by seq) for the queue. In the open transaction.
  Expected<std::vector<JobRow>> WithdrawResults(const std::string& worker,
                                                const std::string& reason);
  // Every failed job pending again with no attempts (`vida run --retry-failed`); returns how
  // many. In the open transaction.
  Expected<long> RetryFailed();
  Status UpsertWorker(const std::string& id, const std::string& host, long pid, int threads,
                      const std::string& status);
  Status TouchWorker(const std::string& id, const std::string& status);
  // Commits the open transaction. First checks that the database file is still where it was
  // opened (SQLITE_FCNTL_HAS_MOVED: one stat): a file deleted or renamed under a running
  // campaign would take every later commit with it, so that is an error.
  Status Flush();
  int pending_writes() const { return writes_; }

  Expected<StatusCounts> Counts();
  Expected<bool> IntegrityOk();
  // SQLite's page cache of this connection, KiB (PRAGMA cache_size; SQLite's default is 2,000):
  // the expansion of a campaign raises it while it inserts (scheduler/campaign.cc).
  Expected<long> CacheKiB();
  Status SetCacheKiB(long kib);
  // Adds the results stored in the open transaction to result_totals now, inside it, so that a
  // read of the totals on this connection counts them (Flush does it before every commit).
  Status WritePendingTotals();
  // Whether result_totals holds the sums of the results (store/result_totals.h): the database
  // has it and no result was edited since it was summed. Then this connection's pending
  // results are written to it, so that a read of it counts them.
  Expected<bool> ResultTotalsCurrent();

 private:
  // The typed reads and writes of store/reads.h and store/stage_tables.h prepare their
  // statements through it.
  friend class Statement;

  Store() = default;
  // Rows as strings, for Open(), Archive(), Counts() and IntegrityOk() only; every other read is
  // a typed function of store/reads.h or store/stage_tables.h.
  Expected<std::vector<std::vector<std::string>>> Query(const std::string& sql);
  Status Exec(const std::string& sql);
  Expected<sqlite3_stmt*> Prepare(const std::string& sql);
  Status Begin();
  Error Fault(const std::string& what) const;
  // Whether a trigger flagged a result edited by hand since result_totals was summed.
  Expected<bool> ResultTotalsStale();
  // Whether the job ids have a unique index: jobs_id, or an older database's column UNIQUE.
  Expected<bool> HasJobIdIndex();
  // Fault() of a write: the open transaction is then rolled back, not committed (Flush, ~Store).
  Error WriteFault(const std::string& what);
  OpenFailure Classify() const;
  // Why the SQLite file at `path` that `s` has open is not a campaign database.
  static std::string NotACampaign(Store& s, const std::string& path);
  Status CheckInPlace();
  static Expected<std::unique_ptr<Store>> OpenReader(const std::string& path, bool immutable);

  sqlite3* db_ = nullptr;
  std::string path_;
  bool in_tx_ = false;
  bool write_failed_ = false;  // a write of the open transaction failed (WriteFault)
  int writes_ = 0;
  int schema_version_ = kSchemaVersion;  // the database's (an older one opened read-only)
  double in_place_at_ = 0;  // s since the epoch: when the file was last seen where it was opened
  std::vector<std::pair<std::string, sqlite3_stmt*>> cache_;  // prepared statements
  PendingTotals totals_;  // the open transaction's results, for result_totals
};

}  // namespace vida::store

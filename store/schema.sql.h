// The schema of a campaign database, version 3 (the intensity measure's columns are added by
// MigrateIntensityColumns in store.cc, to new and old databases alike). docs/schema.md explains
// every column. Store::Open runs kSchemaSqlBeforeResults, ResultsTableSql()
// (store/results_table.h), kSchemaSqlAfterResults, migrates an older database's results table
// (ResultsMigrationSql), then creates kViews.
#pragma once

namespace vida::store {

// Up to the results table.
inline constexpr const char* kSchemaSqlBeforeResults = R"SQL(
CREATE TABLE IF NOT EXISTS meta (
  key   TEXT PRIMARY KEY,
  value TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS campaign (
  id              INTEGER PRIMARY KEY CHECK (id = 1),
  name            TEXT NOT NULL,
  config_path     TEXT NOT NULL,
  config_text     TEXT NOT NULL,
  config_hash     TEXT NOT NULL,
  model_hash      TEXT NOT NULL,
  model_json      TEXT NOT NULL,
  integrator_json TEXT NOT NULL,
  engine_version  TEXT NOT NULL,
  t1_s            REAL NOT NULL,
  period_s        REAL NOT NULL,
  duplicates      INTEGER NOT NULL DEFAULT 0,
  created_at      REAL NOT NULL DEFAULT ((julianday('now') - 2440587.5) * 86400.0)
);
CREATE TABLE IF NOT EXISTS records (
  hash        TEXT PRIMARY KEY,
  name        TEXT NOT NULL,
  source      TEXT NOT NULL,
  description TEXT NOT NULL,
  dt_s        REAL NOT NULL,
  npts        INTEGER NOT NULL,
  duration_s  REAL NOT NULL,
  pga_g       REAL NOT NULL,
  sa_period_g REAL NOT NULL,
  samples     BLOB NOT NULL
);
-- id's uniqueness is the index jobs_id, not a column constraint: Store::Open creates it where
-- the table has neither it nor the UNIQUE of a database made before schema version 6
-- (sqlite_autoindex_jobs_1), and a fresh campaign's expansion builds it after its rows
-- (Store::DeferJobIdIndex, docs/performance.md).
CREATE TABLE IF NOT EXISTS jobs (
  seq            INTEGER PRIMARY KEY,
  id             TEXT NOT NULL,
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
                 -- comparisons, not IN (...): an IN list is a temporary b-tree built for
                 -- every row an UPDATE changes (docs/performance.md)
                 CHECK (status = 'pending' OR status = 'leased' OR status = 'done'
                        OR status = 'failed'),
  attempts       INTEGER NOT NULL DEFAULT 0,
  worker         TEXT,
  lease_deadline REAL,
  error          TEXT,
  updated_at     REAL
);
CREATE INDEX IF NOT EXISTS jobs_status ON jobs(status);
CREATE INDEX IF NOT EXISTS jobs_point ON jobs(stage, design_point);
)SQL";

// After the results table.
inline constexpr const char* kSchemaSqlAfterResults = R"SQL(
CREATE TABLE IF NOT EXISTS harmonic_jobs (
  job_seq            INTEGER PRIMARY KEY REFERENCES jobs(seq),
  amplitude_ms2      REAL NOT NULL,
  frequency_hz       REAL NOT NULL,
  samples_per_period INTEGER NOT NULL,
  transient_periods  INTEGER NOT NULL,
  kept_periods       INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS harmonic_results (
  job_seq      INTEGER PRIMARY KEY REFERENCES jobs(seq),
  orbit_period INTEGER NOT NULL,
  n_imp_kept   INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS poincare (
  job_seq INTEGER NOT NULL REFERENCES jobs(seq),
  k       INTEGER NOT NULL,
  disp_m  REAL NOT NULL,
  vel_ms  REAL NOT NULL,
  PRIMARY KEY (job_seq, k)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS workers (
  id           TEXT PRIMARY KEY,
  host         TEXT NOT NULL,
  pid          INTEGER NOT NULL,
  threads      INTEGER NOT NULL,
  status       TEXT NOT NULL,
  connected_at REAL NOT NULL DEFAULT ((julianday('now') - 2440587.5) * 86400.0),
  last_seen    REAL NOT NULL DEFAULT ((julianday('now') - 2440587.5) * 86400.0)
);

-- Results checked, not trusted (docs/reliability.md): each re-run of a finished job on another
-- worker and its outcome; each worker quarantined and why.
CREATE TABLE IF NOT EXISTS verification (
  id              INTEGER PRIMARY KEY,
  job_seq         INTEGER NOT NULL REFERENCES jobs(seq),
  job_id          TEXT NOT NULL,
  first_worker    TEXT NOT NULL,
  checking_worker TEXT NOT NULL,
  outcome         TEXT NOT NULL CHECK (outcome = 'match' OR outcome = 'mismatch'
                                      OR outcome = 'withdrawn'),
  detail          TEXT,
  wrong_worker    TEXT,
  checked_at      REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS quarantine (
  worker         TEXT PRIMARY KEY,
  reason         TEXT NOT NULL,
  failures       INTEGER NOT NULL,
  outcomes       INTEGER NOT NULL,
  withdrawn      INTEGER NOT NULL DEFAULT 0,
  quarantined_at REAL NOT NULL
);

CREATE VIEW IF NOT EXISTS bifurcation AS
  SELECT j.design_point AS point, h.amplitude_ms2 AS amplitude, h.frequency_hz AS frequency,
         j.gap_m AS gap, j.cor, p.k, p.disp_m AS disp, p.vel_ms AS vel, hr.orbit_period,
         hr.n_imp_kept, j.id AS job_id
  FROM poincare p JOIN jobs j ON j.seq = p.job_seq JOIN harmonic_jobs h ON h.job_seq = p.job_seq
       LEFT JOIN harmonic_results hr ON hr.job_seq = p.job_seq;

CREATE VIEW IF NOT EXISTS failures AS
  SELECT j.id AS job_id, j.stage, j.gap_m AS gap, j.cor, j.sa_g AS sa, rec.name AS record,
         j.attempts, j.error, j.worker, j.updated_at
  FROM jobs j LEFT JOIN records rec ON rec.hash = j.record_hash WHERE j.status = 'failed';

CREATE TABLE IF NOT EXISTS surrogate_models (
  output             TEXT PRIMARY KEY,
  trend              TEXT NOT NULL,
  kernel             TEXT NOT NULL,
  theta_json         TEXT NOT NULL,
  nugget             REAL NOT NULL,
  sigma2             REAL NOT NULL,
  beta_json          TEXT NOT NULL,
  lower_json         TEXT NOT NULL,
  upper_json         TEXT NOT NULL,
  inputs_json        TEXT NOT NULL,
  outputs_json       TEXT NOT NULL,
  neg_log_likelihood REAL NOT NULL,
  loo_mse            REAL NOT NULL,
  q2                 REAL NOT NULL,
  points             INTEGER NOT NULL,
  created_at         REAL NOT NULL DEFAULT ((julianday('now') - 2440587.5) * 86400.0),
  transform          TEXT,
  back_transform     TEXT,
  noise_json         TEXT,
  q2_original        REAL,
  measure            TEXT
);
CREATE TABLE IF NOT EXISTS pareto_grid (
  gap REAL NOT NULL, cor REAL NOT NULL, sa REAL NOT NULL,
  o1 REAL NOT NULL, o2 REAL NOT NULL, o1_var REAL NOT NULL, o2_var REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS pareto_front (
  front TEXT NOT NULL CHECK (front IN ('global', 'sa')),
  sa_level REAL,
  rank INTEGER NOT NULL,
  gap REAL NOT NULL, cor REAL NOT NULL, sa REAL NOT NULL, o1 REAL NOT NULL, o2 REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS ida_designs (
  design INTEGER PRIMARY KEY, gap REAL NOT NULL, cor REAL NOT NULL, source TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS fragility (
  design INTEGER NOT NULL, threshold REAL NOT NULL, method TEXT NOT NULL, median_sa REAL,
  beta REAL, used INTEGER NOT NULL, censored INTEGER NOT NULL,
  median_lo REAL, median_hi REAL, beta_lo REAL, beta_hi REAL, PRIMARY KEY (design, threshold)
);
CREATE TABLE IF NOT EXISTS fragility_surface (
  design INTEGER NOT NULL, threshold REAL NOT NULL, sa REAL NOT NULL, probability REAL,
  observed REAL
);
CREATE TABLE IF NOT EXISTS design_choice (
  design INTEGER PRIMARY KEY, gap REAL NOT NULL, cor REAL NOT NULL, volume REAL,
  chosen INTEGER NOT NULL, coverage REAL, volume_lo REAL, volume_hi REAL,
  resamples INTEGER, overlaps INTEGER, smallest_share REAL
);
-- The site's hazard curve of the campaign's intensity (config/hazard_config.h) and, per design
-- and threshold, the annual rate of exceeding it there (engine/analysis/risk.h).
CREATE TABLE IF NOT EXISTS hazard_curve (
  point INTEGER PRIMARY KEY, sa_g REAL NOT NULL, annual_rate REAL NOT NULL, source TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS risk (
  design INTEGER NOT NULL, threshold REAL NOT NULL, annual_rate REAL, rate_lo REAL,
  rate_hi REAL, return_period_years REAL, p_50_years REAL, p_50_lo REAL, p_50_hi REAL,
  PRIMARY KEY (design, threshold)
);
CREATE TABLE IF NOT EXISTS surrogate_refinement (
  round     INTEGER PRIMARY KEY,
  added     INTEGER NOT NULL,
  total     INTEGER NOT NULL,
  q2        REAL,
  q2_source TEXT NOT NULL,
  stop      TEXT
);
CREATE TABLE IF NOT EXISTS surrogate_validation (
  output        TEXT PRIMARY KEY,
  transform     TEXT NOT NULL,
  points        INTEGER NOT NULL,
  records       INTEGER NOT NULL,
  q2            REAL,
  q2_original   REAL,
  rmse          REAL NOT NULL,
  rmse_original REAL NOT NULL,
  coverage      REAL NOT NULL,
  warning       TEXT
);
CREATE TABLE IF NOT EXISTS surrogate_validation_points (
  output    TEXT NOT NULL,
  gap REAL NOT NULL, cor REAL NOT NULL, sa REAL NOT NULL,
  records   INTEGER NOT NULL,
  simulated REAL NOT NULL,
  predicted REAL NOT NULL,
  lower     REAL NOT NULL,
  upper     REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS direct_front (
  front TEXT NOT NULL CHECK (front IN ('global', 'sa')),
  sa_level REAL,
  rank INTEGER NOT NULL,
  gap REAL NOT NULL, cor REAL NOT NULL, sa REAL NOT NULL, o1 REAL NOT NULL, o2 REAL NOT NULL,
  records INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS front_check (
  sa_level REAL,
  designs INTEGER NOT NULL,
  direct_size INTEGER NOT NULL,
  surrogate_size INTEGER NOT NULL,
  found INTEGER NOT NULL,
  hv_direct REAL NOT NULL,
  hv_surrogate REAL NOT NULL,
  missed_json TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS surrogate_loo_points (
  output    TEXT NOT NULL,
  gap REAL NOT NULL, cor REAL NOT NULL, sa REAL NOT NULL,
  records   INTEGER NOT NULL,
  simulated REAL NOT NULL,
  predicted REAL NOT NULL,
  lower     REAL NOT NULL,
  upper     REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS config_history (
  run         INTEGER PRIMARY KEY,
  run_at      REAL NOT NULL DEFAULT ((julianday('now') - 2440587.5) * 86400.0),
  config_path TEXT NOT NULL,
  config_hash TEXT NOT NULL,
  config_text TEXT NOT NULL,
  changed     TEXT,
  warnings    TEXT
);
)SQL";

// The views that follow the results table's columns. Store::Open creates each one whose text in
// the database differs from this (SQLite keeps the CREATE statement as written), so a database
// made by an older vida gets the current views, and a current database's file is not written.
//
// results_view: one row per result with its job and record. The demand columns added by schema
// version 2 are NULL for the rows of an older engine. `sa` is the intensity level in the
// campaign's measure (docs/intensity.md), `im` the scaled record's intensity (NULL in the rows
// of a version-2 database) and `im_unit` their unit (g, or m/s for pgv).
inline constexpr const char* kResultsView = R"SQL(CREATE VIEW results_view AS
  SELECT j.id AS job_id, j.stage, j.design_point, j.point_kind,
         j.gap_m AS gap, j.cor, j.sa_g AS sa, j.scale_factor,
         rec.name AS record, j.record_hash,
         rec.event, rec.event_date, rec.event_year, rec.station, rec.component, rec.magnitude,
         rec.description AS record_description,
         r.n_imp, r.n_imp_all, r.n_contacts, r.e_in_j AS e_in, r.e_dam_j AS e_dam,
         r.e_imp_j AS e_imp, r.e_tot_j AS e_tot, r.o1, r.n_imp AS o2,
         r.max_abs_disp_m AS max_abs_disp, r.n_episodes, r.max_impact_speed_ms AS max_impact_speed,
         r.impulse_sum_ns AS impulse_sum, r.max_bending_stress_pa AS max_bending_stress,
         r.max_support_force_n AS max_support_force, r.n_energy_gain, r.e_gain_j AS e_gain,
         r.energy_balance_residual, r.cpu_s, r.worker, j.attempts, j.im,
         (SELECT coalesce(im_unit, 'g') FROM campaign) AS im_unit,
         r.contact_time_s AS contact_time, r.n_contact_steps
  FROM results r JOIN jobs j ON j.seq = r.job_seq LEFT JOIN records rec ON rec.hash = j.record_hash)SQL";

// design_means: the record means of each design point at each of its levels: one row per
// point of the campaign, validation and simulated-front stages, one per design and level of the
// IDA. `point` names the point across stages ("campaign/3", "ida/0"): each stage numbers its own.
inline constexpr const char* kDesignMeansView = R"SQL(CREATE VIEW design_means AS
  SELECT stage, design_point, stage || '/' || design_point AS point, point_kind, gap, cor, sa,
         count(*) AS records, avg(o1) AS mean_o1, avg(n_imp) AS mean_n_imp,
         avg(max_abs_disp) AS mean_max_abs_disp, min(n_imp) AS min_n_imp, max(n_imp) AS max_n_imp,
         avg(n_imp_all) AS mean_n_imp_all, avg(n_episodes) AS mean_n_episodes,
         avg(max_bending_stress) AS mean_max_bending_stress,
         avg(max_support_force) AS mean_max_support_force, max(im_unit) AS im_unit,
         avg(n_contact_steps) AS mean_n_contact_steps
  FROM results_view GROUP BY stage, design_point, gap, cor, sa)SQL";

// ida_curves: the IDA runs of the current designs with every EDP fragility.edp may name. A
// design is its (gap, COR), never its position in ida_designs: the positions are renumbered
// whenever the designs change, and the jobs keep the number they were planned under
// (jobs.design_point), so a join on it would give a new design 0 the runs of an old one. The
// jobs copy gap and COR from ida_designs, so equality is exact. `sa` is the level (the IDA's
// x axis) in the campaign's intensity measure, `im` the scaled record's, `im_unit` theirs.
inline constexpr const char* kIdaCurvesView = R"SQL(CREATE VIEW ida_curves AS
  SELECT d.design, d.gap, d.cor, rec.name AS record, j.record_hash, j.sa_g AS sa,
         rec.event, rec.event_date, rec.event_year, rec.station, rec.component, rec.magnitude,
         rec.description AS record_description,
         r.n_imp, r.max_abs_disp_m AS max_abs_disp, r.o1, r.n_episodes,
         r.max_impact_speed_ms AS max_impact_speed, r.impulse_sum_ns AS impulse_sum,
         r.max_bending_stress_pa AS max_bending_stress, r.max_support_force_n AS max_support_force,
         j.id AS job_id, j.im, (SELECT coalesce(im_unit, 'g') FROM campaign) AS im_unit,
         r.n_contact_steps, r.n_imp_all
  FROM jobs j JOIN results r ON r.job_seq = j.seq
       JOIN ida_designs d ON d.gap = j.gap_m AND d.cor = j.cor
       LEFT JOIN records rec ON rec.hash = j.record_hash
  WHERE j.stage = 'ida')SQL";

struct ViewSql {
  const char* name;
  const char* sql;
};
// Per worker: its results, CPU, and jobs/s between its first and last result; from
// result_totals (store/result_totals.h), not from a scan of the results, unless a result was
// edited by hand since the table was summed (meta.result_totals_stale): then from the results.
// The EXISTS terms name no table of their query, so SQLite tests them once, before it reads
// either part.
inline constexpr const char* kWorkerThroughputView = R"SQL(CREATE VIEW worker_throughput AS
  SELECT w.id AS worker, w.host, w.threads, w.status, coalesce(sum(t.results), 0) AS jobs_done,
         sum(t.cpu_s) AS cpu_s,
         CASE WHEN max(t.last_at) > min(t.first_at)
              THEN (sum(t.results) - 1) / (max(t.last_at) - min(t.first_at)) END AS jobs_per_s,
         w.last_seen
  FROM workers w LEFT JOIN result_totals t ON t.worker = w.id
  WHERE NOT EXISTS (SELECT 1 FROM meta WHERE key = 'result_totals_stale') GROUP BY w.id
  UNION ALL
  SELECT w.id, w.host, w.threads, w.status, count(r.job_id), sum(r.cpu_s),
         CASE WHEN max(r.received_at) > min(r.received_at)
              THEN (count(r.job_id) - 1) / (max(r.received_at) - min(r.received_at)) END,
         w.last_seen
  FROM workers w LEFT JOIN results r ON r.worker = w.id
  WHERE EXISTS (SELECT 1 FROM meta WHERE key = 'result_totals_stale') GROUP BY w.id)SQL";

inline constexpr ViewSql kViews[] = {
    {"results_view", kResultsView},
    {"design_means", kDesignMeansView},
    {"ida_curves", kIdaCurvesView},
    {"worker_throughput", kWorkerThroughputView},
};

}  // namespace vida::store

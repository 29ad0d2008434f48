#include "store/reads.h"

#include <nlohmann/json.hpp>

#include "store/rows.h"
#include "store/statement.h"

namespace vida::store {

Expected<std::vector<DesignMean>> DesignMeans(Store& st, const std::string& stage) {
  // An older database opened read-only keeps its own view: NULL for the means it lacks.
  const std::string sql =
      std::string(
          "SELECT design_point, point_kind, gap, cor, sa, records, mean_o1, mean_n_imp,"
          " mean_max_abs_disp, min_n_imp, max_n_imp, ") +
      (st.schema_version() >= 2 ? "mean_n_imp_all, mean_n_episodes, " : "NULL, NULL, ") +
      (st.schema_version() >= 5 ? "mean_n_contact_steps" : "NULL") +
      " FROM design_means WHERE stage = ? ORDER BY design_point";
  auto s = Statement::Read(st, sql.c_str(), "reading the design means");
  if (!s) return Error{s.error()};
  s->Bind(stage);
  return AllRows(s.value(), [](Statement& r) {
    return DesignMean{r.Int(0),  r.Text(1),     r.Real(2),     r.Real(3),    r.Real(4),
                      r.Int(5),  r.Real(6),     r.Real(7),     r.Real(8),    r.Int(9),
                      r.Int(10), r.OptReal(11), r.OptReal(12), r.OptReal(13)};
  });
}

std::optional<double> DesignMean::MeanCount(const std::string& measure) const {
  if (measure == "n_imp") return mean_n_imp;
  if (measure == "n_imp_all") return mean_n_imp_all;
  if (measure == "n_episodes") return mean_n_episodes;
  if (measure == "n_contact_steps") return mean_n_contact_steps;
  return std::nullopt;
}

Expected<std::vector<PointResult>> StageResults(Store& st, const std::string& stage) {
  const std::string sql =
      std::string(
          "SELECT design_point, point_kind, gap, cor, sa, record, o1, n_imp, max_abs_disp, ") +
      (st.schema_version() >= 2 ? "n_imp_all, n_episodes, " : "NULL, NULL, ") +
      (st.schema_version() >= 5 ? "n_contact_steps" : "NULL") +
      " FROM results_view WHERE stage = ? ORDER BY design_point, record";
  auto s = Statement::Read(st, sql.c_str(), "reading the results");
  if (!s) return Error{s.error()};
  s->Bind(stage);
  return AllRows(s.value(), [](Statement& r) {
    return PointResult{r.Int(0),  r.Text(1), r.Real(2), r.Real(3),   r.Real(4),    r.OptText(5),
                       r.Real(6), r.Int(7),  r.Real(8), r.OptInt(9), r.OptInt(10), r.OptInt(11)};
  });
}

std::optional<double> PointResult::Count(const std::string& measure) const {
  const auto real = [](std::optional<long> v) {
    return v ? std::optional<double>(static_cast<double>(*v)) : std::nullopt;
  };
  if (measure == "n_imp") return static_cast<double>(n_imp);
  if (measure == "n_imp_all") return real(n_imp_all);
  if (measure == "n_episodes") return real(n_episodes);
  if (measure == "n_contact_steps") return real(n_contact_steps);
  return std::nullopt;
}

Expected<std::vector<RecordRow>> Records(Store& st) {
  // records.im came with schema version 3, the metadata columns later (added by Store::Open):
  // NULL in an older database opened read-only.
  auto columns = Statement::Read(
      st, "SELECT count(*) FROM pragma_table_info('records') WHERE name = 'metadata_source'",
      "reading the records' columns");
  if (!columns) return Error{columns.error()};
  auto has = FirstRow(columns.value(), [](Statement& r) { return r.Int(0); });
  if (!has) return Error{has.error()};
  const bool metadata = has->value_or(0) > 0;
  const std::string sql =
      std::string(
          "SELECT hash, name, source, description, dt_s, npts, duration_s, pga_g, sa_period_g, ") +
      (st.schema_version() >= 3 ? "im" : "NULL") +
      (metadata ? ", event, event_date, event_year, station, component, magnitude, metadata_source"
                : ", NULL, NULL, NULL, NULL, NULL, NULL, NULL") +
      " FROM records ORDER BY name, hash";
  auto s = Statement::Read(st, sql.c_str(), "reading the records");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    return RecordRow{r.Text(0),     r.Text(1),     r.Text(2),    r.Text(3),     r.Real(4),
                     r.Int(5),      r.Real(6),     r.Real(7),    r.Real(8),     r.OptReal(9),
                     r.OptText(10), r.OptText(11), r.OptInt(12), r.OptText(13), r.OptText(14),
                     r.OptReal(15), r.OptText(16)};
  });
}

Expected<motion::IntensityMeasure> CampaignIntensity(const CampaignRow& row) {
  if (!row.im_measure)
    return motion::IntensityMeasure{
        row.period_s == row.t1_s ? motion::Measure::kSaT1 : motion::Measure::kSa, {row.period_s}};
  motion::IntensityMeasure im;
  if (!motion::MeasureFromName(*row.im_measure, &im.measure))
    return Error{"the stored campaign's intensity measure '" + *row.im_measure + "' is unknown"};
  try {
    im.periods =
        nlohmann::json::parse(row.im_periods_json.value_or("[]")).get<std::vector<double>>();
  } catch (const nlohmann::json::exception& e) {
    return Error{std::string("the stored campaign's intensity periods are damaged: ") + e.what()};
  }
  const bool one = im.measure == motion::Measure::kSaT1 || im.measure == motion::Measure::kSa;
  if ((one && im.periods.size() != 1) ||
      (im.measure == motion::Measure::kSaAvg && im.periods.empty()))
    return Error{"the stored campaign's intensity periods do not fit its measure " +
                 *row.im_measure};
  return im;
}

namespace {

// The columns ReadIdaPoint reads, in its order: the demand measures of schema version 2 are
// NULL in an older database opened read-only (its view has not got them).
std::string IdaColumns(const Store& st) {
  return std::string(
             "SELECT design, gap, cor, record, record_hash, sa, n_imp, max_abs_disp, o1, ") +
         (st.schema_version() >= 2
              ? "n_episodes, max_impact_speed, impulse_sum, max_bending_stress, max_support_force"
              : "NULL, NULL, NULL, NULL, NULL") +
         (st.schema_version() >= 5 ? ", n_contact_steps, n_imp_all" : ", NULL, NULL") +
         " FROM ida_curves";
}

IdaPoint ReadIdaPoint(Statement& r) {
  return IdaPoint{r.Int(0),      r.Real(1),     r.Real(2),     r.OptText(3),
                  r.Text(4),     r.Real(5),     r.Int(6),      r.Real(7),
                  r.Real(8),     r.OptReal(9),  r.OptReal(10), r.OptReal(11),
                  r.OptReal(12), r.OptReal(13), r.OptReal(14), r.OptReal(15)};
}

}  // namespace

std::optional<double> EdpValue(const IdaPoint& p, const std::string& edp) {
  if (edp == "max_abs_disp") return p.max_abs_disp_m;
  if (edp == "o1") return p.o1;
  if (edp == "n_episodes") return p.n_episodes;
  if (edp == "max_impact_speed") return p.max_impact_speed;
  if (edp == "impulse_sum") return p.impulse_sum;
  if (edp == "max_bending_stress") return p.max_bending_stress;
  if (edp == "max_support_force") return p.max_support_force;
  if (edp == "n_contact_steps") return p.n_contact_steps;
  if (edp == "n_imp_all") return p.n_imp_all;
  if (edp == "n_imp") return static_cast<double>(p.n_imp);
  return std::nullopt;
}

Expected<std::vector<IdaPoint>> IdaCurves(Store& st) {
  auto s =
      Statement::Read(st, (IdaColumns(st) + " ORDER BY design, record, record_hash, sa").c_str(),
                      "reading the IDA curves");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), ReadIdaPoint);
}

Expected<std::vector<IdaPoint>> IdaCurve(Store& st, double gap_m, double cor,
                                         const std::string& record_hash) {
  auto s = Statement::Read(
      st, (IdaColumns(st) + " WHERE gap = ? AND cor = ? AND record_hash = ? ORDER BY sa").c_str(),
      "reading an IDA curve");
  if (!s) return Error{s.error()};
  s->Bind(gap_m, cor, record_hash);
  return AllRows(s.value(), ReadIdaPoint);
}

Expected<std::optional<double>> IdaScaleFactor(Store& st, double gap_m, double cor,
                                               const std::string& record_hash, double sa_g) {
  auto s = Statement::Read(st,
                           "SELECT scale_factor FROM jobs WHERE stage = 'ida' AND gap_m = ? AND"
                           " cor = ? AND record_hash = ? AND sa_g = ? LIMIT 1",
                           "reading an IDA run's scale factor");
  if (!s) return Error{s.error()};
  s->Bind(gap_m, cor, record_hash, sa_g);
  return FirstRow(s.value(), [](Statement& r) { return r.Real(0); });
}

Expected<long> OpenIdaJobs(Store& st, double gap_m, double cor, const std::string& record_hash) {
  auto s = Statement::Read(st,
                           "SELECT count(*) FROM jobs WHERE stage = 'ida' AND gap_m = ? AND"
                           " cor = ? AND record_hash = ? AND status IN ('pending', 'leased')",
                           "counting open IDA jobs");
  if (!s) return Error{s.error()};
  s->Bind(gap_m, cor, record_hash);
  auto n = FirstRow(s.value(), [](Statement& r) { return r.Int(0); });
  if (!n) return Error{n.error()};
  return n->value_or(0);
}

Expected<std::vector<BifurcationSample>> BifurcationSamples(Store& st) {
  auto s =
      Statement::Read(st,
                      "SELECT point, amplitude, frequency, gap, cor, k, disp, vel, orbit_period,"
                      " n_imp_kept FROM bifurcation ORDER BY point, k",
                      "reading the stroboscopic samples");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    return BifurcationSample{r.Int(0), r.Real(1), r.Real(2), r.Real(3),   r.Real(4),
                             r.Int(5), r.Real(6), r.Real(7), r.OptInt(8), r.OptInt(9)};
  });
}

Expected<ResultTotals> Totals(Store& st) {
  auto fast = st.ResultTotalsCurrent();
  if (!fast) return Error{fast.error()};
  auto s = Statement::Read(
      st,
      *fast ? "SELECT coalesce(sum(results), 0), coalesce(sum(cpu_s), 0), min(first_at),"
              " max(last_at) FROM result_totals"
            : "SELECT count(*), coalesce(sum(cpu_s), 0), min(received_at), max(received_at)"
              " FROM results",
      "reading the result totals");
  if (!s) return Error{s.error()};
  auto t = FirstRow(s.value(), [](Statement& r) {
    return ResultTotals{r.Int(0), r.Real(1), r.OptReal(2), r.OptReal(3)};
  });
  if (!t) return Error{t.error()};
  return t->value_or(ResultTotals{});
}

Expected<std::vector<StageTotal>> StageTotals(Store& st) {
  auto fast = st.ResultTotalsCurrent();
  if (!fast) return Error{fast.error()};
  auto s = Statement::Read(
      st,
      *fast ? "SELECT stage, sum(results), sum(cpu_s), min(first_at), max(last_at), sum(n_imp)"
              " FROM result_totals GROUP BY stage HAVING sum(results) > 0 ORDER BY min(first_at)"
            : "SELECT j.stage, count(*), coalesce(sum(r.cpu_s), 0), min(r.received_at),"
              " max(r.received_at), coalesce(sum(r.n_imp), 0) FROM results r"
              " JOIN jobs j ON j.seq = r.job_seq GROUP BY j.stage ORDER BY min(r.received_at)",
      "reading the stage totals");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    return StageTotal{r.Text(0), r.Int(1), r.Real(2), r.Real(3), r.Real(4), r.Int(5)};
  });
}

namespace {

// The jobs of each stage without a scan of the jobs table (which took 4.2 s at 10^7 jobs, warm),
// nor a count of every job: the stages other than the campaign are read on their ranges of
// jobs_point (stage, design_point); the open jobs (pending, leased, failed) are counted on
// jobs_status, and the campaign's are those less the other stages'; the campaign's done jobs
// are its results in result_totals (a job is done exactly when it has a result: Store::Counts).
// The campaign's first job is found by seq from the start (+stage: not on jobs_point), only when
// it has one. One statement: one snapshot of a database the scheduler is writing. The cost grows
// with the jobs of the other stages and with the open jobs, not with the finished campaign's:
// `vida status` on 10^7 results reads a few pages; on 10^7 pending jobs it counts them on
// jobs_status (count(*) per status: 0.3 s there, 1.4 s for sum(status = ...) over the same range).
constexpr const char* kStageCountsFromTotals = R"SQL(
WITH others AS (
  SELECT stage, count(*) AS total, sum(status = 'leased') AS leased, sum(status = 'done') AS done,
         sum(status = 'failed') AS failed, min(seq) AS first
  FROM jobs WHERE stage < 'campaign' GROUP BY stage
  UNION ALL
  SELECT stage, count(*), sum(status = 'leased'), sum(status = 'done'), sum(status = 'failed'),
         min(seq)
  FROM jobs WHERE stage > 'campaign' GROUP BY stage),
open AS (
  SELECT (SELECT count(*) FROM jobs WHERE status = 'pending') AS pending,
         (SELECT count(*) FROM jobs WHERE status = 'leased') AS leased,
         (SELECT count(*) FROM jobs WHERE status = 'failed') AS failed),
campaign AS (
  SELECT (SELECT coalesce(sum(results), 0) FROM result_totals WHERE stage = 'campaign') AS done,
         o.pending - (SELECT coalesce(sum(total - leased - done - failed), 0) FROM others)
           AS pending,
         o.leased - (SELECT coalesce(sum(leased), 0) FROM others) AS leased,
         o.failed - (SELECT coalesce(sum(failed), 0) FROM others) AS failed
  FROM open o),
stages AS (
  SELECT stage, total, leased, done, failed, first FROM others
  UNION ALL
  SELECT 'campaign', done + pending + leased + failed, leased, done, failed,
         CASE WHEN done + pending + leased + failed > 0
              THEN (SELECT seq FROM jobs WHERE +stage = 'campaign' ORDER BY seq LIMIT 1) END
  FROM campaign)
SELECT stage, total, leased, done, failed FROM stages WHERE total > 0 ORDER BY first)SQL";

// A database without current result_totals (store/result_totals.h): a scan of the jobs.
constexpr const char* kStageCountsByScan =
    "SELECT stage, count(*), sum(status = 'leased'), sum(status = 'done'), sum(status = 'failed')"
    " FROM jobs GROUP BY stage ORDER BY min(seq)";

}  // namespace

Expected<long> DuplicateResults(Store& st) {
  auto s = Statement::Read(st, "SELECT coalesce(max(duplicates), 0) FROM campaign",
                           "reading the duplicate results");
  if (!s) return Error{s.error()};
  auto n = FirstRow(s.value(), [](Statement& r) { return r.Int(0); });
  if (!n) return Error{n.error()};
  return n->value_or(0);
}

Expected<std::vector<StageCount>> StageCounts(Store& st) {
  auto fast = st.ResultTotalsCurrent();
  if (!fast) return Error{fast.error()};
  auto s = Statement::Read(st, *fast ? kStageCountsFromTotals : kStageCountsByScan,
                           "reading the jobs of each stage");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    StageCount c{r.Text(0), r.Int(1), 0, r.Int(2), r.Int(3), r.Int(4)};
    c.pending = c.total - c.leased - c.done - c.failed;
    return c;
  });
}

namespace {

Expected<std::vector<Exceedance>> Above(Store& st, const char* sql, double limit) {
  auto s = Statement::Read(st, sql, "reading the values above a sanity limit");
  if (!s) return Error{s.error()};
  s->Bind(limit);
  return AllRows(s.value(), [](Statement& r) {
    return Exceedance{r.Text(0), r.Int(1), r.Real(2), r.OptText(3)};
  });
}

}  // namespace

Expected<std::vector<Exceedance>> StressAbove(Store& st, double limit_pa) {
  if (st.schema_version() < 2) return std::vector<Exceedance>{};
  // The results are read only when some stage's largest stress, kept in result_totals, is above
  // the limit (`vida status` on 10^7 results: the scan took seconds, to find nothing).
  auto fast = st.ResultTotalsCurrent();
  if (!fast) return Error{fast.error()};
  if (*fast) {
    auto any =
        Statement::Read(st, "SELECT EXISTS (SELECT 1 FROM result_totals WHERE max_stress_pa > ?)",
                        "reading the largest stresses");
    if (!any) return Error{any.error()};
    any->Bind(limit_pa);
    auto above = FirstRow(any.value(), [](Statement& r) { return r.Int(0); });
    if (!above) return Error{above.error()};
    if (above->value_or(0) == 0) return std::vector<Exceedance>{};
  }
  // The bare rec.name goes with the row of max(): SQLite's documented aggregate rule.
  return Above(st,
               "SELECT j.stage, count(*), max(r.max_bending_stress_pa), rec.name FROM results r"
               " JOIN jobs j ON j.seq = r.job_seq LEFT JOIN records rec ON rec.hash = j.record_hash"
               " WHERE r.max_bending_stress_pa > ? GROUP BY j.stage ORDER BY min(j.seq)",
               limit_pa);
}

Expected<std::vector<Exceedance>> ScaleAbove(Store& st, double limit) {
  // The campaign stage's jobs are of the kind of its design: a benchmark or bifurcation
  // campaign's (its first job's kind) are not scaled, and are not read (at 10^7 benchmark jobs a
  // scan of them took seconds); the other stages' are found on their ranges of jobs_point.
  auto first =
      Statement::Read(st, "SELECT kind FROM jobs WHERE +stage = 'campaign' ORDER BY seq LIMIT 1",
                      "reading the campaign's kind of job");
  if (!first) return Error{first.error()};
  auto kind = FirstRow(first.value(), [](Statement& r) { return r.Text(0); });
  if (!kind) return Error{kind.error()};
  constexpr const char* kScaled =
      "SELECT j.seq, j.stage, j.scale_factor, rec.name AS record FROM jobs j"
      " LEFT JOIN records rec ON rec.hash = j.record_hash"
      " WHERE j.kind = 'simulation' AND j.scale_factor > ?1 AND j.stage ";
  const std::string sql =
      std::string("SELECT stage, count(*), max(scale_factor), record FROM (") + kScaled +
      "< 'campaign' UNION ALL " + kScaled + "> 'campaign'" +
      (kind->value_or("") == "simulation" ? std::string(" UNION ALL ") + kScaled + "= 'campaign'"
                                          : std::string()) +
      ") GROUP BY stage ORDER BY min(seq)";
  return Above(st, sql.c_str(), limit);
}

Expected<std::vector<WorkerStatus>> Workers(Store& st) {
  // The worker_throughput view (it reads result_totals) when the totals are current; else its
  // columns from the results (a database of an older version may have a table it cannot trust).
  auto fast = st.ResultTotalsCurrent();
  if (!fast) return Error{fast.error()};
  auto s = Statement::Read(
      st,
      *fast ? "SELECT worker, host, threads, status, jobs_done, jobs_per_s, coalesce(cpu_s, 0),"
              " last_seen FROM worker_throughput ORDER BY worker"
            : "SELECT w.id, w.host, w.threads, w.status, count(r.job_id),"
              " CASE WHEN max(r.received_at) > min(r.received_at) THEN (count(r.job_id) - 1) /"
              " (max(r.received_at) - min(r.received_at)) END, coalesce(sum(r.cpu_s), 0),"
              " w.last_seen FROM workers w LEFT JOIN results r ON r.worker = w.id GROUP BY w.id"
              " ORDER BY w.id",
      "reading the workers");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    return WorkerStatus{r.Text(0), r.Text(1),    r.Int(2),  r.Text(3),
                        r.Int(4),  r.OptReal(5), r.Real(6), r.Real(7)};
  });
}

Expected<std::vector<FailedJob>> Failures(Store& st, long limit) {
  auto s = Statement::Read(
      st,
      "SELECT job_id, stage, gap, cor, sa, record, attempts, error, worker, updated_at"
      " FROM failures ORDER BY updated_at, job_id LIMIT ?",
      "reading the failures");
  if (!s) return Error{s.error()};
  s->Bind(limit);
  return AllRows(s.value(), [](Statement& r) {
    return FailedJob{r.Text(0),    r.Text(1), r.Real(2),    r.Real(3),    r.Real(4),
                     r.OptText(5), r.Int(6),  r.OptText(7), r.OptText(8), r.OptReal(9)};
  });
}

Expected<std::optional<double>> CampaignCreatedAt(Store& st) {
  auto s =
      Statement::Read(st, "SELECT created_at FROM campaign WHERE id = 1", "reading the campaign");
  if (!s) return Error{s.error()};
  return FirstRow(s.value(), [](Statement& r) { return r.Real(0); });
}

Expected<DemandTotals> Demands(Store& st) {
  auto fast = st.ResultTotalsCurrent();
  if (!fast) return Error{fast.error()};
  // A database of schema version 1 opened read-only has not got the columns of version 2.
  const std::string sql =
      *fast
          ? "SELECT coalesce(sum(results), 0), coalesce(sum(n_imp), 0), sum(n_imp_all),"
            " coalesce(sum(n_stress), 0), sum(n_energy_gain), sum(e_gain_j), max(max_stress_pa),"
            " max(max_force_n) FROM result_totals"
          : std::string("SELECT count(*), coalesce(sum(n_imp), 0), ") +
                (st.schema_version() >= 2 ? "sum(n_imp_all), count(max_bending_stress_pa), "
                                            "sum(n_energy_gain), sum(e_gain_j),"
                                            " max(max_bending_stress_pa), max(max_support_force_n)"
                                          : "NULL, 0, NULL, NULL, NULL, NULL") +
                " FROM results";
  auto s = Statement::Read(st, sql.c_str(), "reading the demand totals");
  if (!s) return Error{s.error()};
  auto t = FirstRow(s.value(), [](Statement& r) {
    return DemandTotals{r.Int(0),    r.Int(1),     r.OptInt(2),  r.Int(3),
                        r.OptInt(4), r.OptReal(5), r.OptReal(6), r.OptReal(7)};
  });
  if (!t) return Error{t.error()};
  return t->value_or(DemandTotals{});
}

Expected<std::vector<PointDemand>> StageDemands(Store& st, const std::string& stage) {
  const std::string sql =
      std::string("SELECT design_point, point_kind, gap, cor, sa, record, n_imp, ") +
      (st.schema_version() >= 2
           ? "n_imp_all, n_episodes, n_energy_gain, max_impact_speed, impulse_sum,"
             " max_bending_stress, max_support_force, e_gain"
           : "NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL") +
      " FROM results_view WHERE stage = ? ORDER BY design_point, record";
  auto s = Statement::Read(st, sql.c_str(), "reading the demand measures");
  if (!s) return Error{s.error()};
  s->Bind(stage);
  return AllRows(s.value(), [](Statement& r) {
    return PointDemand{r.Int(0),      r.Text(1),     r.Real(2),     r.Real(3),     r.Real(4),
                       r.OptText(5),  r.Int(6),      r.OptInt(7),   r.OptInt(8),   r.OptInt(9),
                       r.OptReal(10), r.OptReal(11), r.OptReal(12), r.OptReal(13), r.OptReal(14)};
  });
}

Expected<std::optional<DesignBox>> StageBox(Store& st, const std::string& stage) {
  auto s = Statement::Read(st,
                           "SELECT min(gap_m), max(gap_m), min(cor), max(cor), min(sa_g), max(sa_g)"
                           " FROM jobs WHERE stage = ? HAVING count(*) > 0",
                           "reading a stage's design box");
  if (!s) return Error{s.error()};
  s->Bind(stage);
  return FirstRow(s.value(), [](Statement& r) {
    return DesignBox{r.Real(0), r.Real(1), r.Real(2), r.Real(3), r.Real(4), r.Real(5)};
  });
}

Expected<std::optional<long>> MaxDesignPoint(Store& st, const std::string& stage) {
  auto s =
      Statement::Read(st, "SELECT max(design_point) FROM jobs WHERE stage = ? HAVING count(*) > 0",
                      "reading a stage's design points");
  if (!s) return Error{s.error()};
  s->Bind(stage);
  return FirstRow(s.value(), [](Statement& r) { return r.Int(0); });
}

Expected<long> DistinctPoints(Store& st, const std::string& stage, const std::string& kind) {
  auto s = Statement::Read(st,
                           "SELECT count(DISTINCT design_point) FROM jobs WHERE stage = ? AND"
                           " point_kind = ?",
                           "counting a stage's design points");
  if (!s) return Error{s.error()};
  s->Bind(stage, kind);
  auto n = FirstRow(s.value(), [](Statement& r) { return r.Int(0); });
  if (!n) return Error{n.error()};
  return n->value_or(0);
}

}  // namespace vida::store

// vida run | scheduler | worker | status: campaigns end to end.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "cli/check_lines.h"
#include "cli/commands.h"
#include "cli/common.h"
#include "cli/status_server.h"
#include "config/campaign_config.h"
#include "proto/curve.h"
#include "proto/model_json.h"
#include "proto/peer_text.h"
#include "scheduler/campaign.h"
#include "scheduler/direct_front.h"
#include "scheduler/refinement.h"
#include "scheduler/scheduler.h"
#include "scheduler/stages.h"
#include "scheduler/status_summary.h"
#include "scheduler/validation.h"
#include "store/config_history.h"
#include "store/lock.h"
#include "store/reads.h"
#include "store/stage_tables.h"
#include "store/store.h"
#include "store/trust.h"
#include "worker/job_runner.h"
#include "worker/worker.h"

namespace vida::cli {

namespace {

// The one scheduler or worker a signal should reach (set while it runs).
std::atomic<scheduler::Scheduler*> g_scheduler{nullptr};
std::atomic<worker::Worker*> g_worker{nullptr};
// A stop was asked for: a run that ends with jobs pending then exits kInterrupted.
std::atomic<bool> g_interrupted{false};

extern "C" void OnSignal(int) {
  g_interrupted.store(true);
  if (auto* s = g_scheduler.load()) s->RequestStop();
  if (auto* w = g_worker.load()) w->RequestDrain();
}

void InstallSignals() {
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

std::string Clock(double s) {
  if (!(s >= 0) || s > 1e7) return "--:--";
  const long t = std::lround(s);
  char b[32];
  if (t >= 3600)
    std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(b, sizeof b, "%ld:%02ld", t / 60, t % 60);
  return b;
}

// Guards stderr and stdout lines: the progress view and log lines from any thread.
std::mutex g_log_mu;

// Progress, one line per stage (the campaign, validation, refinement round 2, IDA round 1, ...):
// on a terminal a bar redrawn in place and ended when the stage ends or a message is logged; a
// plain line every few seconds otherwise. Each stage counts its own jobs (those not finished when
// it began, and those added since) and its ETA is the stage's own: its remaining jobs at its mean
// rate so far, so jobs joining in a later stage never make an earlier ETA jump. Thread-safe:
// each public member but BreakLine takes g_log_mu, and LogLine calls BreakLine holding it.
class ProgressView {
 public:
  ProgressView() : tty_(isatty(1)), start_(std::chrono::steady_clock::now()) {}
  // A new stage begins at progress `at`: the line of the one before is ended.
  void Begin(const std::string& stage, const scheduler::Progress& at) {
    std::lock_guard<std::mutex> l(g_log_mu);
    BreakLine();
    stage_ = stage;
    base_ = at.done + at.failed;
    start_ = std::chrono::steady_clock::now();
    last_ = -1e9;
  }
  void Show(const scheduler::Progress& p, bool final) {
    std::lock_guard<std::mutex> l(g_log_mu);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const long finished = p.done + p.failed - base_;
    const long total = p.total - base_;
    const double rate = elapsed > 0 && finished > 0 ? finished / elapsed : 0;
    const double eta = finished >= total ? 0 : rate > 0 ? (total - finished) / rate : -1;
    // A stage whose line was ended as it stands is not drawn again.
    const std::array<long, 3> state = {finished, total, p.failed};
    if (!open_ && state == shown_) return;
    if (tty_) {
      const int width = 30;
      const int fill = total > 0 ? static_cast<int>(width * finished / total) : width;
      std::string bar(fill, '=');
      if (fill < width) bar += '>' + std::string(width - fill - 1, ' ');
      std::printf(
          "\r%-10s [%s] %ld/%ld done, %ld failed, %ld running | %d worker(s) | %.1f jobs/s | ETA "
          "%s   ",
          stage_.c_str(), bar.c_str(), finished, total, p.failed, p.running, p.workers, rate,
          Clock(eta).c_str());
      open_ = true;
      shown_ = state;
      if (final) BreakLine();
      std::fflush(stdout);
      return;
    }
    if (!final && elapsed - last_ < 2.0) return;
    last_ = elapsed;
    shown_ = state;
    std::printf("%s %s %ld/%ld done, %ld failed, %ld running, %d worker(s), %.1f jobs/s, ETA %s\n",
                stage_.c_str(), Clock(elapsed).c_str(), finished, total, p.failed, p.running,
                p.workers, rate, Clock(eta).c_str());
    std::fflush(stdout);
  }
  // Ends the line of a bar drawn in place (what is printed next starts a line of its own).
  void End() {
    std::lock_guard<std::mutex> l(g_log_mu);
    BreakLine();
  }
  // The same with g_log_mu held (LogLine). REQUIRES: g_log_mu held.
  void BreakLine() {
    if (!open_) return;
    std::printf("\n");
    std::fflush(stdout);
    open_ = false;
  }

 private:
  bool tty_;
  bool open_ = false;  // a bar is on the terminal's last line
  std::string stage_ = "campaign";
  long base_ = 0;  // jobs finished before the stage began
  std::chrono::steady_clock::time_point start_;
  double last_ = -1e9;                        // s into the stage of the last plain line
  std::array<long, 3> shown_ = {-1, -1, -1};  // finished, total, failed of the last line shown
};

// The view whose bar a log line must not share a line with (set while one runs).
std::atomic<ProgressView*> g_view{nullptr};

void LogLine(const std::string& who, const std::string& line) {
  std::lock_guard<std::mutex> l(g_log_mu);
  if (auto* v = g_view.load()) v->BreakLine();
  std::fprintf(stderr, "vida %s: %s\n", who.c_str(), proto::Printable(line).c_str());
}

// N one-thread workers on threads of this process, for embedded runs.
class LocalWorkers {
 public:
  void Start(zmq::context_t& ctx, const std::string& endpoint, int n, bool allow_test_jobs) {
    for (int i = 0; i < n; ++i) {
      worker::WorkerOptions wo;
      wo.endpoint = endpoint;
      wo.threads = 1;
      wo.allow_test_jobs = allow_test_jobs;
      wo.name = "local-" + std::to_string(i + 1);
      workers_.push_back(std::make_unique<worker::Worker>(ctx, wo));
      threads_.emplace_back([this, w = workers_.back().get()] {
        // A worker that cannot make its sockets (too many open files) stops the run cleanly.
        try {
          w->Run();
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> l(mu_);
          const bool memory = dynamic_cast<const std::bad_alloc*>(&e) != nullptr;
          if (error_.empty())
            error_ = std::string("a local worker failed: ") + (memory ? "out of memory" : e.what());
          if (auto* s = g_scheduler.load()) s->RequestStop();
        }
      });
    }
  }
  // After Stop(): why a worker failed, or "".
  std::string error() {
    std::lock_guard<std::mutex> l(mu_);
    return error_;
  }
  void Stop() {
    for (auto& w : workers_) w->RequestDrain();
    for (auto& t : threads_) t.join();
    threads_.clear();
  }
  ~LocalWorkers() { Stop(); }

 private:
  std::vector<std::unique_ptr<worker::Worker>> workers_;
  std::vector<std::thread> threads_;
  std::mutex mu_;
  std::string error_;  // guarded by mu_
};

int DefaultWorkers(int n) {
  return n > 0 ? n : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

struct Opened {
  std::unique_ptr<store::DatabaseLock> lock;  // first: destroyed after the store (see store/lock.h)
  scheduler::PreparedCampaign campaign;
  std::unique_ptr<store::Store> store;
};

// A store failure at start: bad input (exit 2) or the system's (exit 1: a full disk, I/O).
[[noreturn]] void OpenFailed(store::OpenFailure kind, const std::string& message) {
  if (kind == store::OpenFailure::kBadInput) BadInput(message);
  RunFailed(message);
}

// The one-writer lock of `db` for `holder` ("vida scheduler"), before anything is written.
std::unique_ptr<store::DatabaseLock> LockDatabase(const std::string& db,
                                                  const std::string& holder) {
  store::OpenFailure kind = store::OpenFailure::kSystem;
  auto lock = store::DatabaseLock::Acquire(db, holder, &kind);
  if (!lock) OpenFailed(kind, lock.error());
  return std::move(lock).value();
}

std::unique_ptr<store::Store> OpenStore(const std::string& db) {
  store::OpenFailure kind = store::OpenFailure::kSystem;
  auto st = store::Store::Open(db, &kind);
  if (!st) OpenFailed(kind, st.error());
  return std::move(st).value();
}

// Loads and validates the config, records included (exit 2 on any fault).
scheduler::PreparedCampaign Check(const std::string& config, const std::string& records_root) {
  config::CampaignOverrides ov;
  if (!records_root.empty()) ov.records_root = records_root;
  auto spec = config::LoadCampaign(config, ov);
  if (!spec) BadInput(spec.error());
  auto prepared = scheduler::Prepare(*spec);
  if (!prepared) BadInput(prepared.error());
  for (const std::string& w : prepared->spec.warnings) LogLine("config", "warning: " + w);
  return std::move(prepared).value();
}

// Stores the config this run runs in the database's history and makes it the campaign's (the
// stages, the report and `vida status` read the latest), with the top-level sections that
// changed since the run before.
void RecordConfigRun(store::Store& st, const scheduler::PreparedCampaign& c) {
  auto history = store::ConfigHistory(st);
  if (!history) RunFailed(history.error());
  store::ConfigRun run;
  run.config_path = c.spec.path;
  run.config_hash = c.row.config_hash;
  run.config_text = c.spec.config_text;
  if (!history->empty()) {
    std::string changed;
    for (const std::string& k :
         config::ChangedSections(history->back().config_text, run.config_text))
      changed += (changed.empty() ? "" : ",") + k;
    run.changed = changed;
  }
  std::string warnings;
  for (const std::string& w : c.spec.warnings) warnings += (warnings.empty() ? "" : "\n") + w;
  if (!warnings.empty()) run.warnings = warnings;
  if (auto a = store::AppendConfigRun(st, run); !a) RunFailed(a.error());
  if (auto f = st.Flush(); !f) RunFailed(f.error());
}

// Loads and validates the config (before the database is touched), locks the database, opens
// it and installs the campaign. A database holding a campaign whose results would differ is
// refused with what differs, or, with `new_campaign`, kept whole under a new name while a
// fresh one starts in its place.
Opened Open(const std::string& config, const std::string& db, const std::string& records_root,
            const std::string& holder, bool new_campaign, bool allow_test_jobs,
            bool retry_failed) {
  auto prepared = Check(config, records_root);
  // Benchmark jobs are test hooks (a sleep instead of a simulation): a campaign file cannot ask
  // for them on its own, the person starting the run must say so.
  if (prepared.benchmark && !allow_test_jobs)
    BadInput(config +
             ": design.type: benchmark makes test jobs (a sleep instead of a simulation): pass "
             "--allow-test-jobs to run them");
  auto lock = LockDatabase(db, holder);
  auto st = OpenStore(db);
  auto differences = scheduler::DifferencesFromStored(*st, prepared);
  if (!differences) RunFailed(differences.error());
  if (!differences->empty()) {
    if (!new_campaign) {
      std::string m = db + " holds a campaign computed with other inputs than " + config +
                      "; running this one there would mix results that cannot be compared "
                      "(every stored result and every stage was computed under the old inputs):";
      for (const std::string& d : *differences) m += "\n  " + d;
      auto stored = st->Campaign();
      if (stored && *stored) {
        std::string sections;
        for (const std::string& k :
             config::ChangedSections((*stored)->config_text, prepared.spec.config_text))
          sections += (sections.empty() ? "" : ", ") + k;
        if (!sections.empty())
          m += "\nsections changed since the last run on " + db + ": " + sections;
      }
      m += "\nnothing was stored";
      BadInput(m + "\nrun it with --new-campaign to keep " + db +
               " intact under a new name and start afresh, "
               "or give another --db");
    }
    st.reset();
    auto moved = store::Store::Archive(db);
    if (!moved) RunFailed(moved.error());
    // The lock went with the file: a new one on the fresh file at `db`, then the archived
    // one's released (no store has that open any more).
    lock = LockDatabase(db, holder);
    LogLine("scheduler",
            db + " holds another campaign: kept as " + *moved + "; starting a new one in " + db);
    st = OpenStore(db);
  }
  // A database made before the config history: its one config becomes run 1 (before Install,
  // which on a fresh database stores this run's config as the campaign's).
  if (auto seeded = store::SeedConfigHistory(*st); !seeded) RunFailed(seeded.error());
  auto added = scheduler::Install(*st, prepared);
  if (!added) RunFailed(added.error());
  RecordConfigRun(*st, prepared);
  if (retry_failed) {
    auto back = st->RetryFailed();
    if (!back) RunFailed(back.error());
    if (auto f = st->Flush(); !f) RunFailed(f.error());
    LogLine("scheduler", std::to_string(*back) + " failed job(s) pending again (--retry-failed)");
  }
  // Workers run what the database's campaign was computed with (the same as the config's,
  // by the identity check; the stored row is what every earlier result used).
  auto stored = st->Campaign();
  if (!stored || !*stored) RunFailed(stored ? db + ": holds no campaign" : stored.error());
  prepared.model_json = nlohmann::json::parse((*stored)->model_json);
  prepared.integrator_json = nlohmann::json::parse((*stored)->integrator_json);
  LogLine("scheduler",
          "campaign '" + prepared.row.name + "': " + std::to_string(prepared.job_count) +
              " jobs (" + std::to_string(*added) +
              " new), T1 = " + std::to_string(prepared.row.t1_s) + " s, database " + db);
  return {std::move(lock), std::move(prepared), std::move(st)};
}

scheduler::SchedulerOptions Options(const scheduler::PreparedCampaign& c, const std::string& bind) {
  scheduler::SchedulerOptions o;
  o.bind = bind;
  o.execution = c.spec.execution;
  o.campaign_name = c.row.name;
  o.model_json = c.model_json;
  o.integrator_json = c.integrator_json;
  // Trivial jobs need a deep pipeline; real ones are spread thinly for balance.
  o.prefetch_per_thread = c.benchmark && c.spec.design.benchmark_work_s == 0 ? 256 : 2;
  o.make_job = [work_s = c.spec.design.benchmark_work_s](const store::JobRow& r) {
    proto::Job j = scheduler::JobMessage(r);
    if (r.kind == "benchmark") j.work_s = work_s;
    return j;
  };
  o.log = [](const std::string& s) { LogLine("scheduler", s); };
  // The referee of a verification whose two results differ: the scheduler runs the job itself,
  // with the code a worker runs (test jobs only where the command line allowed them).
  auto runner = worker::JobRunner::Make(c.model_json, c.integrator_json,
                                        {c.benchmark, /*referee=*/true});
  if (!runner) RunFailed("the campaign's model cannot be run: " + runner.error());
  o.referee = [runner = std::move(runner).value(), timeout = c.spec.execution.job_timeout_s](
                  const proto::Job& job, const motion::Record* record) -> Expected<proto::Result> {
    worker::JobOutcome out = runner->Run(job, record, timeout);
    if (!out.result) return Error{out.message};
    return std::move(*out.result);
  };
  return o;
}

int Finish(store::Store& st, const Expected<bool>& run) {
  if (!run) {
    LogLine("scheduler", "stopped: " + run.error());
    return kRunFailed;
  }
  auto c = st.Counts();
  if (!c) {
    LogLine("scheduler", c.error());
    return kRunFailed;
  }
  std::printf("%ld jobs: %ld done, %ld failed, %ld pending; %ld duplicate result(s) ignored\n",
              c->total, c->done, c->failed, c->pending + c->leased, c->duplicates);
  if (auto trust = store::ReadTrust(st); trust) {
    for (const store::QuarantineRow& q : trust->quarantined)
      LogLine("scheduler", "worker " + q.worker + " quarantined: " + q.reason + "; " +
                               std::to_string(q.withdrawn) + " of its result(s) withdrawn");
    if (trust->mismatches > 0)
      LogLine("scheduler", std::to_string(trust->mismatches) +
                               " verification(s) found results that differ (vida status)");
  }
  if (c->failed > 0)
    LogLine("scheduler", std::to_string(c->failed) +
                             " job(s) failed for good (vida status lists them); the same command "
                             "with --retry-failed runs them again");
  if (g_interrupted.load() && c->pending + c->leased > 0) {
    LogLine(
        "scheduler",
        "interrupted with " + std::to_string(c->pending + c->leased) +
            " job(s) pending; every result so far is stored: run the same command again to resume");
    return kInterrupted;
  }
  return kOk;
}

// The campaign, then the stages its config asks for: surrogate, Pareto, IDA jobs through the
// same scheduler and workers, fragility.
Expected<bool> Pipeline(scheduler::Scheduler& s, store::Store& st, const config::StagesSpec& stages,
                        ProgressView* view) {
  // Each run of the queue gets its own progress line (and ETA).
  auto begin = [&](const std::string& stage) {
    if (view) view->Begin(stage, s.progress());
  };
  // The campaign's line counts the jobs this run has to do: a resumed or grown campaign's
  // stored results are not this run's progress.
  if (view) {
    auto c = st.Counts();
    if (!c) return Error{c.error()};
    scheduler::Progress at;
    at.done = c->done;
    at.failed = c->failed;
    view->Begin("campaign", at);
  }
  // A run of the queue, its progress line ended after it (the stages print below it).
  auto run = [&](bool final) {
    Expected<bool> e = s.Run(final);
    if (view) view->End();
    return e;
  };
  // The last run of the queue tells the workers the campaign is over: later stages may add jobs.
  const bool more_jobs = stages.ida || scheduler::WantsDirectFront(stages) || stages.validation ||
                         (stages.surrogate && stages.refine);
  auto r = run(/*final=*/!more_jobs);
  if (!r) return r;
  const scheduler::Progress p = s.progress();
  if (p.done + p.failed < p.total) return true;  // stopped early: the stages wait
  auto step = [](const std::string& name, Expected<bool> e) -> Expected<bool> {
    if (!e) return Error{name + ": " + e.error()};
    LogLine("stages", name + " done");
    return true;
  };
  // The simulations that check the surrogate and the fronts, through the same workers: the
  // validation designs and the grid of the simulated fronts.
  {
    auto v = scheduler::PlanValidation(st, stages);
    if (!v) return Error{"validation: " + v.error()};
    if (*v > 0) LogLine("stages", "validation: " + std::to_string(*v) + " new job(s)");
    auto n = scheduler::PlanDirectFront(st, stages);
    if (!n) return Error{"pareto: " + n.error()};
    if (*n > 0)
      LogLine("stages", "pareto: " + std::to_string(*n) + " new job(s) on the simulated grid");
    if (*v + *n > 0) {
      begin(*v > 0 ? "validation" : "pareto");
      if (auto e = run(/*final=*/false); !e) return e;
      const scheduler::Progress q = s.progress();
      if (q.done + q.failed < q.total) return true;  // stopped early
    }
  }
  // The surrogate and its validation; again after each round of refinement.
  auto fit = [&]() -> Expected<bool> {
    if (auto e = step("surrogate", scheduler::RunSurrogate(st, stages)); !e) return e;
    if (!stages.validation) return true;
    auto lines = scheduler::RunValidation(st, stages);
    if (!lines) return Error{"validation: " + lines.error()};
    for (const std::string& l : *lines) LogLine("stages", "validation, " + l);
    return true;
  };
  if (stages.surrogate)
    if (auto e = fit(); !e) return e;
  if (stages.surrogate && stages.refine) {
    for (;;) {
      auto round = scheduler::PlanRefinement(st, stages);
      if (!round) return Error{"refinement: " + round.error()};
      char q2[32] = "n/a";
      if (round->q2) std::snprintf(q2, sizeof q2, "%.3f", *round->q2);
      if (round->added == 0) {
        LogLine("stages", "refinement stops at round " + std::to_string(round->round) + ": " +
                              round->stop.value_or("") + " (" + round->q2_source + " Q^2 " +
                              std::string(q2) + ", " + std::to_string(round->total) +
                              " point(s) added)");
        break;
      }
      LogLine("stages", "refinement round " + std::to_string(round->round) + ": " +
                            round->q2_source + " Q^2 " + std::string(q2) + ", " +
                            std::to_string(round->added) + " new design point(s)");
      begin("refine " + std::to_string(round->round));
      if (auto e = run(/*final=*/false); !e) return e;
      const scheduler::Progress q = s.progress();
      if (q.done + q.failed < q.total) return true;  // stopped early
      if (auto e = fit(); !e) return e;
    }
  }
  if (stages.pareto && stages.surrogate)
    if (auto e = step("pareto", scheduler::RunPareto(st, stages)); !e) return e;
  if (scheduler::WantsDirectFront(stages)) {
    auto lines = scheduler::RunDirectFront(st, stages);
    if (!lines) return Error{"pareto: " + lines.error()};
    for (const std::string& l : *lines) LogLine("stages", "simulated front, " + l);
  }
  if (more_jobs && !stages.ida)
    if (auto e = run(/*final=*/true); !e) return e;
  if (stages.ida) {
    // A fixed grid plans every job at once; hunt-and-fill one run per record per round.
    for (int round = 1;; ++round) {
      auto n = scheduler::PlanIda(st, stages);
      if (!n) return Error{"ida: " + n.error()};
      if (*n == 0) break;
      LogLine("stages",
              "ida round " + std::to_string(round) + ": " + std::to_string(*n) + " new job(s)");
      begin("ida " + std::to_string(round));
      if (auto e = run(/*final=*/false); !e) return e;
      const scheduler::Progress q = s.progress();
      if (q.done + q.failed < q.total) return true;  // stopped early
    }
    if (auto e = run(/*final=*/true); !e) return e;
  }
  if (stages.fragility)
    if (auto e = step("fragility", scheduler::RunFragility(st, stages)); !e) return e;
  return true;
}

struct RunOptions {
  std::string config, db, records, http;
  int workers = 0;
  bool new_campaign = false, allow_test_jobs = false, retry_failed = false;
};

int Run(const RunOptions& o) {
  const std::string db =
      o.db.empty() ? std::filesystem::path(o.config).stem().string() + ".db" : o.db;
  // The status server first: a bad --http is bad input, before the database is touched.
  std::unique_ptr<StatusServer> http;
  if (!o.http.empty()) http = std::make_unique<StatusServer>(o.http, db);
  Opened op = Open(o.config, db, o.records, "vida run", o.new_campaign, o.allow_test_jobs,
                   o.retry_failed);
  if (http) LogLine("run", "live status at " + http->url());
  zmq::context_t ctx(1);
  const std::string endpoint = "inproc://vida-run";
  LocalWorkers workers;
  scheduler::SchedulerOptions so = Options(op.campaign, endpoint);
  ProgressView view;
  so.on_progress = [&view](const scheduler::Progress& p) { view.Show(p, false); };
  so.on_bound = [&] { workers.Start(ctx, endpoint, DefaultWorkers(o.workers), o.allow_test_jobs); };
  so.log = [](const std::string& s) {
    if (std::getenv("VIDA_DEBUG")) LogLine("scheduler", s);
  };
  scheduler::Scheduler s(ctx, *op.store, so);
  g_scheduler.store(&s);
  InstallSignals();
  g_view.store(&view);
  const auto run = Pipeline(s, *op.store, op.campaign.spec.stages, &view);
  g_scheduler.store(nullptr);
  view.Show(s.progress(), true);
  g_view.store(nullptr);
  workers.Stop();
  if (!workers.error().empty()) RunFailed(workers.error());
  return Finish(*op.store, run);
}

struct SchedulerCmd {
  std::string config, db, bind = "tcp://127.0.0.1:5555", records, keys, http, http_token;
  bool quiet = false, insecure = false, new_campaign = false, allow_test_jobs = false;
  bool retry_failed = false;
};

// Off loopback a scheduler authenticates its workers, unless told --insecure.
void CheckSecurity(const SchedulerCmd& o) {
  if (o.keys.empty()) {
    if (!proto::IsLoopback(o.bind) && !o.insecure)
      BadInput("--bind " + o.bind +
               " is reachable from other machines: give --keys DIR (CURVE, workers "
               "admitted from DIR/allowed) or --insecure");
    return;
  }
  if (!proto::CurveAvailable())
    BadInput("--keys: this libzmq was built without CURVE; secure mode is impossible here");
  auto k = proto::ReadKeyPair((std::filesystem::path(o.keys) / "scheduler.key").string());
  if (!k)
    BadInput("--keys: " + k.error() + " (make it with: vida keys generate --dir " + o.keys +
             " --name scheduler)");
  auto allowed = proto::AllowedKeys(o.keys);
  if (!allowed) BadInput("--keys: " + allowed.error());
}

// What a scheduler's endpoint means for who can reach it, for its "listening on" line.
std::string Reach(const std::string& endpoint) {
  if (proto::IsLoopback(endpoint)) return "loopback: only workers on this machine can connect";
  return "reachable from other machines";
}

// Fails (exit 2) when the scheduler could not listen on `endpoint` (a port in use, an address
// not on this machine), before the database is created or touched: a throwaway socket binds it
// and lets it go.
void CheckBindable(const std::string& endpoint) {
  try {
    zmq::context_t ctx(1);
    zmq::socket_t probe(ctx, zmq::socket_type::router);
    probe.set(zmq::sockopt::linger, 0);
    probe.bind(endpoint);
  } catch (const zmq::error_t& e) {
    BadInput("--bind " + endpoint + ": cannot listen there: " + e.what() +
             (e.num() == EADDRINUSE ? " (another scheduler, or another program, has that port: "
                                      "stop it or give another port)"
                                    : ""));
  }
}

int RunScheduler(const SchedulerCmd& o) {
  if (o.db.empty()) BadInput("--db: the campaign database file is required");
  CheckSecurity(o);
  CheckBindable(o.bind);
  std::unique_ptr<StatusServer> http;
  if (!o.http_token.empty() && o.http.empty()) BadInput("--http-token: needs --http HOST:PORT");
  if (!o.http.empty()) http = std::make_unique<StatusServer>(o.http, o.db, o.http_token);
  Opened op = Open(o.config, o.db, o.records, "vida scheduler", o.new_campaign, o.allow_test_jobs,
                   o.retry_failed);
  if (http) LogLine("scheduler", "live status at " + http->url());
  zmq::context_t ctx(1);
  scheduler::SchedulerOptions so = Options(op.campaign, o.bind);
  so.keys_dir = o.keys;
  ProgressView view;
  if (!o.quiet) so.on_progress = [&view](const scheduler::Progress& p) { view.Show(p, false); };
  so.on_bound = [&] {
    LogLine("scheduler", "listening on " + o.bind + " (" + Reach(o.bind) +
                             (o.keys.empty() ? "" : "; CURVE") + ")");
  };
  scheduler::Scheduler s(ctx, *op.store, so);
  g_scheduler.store(&s);
  InstallSignals();
  if (!o.quiet) g_view.store(&view);
  const auto run = Pipeline(s, *op.store, op.campaign.spec.stages, o.quiet ? nullptr : &view);
  g_scheduler.store(nullptr);
  if (!o.quiet) view.Show(s.progress(), true);
  g_view.store(nullptr);
  return Finish(*op.store, run);
}

struct WorkerCmd {
  std::string connect, name, keys, key_name = "worker";
  int threads = 0;
  bool allow_test_jobs = false;
  double idle_exit_s = 0;
};

// The CURVE keys a client of the scheduler (a worker, `vida status --connect`) presents: the
// scheduler's public key DIR/scheduler.pub and its own pair DIR/NAME.key. Exit 2 naming what
// is missing and how to make it.
struct ClientKeys {
  std::string server;
  proto::KeyPair own;
};
ClientKeys LoadClientKeys(const std::string& dir, const std::string& name) {
  if (!proto::CurveAvailable()) BadInput("--keys: this libzmq was built without CURVE");
  auto server = proto::ReadPublicKey((std::filesystem::path(dir) / "scheduler.pub").string());
  if (!server)
    BadInput("--keys: " + server.error() + " (copy the scheduler's scheduler.pub there)");
  auto own = proto::ReadKeyPair((std::filesystem::path(dir) / (name + ".key")).string());
  if (!own)
    BadInput("--keys: " + own.error() + " (make it with: vida keys generate --dir " + dir +
             " --name " + name + ", and allow it on the scheduler)");
  return {*server, *own};
}

int RunWorker(const WorkerCmd& o) {
  if (auto e = worker::CheckEndpoint(o.connect); !e) BadInput("--connect: " + e.error());
  worker::WorkerOptions wo;
  wo.endpoint = o.connect;
  if (!o.keys.empty()) {
    const ClientKeys k = LoadClientKeys(o.keys, o.key_name);
    wo.server_key = k.server;
    wo.public_key = k.own.public_key;
    wo.secret_key = k.own.secret_key;
  } else if (!proto::IsLoopback(o.connect)) {
    LogLine("worker", "warning: connecting to " + o.connect +
                          " without --keys: traffic is neither authenticated nor encrypted");
  }
  wo.threads = DefaultWorkers(o.threads);
  if (o.name.size() > proto::kMaxNameBytes)
    BadInput("--name: at most " + std::to_string(proto::kMaxNameBytes) +
             " bytes (the scheduler refuses a longer name)");
  wo.name = o.name;
  wo.allow_test_jobs = o.allow_test_jobs;
  if (!(o.idle_exit_s >= 0) || !std::isfinite(o.idle_exit_s))
    BadInput("--idle-exit: must be a number of seconds >= 0 (0: never)");
  wo.idle_exit_s = o.idle_exit_s;
  wo.log = [](const std::string& s) { LogLine("worker", s); };
  zmq::context_t ctx(1);
  worker::Worker w(ctx, wo);
  g_worker.store(&w);
  InstallSignals();
  const int code = w.Run();
  g_worker.store(nullptr);
  LogLine("worker", std::to_string(w.completed()) + " job(s) completed");
  return code;
}

// A number as `vida status` has always printed it: as SQLite renders a REAL ("%!.15g": 15
// significant digits, and a ".0" where printf would show none).
std::string SqlReal(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.15g", v);
  std::string s = b;
  if (s.find_first_of(".en") == std::string::npos)
    s += ".0";
  else if (const size_t e = s.find('e'); e != std::string::npos && s.find('.') == std::string::npos)
    s.insert(e, ".0");
  return s;
}

// SQLite's round(v, 2): printf's rounding to two decimals, read back.
double Round2(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.2f", v);
  return std::strtod(b, nullptr);
}

// A string of the summary as it is printed: escaped, since it may be a peer's (a worker's name,
// host or error; with --connect, the whole summary comes from the scheduler).
std::string Text(const nlohmann::json& v) { return proto::Printable(v.get<std::string>()); }

// The impact demand as `vida status` prints it (docs/demands.md): the counts, the peaks, and a
// warning when the impact law added energy. `d`: the summary's "demands".
void PrintDemands(const nlohmann::json& d, const std::string& engine) {
  const long results = d["results"].get<long>(), measured = d["measured_results"].get<long>();
  if (results == 0) {
    std::printf("impacts: n/a — no results yet\n");
    return;
  }
  const std::string law = d["impact_law"].is_string() ? Text(d["impact_law"]) : "";
  const std::string old = "n/a — results of " + engine;
  const std::string all = d["n_imp_all"].is_number()
                              ? std::to_string(d["n_imp_all"].get<long>()) + " (every rebound)"
                              : old;
  // Results of vida-engine 0.1 only: its n_imp counted every rebound above v_min.
  std::printf("impacts over %ld result(s): n_imp %ld (%s), n_imp_all %s\n", results,
              d["n_imp"].get<long>(),
              measured ? "approach >= count_speed"
                       : ("counted by " + engine + ": every rebound above v_min").c_str(),
              all.c_str());
  const nlohmann::json &stress = d["max_bending_stress_pa"], &force = d["max_support_force_n"];
  if (measured == 0 || !stress.is_number() || !force.is_number()) {
    std::printf("largest bending stress and support force: %s\n", old.c_str());
  } else {
    std::printf("largest bending stress %.4g MPa, largest support force %.4g kN",
                stress.get<double>() / 1e6, force.get<double>() / 1e3);
    if (measured < results)
      std::printf(
          " (over %ld of %ld results; the other %ld: n/a — results of an older vida-engine)",
          measured, results, results - measured);
    std::printf("\n");
  }
  const long gains = d["n_energy_gain"].is_number() ? d["n_energy_gain"].get<long>() : 0;
  if (gains > 0)
    std::printf(
        "WARNING: the impact law %s added energy in %ld impact(s) (%.4g J in all); mass_impulse "
        "never does (docs/demands.md, section 5)\n",
        law.empty() ? "of this campaign" : law.c_str(), gains,
        d["e_gain_j"].is_number() ? d["e_gain_j"].get<double>() : 0.0);
}

// The runs of the database's config, oldest first (the summary's "config_history"): when, the
// config's hash, what changed.
void PrintHistory(const nlohmann::json& history) {
  if (history.empty()) {
    std::printf("config history: n/a (a database made before vida stored it)\n");
    return;
  }
  std::printf("config history (%zu run(s); the stages and the report use the latest):\n",
              history.size());
  for (size_t i = 0; i < history.size(); ++i) {
    const nlohmann::json& r = history[i];
    std::string what = "first run";
    if (r["changed"].is_array() && !r["changed"].empty()) {
      what = "changed:";
      for (const nlohmann::json& k : r["changed"])
        what += (what.back() == ':' ? " " : ",") + Text(k);
    } else if (r["changed"].is_array()) {
      // The same sections; a different hash is comments or layout.
      what = i > 0 && history[i - 1]["config_hash"] != r["config_hash"]
                 ? "same sections (comments or layout changed)"
                 : "same config";
    }
    std::printf("  %3ld  %s UTC  %s  %-24s %s\n", r["run"].get<long>(), Text(r["time"]).c_str(),
                Text(r["config_hash"]).substr(0, 12).c_str(), Text(r["config_path"]).c_str(),
                what.c_str());
  }
}

// The verifications and the quarantined workers of a status summary (absent from an older
// scheduler's).
void PrintTrust(const nlohmann::json& j) {
  if (j.contains("verification")) {
    const nlohmann::json& v = j["verification"];
    const long checked = v["match"].get<long>() + v["mismatch"].get<long>();
    if (checked + v["withdrawn"].get<long>() > 0)
      std::printf("verification: %ld result(s) run again on another worker, %ld the same bits, %ld "
                  "different%s\n",
                  checked, v["match"].get<long>(), v["mismatch"].get<long>(),
                  v["withdrawn"].get<long>() ? " (and checks of withdrawn results)" : "");
  }
  if (!j.contains("quarantined")) return;
  for (const nlohmann::json& q : j["quarantined"])
    std::printf("QUARANTINED worker %s since %s UTC: %s; %ld result(s) withdrawn and run again\n",
                q["worker"].get<std::string>().c_str(), q["at"].get<std::string>().c_str(),
                q["reason"].get<std::string>().c_str(), q["withdrawn"].get<long>());
}

// The summary (scheduler/status_summary.h) as `vida status` prints it; `where`: the database or
// the scheduler it came from.
void PrintStatus(const nlohmann::json& j, const std::string& where) {
  const nlohmann::json& c = j["jobs"];
  const long total = c["total"], done = c["done"], failed = c["failed"];
  const nlohmann::json& t = j["totals"];
  const long n = t["results"];
  const double cpu = t["cpu_s"];
  const double span =
      n ? t["last_received_s"].get<double>() - t["first_received_s"].get<double>() : 0.0;
  std::printf("campaign %s (%s), T1 = %.4f s\n", Text(j["campaign"]).c_str(), where.c_str(),
              j["t1_s"].get<double>());
  std::printf(
      "jobs: %ld total, %ld done, %ld failed, %ld running, %ld pending (%.1f %% finished)\n", total,
      done, failed, c["leased"].get<long>(), c["pending"].get<long>(),
      total ? 100.0 * (done + failed) / total : 0.0);
  std::printf(
      "duplicate results ignored: %ld; CPU %.2f s in all, %.4f s per job; results over %.1f s\n",
      j["duplicates"].get<long>(), cpu, n ? cpu / n : 0.0, span);
  PrintDemands(j["demands"], Text(j["engine_version"]));
  PrintHistory(j["config_history"]);
  for (const nlohmann::json& w : j["warnings"])
    std::printf("WARNING (units): %s\n", Text(w).c_str());
  for (const nlohmann::json& v : j["validation"]) {
    std::printf(
        "surrogate validation, %s: Q^2 %s (%s space), %s in the output's units, 95 %% "
        "coverage %.0f %% over %ld points\n",
        Text(v["output"]).c_str(),
        v["q2"].is_number() ? SqlReal(Round2(v["q2"].get<double>())).c_str() : "n/a",
        Text(v["transform"]).c_str(),
        v["q2_original"].is_number() ? SqlReal(Round2(v["q2_original"].get<double>())).c_str()
                                     : "n/a",
        100 * v["coverage"].get<double>(), v["points"].get<long>());
    if (v["warning"].is_string()) std::printf("WARNING: %s\n", Text(v["warning"]).c_str());
  }
  if (!j["workers"].empty()) {
    std::printf("\n%-28s %-16s %7s %-9s %9s %9s  %s\n", "worker", "host", "threads", "status",
                "done", "jobs/s", "last seen (UTC)");
    for (const nlohmann::json& w : j["workers"])
      std::printf("%-28s %-16s %7ld %-9s %9ld %9s  %s\n", Text(w["worker"]).c_str(),
                  Text(w["host"]).c_str(), w["threads"].get<long>(), Text(w["status"]).c_str(),
                  w["jobs_done"].get<long>(), SqlReal(w["jobs_per_s"].get<double>()).c_str(),
                  Text(w["last_seen"]).c_str());
  }
  PrintTrust(j);
  if (!j["failures"].empty()) {
    std::printf("\nfailed jobs (first 20):\n");
    for (const nlohmann::json& f : j["failures"])
      std::printf("  %s  %s gap %s cor %s sa %s, %ld attempt(s): %s\n",
                  Text(f["job"]).substr(0, 12).c_str(), Text(f["record"]).c_str(),
                  SqlReal(f["gap_m"].get<double>()).c_str(),
                  SqlReal(f["cor"].get<double>()).c_str(), SqlReal(f["sa_g"].get<double>()).c_str(),
                  f["attempts"].get<long>(), Text(f["error"]).c_str());
  }
}

int Status(const std::string& db, bool json) {
  if (!std::filesystem::exists(db)) BadInput(db + ": no such file");
  auto st = store::Store::OpenReadOnly(db);
  if (!st) BadInput(st.error());
  auto summary = scheduler::StatusSummary(**st);
  if (!summary) BadInput(summary.error());
  if (json) {
    std::cout << summary->dump(2) << "\n";
    return kOk;
  }
  PrintStatus(*summary, db);
  return kOk;
}

struct StatusCmd {
  std::string db, connect, keys, key_name = "worker";
  bool json = false;
  double timeout_s = 5;
};

// `vida status --connect`: the summary from the running scheduler (STATUS_REQUEST), not from the
// database file, so that a login node never reads a live SQLite database over NFS.
int StatusConnect(const StatusCmd& o) {
  if (auto e = worker::CheckEndpoint(o.connect); !e) BadInput("--connect: " + e.error());
  if (!(o.timeout_s > 0) || !std::isfinite(o.timeout_s)) BadInput("--timeout: must be above 0");
  zmq::context_t ctx(1);
  zmq::socket_t d(ctx, zmq::socket_type::dealer);
  d.set(zmq::sockopt::linger, 0);
  d.set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(proto::kMaxMessageBytes));
  if (!o.keys.empty()) {
    const ClientKeys k = LoadClientKeys(o.keys, o.key_name);
    d.set(zmq::sockopt::curve_serverkey, k.server);
    d.set(zmq::sockopt::curve_publickey, k.own.public_key);
    d.set(zmq::sockopt::curve_secretkey, k.own.secret_key);
  }
  d.connect(o.connect);
  const std::vector<std::string> req = proto::Encode(proto::StatusRequest{});
  d.send(zmq::buffer(req[0]), zmq::send_flags::sndmore);
  d.send(zmq::buffer(req[1]), zmq::send_flags::none);
  zmq::pollitem_t item = {d.handle(), 0, ZMQ_POLLIN, 0};
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.timeout_s);
  while (std::chrono::steady_clock::now() < until) {
    zmq::poll(&item, 1, std::chrono::milliseconds(50));
    if (!(item.revents & ZMQ_POLLIN)) continue;
    std::vector<zmq::message_t> parts;
    if (!zmq::recv_multipart(d, std::back_inserter(parts))) continue;
    std::vector<std::string> frames;
    for (auto& p : parts) frames.push_back(p.to_string());
    auto m = proto::Decode(frames);
    if (!m) RunFailed("status from " + o.connect + ": " + m.error());
    if (const auto* r = std::get_if<proto::Refuse>(&*m))
      RunFailed("the scheduler at " + o.connect + " refused: " + r->reason);
    const auto* s = std::get_if<proto::StatusReply>(&*m);
    if (!s) continue;  // a heartbeat or BYE meant for a worker session: not ours
    try {
      if (o.json)
        std::cout << s->status.dump(2) << "\n";
      else
        PrintStatus(s->status, o.connect);
    } catch (const nlohmann::json::exception& e) {
      RunFailed("status from " + o.connect + ": a summary this vida cannot read (" + e.what() +
                ")");
    }
    return kOk;
  }
  RunFailed("no status from " + o.connect + " within " + SqlReal(o.timeout_s) +
            " s: no scheduler listening there" +
            (o.keys.empty()
                 ? " (or it runs with --keys: give --keys DIR)"
                 : ", or it does not allow this key (vida keys allow on the scheduler)"));
  return kRunFailed;
}

struct StageCmd {
  std::string db;
  int workers = 0;
};

// A stage on an existing campaign database, with the stages of its stored config.
int Stage(const std::string& which, const StageCmd& o) {
  if (!std::filesystem::exists(o.db)) BadInput(o.db + ": no such file");
  const auto lock = LockDatabase(o.db, "vida " + which);
  const std::unique_ptr<store::Store> st = OpenStore(o.db);
  auto camp = st->Campaign();
  if (!camp || !*camp) BadInput(o.db + ": holds no campaign");
  auto stages = config::StagesFromText((*camp)->config_text, (*camp)->config_path);
  if (!stages) BadInput(stages.error());
  Expected<bool> r = true;
  if (which == "surrogate") {
    r = scheduler::RunSurrogate(*st, *stages);
    if (r && stages->validation) {
      // Against the validation simulations stored so far (`vida run` runs what is missing).
      auto lines = scheduler::RunValidation(*st, *stages);
      if (!lines) {
        r = Error{lines.error()};
      } else {
        for (const std::string& l : *lines) LogLine("surrogate", "validation, " + l);
      }
    }
  } else if (which == "pareto") {
    if (stages->surrogate) r = scheduler::RunPareto(*st, *stages);
    if (r && scheduler::WantsDirectFront(*stages)) {
      // From the simulated grid stored so far (`vida run` on the campaign runs what is missing).
      auto lines = scheduler::RunDirectFront(*st, *stages);
      if (!lines) {
        r = Error{lines.error()};
      } else {
        for (const std::string& l : *lines) LogLine("pareto", "simulated front, " + l);
      }
    }
  } else if (which == "fragility") {
    if (!stages->fragility)
      BadInput((*camp)->config_path + ": stages.fragility: is not configured");
    r = scheduler::RunFragility(*st, *stages);
  } else {  // ida: plan, then run the jobs here with local workers
    if (!stages->ida) BadInput((*camp)->config_path + ": stages.ida: is not configured");
    zmq::context_t ctx(1);
    const std::string endpoint = "inproc://vida-stage";
    scheduler::SchedulerOptions so;
    so.bind = endpoint;
    so.campaign_name = (*camp)->name;
    so.model_json = nlohmann::json::parse((*camp)->model_json);
    so.integrator_json = nlohmann::json::parse((*camp)->integrator_json);
    so.make_job = scheduler::JobMessage;
    ProgressView view;
    so.on_progress = [&view](const scheduler::Progress& p) { view.Show(p, false); };
    LocalWorkers workers;
    so.on_bound = [&] {
      workers.Start(ctx, endpoint, DefaultWorkers(o.workers), /*allow_test_jobs=*/false);
    };
    scheduler::Scheduler s(ctx, *st, so);
    g_scheduler.store(&s);
    g_view.store(&view);
    InstallSignals();
    for (int round = 1; r; ++round) {
      auto n = scheduler::PlanIda(*st, *stages);
      if (!n) BadInput(n.error());
      if (*n == 0) break;
      LogLine("stages",
              "ida round " + std::to_string(round) + ": " + std::to_string(*n) + " new job(s)");
      view.Begin("ida " + std::to_string(round), s.progress());
      r = s.Run(false);
      const scheduler::Progress q = s.progress();
      if (q.done + q.failed < q.total) break;  // stopped early
    }
    if (r) r = s.Run(true);
    g_scheduler.store(nullptr);
    view.Show(s.progress(), true);
    g_view.store(nullptr);
    workers.Stop();
    if (!workers.error().empty()) RunFailed(workers.error());
  }
  if (!r) {
    LogLine(which, r.error());
    return kRunFailed;
  }
  if (which == "ida" && g_interrupted.load()) return Finish(*st, r);
  LogLine(which, "done: " + o.db);
  return kOk;
}

// --bind and --connect: a transport (worker::CheckEndpoint's "did you mean tcp://...?") and, for
// tcp, a port in 1..65535 (libzmq would take 70000 as 4464). A --connect is also parsed by libzmq.
CLI::Validator Endpoint(bool bind) {
  return CLI::Validator(
      [bind](std::string& e) -> std::string {
        // HOST:PORT (a port after the last colon, digits only) is TCP: "127.0.0.1:5555" means
        // tcp://127.0.0.1:5555, as an engineer who writes it means.
        if (e.find("://") == std::string::npos) {
          const size_t colon = e.rfind(':');
          const std::string port = colon == std::string::npos ? "" : e.substr(colon + 1);
          if (colon != std::string::npos && colon > 0 && !port.empty() &&
              std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; }))
            e = "tcp://" + e;
        }
        if (e.find("://") == std::string::npos || !bind)
          if (auto ok = worker::CheckEndpoint(e); !ok) return ok.error();
        if (e.rfind("tcp://", 0) != 0) return "";
        const std::string port = e.substr(e.rfind(':') + 1);
        const bool digits =
            !port.empty() && port.size() <= 5 &&
            std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; });
        if (digits && std::stoi(port) >= 1 && std::stoi(port) <= 65535) return "";
        return "'" + e + "': the port must be in 1..65535, not '" + port + "'";
      },
      "ENDPOINT");
}

// Local workers: each is two threads and three ZeroMQ sockets of one context (1023 at most).
constexpr int kMaxLocalWorkers = 256;
// Compute threads of one worker (0: the number of cores): a socket and a file descriptor each.
constexpr int kMaxThreads = 512;

constexpr const char* kNewCampaignHelp =
    "when --db holds a campaign computed with other inputs (model, integrator, records, ...), keep "
    "it "
    "whole as DB-stem.N.db and start this campaign afresh (without it: refused, exit 2)";
constexpr const char* kAllowTestJobsHelp =
    "run a `design: {type: benchmark}` campaign: test jobs that do no simulation (a sleep). A "
    "campaign file cannot ask for them alone";
constexpr const char* kRetryFailedHelp =
    "put the jobs that failed for good back in the queue, attempts reset, before running (a "
    "worker misconfigured or quarantined in an earlier run may have failed them)";
constexpr const char* kCampaignExitCodes =
    "Exit codes: 0 the campaign is complete; 1 the run failed (a database write, the disk); 2 bad "
    "input, "
    "or --db is in use by another vida process, or holds a campaign with other inputs; 3 "
    "interrupted "
    "(SIGINT, SIGTERM) with jobs pending: every result is stored, run the same command again to "
    "resume.";

constexpr const char* kHttpTokenHelp =
    "a secret every request to the --http page must carry (?token=, or Authorization: Bearer); "
    "allows a non-loopback --http. Also read from VIDA_HTTP_TOKEN";

}  // namespace

void AddCampaignCommands(CLI::App& app, int& exit_code) {
  for (const std::string which : {"surrogate", "pareto", "ida", "fragility"}) {
    CLI::App* c =
        app.add_subcommand(which, "re-run the " + which + " stage on a campaign database");
    auto so = std::make_shared<StageCmd>();
    c->add_option("--db", so->db, "campaign database")->required();
    if (which == "ida")
      c->add_option("--workers", so->workers, "local workers (default: the number of cores)")
          ->check(Within(1, kMaxLocalWorkers));
    c->callback([which, so, &exit_code] { exit_code = Stage(which, *so); });
  }

  CLI::App* run =
      app.add_subcommand("run", "run a campaign here: scheduler and local workers in one process");
  auto ro = std::make_shared<RunOptions>();
  run->add_option("CONFIG", ro->config, "campaign YAML file")->required();
  run->add_option("--db", ro->db, "campaign database (default: CONFIG's name with .db)");
  run->add_option("--workers", ro->workers, "local workers (default: the number of cores)")
      ->check(Within(1, kMaxLocalWorkers));
  run->add_option("--records", ro->records, "folder the config's record files are relative to");
  run->add_option("--http", ro->http,
                  "serve the live status page and JSON API on HOST:PORT (loopback)");
  run->add_flag("--new-campaign", ro->new_campaign, kNewCampaignHelp);
  run->add_flag("--allow-test-jobs", ro->allow_test_jobs, kAllowTestJobsHelp);
  run->add_flag("--retry-failed", ro->retry_failed, kRetryFailedHelp);
  run->footer(kCampaignExitCodes);
  run->callback([ro, &exit_code] { exit_code = Run(*ro); });

  CLI::App* check =
      app.add_subcommand("check", "validate a campaign file (records included) without running it");
  auto co = std::make_shared<std::pair<std::string, std::string>>();
  check->add_option("CONFIG", co->first, "campaign YAML file")->required();
  check->add_option("--records", co->second, "folder the config's record files are relative to");
  check->callback([co, &exit_code] {
    const scheduler::PreparedCampaign c = Check(co->first, co->second);
    std::printf(
        "%s: campaign '%s' is valid: %ld jobs, %zu records, T1 = %.6g s, levels in %s, %s\n",
        co->first.c_str(), c.row.name.c_str(), c.job_count, c.records.size(), c.row.t1_s,
        motion::MeasureLabel(c.intensity).c_str(), motion::MeasureUnit(c.intensity.measure));
    for (const std::string& line : CheckLines(c)) std::printf("%s\n", line.c_str());
    exit_code = kOk;
  });

  CLI::App* sch =
      app.add_subcommand("scheduler", "serve a campaign's jobs to `vida worker` processes");
  auto so = std::make_shared<SchedulerCmd>();
  sch->add_option("CONFIG", so->config, "campaign YAML file")->required();
  sch->add_option("--db", so->db, "campaign database")->required();
  sch->add_option("--bind", so->bind,
                  "ZeroMQ endpoint to listen on: tcp://HOST:PORT (HOST:PORT means the same; on "
                  "127.0.0.1 only this machine's workers can connect)")
      ->capture_default_str()
      ->transform(Endpoint(true));
  sch->add_option("--records", so->records, "folder the config's record files are relative to");
  sch->add_flag("--quiet", so->quiet, "no progress output");
  sch->add_option("--keys", so->keys,
                  "CURVE keys folder: scheduler.key, and allowed/*.pub for the workers admitted");
  sch->add_flag("--insecure", so->insecure, "allow a non-loopback --bind without --keys");
  sch->add_option("--http", so->http, "serve the live status page and JSON API on HOST:PORT");
  sch->add_option("--http-token", so->http_token, kHttpTokenHelp)->envname("VIDA_HTTP_TOKEN");
  sch->add_flag("--new-campaign", so->new_campaign, kNewCampaignHelp);
  sch->add_flag("--allow-test-jobs", so->allow_test_jobs, kAllowTestJobsHelp);
  sch->add_flag("--retry-failed", so->retry_failed, kRetryFailedHelp);
  sch->footer(kCampaignExitCodes);
  sch->callback([so, &exit_code] { exit_code = RunScheduler(*so); });

  CLI::App* wk = app.add_subcommand("worker", "run jobs for a scheduler");
  auto wo = std::make_shared<WorkerCmd>();
  wk->add_option("--connect", wo->connect,
                 "the scheduler's endpoint, e.g. tcp://host:5555 (host:5555 means the same)")
      ->required()
      ->transform(Endpoint(false));
  wk->add_option("--threads", wo->threads, "compute threads (default: the number of cores)")
      ->check(Within(0, kMaxThreads));
  wk->add_option("--name", wo->name, "worker name (default host:pid)");
  wk->add_option("--keys", wo->keys, "CURVE keys folder: scheduler.pub and this worker's NAME.key");
  wk->add_option("--key-name", wo->key_name, "this worker's key pair in --keys")
      ->capture_default_str();
  wk->add_flag("--allow-test-jobs", wo->allow_test_jobs,
               "run benchmark (test) jobs: a sleep instead of a simulation; without it they fail");
  wk->add_option(
      "--idle-exit", wo->idle_exit_s,
      "exit (code 0) after SECONDS without a job, e.g. when the scheduler died (0: never)");
  wk->callback([wo, &exit_code] { exit_code = RunWorker(*wo); });

  CLI::App* keys = app.add_subcommand("keys", "CURVE keys for authenticated workers");
  keys->require_subcommand(1);
  auto ko = std::make_shared<std::pair<std::string, std::string>>("keys", "");
  CLI::App* gen =
      keys->add_subcommand("generate", "make a key pair: DIR/NAME.key (secret) and DIR/NAME.pub");
  gen->add_option("--dir", ko->first, "keys folder")->capture_default_str();
  gen->add_option("--name", ko->second, "key name: scheduler, or a worker's name")->required();
  gen->callback([ko, &exit_code] {
    auto k = proto::GenerateKeyPair();
    if (!k) BadInput(k.error());
    auto path = proto::WriteKeyPair(ko->first, ko->second, *k);
    if (!path) BadInput(path.error());
    std::printf("wrote %s (secret: keep it on this machine) and %s.pub\npublic key %s\n",
                path->c_str(), (std::filesystem::path(ko->first) / ko->second).c_str(),
                k->public_key.c_str());
    exit_code = kOk;
  });
  auto ka = std::make_shared<std::pair<std::string, std::vector<std::string>>>(
      "keys", std::vector<std::string>{});
  CLI::App* allow =
      keys->add_subcommand("allow", "admit workers: copy their NAME.pub into DIR/allowed/");
  allow->add_option("--dir", ka->first, "the scheduler's keys folder")->capture_default_str();
  allow->add_option("PUB", ka->second, "workers' public key files")->required();
  allow->callback([ka, &exit_code] {
    for (const std::string& f : ka->second) {
      auto dest = proto::AllowKey(ka->first, f);
      if (!dest) BadInput(dest.error());
      std::printf("allowed %s -> %s\n", f.c_str(), dest->c_str());
    }
    exit_code = kOk;
  });

  CLI::App* status = app.add_subcommand("status", "summarise a campaign database, live or not");
  auto st = std::make_shared<StatusCmd>();
  auto* db_opt =
      status->add_option("--db", st->db, "campaign database (not over NFS while it runs)");
  auto* connect_opt =
      status->add_option("--connect", st->connect,
                         "ask the running scheduler at ENDPOINT instead, e.g. tcp://host:5555");
  db_opt->excludes(connect_opt);
  status->add_option("--keys", st->keys,
                     "with --connect: CURVE keys folder (scheduler.pub, NAME.key)");
  status->add_option("--key-name", st->key_name,
                     "with --keys: this client's key pair (default worker)");
  status->add_option("--timeout", st->timeout_s,
                     "with --connect: seconds to wait for the answer (5)");
  status->add_flag("--json", st->json, "print JSON");
  auto sh = std::make_shared<std::pair<std::string, std::string>>();  // --http, --http-token
  status->add_option("--http", sh->first,
                     "with --db: serve the status page and JSON API on HOST:PORT until stopped "
                     "(loopback unless --http-token)");
  status->add_option("--http-token", sh->second, kHttpTokenHelp)->envname("VIDA_HTTP_TOKEN");
  status->callback([st, sh, &exit_code] {
    if (st->db.empty() == st->connect.empty())
      BadInput("status: give --db FILE or --connect ENDPOINT");
    if (!st->keys.empty() && st->connect.empty()) BadInput("status: --keys goes with --connect");
    if (!sh->second.empty() && sh->first.empty()) BadInput("--http-token: needs --http HOST:PORT");
    if (!sh->first.empty() && st->db.empty()) BadInput("--http: needs --db FILE");
    if (!sh->first.empty()) {
      exit_code = ServeStatus(sh->first, st->db, sh->second);
      return;
    }
    exit_code = st->connect.empty() ? Status(st->db, st->json) : StatusConnect(*st);
  });
}

}  // namespace vida::cli

// vida surrogate | pareto | ida | fragility: one stage re-run on a campaign database, with the
// stages of its stored config (stages/stage_plan.h, the stage commands).
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <zmq.hpp>

#include "cli/campaign_db.h"
#include "cli/campaign_run.h"
#include "cli/commands.h"
#include "cli/common.h"
#include "cli/progress_view.h"
#include "config/campaign_config.h"
#include "scheduler/campaign_options.h"
#include "scheduler/scheduler.h"
#include "stages/pipeline.h"
#include "stages/stage_plan.h"
#include "store/store.h"

namespace vida::cli {

namespace {

struct StageCmd {
  std::string db;
  int workers = 0;
};

// `vida ida`: the IDA's rounds (stages::Scope::kIda) through a scheduler of its own and local
// workers. A round that cannot be planned is bad input (exit 2).
vida::Status StageIda(store::Store& st, const store::CampaignRow& camp,
                      const config::StagesSpec& spec, int n_workers) {
  zmq::context_t ctx(1);
  const std::string endpoint = "inproc://vida-stage";
  scheduler::SchedulerOptions so = scheduler::StoredCampaignOptions(camp, endpoint);
  ProgressView view;
  so.on_progress = [&view](const scheduler::Progress& p) { view.Show(p, false); };
  LocalWorkers workers;
  so.on_bound = [&] {
    workers.Start(ctx, endpoint, DefaultWorkers(n_workers), /*allow_test_jobs=*/false);
  };
  scheduler::Scheduler s(ctx, st, so);
  SetSignalScheduler(&s);
  SetLogView(&view);
  InstallSignals();
  stages::SchedulerQueue queue(s);
  stages::PipelineHooks hooks;
  hooks.log = [](const std::string& line) { LogLine("stages", line); };
  hooks.begin = [&view](const std::string& name, const scheduler::Progress& at) {
    view.Begin(name, at);
  };
  stages::StagePlan plan(spec, stages::Scope::kIda);
  const std::optional<stages::StepFailure> failed = stages::RunPlan(plan, st, spec, &queue, hooks);
  if (failed && failed->step.kind == stages::Step::Kind::kPlanJobs) BadInput(failed->error.message);
  SetSignalScheduler(nullptr);
  view.Show(s.progress(), true);
  SetLogView(nullptr);
  workers.Stop();
  if (!workers.error().empty()) RunFailed(workers.error());
  return failed ? vida::Status(failed->error) : vida::Status::Ok();
}

// A stage on an existing campaign database, with the stages of its stored config.
int Stage(const std::string& which, const StageCmd& o) {
  if (!std::filesystem::exists(o.db)) BadInput(o.db + ": no such file");
  const auto lock = LockDatabase(o.db, "vida " + which);
  const std::unique_ptr<store::Store> st = OpenStore(o.db);
  auto camp = st->Campaign();
  if (!camp || !*camp) BadInput(o.db + ": holds no campaign");
  auto stages = config::StagesFromText((*camp)->config_text, (*camp)->config_path);
  if (!stages) BadInput(stages.error());
  vida::Status r;
  if (which == "ida") {
    if (!stages->ida) BadInput((*camp)->config_path + ": stages.ida: is not configured");
    r = StageIda(*st, **camp, *stages, o.workers);
  } else {
    if (which == "fragility" && !stages->fragility)
      BadInput((*camp)->config_path + ": stages.fragility: is not configured");
    const stages::Scope scope = which == "surrogate" ? stages::Scope::kSurrogate
                                : which == "pareto"  ? stages::Scope::kPareto
                                                     : stages::Scope::kFragility;
    stages::StagePlan plan(*stages, scope);
    stages::PipelineHooks hooks;
    hooks.log = [which](const std::string& line) { LogLine(which, line); };
    if (auto failed = stages::RunPlan(plan, *st, *stages, nullptr, hooks)) r = failed->error;
  }
  if (!r) {
    LogLine(which, r.error());
    return r.code() == ErrorCode::kBadInput ? kBadInput : kRunFailed;
  }
  if (which == "ida" && Interrupted()) return Finish(*st, r);
  LogLine(which, "done: " + o.db);
  return kOk;
}

}  // namespace

void AddStageCommands(CLI::App& app, int& exit_code) {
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
}

}  // namespace vida::cli

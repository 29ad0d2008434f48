#include "cli/variants_run.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <set>
#include <utility>
#include <vector>

#include "cli/campaign_db.h"
#include "cli/common.h"
#include "cli/progress_view.h"
#include "proto/hash.h"
#include "scheduler/campaign.h"
#include "stages/robustness.h"
#include "store/stage_tables.h"
#include "store/variants.h"

namespace vida::cli {

namespace {

namespace fs = std::filesystem;
using Design = std::pair<double, double>;

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

std::string DesignText(const Design& d) {
  return "gap " + Num(d.first) + " m, COR " + Num(d.second);
}

// A variant's decision and its IDA designs, read from its database.
struct Decision {
  std::vector<store::DesignChoiceRow> choices;
  std::vector<Design> ida;
};
Decision ReadDecision(const std::string& db) {
  auto st = store::Store::OpenReadOnly(db);
  if (!st) RunFailed(st.error());
  Decision d;
  auto choices = store::DesignChoices(**st);
  if (!choices) RunFailed(choices.error());
  d.choices = std::move(choices).value();
  auto ida = store::IdaDesigns(**st);
  if (!ida) RunFailed(ida.error());
  for (const store::IdaDesignRow& r : *ida) d.ida.emplace_back(r.gap_m, r.cor);
  return d;
}

// The row's decision fields from the variant's design_choice.
void SetDecision(store::VariantRow& row, const Decision& d, bool first) {
  row.decision.reset();
  row.reason.reset();
  row.choose_by.reset();
  row.chosen_gap.reset();
  row.chosen_cor.reset();
  for (const store::DesignChoiceRow& c : d.choices) {
    row.choose_by = stages::ScoreKind(c);
    if (c.decision && (!row.decision || c.chosen)) row.decision = c.decision, row.reason = c.reason;
    if (c.chosen) row.chosen_gap = c.gap_m, row.chosen_cor = c.cor, row.decision = "chosen";
  }
  if (first) row.first_gap = row.chosen_gap, row.first_cor = row.chosen_cor;
}

void SetCounts(store::VariantRow& row, const std::string& db) {
  auto st = store::Store::OpenReadOnly(db);
  if (!st) RunFailed(st.error());
  auto c = (*st)->Counts();
  if (!c) RunFailed(c.error());
  row.jobs = c->total;
  row.done = c->done;
  row.failed = c->failed;
}

const char* StateOf(int code) {
  switch (code) {
    case kOk:
      return "done";
    case kInterrupted:
      return "stopped";
    default:
      return "failed";
  }
}

// The table printed at the end: each variant's choice (or, when it chose none, the design it
// ranks first), what that design costs at worst, then the robust choice.
void PrintRobustness(const std::vector<store::VariantRow>& rows,
                     const std::vector<store::RobustnessRow>& robustness) {
  std::printf("\n%-24s %-42s %s\n", "variant", "its decision", "worst-case regret");
  for (const store::VariantRow& v : rows) {
    std::optional<Design> d;
    std::string what = "none (no design comparable: variants.reason)";
    if (v.chosen_gap) {
      d = Design{*v.chosen_gap, *v.chosen_cor};
      what = "chooses " + DesignText(*d);
    } else {
      for (const store::RobustnessRow& r : robustness)
        if (r.variant == v.name && r.rank == 1) d = Design{r.gap_m, r.cor};
      if (d) what = "none; ranks first " + DesignText(*d);
    }
    std::string worst = "-";
    for (const store::RobustnessRow& r : robustness)
      if (d && r.gap_m == d->first && r.cor == d->second && r.worst_regret)
        worst = "+" + Num(100 * *r.worst_regret) + " %";
    std::printf("%-24s %-42s %s\n", v.name.c_str(), what.c_str(), worst.c_str());
  }
  std::set<std::string> comparing;
  for (const store::RobustnessRow& r : robustness)
    if (r.compares) comparing.insert(r.variant);
  for (const store::RobustnessRow& r : robustness)
    if (r.robust) {
      std::printf(
          "robust choice: %s (worst-case regret +%s %% over the %zu of %zu variants that score "
          "every candidate)\n",
          DesignText({r.gap_m, r.cor}).c_str(), Num(100 * *r.worst_regret).c_str(),
          comparing.size(), rows.size());
      return;
    }
  std::printf("robust choice: none (no variant scores every candidate design)\n");
}

}  // namespace

int RunVariants(const config::CampaignSpec& base, const std::string& parent_db,
                const config::CampaignOverrides& overrides, bool new_campaign,
                const RunCampaign& run) {
  // The parent and the folder of its variants must be two names.
  if (fs::path(parent_db).extension() == ".variants")
    BadInput("--db " + parent_db +
             ": a variants campaign keeps its variants' databases in the folder DB-stem.variants; "
             "give the parent database another extension (.db)");
  // Every variant checked (records included) before anything is written, and each database a
  // variant has already checked against it: a variant whose inputs changed is refused here,
  // before the parent's list says it was run with them.
  std::vector<scheduler::PreparedCampaign> prepared;
  for (const config::VariantSpec& v : base.variants) prepared.push_back(Check(v.spec));
  const fs::path folder = store::VariantsFolder(parent_db);
  const fs::path parent_dir = fs::path(parent_db).parent_path();
  // A variant's database: its name in the variants table (relative to the parent's folder).
  const auto relative = [&](const std::string& name) {
    return (folder.filename() / (name + ".db")).string();
  };
  for (size_t i = 0; i < prepared.size() && !new_campaign; ++i) {
    const std::string db = (parent_dir / relative(base.variants[i].name)).string();
    if (!fs::is_regular_file(db)) continue;
    auto st = store::Store::OpenReadOnly(db);
    if (!st) BadInput(st.error());
    auto differences = scheduler::DifferencesFromStored(**st, prepared[i]);
    if (!differences) RunFailed(differences.error());
    if (differences->empty()) continue;
    std::string m = db + " holds variant '" + base.variants[i].name +
                    "' computed with other inputs than " + base.path + " now gives it:";
    for (const std::string& d : *differences) m += "\n  " + d;
    BadInput(m +
             "\nnothing was stored; run it with --new-campaign to keep the old database under a "
             "new name and start that variant afresh");
  }
  auto lock = LockDatabase(parent_db, "vida run (variants)");
  auto opened = store::VariantsStore::Open(parent_db);
  if (!opened) BadInput(opened.error());
  store::VariantsStore& vs = **opened;
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) RunFailed(folder.string() + ": cannot be created: " + ec.message());
  auto stored = vs.Variants();
  if (!stored) RunFailed(stored.error());
  std::vector<store::VariantRow> rows;
  for (size_t i = 0; i < base.variants.size(); ++i) {
    const config::VariantSpec& v = base.variants[i];
    store::VariantRow r;
    for (const store::VariantRow& s : *stored)
      if (s.name == v.name) r = s;
    r.name = v.name;
    r.position = static_cast<long>(i);
    r.database = relative(v.name);
    r.overrides = v.overrides;
    const std::string identity = proto::Sha256Hex(scheduler::Identity(prepared[i]).dump());
    // Whose results it starts from is decided once, when its database is made: kept while the
    // database is there (a reordered list does not change what was copied).
    const bool made = fs::exists(parent_dir / r.database) && r.identity == identity;
    r.identity = identity;
    if (!made) {
      r.results_from.reset();
      for (size_t j = 0; j < i; ++j)
        if (rows[j].identity == r.identity) {
          r.results_from = rows[j].name;
          break;
        }
    }
    rows.push_back(std::move(r));
  }
  if (Status s = vs.SetConfig(base.path, base.config_text); !s) RunFailed(s.error());
  if (Status s = vs.ReplaceVariants(rows); !s) RunFailed(s.error());
  // This run computes the robustness anew; until it has, there is none (an earlier run's would
  // be of other variants, or of other results).
  if (Status s = vs.ReplaceRobustness({}); !s) RunFailed(s.error());
  auto db_of = [&](const store::VariantRow& r) { return (parent_dir / r.database).string(); };
  auto store_row = [&](const store::VariantRow& r) {
    if (Status s = vs.UpdateVariant(r); !s) RunFailed(s.error());
  };
  // Each variant's decision and IDA designs as its last complete run left them (read once a run).
  const size_t n = rows.size();
  std::vector<Decision> decided(n);
  // Runs `spec` into variant i's database and stores its state, counts and decision (the first
  // round's also as its first), and its copies; the run's exit code.
  auto run_variant = [&](size_t i, const config::CampaignSpec& spec, bool first) {
    store::VariantRow& r = rows[i];
    const std::string db = db_of(r);
    // "running" until it ends: a run killed outright leaves it so (the same command resumes it).
    r.state = "running";
    store_row(r);
    int code = kRunFailed;
    try {
      code = run(spec, db);
    } catch (const CommandError&) {
      r.state = "failed";
      store_row(r);
      throw;
    }
    r.state = StateOf(code);
    if (fs::exists(db)) SetCounts(r, db);
    if (code == kOk) {
      decided[i] = ReadDecision(db);
      SetDecision(r, decided[i], first);
    }
    store_row(r);
    if (code == kOk)
      if (Status c = vs.CopyVariant(r.name, db); !c) RunFailed(c.error());
    return code;
  };
  // Round 1: each variant on its own designs.
  for (size_t i = 0; i < n; ++i) {
    store::VariantRow& r = rows[i];
    const std::string db = db_of(r);
    if (r.results_from && !fs::exists(db)) {
      const store::VariantRow& from = *std::find_if(
          rows.begin(), rows.end(), [&](auto& o) { return o.name == *r.results_from; });
      if (fs::exists(db_of(from))) {
        if (Status c = store::CopyCampaignDatabase(db_of(from), db, base.variants[i].spec.name); !c)
          RunFailed(c.error());
        LogLine("variants",
                "variant '" + r.name + "' starts from the results of '" + from.name +
                    "' (the same model, integrator and records: only its stages differ)");
      }
    }
    LogLine("variants", "variant " + std::to_string(i + 1) + "/" + std::to_string(n) + " '" +
                            r.name + "' (" + r.overrides + ") in " + db);
    if (const int code = run_variant(i, base.variants[i].spec, true); code != kOk) return code;
  }
  // Round 2: the designs the others chose, beside each variant's own (its fragility scores them).
  const bool decides = std::all_of(base.variants.begin(), base.variants.end(), [](auto& v) {
    return v.spec.stages.ida && v.spec.stages.fragility;
  });
  if (!decides) {
    LogLine("variants", "not every variant has an IDA and fragility stage: no decision to compare");
    return kOk;
  }
  // The candidates: each variant's choice, or its leader when it chose none.
  std::set<Design> chosen;
  for (size_t i = 0; i < n; ++i) {
    if (rows[i].first_gap) chosen.insert({*rows[i].first_gap, *rows[i].first_cor});
    const stages::VariantDecision first{rows[i].name, decided[i].choices,
                                        base.variants[i].spec.stages.min_coverage};
    if (auto lead = stages::Leader(first)) chosen.insert(*lead);
  }
  for (size_t i = 0; i < n; ++i) {
    const store::VariantRow& r = rows[i];
    const Decision& own = decided[i];
    std::vector<Design> also;
    for (const Design& d : chosen)
      if (std::find(own.ida.begin(), own.ida.end(), d) == own.ida.end()) also.push_back(d);
    if (also.empty()) continue;
    auto spec = config::WithAlsoDesigns(base.variants[i], also, overrides);
    if (!spec) RunFailed(spec.error());
    LogLine("variants", "variant '" + r.name + "': the IDA of " + std::to_string(also.size()) +
                            " design(s) the other variants chose, beside its own");
    if (const int code = run_variant(i, *spec, false); code != kOk) return code;
  }
  std::vector<stages::VariantDecision> decisions;
  for (size_t i = 0; i < n; ++i)
    decisions.push_back(
        {rows[i].name, decided[i].choices, base.variants[i].spec.stages.min_coverage});
  const std::vector<store::RobustnessRow> robustness = stages::DecisionRobustness(decisions);
  if (Status s = vs.ReplaceRobustness(robustness); !s) RunFailed(s.error());
  PrintRobustness(rows, robustness);
  LogLine("variants", "decision_robustness and each variant's results in " + parent_db +
                          "; each variant's campaign in " + folder.string() + "/");
  return kOk;
}

}  // namespace vida::cli

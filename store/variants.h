// The database of a variants campaign (docs/variants.md): a campaign whose config lists
// `variants:` runs each variant as a campaign database of its own (DIR/NAME.db, DIR the parent's
// path with ".variants" for ".db"), which every vida command reads as any other. The parent
// database holds what compares them: the list of variants and the state of each, copies of each
// variant's results and decision tables with a `variant` column (variant_results, with the view
// results_view over it; variant_design_choice, variant_fragility, variant_ida_designs), and
// decision_robustness, the decision's robustness across the variants (stages/robustness.h).
//
// One writer (the `vida run` that holds the parent's DatabaseLock), readers at any time. Every
// write is its own transaction. Not thread-safe.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/common/expected.h"
#include "store/export.h"

struct sqlite3;

namespace vida::store {

inline constexpr int kVariantsSchemaVersion = 1;

struct VariantRow {
  std::string name;
  long position = 0;      // in the config's list, from 0
  std::string database;   // the variant's campaign database, relative to the parent's folder
  std::string overrides;  // what the variant changes of the base, as flow YAML
  // SHA-256 of its results' identity (scheduler::Identity): variants with the same identity
  // compute the same results (they differ in their stages only).
  std::string identity;
  // The variant whose database this one's started as a copy of (the same identity): its jobs
  // were not run twice.
  std::optional<std::string> results_from;
  // planned | running (or killed outright while running) | done | stopped | failed
  std::string state = "planned";
  std::optional<long> jobs, done, failed;
  // Its decision (design_choice): what it ranks by, chosen | none and why, and the design.
  std::optional<std::string> choose_by, decision, reason;
  std::optional<double> chosen_gap, chosen_cor;
  // Its decision before the other variants' choices ran beside its own designs.
  std::optional<double> first_gap, first_cor;
};

// One candidate design scored under one variant.
struct RobustnessRow {
  double gap_m = 0, cor = 0;
  std::string variant;
  std::string score_kind;       // what the variant ranks by: volume (g) or risk (1/year)
  std::optional<double> score;  // none: no volume (or rate) for the design under the variant
  std::optional<long> rank;     // 1 for the best of the candidates the variant scores
  // (score - best) / best under the variant: what choosing this design costs if the variant is
  // the truth, as a share of the best it allows.
  std::optional<double> regret;
  std::optional<std::string> chosen_by;  // the variants that choose it, in order, ", "-joined
  // Whether the variant scores every candidate (compares them): only those count in the worst
  // case. A variant that scores some cannot say what the others cost.
  bool compares = false;
  // The largest regret over the variants that compare; none when no variant compares.
  std::optional<double> worst_regret;
  bool robust = false;  // the design with the smallest worst-case regret
};

// Whether `path` is a variants database (it has the table variants_meta). False for a file that
// does not exist or is not SQLite.
bool IsVariantsDatabase(const std::string& path);
// "runs/paper-variants.db" -> "runs/paper-variants.variants" (any extension; none: + ".variants").
std::string VariantsFolder(const std::string& parent_db);

// A copy of the campaign database `from` at `to` (which must not exist): written to a temporary
// name beside it, then renamed, so that `to` is either absent or whole. A variant whose results
// are another's (the same identity) starts from such a copy, and only its stages run.
// The copy's campaign is renamed `name` (the variant's, not the one it was copied from).
Status CopyCampaignDatabase(const std::string& from, const std::string& to,
                            const std::string& name);

class VariantsStore {
 public:
  // Opens (creating when absent, unless read-only) a variants database. A SQLite file that is
  // not one (a campaign database among them) is refused, naming it.
  static Expected<std::unique_ptr<VariantsStore>> Open(const std::string& path,
                                                       bool read_only = false);
  ~VariantsStore();
  VariantsStore(const VariantsStore&) = delete;
  VariantsStore& operator=(const VariantsStore&) = delete;

  const std::string& path() const { return path_; }

  // The config this run runs (variants_meta: config_path, config_text).
  Status SetConfig(const std::string& config_path, const std::string& config_text);
  Expected<std::optional<std::string>> ConfigText();
  // The list as the config gives it: a variant no longer listed is removed with its copies (its
  // database stays on disk); a listed one keeps the copies until CopyVariant replaces them.
  Status ReplaceVariants(const std::vector<VariantRow>& rows);
  Status UpdateVariant(const VariantRow& row);
  Expected<std::vector<VariantRow>> Variants();
  // Copies the variant's results_view, design_choice, fragility and ida_designs from its
  // database `variant_db` into variant_results, variant_design_choice, variant_fragility and
  // variant_ida_designs (replacing its earlier copies). A table the variant lacks copies nothing.
  Status CopyVariant(const std::string& name, const std::string& variant_db);
  Status ReplaceRobustness(const std::vector<RobustnessRow>& rows);
  Expected<std::vector<RobustnessRow>> Robustness();
  // A table for `vida export` and the Python module: results (variant_results), design_choice,
  // fragility, ida_designs (the variants' copies), variants, robustness; the column names with
  // their unit as for a campaign (store/export.h).
  Expected<ExportTable> Export(const std::string& what);

 private:
  VariantsStore() = default;
  Status Exec(const std::string& sql);
  Error Fault(const std::string& what) const;
  // Creates `to` with the columns of `from` in the attached variant (and `variant` first), or
  // adds the columns it lacks; then copies the variant's rows.
  Status CopyTable(const std::string& from, const std::string& to, const std::string& name);

  sqlite3* db_ = nullptr;
  std::string path_;
  bool read_only_ = false;
};

// "results, design_choice, fragility, ida_designs, variants, robustness".
std::string VariantsExportList();

}  // namespace vida::store

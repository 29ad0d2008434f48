// vida run of a config with `variants:` (docs/variants.md): each variant run as a campaign of its
// own, in its own database beside the parent's (store/variants.h); then every variant's IDA runs
// the designs the others chose beside its own, so that each design is scored under every
// variant; then the parent stores copies of the variants' results and decisions and the
// decision's robustness (stages/robustness.h), and prints it.
#pragma once

#include <functional>
#include <string>

#include "config/campaign_config.h"

namespace vida::cli {

// Runs one campaign in `db` to its end (vida run's embedded scheduler and workers) and returns
// its exit code.
using RunCampaign = std::function<int(const config::CampaignSpec& spec, const std::string& db)>;

// Runs the variants of `base` (base.variants non-empty) with `run`; `parent_db` is the variants
// database. A variant that stops (interrupted, failed, bad input) stops the campaign with its
// exit code: the next `vida run` resumes from there. Returns kOk when every variant is complete.
// A variant whose database holds results of other inputs is refused before anything is
// written, unless `new_campaign` (then its run keeps the old database under a new name).
int RunVariants(const config::CampaignSpec& base, const std::string& parent_db,
                const config::CampaignOverrides& overrides, bool new_campaign,
                const RunCampaign& run);

}  // namespace vida::cli

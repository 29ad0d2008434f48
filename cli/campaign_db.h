// The campaign database a command works on: its config checked, its one-writer lock taken, the
// store opened and the campaign installed. Failures end the command: exit 2 for bad input (the
// config, a database of another campaign, one in use), 1 for the system's (a full disk, I/O).
#pragma once

#include <memory>
#include <string>

#include "config/campaign_config.h"
#include "scheduler/campaign.h"
#include "store/lock.h"
#include "store/store.h"

namespace vida::cli {

// A campaign's database, locked and open, and the campaign prepared from its config.
struct Opened {
  std::unique_ptr<store::DatabaseLock> lock;  // first: destroyed after the store (see store/lock.h)
  scheduler::PreparedCampaign campaign;
  std::unique_ptr<store::Store> store;
};

// The one-writer lock of `db` for `holder` ("vida scheduler"), before anything is written.
std::unique_ptr<store::DatabaseLock> LockDatabase(const std::string& db, const std::string& holder);

// `db` opened for writing.
std::unique_ptr<store::Store> OpenStore(const std::string& db);

// --records as the config's overrides.
config::CampaignOverrides Overrides(const std::string& records_root);
// Loads and validates the config file, records not read (exit 2 on any fault).
config::CampaignSpec LoadSpec(const std::string& config, const std::string& records_root);
// Loads and validates the config, records included (exit 2 on any fault). A config with
// `variants:` is refused: only `vida run` runs those (cli/variants_run.h).
scheduler::PreparedCampaign Check(const std::string& config, const std::string& records_root);
// The same for a config already loaded (a variant's among them).
scheduler::PreparedCampaign Check(const config::CampaignSpec& spec);

// Loads and validates the config (before the database is touched), locks the database, opens
// it and installs the campaign. A database holding a campaign whose results would differ is
// refused with what differs, or, with `new_campaign`, kept whole under a new name while a
// fresh one starts in its place.
Opened Open(const std::string& config, const std::string& db, const std::string& records_root,
            const std::string& holder, bool new_campaign, bool allow_test_jobs, bool retry_failed);
// The same for a config already loaded (a variant's among them).
Opened Open(const config::CampaignSpec& spec, const std::string& db, const std::string& holder,
            bool new_campaign, bool allow_test_jobs, bool retry_failed);

}  // namespace vida::cli

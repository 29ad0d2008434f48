// The campaign commands of vida, in the order `vida --help` lists them.
#include "cli/commands.h"

namespace vida::cli {

void AddCampaignCommands(CLI::App& app, int& exit_code) {
  AddStageCommands(app, exit_code);
  AddRunCommand(app, exit_code);
  AddCheckCommand(app, exit_code);
  AddSchedulerCommand(app, exit_code);
  AddWorkerCommand(app, exit_code);
  AddKeysCommands(app, exit_code);
  AddStatusCommand(app, exit_code);
}

}  // namespace vida::cli

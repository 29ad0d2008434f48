// The subcommands of `vida`. Each Add* registers its commands on `app`; a command's callback
// sets `exit_code` or throws CommandError.
#pragma once

#include <CLI/CLI.hpp>

namespace vida::cli {

void AddModelCommands(CLI::App& app, int& exit_code);
void AddRecordsCommands(CLI::App& app, int& exit_code);
void AddSimulateCommand(CLI::App& app, int& exit_code);
// The campaign commands: AddStageCommands (vida surrogate | pareto | ida | fragility),
// AddRunCommand, AddCheckCommand, AddSchedulerCommand, AddWorkerCommand, AddKeysCommands,
// AddStatusCommand, in that order.
void AddCampaignCommands(CLI::App& app, int& exit_code);
void AddStageCommands(CLI::App& app, int& exit_code);
void AddRunCommand(CLI::App& app, int& exit_code);
void AddCheckCommand(CLI::App& app, int& exit_code);
void AddSchedulerCommand(CLI::App& app, int& exit_code);
void AddWorkerCommand(CLI::App& app, int& exit_code);
void AddKeysCommands(CLI::App& app, int& exit_code);
void AddStatusCommand(CLI::App& app, int& exit_code);
void AddWavesCommands(CLI::App& app, int& exit_code);
void AddChaosCommands(CLI::App& app, int& exit_code);
void AddReportCommand(CLI::App& app, int& exit_code);
void AddExportCommand(CLI::App& app, int& exit_code);

}  // namespace vida::cli

// vida: incremental dynamic analysis of pipes with vibro-impact bumpers.
#include <yaml-cpp/exceptions.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <new>
#include <string>

#include "cli/commands.h"
#include "cli/common.h"
#include "scheduler/campaign.h"

int main(int argc, char** argv) {
  // Standard output a line at a time, wherever it goes (a file, a pipe): standard error is
  // unbuffered, so with both streams sent to one file their lines land in the order written.
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  CLI::App app{"vida: IDA campaigns for pipelines on pipe racks protected by vibro-impact bumpers"};
  app.require_subcommand(1);
  // The release, and the engine version that makes a campaign's results comparable (a database
  // resumes only under the engine version it was made with).
  app.set_version_flag("--version", std::string("vida ") + VIDA_VERSION + " (" +
                                        vida::scheduler::kEngineVersion + ")");
  app.footer(
      "Exit codes: 0 success, 1 a failed run, 2 bad usage or bad input, 3 a campaign interrupted "
      "with jobs pending (resumable).");
  int exit_code = vida::cli::kOk;
  vida::cli::AddModelCommands(app, exit_code);
  vida::cli::AddRecordsCommands(app, exit_code);
  vida::cli::AddSimulateCommand(app, exit_code);
  vida::cli::AddCampaignCommands(app, exit_code);
  vida::cli::AddWavesCommands(app, exit_code);
  vida::cli::AddChaosCommands(app, exit_code);
  vida::cli::AddReportCommand(app, exit_code);
  vida::cli::AddExportCommand(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return vida::cli::kBadInput;
  } catch (const vida::cli::CommandError& e) {
    std::cerr << "vida: error: " << e.message << "\n";
    return e.code;
  } catch (const YAML::Exception& e) {
    // Config readers turn YAML faults into keyed errors; one that escapes is still bad input,
    // and its mark says where.
    std::cerr << "vida: error: YAML";
    if (!e.mark.is_null())
      std::cerr << " at line " << e.mark.line + 1 << ", column " << e.mark.column + 1;
    std::cerr << ": " << e.msg << "\n";
    return vida::cli::kBadInput;
  } catch (const std::bad_alloc&) {
    // The last resort: what a campaign needs is bounded before it runs (vida check), so this is
    // input nobody bounded yet, or too little memory on this machine.
    std::string command = "vida";
    for (const CLI::App* c = &app; !c->get_subcommands().empty();) {
      c = c->get_subcommands().front();
      command += " " + c->get_name();
    }
    std::cerr << "vida: error: out of memory while running `" << command
              << "`: this machine has too little memory for the input (give a smaller one); "
                 "nothing already stored was lost\n";
    return vida::cli::kRunFailed;
  } catch (const std::exception& e) {
    // A fault nobody planned for: say so (not an abort with a core dump) and fail the run.
    std::cerr << "vida: internal error: " << e.what() << "\n";
    return vida::cli::kRunFailed;
  }
  return exit_code;
}

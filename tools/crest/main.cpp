// crest: CRONE reset control design, analysis and the distributed real-time runtime.
#include <CLI/CLI.hpp>

#include "common/version.hpp"
#include "crest/cli.hpp"
#include "devices/driver_plugin.hpp"

int main(int argc, char** argv) {
  CLI::App app{"crest: CRONE reset control design, analysis and distributed runtime"};
  app.set_version_flag("--version", std::string("crest ") + crest::kVersion +
                                        " (driver ABI version " +
                                        std::to_string(crest::components::kDriverAbiVersion) + ")");
  app.require_subcommand(1);
  int exit_code = crest::cli::kOk;
  crest::cli::AddDesignCommand(app, &exit_code);
  crest::cli::AddDfCommand(app, &exit_code);
  crest::cli::AddBodeCommand(app, &exit_code);
  crest::cli::AddStabilityCommand(app, &exit_code);
  crest::cli::AddBenchCommand(app, &exit_code);
  crest::cli::AddProcessCommand(app, &exit_code);
  crest::cli::AddLaunchCommand(app, &exit_code);
  crest::cli::AddRunIdCommand(app, &exit_code);
  crest::cli::AddSimulateCommand(app, &exit_code);
  crest::cli::AddReportCommand(app, &exit_code);
  crest::cli::AddIdentifyCommand(app, &exit_code);
  crest::cli::AddExperimentCommand(app, &exit_code);
  crest::cli::AddMonitorCommand(app, &exit_code);
  crest::cli::AddSecurityCommand(app, &exit_code);
  crest::cli::AddScopeCommand(app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : crest::cli::kBadInput;
  }
  return exit_code;
}

// crest report DEPLOY.yaml --run-dir DIR [--out DIR] [--update K:...]
//
// The report of a run made with crest launch (crest::experiments, run_report.hpp, writes it):
// whether the distributed record is crest simulate's to the bit, the tracking burst, and the
// stepped-sine identification against the describing-function prediction.
#include <iostream>
#include <memory>

#include "crest/cli.hpp"
#include "experiments/run_report.hpp"

namespace crest::cli {
namespace {

struct ReportCommand {
  std::string deploy, run_dir, out, update;
};

int RunReport(const ReportCommand& c) {
  const std::filesystem::path report =
      experiments::WriteRunReport({c.deploy, c.run_dir, c.out, c.update});
  std::cout << "report: " << std::filesystem::absolute(report).string() << "\n";
  return kOk;
}

}  // namespace

void AddReportCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<ReportCommand>();
  CLI::App* cmd = app.add_subcommand(
      "report", "Report of a crest launch run: determinism, tracking, identification");
  cmd->add_option("deploy", o->deploy, "the deploy file of the run")->required();
  cmd->add_option("--run-dir", o->run_dir,
                  "the run's folder (loop.csv, launch.json, the identifier's files)")
      ->required();
  cmd->add_option("--out", o->out,
                  "where to write report.md and the figures (default: the run folder)");
  cmd->add_option("--update", o->update, "the live update the run was given (for the comparison)");
  cmd->callback([o, exit_code] { *exit_code = Guard("report", [&] { return RunReport(*o); }); });
}

}  // namespace crest::cli

// crest experiment tracking STUDY.yaml [--p 1,0.75,0.5,0.25,0] [--gamma 0.5] [--cycles N]
//                  [--deploy DEPLOY.yaml] [--out DIR] [--json] [--png] [--allow-uncertified]
// crest experiment noise STUDY.yaml [--p 1,0] [--freq-hz 300,...,1000] [--amplitude-m 2e-6]
//                  [--duration-s 5] [--settle-s T] ...
//
// The paper's section VI studies, one command each (crest::experiments, experiment.hpp, does the
// work): tracking is Table II, noise Table III. Prints the main table (or with --json the summary)
// and exits 3 when a controller was not run for want of a certificate.
#include <unistd.h>

#include <iostream>
#include <memory>

#include "crest/cli.hpp"
#include "experiments/experiment.hpp"

namespace crest::cli {
namespace {

struct ExperimentCommand {
  experiments::ExperimentOptions run;
  std::string study, deploy, out;  // as given: CLI11 fills strings
  bool json = false;
};

int RunExperiment(ExperimentCommand& c, bool tracking) {
  experiments::ExperimentOptions& o = c.run;
  o.study = c.study, o.deploy = c.deploy, o.out = c.out;
  o.progress = isatty(2) && !c.json;
  if (!c.json)
    o.announce = [](const std::string& line) { std::cerr << "crest experiment: " << line << "\n"; };
  const experiments::ExperimentOutcome outcome =
      tracking ? experiments::RunTrackingExperiment(o) : experiments::RunNoiseExperiment(o);
  if (c.json)
    std::cout << outcome.summary.dump(2) << "\n";
  else
    std::cout << outcome.table << "wrote " << outcome.report.string() << "\n";
  return outcome.refused_uncertified ? kNotCertified : kOk;
}

void AddCommon(CLI::App* cmd, ExperimentCommand& c) {
  experiments::ExperimentOptions& o = c.run;
  cmd->add_option("study", c.study, "study config (YAML), e.g. deploy/studies/paper.yaml")
      ->required();
  cmd->add_option("--p", o.p, "reset percentages p to compare (the first is the reference)")
      ->delimiter(',')
      ->check(Within(0, 1));
  cmd->add_option("--gamma", o.gamma,
                  "partial reset gamma for every controller (default: the study's)")
      ->check(Within(0, 1));
  cmd->add_option("--deploy", c.deploy,
                  "run through this deployment's processes (lockstep); default: in this process");
  cmd->add_option("--bus", o.bus, "with --deploy: bus for every process");
  cmd->add_option("--domain", o.domain, "with --deploy: DDS domain id")
      ->check(Within(0, kMaxDomainId));
  cmd->add_option("--out", c.out, "output folder");
  cmd->add_flag("--allow-uncertified", o.allow_uncertified,
                "run controllers without a stability certificate");
  cmd->add_flag("--json", c.json, "print the JSON summary");
  cmd->add_flag("--png", o.png, "PNG figures beside the SVG ones");
  cmd->add_flag("--force", o.force, "overwrite the records of an earlier study in --out");
}

}  // namespace

void AddExperimentCommand(CLI::App& app, int* exit_code) {
  CLI::App* cmd =
      app.add_subcommand("experiment", "The paper's tracking and noise studies, one command each");
  cmd->require_subcommand(1);
  auto t = std::make_shared<ExperimentCommand>();
  CLI::App* tracking =
      cmd->add_subcommand("tracking", "Table II: RMS error of a fourth-order scan for each p");
  AddCommon(tracking, *t);
  tracking->add_option("--cycles", t->run.cycles, "scan cycles (default: the study's)")
      ->check(Within(1, 1000));
  tracking->callback([t, exit_code] {
    *exit_code = Guard("experiment tracking", [&] { return RunExperiment(*t, true); });
  });
  auto n = std::make_shared<ExperimentCommand>();
  CLI::App* noise =
      cmd->add_subcommand("noise", "Table III: output power reduction for a sine at the sensor");
  AddCommon(noise, *n);
  noise->add_option("--freq-hz", n->run.freq_hz, "sine frequencies (Hz)")
      ->delimiter(',')
      ->check(Positive(kMaxFrequencyHz));
  noise->add_option("--amplitude-m", n->run.amplitude_m, "sine amplitude (m)")
      ->check(Positive(kMaxTravelM));
  noise->add_option("--duration-s", n->run.duration_s, "measured time per frequency (s)")
      ->check(Positive(kMaxRunS));
  noise->add_option("--settle-s", n->run.settle_s, "settling time per frequency, discarded (s)")
      ->check(Within(0, kMaxRunS));
  noise->callback([n, exit_code] {
    *exit_code = Guard("experiment noise", [&] { return RunExperiment(*n, false); });
  });
}

}  // namespace crest::cli

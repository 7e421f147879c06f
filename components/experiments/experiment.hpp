#pragma once
// The paper's section VI studies as runs (crest experiment tracking / noise). For every p the
// controller is redesigned from the study's design config (nu* for the phase margin), certified
// and run on the stage: in this process on the study's stage (crest simulate's loop), or through a
// lockstep deployment's processes (crest launch); the two give the same records to the bit.
// Tracking runs the fourth-order scan with its feedforward and tabulates the RMS and maximum
// error, max |u|, resets and the predicted phase margins (Table II); noise adds a sine at the
// sensor per frequency and compares the output power of each p with the first one's (Table III).
// Both write report.md with the paper's numbers beside ours, their figures (SVG, PNG on request)
// and the open-loop Bode plot of every controller, a JSON summary, and per run its parameter files
// and loop record.

#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "crone/design/analysis.hpp"
#include "io/design_config.hpp"
#include "plot/plot.hpp"
#include "runtime/deploy.hpp"
#include "studies/study.hpp"

namespace crest::experiments {

struct ExperimentOptions {
  std::filesystem::path study;
  std::vector<double> p;         // empty: the study's
  std::optional<double> gamma;   // the study's when unset
  std::filesystem::path deploy;  // empty: in this process on the study's stage
  std::string bus;               // with deploy: the bus of every process
  int domain = -1;               // with deploy: the DDS domain id
  std::filesystem::path out;     // empty: experiment-tracking / experiment-noise
  bool allow_uncertified = false;
  bool force = false;  // overwrite the records of an earlier study in out
  bool png = false;
  bool progress = false;        // crest launch's progress line on stderr (distributed runs)
  std::optional<int> cycles;    // tracking: scan cycles
  std::vector<double> freq_hz;  // noise: sine frequencies
  std::optional<double> amplitude_m, duration_s, settle_s;  // noise
  std::function<void(const std::string&)> announce;         // a line per run, when set
};

// What a study wrote and found.
struct ExperimentOutcome {
  nlohmann::json summary;            // also out/tracking.json or out/noise.json
  std::string table;                 // the main table of report.md, for a terminal
  std::filesystem::path report;      // out/report.md
  bool refused_uncertified = false;  // a p was not run: it has no certificate
};

// Throw InvalidSpec for bad input (naming the file, key or option) and NotCertified when the
// noise study's reference controller has no certificate (then nothing ran).
ExperimentOutcome RunTrackingExperiment(const ExperimentOptions& o);
ExperimentOutcome RunNoiseExperiment(const ExperimentOptions& o);

// ---------------------------------------------------------------------------------------------
// The pieces both studies share.

// The paper's Table II (RMS error of the scan, nm) and Table III (noise power reduction of p = 0
// against p = 1, dB), both at gamma = 0.5: nullopt for another gamma or a p / f it has no row for.
std::optional<double> PaperTrackingRmsNm(double p, double gamma);
std::optional<double> PaperNoiseReductionDb(double f_hz, double gamma);
// Whether a study is the paper's own: its stage (eq. plant, with the 250 us delay), its spec (55
// deg at 100 Hz), lag reset, gamma = 0.5. Only then do the reports set the paper's numbers beside
// their own; on another loop they would compare unlike with unlike.
bool IsPapersLoop(const io::DesignConfig& config, double gamma);

// One controller of a study: its design, the phase margins it predicts and its certificate.
struct StudyController {
  double p = 1.0;
  crone::CroneResetDesign design;
  std::optional<double> pm_deg, pm_no_delay_deg;  // DF, on the plant with and without its delay
  bool certified = false;
  std::string why_not;
  std::function<crone::Complex(double)> loop;  // L(j w) the describing function predicts
  double PredictedT(double f_hz) const;        // |T| = |L / (1 + L)| at f_hz
};
StudyController DesignStudyController(const io::DesignConfig& config, double gamma, double p);
const StudyController& ControllerFor(const std::vector<StudyController>& controllers, double p);

// The study file with the options' values over the file's, checked (origin names both).
studies::StudyConfig LoadStudy(const ExperimentOptions& o, const std::string& command);

// Runs one configuration of the loop, in this process or through the deployment, and returns its
// record (also written to dir/loop.csv, in both cases the same bytes).
class ExperimentRunner {
 public:
  ExperimentRunner(const ExperimentOptions& o, const studies::StudyConfig& study);
  bool distributed() const { return !o_.deploy.empty(); }
  std::string where() const;
  const runtime::DeploySpec& spec() const { return spec_; }
  // params: kind -> parameter file over the deployment's.
  std::vector<crone::LoopSample> Run(const std::filesystem::path& dir,
                                     std::map<std::string, std::filesystem::path> params,
                                     uint64_t samples) const;

 private:
  const ExperimentOptions& o_;
  const studies::StudyConfig& study_;
  runtime::DeploySpec spec_;
};

// What both studies carry while they run: their inputs, each p's controller, the report's lines on
// controllers without a certificate, whether one was refused.
struct StudyRun {
  StudyRun(const ExperimentOptions& o_, const studies::StudyConfig& study_,
           const ExperimentRunner& runner_, std::filesystem::path out_)
      : o(o_), study(study_), runner(runner_), out(std::move(out_)) {}
  const ExperimentOptions& o;
  const studies::StudyConfig& study;
  const ExperimentRunner& runner;
  std::filesystem::path out;
  std::vector<StudyController> controllers;
  std::string certificates;
  bool refused = false;  // a p was not run: no certificate
  bool papers = false;   // the paper's own loop (IsPapersLoop): its columns are shown
  void Announce(const std::string& line) const {
    if (o.announce) o.announce(line);
  }
};

// The report's opening paragraph: the study, its design and gamma, where it ran.
std::string StudyHeader(const ExperimentOptions& o, const studies::StudyConfig& s,
                        const ExperimentRunner& runner);
// The open loop of every controller (DF, plant with delay).
plot::Figure StudyBode(const studies::StudyConfig& study, const io::DesignConfig& config,
                       const std::vector<StudyController>& controllers);
// "p = 1 (linear)" or "p = 0.5".
std::string FractionLabel(double p);
// What the study's certificates cover, as one report line: the loop's delay and its treatment,
// with the design file that chose it.
std::string CertificateScopeLine(const io::DesignConfig& config);
// The "- p = .. was not run / ran without a certificate" line of the report, or "" when certified.
std::string CertificateLine(const StudyController& c, bool allowed);
// "-" for nullopt, else the value with digits decimals; JSON null or the value.
std::string Optional(const std::optional<double>& v, int digits);
nlohmann::json Json(const std::optional<double>& v);

}  // namespace crest::experiments

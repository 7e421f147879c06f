// crest experiment noise: the paper's Table III (see experiment.hpp).
#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "crone/identification/excitation.hpp"
#include "experiments/experiment.hpp"
#include "experiments/figures.hpp"
#include "frequency_identifier/identifier_core.hpp"
#include "io/strict_yaml.hpp"

namespace crest::experiments {

namespace fs = std::filesystem;

namespace {

// The study as it runs.
struct Noise : StudyRun {
  using StudyRun::StudyRun;
  std::vector<double> ps;  // the fractions that run; the first is the reference
  nlohmann::json summary;
  plot::Figure response, reduction;
  std::map<std::pair<double, bool>, plot::Series> reduction_series;  // (p, at f only)
  plot::Series paper_series{"paper, p = 0 (Table III)", {}, {}, true};
  std::ostringstream table, sentences;
  std::vector<double> rest_min, rest_max;  // nm rms of y without the sine, per p
};

// One run's measurement: the average power of y and the part of it at the sine's frequency
// (|Y_1|^2 / 2, Y_1 the fundamental); the rest is the disturbance's response, noise, quantisation
// and the harmonics the resets make.
struct Measured {
  double power = 0.0, at_f = 0.0;
};

// Designs and certifies every p; the ones that may run go to n.ps.
void DesignFractions(Noise& n, const io::DesignConfig& config) {
  n.certificates += CertificateScopeLine(config);
  n.controllers.reserve(n.study.noise.p.size());
  for (double p : n.study.noise.p) {
    n.controllers.push_back(DesignStudyController(config, n.study.gamma, p));
    const StudyController& c = n.controllers.back();
    n.certificates += CertificateLine(c, n.o.allow_uncertified);
    if (c.certified || n.o.allow_uncertified) {
      n.ps.push_back(p);
      continue;
    }
    if (p == n.study.noise.p.front()) {
      throw NotCertified("the reference p = " + FormatNumber(p) + " is not certified (" +
                         c.why_not + "); nothing was run (--allow-uncertified runs it anyway)");
    }
    n.Announce("noise p = " + FormatNumber(p) + ": not certified, not run (" + c.why_not + ")");
    n.refused = true;
  }
  n.rest_min.assign(n.ps.size(), 1e300);
  n.rest_max.assign(n.ps.size(), 0.0);
}

void StartFiguresAndTable(Noise& n) {
  const double reference_p = n.ps.front();
  n.response = {"Noise response y to a sine at the sensor: the last 10 ms at " +
                    FormatNumber(n.study.noise.freq_hz.back()) + " Hz",
                "time (s)",
                false,
                {},
                900,
                300};
  n.response.panels = {{"measured output y (nm)", {}}};
  n.reduction = {"Output power reduction against p = " + FormatNumber(reference_p),
                 "frequency (Hz)",
                 false,
                 {},
                 900,
                 300};
  n.reduction.panels = {{"reduction (dB)", {}}};
  n.table << "| f (Hz) |";
  for (double p : n.ps)
    n.table << " y rms, p = " << FormatNumber(p) << " (nm) | abs T, p = " << FormatNumber(p)
            << " (dB) |";
  for (size_t i = 1; i < n.ps.size(); ++i)
    n.table << " reduction, p = " << FormatNumber(n.ps[i])
            << " (dB) | at f, p = " << FormatNumber(n.ps[i]) << " (dB) | DF predicts (dB) |";
  // The paper's column on the paper's own loop, against p = 1, only.
  const bool paper = n.papers && reference_p == 1.0;
  n.table << (paper ? " paper (dB) |\n|" : "\n|");
  // Columns: f, 2 per p, 3 per compared p, paper.
  for (size_t i = 0; i < 5 * n.ps.size() - (paper ? 1 : 2); ++i) n.table << "---|";
  n.table << "\n";
}

// Runs p = n.ps[i] with the sine at f and measures it.
Measured RunFraction(Noise& n, size_t i, double f, const components::IdentifierParams& ident,
                     const messages::ExcitationPlan& plan, nlohmann::json& entry) {
  const double p = n.ps[i], fs_hz = n.study.sample_rate_hz;
  const crone::Excitation excitation(plan, fs_hz);
  const uint64_t first = excitation.measure_start(0), count = excitation.measure_samples(0);
  const fs::path dir = n.out / ("f=" + FormatNumber(f)) / ("p=" + FormatNumber(p));
  fs::create_directories(dir);
  io::WriteFileAtomically(dir / "reset_controller.yaml", studies::NoiseControllerYaml(n.study, p));
  io::WriteFileAtomically(dir / "frequency_identifier.yaml",
                          components::IdentifierParamsYaml(ident));
  const std::vector<crone::LoopSample> record =
      n.runner.Run(dir,
                   {{"reset_controller", dir / "reset_controller.yaml"},
                    {"frequency_identifier", dir / "frequency_identifier.yaml"}},
                   excitation.end_k());
  Measured m;
  m.power = studies::OutputPower(record, first, count);
  const crone::SteppedSinePoint point = crone::EstimatePlan(record, plan, fs_hz).front();
  m.at_f = std::norm(point.y) / 2.0;
  const double rest_nm = std::sqrt(std::max(0.0, m.power - m.at_f)) * 1e9;
  n.rest_min[i] = std::min(n.rest_min[i], rest_nm),
  n.rest_max[i] = std::max(n.rest_max[i], rest_nm);
  const double t_db = 20.0 * std::log10(std::abs(point.T));
  entry["runs"].push_back({{"p", p},
                           {"output_power_m2", m.power},
                           {"output_rms_nm", std::sqrt(m.power) * 1e9},
                           {"power_at_f_m2", m.at_f},
                           {"rest_rms_nm", rest_nm},
                           {"abs_t_db", t_db},
                           {"y_harmonics_db_3_5_7", HarmonicsDbJson(point.y_harmonics)},
                           {"record", (dir / "loop.csv").string()}});
  n.table << " " << FormatFixed(std::sqrt(m.power) * 1e9, 1) << " | " << FormatFixed(t_db, 2)
          << " |";
  n.Announce("noise " + FormatNumber(f) + " Hz, p = " + FormatNumber(p) + ": y rms " +
             FormatFixed(std::sqrt(m.power) * 1e9, 2) + " nm, abs T " + FormatFixed(t_db, 2) +
             " dB");
  if (f == n.study.noise.freq_hz.back()) {  // the response figure: the last 10 ms
    std::vector<double> t, y;
    const uint64_t from =
        first + count - std::min<uint64_t>(count, static_cast<uint64_t>(0.01 * fs_hz));
    for (const crone::LoopSample& x : record)
      if (x.k >= from && x.k < first + count)
        t.push_back(static_cast<double>(x.k) / fs_hz), y.push_back(x.y * 1e9);
    n.response.panels[0].series.push_back(plot::Series{FractionLabel(p), t, y});
  }
  return m;
}

// Each p against the reference at f: measured, at the sine's frequency, and as the describing
// function predicts it (20 log10 |T_ref / T_p| at the plan's exact frequency f_exact).
void Compare(Noise& n, double f, double f_exact, const std::vector<Measured>& m,
             nlohmann::json& entry) {
  for (size_t i = 1; i < m.size(); ++i) {
    const double db = studies::PowerReductionDb(m[0].power, m[i].power),
                 db_f = studies::PowerReductionDb(m[0].at_f, m[i].at_f);
    const double db_df =
        20.0 * std::log10(ControllerFor(n.controllers, n.ps[0]).PredictedT(f_exact) /
                          ControllerFor(n.controllers, n.ps[i]).PredictedT(f_exact));
    entry["runs"][i]["reduction_db"] = db;
    entry["runs"][i]["reduction_at_f_db"] = db_f;
    entry["runs"][i]["predicted_reduction_at_f_db"] = db_df;
    n.table << " " << FormatFixed(db, 2) << " | " << FormatFixed(db_f, 2) << " | "
            << FormatFixed(db_df, 2) << " |";
    for (const bool fundamental : {false, true}) {
      plot::Series& series = n.reduction_series[{n.ps[i], fundamental}];
      series.title = std::string(fundamental ? "at f, " : "total, ") + FractionLabel(n.ps[i]);
      series.points = true;
      series.x.push_back(f), series.y.push_back(fundamental ? db_f : db);
    }
  }
  const bool column = n.papers && n.ps.front() == 1.0;
  const auto paper = column ? PaperNoiseReductionDb(f, n.study.gamma) : std::nullopt;
  entry["paper_reduction_db"] = Json(paper);
  n.table << (column ? " " + Optional(paper, 2) + " |\n" : std::string("\n"));
  if (!paper) return;
  n.paper_series.x.push_back(f), n.paper_series.y.push_back(*paper);
  const auto zero = std::find(n.ps.begin(), n.ps.end(), 0.0);
  if (zero == n.ps.end() || zero == n.ps.begin()) return;
  const size_t z = static_cast<size_t>(zero - n.ps.begin());
  const double total = studies::PowerReductionDb(m[0].power, m[z].power),
               fundamental = studies::PowerReductionDb(m[0].at_f, m[z].at_f);
  n.sentences << "- " << FormatNumber(f) << " Hz: at the sine's frequency "
              << FormatFixed(fundamental, 2) << " dB here against " << FormatFixed(*paper, 2)
              << " dB in the paper (" << FormatFixed(fundamental - *paper, 2)
              << " dB apart); the total power "
              << (total >= 0.0 ? "falls by " + FormatFixed(total, 2) + " dB"
                               : "**rises** by " + FormatFixed(-total, 2) + " dB")
              << ".\n";
}

void MeasureFrequency(Noise& n, double f) {
  const components::IdentifierParams ident = studies::NoiseIdentifier(n.study, f);
  const messages::ExcitationPlan plan =
      components::ExcitationPlanFor(ident, n.study.sample_rate_hz, 1);
  nlohmann::json entry = {{"frequency_hz", plan.frequency_hz[0]},
                          {"runs", nlohmann::json::array()}};
  n.table << "| " << FormatNumber(plan.frequency_hz[0]) << " |";
  std::vector<Measured> measured;
  for (size_t i = 0; i < n.ps.size(); ++i)
    measured.push_back(RunFraction(n, i, f, ident, plan, entry));
  Compare(n, f, plan.frequency_hz[0], measured, entry);
  n.summary["frequencies"].push_back(entry);
}

std::string NoiseReport(const Noise& n) {
  const studies::NoiseStudy& s = n.study.noise;
  std::ostringstream md;
  md << (n.papers ? "# Noise study: the paper's Table III\n\n"
                  : "# Noise study (the paper's Table III on this loop; not the paper's, so not "
                    "compared)\n\n")
     << StudyHeader(n.o, n.study, n.runner) << "A sine of " << FormatNumber(s.amplitude_m * 1e6)
     << " um at the sensor (n in e = r - (y + n)), no reference; after " << FormatNumber(s.settle_s)
     << " s to settle the output y (the encoder's position) is recorded for "
     << FormatNumber(s.duration_s)
     << " s and its average power compared with p = " << FormatNumber(n.ps.front())
     << ". abs T is the fundamental of y over the sine's (the describing function of T at that "
        "frequency).\n\n"
     << n.table.str() << "\n"
     << "The part of y that is not the sine (disturbance response, sensor noise, quantisation, "
        "harmonics) is";
  // A range over several frequencies; one value for one.
  for (size_t i = 0; i < n.ps.size(); ++i) {
    const std::string lo = FormatFixed(n.rest_min[i], 1), hi = FormatFixed(n.rest_max[i], 1);
    md << (i ? "; " : " ") << (lo == hi ? lo : lo + " to " + hi) << " nm rms at "
       << FractionLabel(n.ps[i]);
  }
  md << (s.freq_hz.size() > 1 ? " over the frequencies." : ".")
     << " Where it grows with reset, the resets the sine triggers (e crosses "
        "zero twice a period) keep the reset filter from building its low-frequency gain, and the "
        "emulator's slow disturbance is rejected less: the total power then rises although the "
        "sine's own transmission falls. The describing function, a one-sine analysis, cannot "
        "show this.\n\n";
  if (!n.sentences.str().empty()) {
    md << "**Against the paper** (p = 0 against p = 1, gamma = 0.5). The paper's Table III is the "
          "reduction of the measured response's power on its stage, with its own disturbances "
          "and noise; the column to set beside it is the reduction at the sine's frequency, which "
          "does not depend on the emulator's disturbance.\n\n"
       << n.sentences.str() << "\n";
  }
  md << "| p | nu* | PM, DF, no delay (deg) | PM, DF, with delay (deg) | certified "
        "|\n|---|---|---|---|---|\n";
  for (const StudyController& c : n.controllers) {
    md << "| " << FormatNumber(c.p) << " | " << FormatFixed(c.design.nu, 5) << " | "
       << Optional(c.pm_no_delay_deg, 2) << " | " << Optional(c.pm_deg, 2) << " | "
       << (c.certified ? "yes" : "NO") << " |\n";
  }
  md << "\n"
     << n.certificates
     << "\n![noise response](noise.svg)\n\n![noise reduction](noise_reduction.svg)\n\n"
        "![open loop](bode.svg)\n";
  return md.str();
}

}  // namespace

ExperimentOutcome RunNoiseExperiment(const ExperimentOptions& o) {
  const studies::StudyConfig study = LoadStudy(o, "noise");
  const ExperimentRunner runner(o, study);
  if (!runner.spec().params.count("frequency_identifier")) {
    throw InvalidSpec(
        runner.spec().file.string() +
        ": the noise study needs a frequency_identifier in the deployment (it plays the sine)");
  }
  const io::DesignConfig config = io::LoadDesignConfig(study.design);
  Noise n{o, study, runner, o.out.empty() ? fs::path("experiment-noise") : o.out};
  n.papers = IsPapersLoop(config, study.gamma);
  fs::create_directories(n.out);
  DesignFractions(n, config);
  n.summary = {{"study", o.study.string()},
               {"kind", "noise"},
               {"gamma", study.gamma},
               {"distributed", runner.distributed()},
               {"reference_p", n.ps.front()},
               {"amplitude_m", study.noise.amplitude_m},
               {"duration_s", study.noise.duration_s},
               {"settle_s", study.noise.settle_s},
               {"frequencies", nlohmann::json::array()}};
  StartFiguresAndTable(n);
  for (double f : study.noise.freq_hz) MeasureFrequency(n, f);

  for (auto& [key, s] : n.reduction_series) n.reduction.panels[0].series.push_back(s);
  if (!n.paper_series.x.empty()) n.reduction.panels[0].series.push_back(n.paper_series);
  Draw(n.response, n.out / "noise.svg", o.png);
  if (!n.reduction.panels[0].series.empty())
    Draw(n.reduction, n.out / "noise_reduction.svg", o.png);
  Draw(StudyBode(study, config, n.controllers), n.out / "bode.svg", o.png);
  ExperimentOutcome outcome;
  outcome.table = n.table.str();
  outcome.report = n.out / "report.md";
  io::WriteFileAtomically(outcome.report, NoiseReport(n));
  io::WriteFileAtomically(n.out / "noise.json", n.summary.dump(2) + "\n");
  outcome.summary = std::move(n.summary);
  outcome.refused_uncertified = n.refused;
  return outcome;
}

}  // namespace crest::experiments

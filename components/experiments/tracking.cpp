// crest experiment tracking: the paper's Table II (see experiment.hpp).
#include <algorithm>
#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "experiments/experiment.hpp"
#include "experiments/figures.hpp"
#include "io/strict_yaml.hpp"

namespace crest::experiments {

namespace fs = std::filesystem;

namespace {

struct TrackingRow {
  double p;
  studies::TrackingFigures f;
};

// The study as it runs: the figures of the p that ran, the summary.
struct Tracking : StudyRun {
  using StudyRun::StudyRun;
  uint64_t samples = 0;
  std::vector<TrackingRow> rows;
  nlohmann::json summary;
  plot::Figure figure;
};

plot::Figure TrackingFigure() {
  plot::Figure fig{"Tracking the fourth-order scan: reference, error r - y and control input",
                   "time (s)",
                   false,
                   {},
                   900,
                   260};
  fig.panels = {{"reference (mm)", {}}, {"error r - y (nm)", {}}, {"control input u", {}}};
  return fig;
}

void AddToFigure(plot::Figure& fig, const std::vector<crone::LoopSample>& record, double p,
                 double fs_hz) {
  std::vector<double> t, r, e, u;
  for (const crone::LoopSample& s : record) {
    t.push_back(static_cast<double>(s.k) / fs_hz), r.push_back(s.r * 1e3),
        e.push_back((s.r - s.y) * 1e9), u.push_back(s.u);
  }
  if (fig.panels[0].series.empty()) fig.panels[0].series.push_back(Envelope("r", t, r));
  fig.panels[1].series.push_back(Envelope(FractionLabel(p), t, e));
  fig.panels[2].series.push_back(Envelope(FractionLabel(p), t, u));
}

// Designs, certifies and (when certified or allowed) runs one p.
void RunFraction(Tracking& t, const io::DesignConfig& config, double p) {
  t.controllers.push_back(DesignStudyController(config, t.study.gamma, p));
  const StudyController& c = t.controllers.back();
  nlohmann::json run = {
      {"p", p},
      {"nu", c.design.nu},
      {"phase_margin_deg", Json(c.pm_deg)},
      {"phase_margin_no_delay_deg", Json(c.pm_no_delay_deg)},
      {"certified", c.certified},
      {"paper_rms_error_nm", Json(t.papers ? PaperTrackingRmsNm(p, t.study.gamma) : std::nullopt)}};
  t.certificates += CertificateLine(c, t.o.allow_uncertified);
  if (!c.certified && !t.o.allow_uncertified) {
    run["refused"] = "not certified: " + c.why_not;
    t.Announce("tracking p = " + FormatNumber(p) + ": not certified, not run (" + c.why_not + ")");
    t.refused = true;
    t.summary["runs"].push_back(run);
    return;
  }
  const fs::path dir = t.out / ("p=" + FormatNumber(p));
  fs::create_directories(dir);
  io::WriteFileAtomically(dir / "reset_controller.yaml",
                          studies::TrackingControllerYaml(t.study, p));
  const std::vector<crone::LoopSample> record =
      t.runner.Run(dir, {{"reset_controller", dir / "reset_controller.yaml"}}, t.samples);
  if (record.size() != t.samples) {
    throw std::runtime_error((dir / "loop.csv").string() + ": " + std::to_string(record.size()) +
                             " of " + std::to_string(t.samples) + " samples");
  }
  const studies::TrackingFigures f = studies::TrackingFiguresOf(record);
  t.rows.push_back({p, f});
  run.update({{"rms_error_nm", f.rms_error_m * 1e9},
              {"max_error_nm", f.max_error_m * 1e9},
              {"max_abs_u", f.max_abs_u},
              {"resets", f.resets},
              {"record", (dir / "loop.csv").string()}});
  t.summary["runs"].push_back(run);
  t.Announce("tracking p = " + FormatNumber(p) + ": nu = " + FormatFixed(c.design.nu, 5) +
             ", rms error " + FormatFixed(f.rms_error_m * 1e9, 1) + " nm, max " +
             FormatFixed(f.max_error_m * 1e9, 1) + " nm, max |u| " + FormatFixed(f.max_abs_u, 3) +
             ", " + std::to_string(f.resets) + " resets");
  AddToFigure(t.figure, record, p, t.study.sample_rate_hz);
}

std::string ScanDescription(const Tracking& t) {
  const components::ReferenceParams& scan = t.study.tracking.scan;
  std::ostringstream md;
  md << "Reference: fourth-order triangular scan 0 -> " << FormatNumber(scan.amplitude_m * 1e3)
     << " mm -> 0, " << scan.cycles << " cycle(s), limits v " << FormatNumber(scan.velocity_m_s)
     << " m/s, a " << FormatNumber(scan.acceleration_m_s2) << " m/s^2, j "
     << FormatNumber(scan.jerk_m_s3) << " m/s^3, s " << FormatNumber(scan.snap_m_s4)
     << " m/s^4, dwell " << FormatNumber(scan.dwell_s) << " s; feedforward "
     << (!t.study.tracking.feedforward ? "none"
         : t.study.tracking.feedforward_from_plant
             ? "from the design plant (mass, damping, stiffness, delay)"
             : "manual")
     << "; " << t.samples << " samples ("
     << FormatNumber(static_cast<double>(t.samples) / t.study.sample_rate_hz)
     << " s) per run. Error e = r - y with y the encoder's position.\n\n";
  return md.str();
}

std::string TrackingTable(const Tracking& t) {
  std::ostringstream md;
  // The paper's column on the paper's own loop only.
  md << "| p | nu* | PM, DF, no delay (deg) | PM, DF, with delay (deg) | certified | RMS error "
        "(nm) | "
     << (t.papers ? "paper (nm) | " : "") << "max error (nm) | max abs u | resets |\n"
     << "|---|---|---|---|---|---|" << (t.papers ? "---|" : "") << "---|---|---|\n";
  for (const StudyController& c : t.controllers) {
    const auto row = std::find_if(t.rows.begin(), t.rows.end(),
                                  [&](const TrackingRow& r) { return r.p == c.p; });
    const bool ran = row != t.rows.end();
    md << "| " << FormatNumber(c.p) << " | " << FormatFixed(c.design.nu, 5) << " | "
       << Optional(c.pm_no_delay_deg, 2) << " | " << Optional(c.pm_deg, 2) << " | "
       << (c.certified ? "yes" : "NO") << " | "
       << (ran ? FormatFixed(row->f.rms_error_m * 1e9, 1) : "not run") << " | "
       << (t.papers ? Optional(PaperTrackingRmsNm(c.p, t.study.gamma), 1) + " | " : "")
       << (ran ? FormatFixed(row->f.max_error_m * 1e9, 1) + " | " +
                     FormatFixed(row->f.max_abs_u, 3) + " | " + std::to_string(row->f.resets)
               : std::string("- | - | -"))
       << " |\n";
  }
  return md.str();
}

// A sentence on each difference from the paper.
std::string AgainstPaper(const Tracking& t) {
  const double gamma = t.study.gamma;
  const auto reference =
      std::find_if(t.rows.begin(), t.rows.end(), [](const TrackingRow& r) { return r.p == 1.0; });
  std::ostringstream md;
  md << "\n**Against the paper.** The paper does not give its scan's amplitude and limits or its "
        "stage's disturbances, so the absolute errors are not comparable; what is comparable is "
        "how the error changes with p against the linear controller (p = 1).\n\n";
  bool falls = true;
  for (size_t i = 1; i < t.rows.size(); ++i) {
    if (t.rows[i].p < t.rows[i - 1].p)
      falls = falls && t.rows[i].f.rms_error_m < t.rows[i - 1].f.rms_error_m;
  }
  for (const TrackingRow& r : t.rows) {
    const auto paper = PaperTrackingRmsNm(r.p, gamma);
    md << "- p = " << FormatNumber(r.p) << ": " << FormatFixed(r.f.rms_error_m * 1e9, 1)
       << " nm here";
    if (paper) md << ", " << FormatFixed(*paper, 1) << " nm in the paper";
    if (reference != t.rows.end() && r.p != 1.0) {
      md << "; against p = 1 the error changes by "
         << FormatFixed(100.0 * (r.f.rms_error_m / reference->f.rms_error_m - 1.0), 1) << " % here";
      if (paper) {
        md << " and by " << FormatFixed(100.0 * (*paper / *PaperTrackingRmsNm(1.0, gamma) - 1.0), 1)
           << " % in the paper";
      }
    }
    md << ".\n";
  }
  if (t.rows.size() > 1) {
    md << "\nThe paper's error falls monotonically as p falls (more reset, lower nu*); here it "
       << (falls ? "does too"
                 : "does **not** fall monotonically: see the figure and the phase margins above")
       << ".\n";
  }
  return md.str();
}

}  // namespace

ExperimentOutcome RunTrackingExperiment(const ExperimentOptions& o) {
  const studies::StudyConfig study = LoadStudy(o, "tracking");
  const ExperimentRunner runner(o, study);
  const io::DesignConfig config = io::LoadDesignConfig(study.design);
  Tracking t{o, study, runner, o.out.empty() ? fs::path("experiment-tracking") : o.out};
  t.papers = IsPapersLoop(config, study.gamma);
  fs::create_directories(t.out);
  t.samples = studies::TrackingSamples(study);
  t.controllers.reserve(study.tracking.p.size());
  t.summary = {{"study", o.study.string()}, {"kind", "tracking"},
               {"gamma", study.gamma},      {"distributed", runner.distributed()},
               {"samples", t.samples},      {"runs", nlohmann::json::array()}};
  t.figure = TrackingFigure();
  for (double p : study.tracking.p) RunFraction(t, config, p);

  ExperimentOutcome outcome;
  outcome.table = TrackingTable(t);
  const std::string md = std::string(t.papers ? "# Tracking study: the paper's Table II\n\n"
                                              : "# Tracking study (the paper's Table II on this "
                                                "loop; not the paper's, so not compared)\n\n") +
                         StudyHeader(o, study, runner) + ScanDescription(t) + outcome.table + "\n" +
                         CertificateScopeLine(config) + t.certificates +
                         (t.papers ? AgainstPaper(t) : std::string()) +
                         "\n![tracking](tracking.svg)\n\n![open loop](bode.svg)\n";
  if (!t.rows.empty()) Draw(t.figure, t.out / "tracking.svg", o.png);
  Draw(StudyBode(study, config, t.controllers), t.out / "bode.svg", o.png);
  outcome.report = t.out / "report.md";
  io::WriteFileAtomically(outcome.report, md);
  io::WriteFileAtomically(t.out / "tracking.json", t.summary.dump(2) + "\n");
  outcome.summary = std::move(t.summary);
  outcome.refused_uncertified = t.refused;
  return outcome;
}

}  // namespace crest::experiments

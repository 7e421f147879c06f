// crest experiment tracking STUDY.yaml [--p 1,0.75,0.5,0.25,0] [--gamma 0.5] [--cycles N] [--deploy
// DEPLOY.yaml] [--out DIR] [--json] crest experiment noise STUDY.yaml [--p 1,0] [--freq-hz
// 300,...,1000] [--amplitude-m 2e-6] [--duration-s 5] [--settle-s T] ...
//
// The paper's section VI studies, one command each. For every p the controller is redesigned from
// the study's design config (nu* for the phase margin), certified and run on the stage: in this
// process on the study's stage (crest simulate's loop), or with --deploy through that deployment's
// processes (crest launch, lockstep); the two give the same records to the bit. tracking runs the
// fourth-order scan with its feedforward and tabulates the RMS and maximum error, max |u|, resets
// and the predicted phase margins (Table II); noise adds a sine at the sensor per frequency and
// compares the output power of each p with the first one's (Table III). Both write report.md with
// the paper's numbers beside ours, their figures (SVG) and the open-loop Bode plot of every
// controller, plus a JSON summary and each run's parameter files and loop record.
#include <unistd.h>

#include <cmath>
#include <functional>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "common/format.hpp"
#include "crest/bode.hpp"
#include "crest/cli.hpp"
#include "crone/design/analysis.hpp"
#include "design/controller_design.hpp"
#include "io/controller_file.hpp"
#include "io/design_config.hpp"
#include "io/record.hpp"
#include "io/strict_yaml.hpp"
#include "plot/plot.hpp"
#include "registry/launch.hpp"
#include "registry/registry.hpp"
#include "runtime/deploy.hpp"
#include "studies/identification.hpp"
#include "studies/in_process_loop.hpp"
#include "studies/study.hpp"

namespace crest::cli {
namespace {

namespace fs = std::filesystem;

struct ExperimentOptions {
  std::string study;
  std::vector<double> p;
  std::optional<double> gamma;
  std::string deploy;  // empty: in this process on the study's stage
  std::string bus;
  int domain = -1;
  std::string out;
  bool json = false;
  bool allow_uncertified = false;
  bool png = false;
  std::optional<int> cycles;    // tracking
  std::vector<double> freq_hz;  // noise
  std::optional<double> amplitude_m, duration_s, settle_s;
};

// The paper's Table II (RMS error of the scan, nm, gamma = 0.5) and Table III (noise power
// reduction of p = 0 against p = 1, dB, gamma = 0.5).
const std::map<double, double> kPaperTrackingRmsNm{
    {1.0, 480.1}, {0.75, 424.5}, {0.5, 385.6}, {0.25, 353.4}, {0.0, 331.5}};
const std::map<double, double> kPaperNoiseReductionDb{{300, 2.85}, {400, 2.50}, {500, 1.90},
                                                      {600, 2.03}, {700, 0.86}, {800, 2.20},
                                                      {900, 1.84}, {1000, 3.44}};

std::optional<double> Paper(const std::map<double, double>& table, double key, double gamma,
                            double expected_gamma) {
  if (gamma != expected_gamma) return std::nullopt;
  const auto it = table.find(key);
  return it == table.end() ? std::nullopt : std::optional<double>(it->second);
}

// One controller of the study: its design, the phase margins it predicts and its certificate.
struct Controller {
  double p = 1.0;
  crone::CroneResetDesign design;
  std::optional<double> pm_deg, pm_no_delay_deg;  // DF, on the plant with and without its delay
  bool certified = false;
  std::string why_not;
  std::function<crone::Complex(double)>
      loop;  // L(j w) the describing function predicts, plant with delay
  double PredictedT(double f_hz) const {
    const crone::Complex l = loop(crone::HzToRadS(f_hz));
    return std::abs(l / (1.0 + l));
  }
};

std::optional<double> Deg(const std::optional<double>& rad) {
  return rad ? std::optional<double>(crone::RadToDeg(*rad)) : std::nullopt;
}

Controller DesignFor(const io::DesignConfig& config, double gamma, double p) {
  io::DesignConfig c = config;
  c.reset.gamma = gamma;
  c.reset.p = p;
  crone::CertifyOptions certify;
  certify.frequency_domain = false;  // the controller component checks the same certificate
  const design::DesignedController d = design::DesignController(c, certify);
  Controller k;
  k.p = p;
  k.design = d.design;
  const crone::DesignAnalysis analysis = crone::AnalyzeDesign(d.design, c.plant);
  k.pm_deg = Deg(analysis.margins.phase_margin_rad);
  const auto [w0, w1] = crone::AnalysisBand(c.design);
  k.pm_no_delay_deg = Deg(
      crone::ComputeMargins(crone::OpenLoop(d.design, c.plant, false), w0, w1).phase_margin_rad);
  k.certified = d.certificate && d.certificate->certified();
  k.why_not = d.certificate ? d.certificate->reason : d.certificate_error;
  k.loop = studies::PredictedLoop(d.file);
  return k;
}

std::string Name(const std::string& what, double v) { return what + "=" + FormatNumber(v); }

// Runs one configuration of the loop, in this process or through the deployment, and returns its
// record (also written to dir/loop.csv, in both cases the same bytes).
class Runner {
 public:
  Runner(const ExperimentOptions& o, const studies::StudyConfig& study) : o_(o), study_(study) {
    const std::string file = o.deploy.empty() ? study.stage.string() : o.deploy;
    spec_ = runtime::LoadDeploy(file, components::CrestCatalog());
    if (spec_.sample_rate_hz != study.sample_rate_hz) {
      throw InvalidSpec(file + " runs at " + FormatNumber(spec_.sample_rate_hz) +
                        " Hz, the study's design " + study.design.string() + " at " +
                        FormatNumber(study.sample_rate_hz) + " Hz");
    }
    if (distributed() && spec_.mode != transport::Mode::kLockstep) {
      throw InvalidSpec(file +
                        ": crest experiment runs lockstep deployments (its mode is realtime)");
    }
    if (!spec_.params.count("reset_controller"))
      throw InvalidSpec(file + ": the deployment has no reset_controller");
  }
  bool distributed() const { return !o_.deploy.empty(); }
  std::string where() const {
    return distributed() ? "through the processes of " + o_.deploy + " (crest launch, lockstep)"
                         : "in one process on " + study_.stage.string();
  }
  const runtime::DeploySpec& spec() const { return spec_; }

  std::vector<crone::LoopSample> Run(const fs::path& dir, std::map<std::string, fs::path> params,
                                     uint64_t samples) const {
    if (study_.emulator && spec_.params.count("plant_emulator"))
      params["plant_emulator"] = *study_.emulator;
    std::string overrides;
    for (const auto& [kind, file] : params)
      overrides += (overrides.empty() ? "" : ",") + kind + "=" + fs::absolute(file).string();
    const fs::path record = dir / "loop.csv";
    if (distributed()) {
      components::LaunchArgs r;
      r.deploy = o_.deploy;
      r.params = overrides;
      r.duration_s = static_cast<double>(samples) / spec_.sample_rate_hz;
      r.run_dir = dir;
      r.record = record;
      r.bus = o_.bus;
      r.domain = o_.domain;
      r.allow_uncertified = o_.allow_uncertified;
      components::LaunchAndWait(r, isatty(2) && !o_.json);
      return io::ReadRecord(record);
    }
    runtime::DeploySpec spec = spec_;
    runtime::OverrideParams(spec, overrides);
    const studies::LoopSetup setup = studies::SetupFromDeploy(spec);
    std::vector<crone::LoopSample> out;
    out.reserve(samples);
    io::RecordWriter writer(record, spec.sample_rate_hz);
    studies::SimulateLoop(setup, samples, std::nullopt, o_.allow_uncertified,
                          [&](std::span<const crone::LoopSample> block) {
                            for (const crone::LoopSample& s : block)
                              writer.Write(s), out.push_back(s);
                          });
    writer.Flush();
    return out;
  }

 private:
  const ExperimentOptions& o_;
  const studies::StudyConfig& study_;
  runtime::DeploySpec spec_;
};

// At most about max_points points of a long series for a figure: per bucket its minimum and
// maximum, in time order, so that peaks survive.
plot::Series Envelope(const std::string& title, const std::vector<double>& x,
                      const std::vector<double>& y, size_t max_points = 3000) {
  plot::Series s{title, {}, {}};
  const size_t bucket = std::max<size_t>(1, 2 * x.size() / max_points);
  for (size_t i = 0; i < x.size(); i += bucket) {
    const size_t end = std::min(x.size(), i + bucket);
    size_t lo = i, hi = i;
    for (size_t j = i; j < end; ++j) {
      if (y[j] < y[lo]) lo = j;
      if (y[j] > y[hi]) hi = j;
    }
    for (size_t j : {std::min(lo, hi), std::max(lo, hi)}) {
      if (!s.x.empty() && s.x.back() == x[j]) continue;
      s.x.push_back(x[j]);
      s.y.push_back(y[j]);
    }
  }
  return s;
}

// The figure as SVG, and as PNG beside it with --png.
void Draw(const ExperimentOptions& o, const plot::Figure& figure, const fs::path& svg) {
  plot::Render(figure, svg);
  if (o.png) plot::Render(figure, fs::path(svg).replace_extension(".png"));
}

std::string Label(double p) { return p == 1.0 ? "p = 1 (linear)" : "p = " + FormatNumber(p); }

plot::Figure BodeOf(const studies::StudyConfig& study, const io::DesignConfig& config,
                    const std::vector<Controller>& controllers) {
  std::vector<LabelledDesign> designs;
  for (const Controller& c : controllers)
    designs.push_back({Label(c.p) + ", nu = " + FormatFixed(c.design.nu, 3), &c.design});
  return OpenLoopBode(
      "open loop of each controller (DF, plant with delay), gamma = " + FormatNumber(study.gamma),
      config.plant, designs, std::max(0.1, config.design.crossover_hz / 1000.0),
      study.sample_rate_hz / 2.0, true);
}

std::vector<double> Fractions(const ExperimentOptions& o, const std::vector<double>& from_study) {
  return o.p.empty() ? from_study : o.p;
}

// The study, with the command line's values over the file's.
studies::StudyConfig LoadStudy(const ExperimentOptions& o, const std::string& command) {
  studies::StudyConfig s = studies::LoadStudyConfig(o.study);
  if (o.gamma) s.gamma = *o.gamma;
  s.tracking.p = Fractions(o, s.tracking.p);
  s.noise.p = Fractions(o, s.noise.p);
  if (o.cycles) {
    if (*o.cycles < 1) throw InvalidSpec("--cycles " + std::to_string(*o.cycles) + ": at least 1");
    s.tracking.scan.cycles = *o.cycles;
  }
  if (!o.freq_hz.empty()) s.noise.freq_hz = o.freq_hz;
  if (o.amplitude_m) s.noise.amplitude_m = *o.amplitude_m;
  if (o.duration_s) s.noise.duration_s = *o.duration_s;
  if (o.settle_s) s.noise.settle_s = *o.settle_s;
  studies::CheckStudy(s, "crest experiment " + command + " (" + o.study + " and the command line)");
  return s;
}

void Announce(const ExperimentOptions& o, const std::string& line) {
  if (!o.json) std::cerr << "crest experiment: " << line << "\n";
}

std::string Optional(const std::optional<double>& v, int digits) {
  return v ? FormatFixed(*v, digits) : "-";
}
nlohmann::json Json(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json();
}

std::string Header(const ExperimentOptions& o, const studies::StudyConfig& s,
                   const Runner& runner) {
  std::ostringstream md;
  md << "Study `" << o.study << "`: design `" << s.design.string()
     << "` with gamma = " << FormatNumber(s.gamma)
     << ", every p redesigned (nu* for the design's phase margin) and certified (H_beta) before it "
        "runs; run "
     << runner.where() << (s.emulator ? ", emulator parameters `" + s.emulator->string() + "`" : "")
     << ".\n\n";
  return md.str();
}

// ---------------------------------------------------------------------------------------------
// tracking

int RunTracking(const ExperimentOptions& o) {
  const studies::StudyConfig study = LoadStudy(o, "tracking");
  const Runner runner(o, study);
  const io::DesignConfig config = io::LoadDesignConfig(study.design);
  const fs::path out = o.out.empty() ? fs::path("experiment-tracking") : fs::path(o.out);
  fs::create_directories(out);
  const double fs_hz = study.sample_rate_hz;
  const uint64_t samples = studies::TrackingSamples(study);

  std::vector<Controller> controllers;
  controllers.reserve(study.tracking.p.size());
  nlohmann::json j = {{"study", o.study},     {"kind", "tracking"},
                      {"gamma", study.gamma}, {"distributed", runner.distributed()},
                      {"samples", samples},   {"runs", nlohmann::json::array()}};
  plot::Figure fig{"Tracking the fourth-order scan: reference, error r - y and control input",
                   "time (s)",
                   false,
                   {},
                   900,
                   260};
  fig.panels = {{"reference (mm)", {}}, {"error r - y (nm)", {}}, {"control input u", {}}};
  struct Row {
    double p;
    studies::TrackingFigures f;
  };
  std::vector<Row> rows;
  int exit_code = kOk;
  std::ostringstream refused;
  for (double p : study.tracking.p) {
    controllers.push_back(DesignFor(config, study.gamma, p));
    const Controller& c = controllers.back();
    nlohmann::json run = {
        {"p", p},
        {"nu", c.design.nu},
        {"phase_margin_deg", Json(c.pm_deg)},
        {"phase_margin_no_delay_deg", Json(c.pm_no_delay_deg)},
        {"certified", c.certified},
        {"paper_rms_error_nm", Json(Paper(kPaperTrackingRmsNm, p, study.gamma, 0.5))}};
    if (!c.certified && !o.allow_uncertified) {
      run["refused"] = "not certified: " + c.why_not;
      refused << "- p = " << FormatNumber(p) << " was not run: not certified (" << c.why_not
              << ")\n";
      Announce(o,
               "tracking p = " + FormatNumber(p) + ": not certified, not run (" + c.why_not + ")");
      exit_code = kNotCertified;
      j["runs"].push_back(run);
      continue;
    }
    if (!c.certified)
      refused << "- p = " << FormatNumber(p)
              << " ran **without a stability certificate** (--allow-uncertified): " << c.why_not
              << "\n";
    const fs::path dir = out / Name("p", p);
    fs::create_directories(dir);
    io::WriteFileAtomically(dir / "reset_controller.yaml",
                            studies::TrackingControllerYaml(study, p));
    const std::vector<crone::LoopSample> record =
        runner.Run(dir, {{"reset_controller", dir / "reset_controller.yaml"}}, samples);
    if (record.size() != samples)
      throw std::runtime_error((dir / "loop.csv").string() + ": " + std::to_string(record.size()) +
                               " of " + std::to_string(samples) + " samples");
    const studies::TrackingFigures f = studies::TrackingFiguresOf(record);
    rows.push_back({p, f});
    run.update({{"rms_error_nm", f.rms_error_m * 1e9},
                {"max_error_nm", f.max_error_m * 1e9},
                {"max_abs_u", f.max_abs_u},
                {"resets", f.resets},
                {"record", (dir / "loop.csv").string()}});
    j["runs"].push_back(run);
    Announce(o, "tracking p = " + FormatNumber(p) + ": nu = " + FormatFixed(c.design.nu, 5) +
                    ", rms error " + FormatFixed(f.rms_error_m * 1e9, 1) + " nm, max " +
                    FormatFixed(f.max_error_m * 1e9, 1) + " nm, max |u| " +
                    FormatFixed(f.max_abs_u, 3) + ", " + std::to_string(f.resets) + " resets");
    std::vector<double> t, r, e, u;
    for (const crone::LoopSample& s : record) {
      t.push_back(static_cast<double>(s.k) / fs_hz), r.push_back(s.r * 1e3),
          e.push_back((s.r - s.y) * 1e9), u.push_back(s.u);
    }
    if (fig.panels[0].series.empty()) fig.panels[0].series.push_back(Envelope("r", t, r));
    fig.panels[1].series.push_back(Envelope(Label(p), t, e));
    fig.panels[2].series.push_back(Envelope(Label(p), t, u));
  }

  // The report.
  const components::ReferenceParams& scan = study.tracking.scan;
  std::ostringstream md;
  md << "# Tracking study: the paper's Table II\n\n"
     << Header(o, study, runner) << "Reference: fourth-order triangular scan 0 -> "
     << FormatNumber(scan.amplitude_m * 1e3) << " mm -> 0, " << scan.cycles
     << " cycle(s), limits v " << FormatNumber(scan.velocity_m_s) << " m/s, a "
     << FormatNumber(scan.acceleration_m_s2) << " m/s^2, j " << FormatNumber(scan.jerk_m_s3)
     << " m/s^3, s " << FormatNumber(scan.snap_m_s4) << " m/s^4, dwell "
     << FormatNumber(scan.dwell_s) << " s; feedforward "
     << (!study.tracking.feedforward ? "none"
         : study.tracking.feedforward_from_plant
             ? "from the design plant (mass, damping, stiffness, delay)"
             : "manual")
     << "; " << samples << " samples (" << FormatNumber(static_cast<double>(samples) / fs_hz)
     << " s) per run. Error e = r - y with y the encoder's position.\n\n"
     << "| p | nu* | PM, DF, no delay (deg) | PM, DF, with delay (deg) | certified | RMS error "
        "(nm) | paper (nm) | max error (nm) | max abs u | resets |\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Controller& c : controllers) {
    const auto row =
        std::find_if(rows.begin(), rows.end(), [&](const Row& r) { return r.p == c.p; });
    md << "| " << FormatNumber(c.p) << " | " << FormatFixed(c.design.nu, 5) << " | "
       << Optional(c.pm_no_delay_deg, 2) << " | " << Optional(c.pm_deg, 2) << " | "
       << (c.certified ? "yes" : "NO") << " | "
       << (row != rows.end() ? FormatFixed(row->f.rms_error_m * 1e9, 1) : "not run") << " | "
       << Optional(Paper(kPaperTrackingRmsNm, c.p, study.gamma, 0.5), 1) << " | "
       << (row != rows.end()
               ? FormatFixed(row->f.max_error_m * 1e9, 1) + " | " +
                     FormatFixed(row->f.max_abs_u, 3) + " | " + std::to_string(row->f.resets)
               : std::string("- | - | -"))
       << " |\n";
  }
  md << "\n" << refused.str();
  // A sentence on each difference from the paper.
  const auto reference =
      std::find_if(rows.begin(), rows.end(), [](const Row& r) { return r.p == 1.0; });
  md << "\n**Against the paper.** The paper does not give its scan's amplitude and limits or its "
        "stage's disturbances, so the "
        "absolute errors are not comparable; what is comparable is how the error changes with p "
        "against the linear controller (p = 1).\n\n";
  bool falls = true;
  for (size_t i = 1; i < rows.size(); ++i)
    falls = falls &&
            (rows[i].p < rows[i - 1].p ? rows[i].f.rms_error_m < rows[i - 1].f.rms_error_m : true);
  for (const Row& r : rows) {
    const auto paper = Paper(kPaperTrackingRmsNm, r.p, study.gamma, 0.5);
    md << "- p = " << FormatNumber(r.p) << ": " << FormatFixed(r.f.rms_error_m * 1e9, 1)
       << " nm here";
    if (paper) md << ", " << FormatFixed(*paper, 1) << " nm in the paper";
    if (reference != rows.end() && r.p != 1.0) {
      md << "; against p = 1 the error changes by "
         << FormatFixed(100.0 * (r.f.rms_error_m / reference->f.rms_error_m - 1.0), 1) << " % here";
      if (paper)
        md << " and by " << FormatFixed(100.0 * (*paper / kPaperTrackingRmsNm.at(1.0) - 1.0), 1)
           << " % in the paper";
    }
    md << ".\n";
  }
  if (rows.size() > 1) {
    md << "\nThe paper's error falls monotonically as p falls (more reset, lower nu*); here it "
       << (falls ? "does too"
                 : "does **not** fall monotonically: see the figure and the phase margins above")
       << ".\n";
  }
  md << "\n![tracking](tracking.svg)\n\n![open loop](bode.svg)\n";
  if (!rows.empty()) Draw(o, fig, out / "tracking.svg");
  Draw(o, BodeOf(study, config, controllers), out / "bode.svg");
  io::WriteFileAtomically(out / "report.md", md.str());
  io::WriteFileAtomically(out / "tracking.json", j.dump(2) + "\n");
  if (o.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    const std::string text = md.str();
    const size_t table = text.find("| p |");
    std::cout << text.substr(table, text.find("\n\n", table) - table) << "\nwrote "
              << (out / "report.md").string() << "\n";
  }
  return exit_code;
}

// ---------------------------------------------------------------------------------------------
// noise

int RunNoise(const ExperimentOptions& o) {
  const studies::StudyConfig study = LoadStudy(o, "noise");
  const Runner runner(o, study);
  if (!runner.spec().params.count("frequency_identifier")) {
    throw InvalidSpec(
        runner.spec().file.string() +
        ": the noise study needs a frequency_identifier in the deployment (it plays the sine)");
  }
  const io::DesignConfig config = io::LoadDesignConfig(study.design);
  const fs::path out = o.out.empty() ? fs::path("experiment-noise") : fs::path(o.out);
  fs::create_directories(out);
  const double fs_hz = study.sample_rate_hz;

  std::vector<Controller> controllers;
  controllers.reserve(study.noise.p.size());
  int exit_code = kOk;
  std::vector<double> ps;  // the fractions that run
  std::ostringstream refused;
  for (double p : study.noise.p) {
    controllers.push_back(DesignFor(config, study.gamma, p));
    const Controller& c = controllers.back();
    if (!c.certified && !o.allow_uncertified) {
      if (p == study.noise.p.front()) {
        std::cerr << "crest experiment noise: the reference p = " << FormatNumber(p)
                  << " is not certified (" << c.why_not
                  << "); nothing was run (--allow-uncertified runs it anyway)\n";
        return kNotCertified;
      }
      refused << "- p = " << FormatNumber(p) << " was not run: not certified (" << c.why_not
              << "); --allow-uncertified runs it\n";
      Announce(o, "noise p = " + FormatNumber(p) + ": not certified, not run (" + c.why_not + ")");
      exit_code = kNotCertified;
      continue;
    }
    if (!c.certified)
      refused << "- p = " << FormatNumber(p)
              << " ran **without a stability certificate** (--allow-uncertified): " << c.why_not
              << "\n";
    ps.push_back(p);
  }
  const double reference_p = ps.front();
  nlohmann::json j = {{"study", o.study},
                      {"kind", "noise"},
                      {"gamma", study.gamma},
                      {"distributed", runner.distributed()},
                      {"reference_p", reference_p},
                      {"amplitude_m", study.noise.amplitude_m},
                      {"duration_s", study.noise.duration_s},
                      {"settle_s", study.noise.settle_s},
                      {"frequencies", nlohmann::json::array()}};
  plot::Figure fig{"Noise response y to a sine at the sensor: the last 10 ms at " +
                       FormatNumber(study.noise.freq_hz.back()) + " Hz",
                   "time (s)",
                   false,
                   {},
                   900,
                   300};
  fig.panels = {{"measured output y (nm)", {}}};
  plot::Figure reduction_fig{"Output power reduction against p = " + FormatNumber(reference_p),
                             "frequency (Hz)",
                             false,
                             {},
                             900,
                             300};
  reduction_fig.panels = {{"reduction (dB)", {}}};
  std::map<std::pair<double, bool>, plot::Series> reduction_series;
  plot::Series paper_series{"paper, p = 0 (Table III)", {}, {}, true};

  // Per frequency and p: the average power of y over the measurement, and the part of it at the
  // sine's frequency (|Y_1|^2 / 2, Y_1 the fundamental): the rest is the disturbance's response,
  // noise, quantisation and the harmonics the resets make.
  std::ostringstream table;
  table << "| f (Hz) |";
  for (double p : ps)
    table << " y rms, p = " << FormatNumber(p) << " (nm) | abs T, p = " << FormatNumber(p)
          << " (dB) |";
  for (size_t i = 1; i < ps.size(); ++i)
    table << " reduction, p = " << FormatNumber(ps[i])
          << " (dB) | at f, p = " << FormatNumber(ps[i]) << " (dB) | DF predicts (dB) |";
  table << " paper (dB) |\n|";
  for (size_t i = 0; i < 5 * ps.size() - 1; ++i)
    table << "---|";  // f, 2 per p, 3 per compared p, paper
  table << "\n";
  std::ostringstream sentences;
  std::vector<double> rest_min(ps.size(), 1e300), rest_max(ps.size(), 0.0);
  for (double f : study.noise.freq_hz) {
    const components::IdentifierParams ident = studies::NoiseIdentifier(study, f);
    const messages::ExcitationPlan plan = components::ExcitationPlanFor(ident, fs_hz, 1);
    const crone::Excitation excitation(plan, fs_hz);
    const uint64_t samples = excitation.end_k(), first = excitation.measure_start(0),
                   count = excitation.measure_samples(0);
    nlohmann::json entry = {{"frequency_hz", plan.frequency_hz[0]},
                            {"runs", nlohmann::json::array()}};
    std::vector<double> power, at_f;
    table << "| " << FormatNumber(plan.frequency_hz[0]) << " |";
    for (size_t i = 0; i < ps.size(); ++i) {
      const double p = ps[i];
      const fs::path dir = out / Name("f", f) / Name("p", p);
      fs::create_directories(dir);
      io::WriteFileAtomically(dir / "reset_controller.yaml",
                              studies::NoiseControllerYaml(study, p));
      io::WriteFileAtomically(dir / "frequency_identifier.yaml",
                              components::IdentifierParamsYaml(ident));
      const std::vector<crone::LoopSample> record =
          runner.Run(dir,
                     {{"reset_controller", dir / "reset_controller.yaml"},
                      {"frequency_identifier", dir / "frequency_identifier.yaml"}},
                     samples);
      power.push_back(studies::OutputPower(record, first, count));
      const crone::SteppedSinePoint point = crone::EstimatePlan(record, plan, fs_hz).front();
      at_f.push_back(std::norm(point.y) / 2.0);
      const double rest_nm = std::sqrt(std::max(0.0, power.back() - at_f.back())) * 1e9;
      rest_min[i] = std::min(rest_min[i], rest_nm), rest_max[i] = std::max(rest_max[i], rest_nm);
      const double t_db = 20.0 * std::log10(std::abs(point.T));
      entry["runs"].push_back({{"p", p},
                               {"output_power_m2", power.back()},
                               {"output_rms_nm", std::sqrt(power.back()) * 1e9},
                               {"power_at_f_m2", at_f.back()},
                               {"rest_rms_nm", rest_nm},
                               {"abs_t_db", t_db},
                               {"y_harmonics_3_5_7", point.y_harmonics},
                               {"record", (dir / "loop.csv").string()}});
      table << " " << FormatFixed(std::sqrt(power.back()) * 1e9, 1) << " | " << FormatFixed(t_db, 2)
            << " |";
      Announce(o, "noise " + FormatNumber(f) + " Hz, p = " + FormatNumber(p) + ": y rms " +
                      FormatFixed(std::sqrt(power.back()) * 1e9, 2) + " nm, abs T " +
                      FormatFixed(t_db, 2) + " dB");
      if (f == study.noise.freq_hz.back()) {
        std::vector<double> t, y;
        const uint64_t from =
            first + count - std::min<uint64_t>(count, static_cast<uint64_t>(0.01 * fs_hz));
        for (const crone::LoopSample& x : record)
          if (x.k >= from && x.k < first + count)
            t.push_back(static_cast<double>(x.k) / fs_hz), y.push_back(x.y * 1e9);
        fig.panels[0].series.push_back(plot::Series{Label(p), t, y});
      }
    }
    for (size_t i = 1; i < power.size(); ++i) {
      const double db = studies::PowerReductionDb(power[0], power[i]),
                   db_f = studies::PowerReductionDb(at_f[0], at_f[i]);
      entry["runs"][i]["reduction_db"] = db;
      entry["runs"][i]["reduction_at_f_db"] = db_f;
      // The describing function's prediction of the same: 20 log10 |T_ref / T_p| at f.
      const auto controller_of = [&](double p) -> const Controller& {
        return *std::find_if(controllers.begin(), controllers.end(),
                             [&](const Controller& c) { return c.p == p; });
      };
      const double db_df = 20.0 * std::log10(controller_of(ps[0]).PredictedT(plan.frequency_hz[0]) /
                                             controller_of(ps[i]).PredictedT(plan.frequency_hz[0]));
      entry["runs"][i]["predicted_reduction_at_f_db"] = db_df;
      table << " " << FormatFixed(db, 2) << " | " << FormatFixed(db_f, 2) << " | "
            << FormatFixed(db_df, 2) << " |";
      for (const bool fundamental : {false, true}) {
        auto& series = reduction_series[{ps[i], fundamental}];
        series.title = std::string(fundamental ? "at f, " : "total, ") + Label(ps[i]);
        series.points = true;
        series.x.push_back(f), series.y.push_back(fundamental ? db_f : db);
      }
    }
    const auto paper =
        reference_p == 1.0 ? Paper(kPaperNoiseReductionDb, f, study.gamma, 0.5) : std::nullopt;
    entry["paper_reduction_db"] = Json(paper);
    table << " " << Optional(paper, 2) << " |\n";
    if (paper) paper_series.x.push_back(f), paper_series.y.push_back(*paper);
    const auto zero = std::find(ps.begin(), ps.end(), 0.0);
    if (paper && zero != ps.end() && zero != ps.begin()) {
      const size_t z = static_cast<size_t>(zero - ps.begin());
      const double total = studies::PowerReductionDb(power[0], power[z]),
                   fundamental = studies::PowerReductionDb(at_f[0], at_f[z]);
      sentences << "- " << FormatNumber(f) << " Hz: at the sine's frequency "
                << FormatFixed(fundamental, 2) << " dB here against " << FormatFixed(*paper, 2)
                << " dB in the paper (" << FormatFixed(fundamental - *paper, 2)
                << " dB apart); the total power "
                << (total >= 0.0 ? "falls by " + FormatFixed(total, 2) + " dB"
                                 : "**rises** by " + FormatFixed(-total, 2) + " dB")
                << ".\n";
    }
    j["frequencies"].push_back(entry);
  }
  std::ostringstream rest;
  rest << "The part of y that is not the sine (disturbance response, sensor noise, quantisation, "
          "harmonics) is";
  for (size_t i = 0; i < ps.size(); ++i)
    rest << (i ? "; " : " ") << FormatFixed(rest_min[i], 1) << " to " << FormatFixed(rest_max[i], 1)
         << " nm rms at " << Label(ps[i]);
  rest << " over the frequencies. Where it grows with reset, the resets the sine triggers (e "
          "crosses zero twice a period) "
          "keep the reset filter from building its low-frequency gain, and the emulator's slow "
          "disturbance is rejected less: "
          "the total power then rises although the sine's own transmission falls. The describing "
          "function, a one-sine "
          "analysis, cannot show this.\n\n";
  std::ostringstream md;
  md << "# Noise study: the paper's Table III\n\n"
     << Header(o, study, runner) << "A sine of " << FormatNumber(study.noise.amplitude_m * 1e6)
     << " um at the sensor (n in e = r - (y + n)), no reference; after "
     << FormatNumber(study.noise.settle_s)
     << " s to settle the output y (the encoder's position) is recorded for "
     << FormatNumber(study.noise.duration_s)
     << " s and its average power compared with p = " << FormatNumber(reference_p)
     << ". abs T is the fundamental of y over the sine's (the describing function of T at that "
        "frequency).\n\n"
     << table.str() << "\n"
     << rest.str();
  if (!sentences.str().empty()) {
    md << "**Against the paper** (p = 0 against p = 1, gamma = 0.5). The paper's Table III is the "
          "reduction of the measured "
          "response's power on its stage, with its own disturbances and noise; the column to set "
          "beside it is the reduction at "
          "the sine's frequency, which does not depend on the emulator's disturbance.\n\n"
       << sentences.str() << "\n";
  }
  md << "| p | nu* | PM, DF, no delay (deg) | PM, DF, with delay (deg) | certified "
        "|\n|---|---|---|---|---|\n";
  for (const Controller& c : controllers) {
    md << "| " << FormatNumber(c.p) << " | " << FormatFixed(c.design.nu, 5) << " | "
       << Optional(c.pm_no_delay_deg, 2) << " | " << Optional(c.pm_deg, 2) << " | "
       << (c.certified ? "yes" : "NO") << " |\n";
  }
  md << "\n"
     << refused.str()
     << "\n![noise response](noise.svg)\n\n![noise reduction](noise_reduction.svg)\n\n![open "
        "loop](bode.svg)\n";
  for (auto& [p, s] : reduction_series) reduction_fig.panels[0].series.push_back(s);
  if (!paper_series.x.empty()) reduction_fig.panels[0].series.push_back(paper_series);
  Draw(o, fig, out / "noise.svg");
  if (!reduction_fig.panels[0].series.empty()) Draw(o, reduction_fig, out / "noise_reduction.svg");
  Draw(o, BodeOf(study, config, controllers), out / "bode.svg");
  io::WriteFileAtomically(out / "report.md", md.str());
  io::WriteFileAtomically(out / "noise.json", j.dump(2) + "\n");
  if (o.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << table.str() << "wrote " << (out / "report.md").string() << "\n";
  }
  return exit_code;
}

void AddCommon(CLI::App* cmd, ExperimentOptions& o) {
  cmd->add_option("study", o.study, "study config (YAML), e.g. deploy/studies/paper.yaml")
      ->required();
  cmd->add_option("--p", o.p, "reset percentages p to compare (the first is the reference)")
      ->delimiter(',');
  cmd->add_option("--gamma", o.gamma,
                  "partial reset gamma for every controller (default: the study's)");
  cmd->add_option("--deploy", o.deploy,
                  "run through this deployment's processes (lockstep); default: in this process");
  cmd->add_option("--bus", o.bus, "with --deploy: bus for every process");
  cmd->add_option("--domain", o.domain, "with --deploy: DDS domain id");
  cmd->add_option("--out", o.out, "output folder");
  cmd->add_flag("--allow-uncertified", o.allow_uncertified,
                "run controllers without a stability certificate");
  cmd->add_flag("--json", o.json, "print the JSON summary");
  cmd->add_flag("--png", o.png, "PNG figures beside the SVG ones");
}

}  // namespace

void AddExperimentCommand(CLI::App& app, int* exit_code) {
  CLI::App* cmd =
      app.add_subcommand("experiment", "The paper's tracking and noise studies, one command each");
  cmd->require_subcommand(1);
  auto t = std::make_shared<ExperimentOptions>();
  CLI::App* tracking =
      cmd->add_subcommand("tracking", "Table II: RMS error of a fourth-order scan for each p");
  AddCommon(tracking, *t);
  tracking->add_option("--cycles", t->cycles, "scan cycles (default: the study's)");
  tracking->callback([t, exit_code] {
    *exit_code = Guard("experiment tracking", [&] { return RunTracking(*t); });
  });
  auto n = std::make_shared<ExperimentOptions>();
  CLI::App* noise =
      cmd->add_subcommand("noise", "Table III: output power reduction for a sine at the sensor");
  AddCommon(noise, *n);
  noise->add_option("--freq-hz", n->freq_hz, "sine frequencies (Hz)")->delimiter(',');
  noise->add_option("--amplitude-m", n->amplitude_m, "sine amplitude (m)");
  noise->add_option("--duration-s", n->duration_s, "measured time per frequency (s)");
  noise->add_option("--settle-s", n->settle_s, "settling time per frequency, discarded (s)");
  noise->callback(
      [n, exit_code] { *exit_code = Guard("experiment noise", [&] { return RunNoise(*n); }); });
}

}  // namespace crest::cli

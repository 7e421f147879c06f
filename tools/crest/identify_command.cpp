// crest identify DEPLOY.yaml|CONFIG.yaml [--method stepped] [--f-min-hz F] [--f-max-hz F] [--points
// N]
//   [--amplitude-m A] [--cycles N] [--settle-s T] [--start-s T] [--in-process] [--bus B] [--domain
//   D]
//   [--out DIR] [--json]
//
// Measures S, T and L = T/S of the loop with a stepped sine added at the sensor, as the paper's
// identification diagram: through the deploy file's components (crest launch with an identifier
// parameter file written here) or, for a design config or with --in-process, in this process on
// crest simulate's loop. In lockstep both give the same numbers to the bit. Writes
// identification.csv, identification.json and identification.svg (measured points against the
// describing-function prediction of the controller file) to --out.
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "common/format.hpp"
#include "crest/cli.hpp"
#include "crone/sim/discrete_controller.hpp"
#include "io/record.hpp"
#include "io/strict_yaml.hpp"
#include "plot/plot.hpp"
#include "registry/launch.hpp"
#include "registry/registry.hpp"
#include "runtime/deploy.hpp"
#include "studies/identification.hpp"
#include "studies/in_process_loop.hpp"

namespace crest::cli {
namespace {

namespace fs = std::filesystem;
using crone::Complex;

struct IdentifyOptions {
  std::string file;
  std::string method = "stepped";
  double f_min_hz = 1.0;
  double f_max_hz = 2500.0;
  int points = 20;
  double amplitude_m = 1e-7;
  int cycles = 4;
  double settle_s = 0.3;
  int periods = 6;
  int discard_periods = 2;
  double sweep_s = 30.0;
  std::string preset;
  std::string estimator = "dft";
  std::string grid = "log";
  bool png = false;
  double start_s = -1.0;  // default: after the deployment's reference burst, else 0
  bool in_process = false;
  std::string bus;
  int domain = -1;
  std::string out = "identification";
  bool json = false;
};

double Db(Complex v) { return 20.0 * std::log10(std::abs(v)); }
double Deg(Complex v) { return crone::RadToDeg(std::arg(v)); }

// Refuses, before anything is injected, an excitation the loop cannot take: a line at or above
// Nyquist, or one whose control effort |C S| A would pass the actuator's limit.
void CheckExcitation(const studies::LoopSetup& setup, const components::IdentifierParams& p) {
  const double fs = setup.sample_rate_hz;
  for (double f : p.frequencies_hz) {
    if (!(f < fs / 2.0)) {
      throw InvalidSpec("--f-max-hz: " + FormatNumber(f) + " Hz is at or above Nyquist (" +
                        FormatNumber(fs / 2.0) + " Hz at " + FormatNumber(fs) +
                        " Hz); nothing was injected");
    }
  }
  // A multisine's lines add up (at worst in phase); a stepped sine has one line at a time.
  const auto loop = studies::DiscreteLinearLoop(setup);
  double total = 0.0;
  for (double f : p.frequencies_hz) {
    const double w = crone::HzToRadS(f);
    const Complex l = loop(w);
    const double line =
        std::abs(crone::LinearResponse(setup.controller.controller.controller, w) / (1.0 + l)) *
        p.amplitude_m;
    total += line;
    const double effort = p.method == "multisine" ? total : line;
    if (effort > setup.actuator.limit) {
      throw InvalidSpec("--amplitude-m " + FormatNumber(p.amplitude_m) + ": at " + FormatNumber(f) +
                        " Hz the controller would need " + FormatNumber(effort) +
                        " of the actuator's " + FormatNumber(setup.actuator.limit) +
                        " (its limit); lower the amplitude or --f-max-hz; nothing was injected");
    }
  }
}

// The identification through the deployment's processes: crest launch with this identifier.
std::vector<crone::SteppedSinePoint> IdentifyDistributed(const IdentifyOptions& o,
                                                         const runtime::DeploySpec& spec,
                                                         const components::IdentifierParams& p,
                                                         uint64_t samples, const fs::path& out) {
  const fs::path params = fs::absolute(out / "identifier.yaml");
  io::WriteFileAtomically(params, components::IdentifierParamsYaml(p));
  components::LaunchArgs run;
  run.deploy = o.file;
  run.params = "frequency_identifier=" + params.string();
  run.duration_s = static_cast<double>(samples) / spec.sample_rate_hz;
  run.run_dir = out;
  run.record = out / "loop.csv";
  run.bus = o.bus;
  run.domain = o.domain;
  components::LaunchAndWait(run, isatty(2) && !o.json);
  // The component made its plan from the parameter file written above, with the same function.
  return crone::EstimatePlan(io::ReadRecord(out / "loop.csv"),
                             components::ExcitationPlanFor(p, spec.sample_rate_hz, 1),
                             spec.sample_rate_hz, o.estimator == "welch");
}

void WriteOutputs(const fs::path& out, const std::vector<crone::SteppedSinePoint>& points,
                  const std::function<Complex(double)>& predicted, bool png, nlohmann::json& j) {
  std::ostringstream csv;
  csv << "f_hz,abs_s_db,arg_s_deg,abs_t_db,arg_t_deg,abs_l_db,arg_l_deg,coherence,h3_pct,h5_pct,h7_"
         "pct\n"
      << std::setprecision(10);
  for (const auto& p : points) {
    csv << p.frequency_hz << "," << Db(p.S) << "," << Deg(p.S) << "," << Db(p.T) << "," << Deg(p.T)
        << "," << Db(p.L) << "," << Deg(p.L) << "," << p.coherence << "," << 100 * p.y_harmonics[0]
        << "," << 100 * p.y_harmonics[1] << "," << 100 * p.y_harmonics[2] << "\n";
    nlohmann::json point = {{"frequency_hz", p.frequency_hz},
                            {"s", {p.S.real(), p.S.imag()}},
                            {"t", {p.T.real(), p.T.imag()}},
                            {"l", {p.L.real(), p.L.imag()}},
                            {"s_db", Db(p.S)},
                            {"t_db", Db(p.T)},
                            {"l_db", Db(p.L)},
                            {"l_deg", Deg(p.L)},
                            {"coherence", p.coherence},
                            {"y_harmonics_3_5_7", p.y_harmonics}};
    if (predicted) {
      const Complex l = predicted(crone::HzToRadS(p.frequency_hz));
      point["predicted_s_db"] = Db(1.0 / (1.0 + l));
      point["predicted_t_db"] = Db(l / (1.0 + l));
    }
    j["points"].push_back(point);
  }
  io::WriteFileAtomically(out / "identification.csv", csv.str());
  if (points.size() < 2) return;
  plot::Figure fig{
      "Stepped-sine S, T and L (points) against the describing-function prediction (lines)",
      "frequency (Hz)",
      true,
      {},
      900,
      300};
  fig.panels = {{"magnitude (dB)", {}}, {"phase (deg)", {}}};
  plot::Series sm{"|S|", {}, {}, true}, tm{"|T|", {}, {}, true}, lm{"|L|", {}, {}, true},
      sp{"arg S", {}, {}, true}, tp{"arg T", {}, {}, true}, lp{"arg L", {}, {}, true};
  for (const auto& p : points) {
    sm.x.push_back(p.frequency_hz), sm.y.push_back(Db(p.S)), sp.x.push_back(p.frequency_hz),
        sp.y.push_back(Deg(p.S));
    tm.x.push_back(p.frequency_hz), tm.y.push_back(Db(p.T)), tp.x.push_back(p.frequency_hz),
        tp.y.push_back(Deg(p.T));
    lm.x.push_back(p.frequency_hz), lm.y.push_back(Db(p.L)), lp.x.push_back(p.frequency_hz),
        lp.y.push_back(Deg(p.L));
  }
  fig.panels[0].series = {sm, tm, lm};
  fig.panels[1].series = {sp, tp, lp};
  if (predicted) {
    plot::Series s{"|S| DF", {}, {}}, t{"|T| DF", {}, {}}, l{"|L| DF", {}, {}},
        sa{"arg S DF", {}, {}}, ta{"arg T DF", {}, {}}, la{"arg L DF", {}, {}};
    const double f0 = points.front().frequency_hz, f1 = points.back().frequency_hz;
    for (int i = 0; i <= 300; ++i) {
      const double f = f0 * std::pow(f1 / f0, i / 300.0);
      const Complex v = predicted(crone::HzToRadS(f));
      s.x.push_back(f), s.y.push_back(Db(1.0 / (1.0 + v))), sa.x.push_back(f),
          sa.y.push_back(Deg(1.0 / (1.0 + v)));
      t.x.push_back(f), t.y.push_back(Db(v / (1.0 + v))), ta.x.push_back(f),
          ta.y.push_back(Deg(v / (1.0 + v)));
      l.x.push_back(f), l.y.push_back(Db(v)), la.x.push_back(f), la.y.push_back(Deg(v));
    }
    fig.panels[0].series.insert(fig.panels[0].series.begin(), {s, t, l});
    fig.panels[1].series.insert(fig.panels[1].series.begin(), {sa, ta, la});
  }
  plot::Render(fig, out / "identification.svg");
  if (png) plot::Render(fig, out / "identification.png");
}

int RunIdentify(IdentifyOptions o) {
  if (o.preset == "paper") {
    // The paper's identification: a sweep from 0.1 Hz to 2.5 kHz, target time 120 s, 480 s in all.
    o.method = "sweep", o.f_min_hz = 0.1, o.f_max_hz = 2500.0, o.sweep_s = 120.0, o.periods = 4,
    o.discard_periods = 0;
  } else if (!o.preset.empty()) {
    throw InvalidSpec("--preset " + o.preset + ": the one preset is paper");
  }
  if (o.method != "stepped" && o.method != "multisine" && o.method != "sweep") {
    throw InvalidSpec("--method " + o.method + ": stepped, sweep or multisine");
  }
  if (o.estimator != "dft" && o.estimator != "welch")
    throw InvalidSpec("--estimator " + o.estimator + ": dft or welch");
  if (o.estimator == "welch" && o.method != "sweep")
    throw InvalidSpec("--estimator welch: for --method sweep only");
  if (!(o.sweep_s > 0.0))
    throw InvalidSpec("--sweep-s " + FormatNumber(o.sweep_s) + ": must be positive");
  if (o.periods <= o.discard_periods || o.discard_periods < 0) {
    throw InvalidSpec("--periods " + std::to_string(o.periods) + " --discard-periods " +
                      std::to_string(o.discard_periods) + ": needs periods > discard periods >= 0");
  }
  if (!(o.amplitude_m > 0.0) || !std::isfinite(o.amplitude_m))
    throw InvalidSpec("--amplitude-m " + FormatNumber(o.amplitude_m) + ": must be positive");
  if (o.cycles < 1) throw InvalidSpec("--cycles " + std::to_string(o.cycles) + ": at least 1");
  if (!(o.settle_s >= 0.0))
    throw InvalidSpec("--settle-s " + FormatNumber(o.settle_s) + ": must be >= 0");

  const bool is_deploy = io::LoadYamlFile(o.file, io::Source{o.file})["hosts"].IsDefined();
  std::optional<runtime::DeploySpec> spec;
  studies::LoopSetup setup;
  if (is_deploy) {
    spec = runtime::LoadDeploy(o.file, components::CrestCatalog());
    if (spec->mode != transport::Mode::kLockstep)
      throw InvalidSpec(o.file + ": crest identify runs lockstep deployments (mode is realtime)");
    setup = studies::SetupFromDeploy(*spec);
    if (!spec->params.count("frequency_identifier"))
      throw InvalidSpec(o.file + ": the deployment has no frequency_identifier");
    if (!setup.controller.excitation_from_identifier) {
      throw InvalidSpec(
          spec->params.at("reset_controller").string() +
          ": excitation_from_identifier is false: the controller would not inject the excitation");
    }
  } else {
    setup = studies::SetupFromDesign(o.file);
  }

  if (o.grid != "log" && o.grid != "linear")
    throw InvalidSpec("--grid " + o.grid + ": log or linear");
  // A grid too sparse to see a resonance or read a margin off is refused (a multisine or sweep is
  // estimated at these frequencies too).
  if (o.grid == "log" && o.f_min_hz > 0.0 && o.f_max_hz > o.f_min_hz && o.points >= 2) {
    const double decades = std::log10(o.f_max_hz / o.f_min_hz);
    if (static_cast<double>(o.points) < 2.0 * decades) {
      throw InvalidSpec("--points " + std::to_string(o.points) + " over " + FormatNumber(decades) +
                        " decades: at least 2 points per decade (" +
                        std::to_string(static_cast<int>(std::ceil(2.0 * decades))) + " here)");
    }
  }
  components::IdentifierParams p = setup.identifier.value_or(components::IdentifierParams{});
  p.method = o.method;
  p.periods = o.periods;
  p.discard_periods = o.discard_periods;
  p.sweep_s = o.sweep_s;
  p.sweep_log = true;
  if (o.grid == "linear") {
    // f_k = k f_min: the harmonics 3, 5, 7 of a line fall on lines of the grid.
    if (!(o.f_min_hz > 0.0) || o.points < 2)
      throw InvalidSpec("--grid linear needs --f-min-hz > 0 and --points >= 2");
    p.frequencies_hz.clear();
    for (int k = 1; k <= o.points; ++k) p.frequencies_hz.push_back(k * o.f_min_hz);
    if (p.method == "stepped") p.base_hz = o.f_min_hz;
  } else {
    p.frequencies_hz = crone::LogGrid(o.f_min_hz, o.f_max_hz, o.points);
  }
  p.amplitude_m = o.amplitude_m;
  p.settle_cycles = o.cycles;
  p.measure_cycles = o.cycles;
  p.settle_s = o.settle_s;
  p.measure_s = 0.0;
  if (o.start_s >= 0.0)
    p.start_s = o.start_s;
  else
    p.start_s = setup.controller.reference.duration_s > 0.0
                    ? setup.controller.reference.duration_s + 0.05
                    : 0.0;
  p.output = "identifier_raw.csv";
  CheckExcitation(setup, p);
  if (p.method == "multisine") {
    // Every line needs a bin of its own in the period 1 / f_min: two that share one cannot both be
    // measured, and the plan would silently drop one.
    const messages::ExcitationPlan plan = components::MultisinePlan(p, setup.sample_rate_hz, 1);
    if (plan.lines != p.frequencies_hz.size()) {
      const double spacing = setup.sample_rate_hz / static_cast<double>(plan.period_samples);
      throw InvalidSpec(
          "--method multisine: " + std::to_string(p.frequencies_hz.size()) +
          " lines do not fit a period of 1 / " + FormatNumber(spacing) + " Hz: only " +
          std::to_string(plan.lines) + " distinct bins " + FormatNumber(spacing) +
          " Hz apart; use fewer --points or a lower --f-min-hz; nothing was injected");
    }
  }

  const fs::path out = o.out;
  fs::create_directories(out);
  nlohmann::json j = {
      {"source", o.file}, {"method", o.method}, {"warnings", nlohmann::json::array()}};
  const crone::DiscreteController& dc = setup.controller.controller.controller;
  if (o.method == "multisine" && dc.strategy != crone::ResetStrategy::kNone && dc.p < 1.0) {
    j["warnings"].push_back(
        "the loop resets (p = " + FormatNumber(dc.p) +
        "): a multisine's harmonics land on other lines, so "
        "its S and T are not the describing function; use --method stepped for a reset loop");
  }
  std::vector<crone::SteppedSinePoint> points;
  const auto t0 = std::chrono::steady_clock::now();
  if (is_deploy && !o.in_process) {
    const messages::ExcitationPlan plan = components::ExcitationPlanFor(p, setup.sample_rate_hz, 1);
    crone::Excitation e;
    e.Set(plan, setup.sample_rate_hz);
    j["run"] = "distributed";
    j["excitation_s"] = static_cast<double>(e.end_k() - plan.start_k) / setup.sample_rate_hz;
    points = IdentifyDistributed(o, *spec, p, e.end_k(), out);
  } else {
    std::function<void(double)> progress;
    if (isatty(2) && !o.json) {
      progress = [t0](double fraction) {
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::cerr << "crest identify: " << static_cast<int>(100.0 * fraction) << " %, about "
                  << static_cast<int>(
                         std::ceil(elapsed * (1.0 - fraction) / std::max(fraction, 1e-9)))
                  << " s left   \r" << std::flush;
      };
    }
    const studies::Identification id =
        studies::IdentifyInProcess(setup, p, o.estimator == "welch", progress);
    if (progress) std::cerr << "\n";
    j["run"] = "in-process";
    j["excitation_s"] = id.excitation_s;
    points = id.points;
  }
  j["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::function<Complex(double)> predicted;
  try {
    predicted = studies::PredictedLoop(setup.controller.controller);
  } catch (const InvalidSpec&) {
  }
  j["points"] = nlohmann::json::array();
  WriteOutputs(out, points, predicted, o.png, j);
  const crone::LoopMargins m = crone::MarginsFromPoints(points);
  j["crossover_hz"] = m.crossover_hz ? nlohmann::json(*m.crossover_hz) : nlohmann::json();
  j["phase_margin_deg"] =
      m.phase_margin_deg ? nlohmann::json(*m.phase_margin_deg) : nlohmann::json();
  j["modulus_margin"] = m.modulus_margin;
  double min_coherence = 1.0;
  for (const auto& pt : points) min_coherence = std::min(min_coherence, pt.coherence);
  j["min_coherence"] = min_coherence;
  io::WriteFileAtomically(out / "identification.json", j.dump(2) + "\n");

  if (o.json) {
    std::cout << j.dump(2) << "\n";
    return kOk;
  }
  for (const auto& w : j["warnings"]) std::cout << "warning: " << w.get<std::string>() << "\n";
  std::cout << "crest identify " << o.file << " (" << j["run"].get<std::string>() << ", "
            << o.method << "): " << points.size() << " lines, "
            << FormatNumber(j["excitation_s"].get<double>()) << " s of excitation\n";
  std::cout << "       f (Hz)   |S| dB  arg S   |T| dB  arg T   |L| dB  arg L  coherence\n"
            << std::fixed;
  for (const auto& pt : points) {
    std::cout << std::setw(13) << std::setprecision(2) << pt.frequency_hz << std::setw(9)
              << Db(pt.S) << std::setw(7) << std::setprecision(1) << Deg(pt.S) << std::setw(9)
              << std::setprecision(2) << Db(pt.T) << std::setw(7) << std::setprecision(1)
              << Deg(pt.T) << std::setw(9) << std::setprecision(2) << Db(pt.L) << std::setw(7)
              << std::setprecision(1) << Deg(pt.L) << std::setw(11) << std::setprecision(5)
              << pt.coherence << "\n";
  }
  std::cout << std::defaultfloat;
  for (const auto& pt : points) {
    if (pt.coherence < 0.9) {
      std::cout << "warning: " << FormatNumber(pt.frequency_hz) << " Hz has coherence "
                << FormatNumber(pt.coherence)
                << ": y there is mostly the encoder's quantisation (T and L are not measured); "
                   "raise --amplitude-m\n";
    }
  }
  if (m.crossover_hz) {
    std::cout << "crossover " << FormatNumber(*m.crossover_hz) << " Hz, phase margin "
              << FormatNumber(*m.phase_margin_deg) << " deg, modulus margin "
              << FormatNumber(m.modulus_margin) << "\n";
  }
  std::cout << "wrote " << fs::absolute(out).string() << "/identification.{csv,json,svg}\n";
  return kOk;
}

}  // namespace

void AddIdentifyCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<IdentifyOptions>();
  CLI::App* cmd = app.add_subcommand(
      "identify", "Measure S, T and L of the loop with a stepped sine at the sensor");
  cmd->add_option("file", o->file,
                  "deploy file (runs its components) or design config (runs in process)")
      ->required();
  cmd->add_option(
      "--method", o->method,
      "stepped (every loop), multisine (linear loops) or sweep (logarithmic, Welch H1)");
  cmd->add_option("--sweep-s", o->sweep_s, "sweep: seconds per sweep (default 30)");
  cmd->add_option(
      "--estimator", o->estimator,
      "sweep: dft (whole sweeps, exact; default) or welch (H1, Hann, half-overlapping segments)");
  cmd->add_option("--preset", o->preset,
                  "paper: the paper's sweep, 0.1 Hz - 2.5 kHz, 120 s a sweep, 4 sweeps (480 s)");
  cmd->add_option("--periods", o->periods,
                  "multisine: periods in all; sweep: sweeps in all (default 6)");
  cmd->add_option("--discard-periods", o->discard_periods,
                  "multisine, sweep: the first ones, to settle (default 2)");
  cmd->add_option("--f-min-hz", o->f_min_hz, "lowest line (default 1)");
  cmd->add_option("--f-max-hz", o->f_max_hz, "highest line (default 2500)");
  cmd->add_option("--points", o->points, "lines (default 20)");
  cmd->add_option("--grid", o->grid,
                  "log (f_min .. f_max, default) or linear (f_k = k f_min: harmonics on lines)");
  cmd->add_flag("--png", o->png, "also write identification.png");
  cmd->add_option("--amplitude-m", o->amplitude_m,
                  "excitation amplitude at the sensor (default 1e-7)");
  cmd->add_option("--cycles", o->cycles,
                  "settle and measure periods per line, at least (default 4)");
  cmd->add_option("--settle-s", o->settle_s, "settle time per line, at least (default 0.3 s)");
  cmd->add_option("--start-s", o->start_s,
                  "first line starts here (default: after the reference burst)");
  cmd->add_flag("--in-process", o->in_process,
                "a deploy file's loop in this process instead of its components");
  cmd->add_option("--bus", o->bus, "bus override for the distributed run (as crest launch)");
  cmd->add_option("--domain", o->domain, "DDS domain id for the distributed run");
  cmd->add_option("--out", o->out, "output folder (default identification/)");
  cmd->add_flag("--json", o->json, "print the JSON summary");
  cmd->callback(
      [o, exit_code] { *exit_code = Guard("identify", [&] { return RunIdentify(*o); }); });
}

}  // namespace crest::cli

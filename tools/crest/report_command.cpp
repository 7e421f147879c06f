// crest report DEPLOY.yaml --run-dir DIR [--out DIR] [--update K:...]
//
// The report of a run made with crest launch (record in DIR/loop.csv, summary in DIR/launch.json,
// the identifier's raw data and plan in DIR): whether the distributed record is crest simulate's
// to the bit, the tracking burst, and the stepped-sine identification of S, T and L against the
// describing-function prediction of the controller file. Writes report.md, tracking.svg and
// identification.svg to --out (default: the run folder).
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
#include "io/record.hpp"
#include "io/strict_yaml.hpp"
#include "plot/plot.hpp"
#include "registry/registry.hpp"
#include "studies/identification.hpp"
#include "studies/in_process_loop.hpp"

namespace crest::cli {
namespace {

namespace fs = std::filesystem;
using crone::Complex;

struct ReportOptions {
  std::string deploy;
  std::string run_dir;
  std::string out;
  std::string update;
};

double Db(Complex v) { return 20.0 * std::log10(std::abs(v)); }
double Deg(Complex v) { return crone::RadToDeg(std::arg(v)); }

// The record against crest simulate of the same deployment: "" when identical, else where not.
std::string CompareWithSimulate(const runtime::DeploySpec& spec,
                                const std::vector<crone::LoopSample>& record,
                                const std::string& update, uint64_t* compared) {
  const studies::LoopSetup setup = studies::SetupFromDeploy(spec);
  std::optional<studies::FractionsUpdate> u;
  if (!update.empty())
    u = studies::ParseFractionsUpdate(update, setup.controller.controller.controller);
  std::string difference;
  size_t i = 0;
  studies::SimulateLoop(
      setup, record.size(), u, false, [&](std::span<const crone::LoopSample> block) {
        for (const crone::LoopSample& s : block) {
          if (difference.empty() && io::RecordRow(s, spec.sample_rate_hz) !=
                                        io::RecordRow(record[i], spec.sample_rate_hz)) {
            difference = "first difference at sample " + std::to_string(s.k);
          }
          ++i;
        }
      });
  *compared = i;
  return difference;
}

int RunReport(const ReportOptions& o) {
  const runtime::DeploySpec spec = runtime::LoadDeploy(o.deploy, components::CrestCatalog());
  const fs::path run = o.run_dir, out = o.out.empty() ? o.run_dir : o.out;
  fs::create_directories(out);
  const std::vector<crone::LoopSample> record = io::ReadRecord(run / "loop.csv");
  if (record.empty()) throw InvalidSpec((run / "loop.csv").string() + ": the record is empty");
  nlohmann::json launch;
  if (std::ifstream in(run / "launch.json"); in) launch = nlohmann::json::parse(in, nullptr, false);
  const double fs_hz = spec.sample_rate_hz;

  std::ostringstream md;
  nlohmann::json j;  // the same figures for scripts: report.json
  j["deploy"] = o.deploy;
  j["samples"] = record.size();
  md << "# crest run report: " << spec.name << "\n\n";
  md << "Deployment `" << o.deploy << "`, mode " << transport::ToString(spec.mode) << ", "
     << FormatNumber(fs_hz) << " Hz, " << record.size() << " samples ("
     << FormatNumber(static_cast<double>(record.size()) / fs_hz) << " s).\n\n";
  md << "| process | host | bus | components |\n|---|---|---|---|\n";
  for (const auto& h : spec.hosts)
    for (const auto& p : h.processes) {
      std::string list;
      for (const auto& c : p.components) list += (list.empty() ? "" : ", ") + c;
      md << "| " << p.name << " | " << h.name << " | " << p.bus << " | " << list << " |\n";
    }
  if (launch.is_object()) {
    md << "\ncrest launch: " << launch.value("recorded", 0) << " samples recorded in "
       << FormatFixed(launch.value("wall_s", 0.0), 2) << " s of wall time, "
       << static_cast<int>(launch.value("samples_per_s", 0.0))
       << " samples per second including start-up, "
       << static_cast<int>(launch.value("run_samples_per_s", 0.0)) << " while running ("
       << FormatNumber(launch.value("run_samples_per_s", 0.0) / fs_hz) << "x real time); "
       << (launch.value("ok", false)
               ? "every process exited cleanly."
               : "the run FAILED: " + launch.value("failure", std::string("?")))
       << "\n";
  }

  // 1. The distributed record against the in-process loop.
  md << "\n## 1. Distributed run against crest simulate\n\n";
  if (spec.params.count("plant_emulator")) {
    uint64_t compared = 0;
    const std::string diff = CompareWithSimulate(spec, record, o.update, &compared);
    j["identical_to_simulate"] = diff.empty();
    j["compared_samples"] = compared;
    md << (diff.empty() ? "**Identical.** Every one of the " + std::to_string(compared) +
                              " recorded samples (k, r, y, n, e, u, reset, to 17 digits) equals "
                              "what `crest simulate` "
                              "computes for the same deployment in one process."
                        : "**Different:** " + diff +
                              ". The processes did not compute what one process computes.")
       << "\n";
  } else {
    md << "Not compared: the deployment has no plant emulator (a hardware run).\n";
  }

  // 2. Tracking.
  const components::ControllerParams cp =
      components::LoadControllerParams(spec.params.at("reset_controller"), fs_hz);
  const double burst_s = cp.reference.kind == components::ReferenceKind::kNone ? 0.0
                         : cp.reference.duration_s > 0.0
                             ? cp.reference.duration_s
                             : static_cast<double>(record.size()) / fs_hz;
  md << "\n## 2. Tracking\n\n";
  if (burst_s > 0.0) {
    double sum2 = 0.0, max_e = 0.0, max_u = 0.0;
    uint64_t n = 0, resets = 0;
    plot::Figure fig{
        "Tracking: reference, position, error and control input", "time (s)", false, {}, 900, 250};
    fig.panels = {{"position (um)", {{"r", {}, {}}, {"y", {}, {}}}},
                  {"r - y (nm)", {{"error", {}, {}}}},
                  {"u", {{"u", {}, {}}}}};
    for (const crone::LoopSample& s : record) {
      const double t = static_cast<double>(s.k) / fs_hz;
      if (t > burst_s + 0.05) break;
      if (t <= burst_s) {
        sum2 += (s.r - s.y) * (s.r - s.y);
        max_e = std::max(max_e, std::abs(s.r - s.y));
        max_u = std::max(max_u, std::abs(s.u));
        resets += s.reset;
        ++n;
      }
      fig.panels[0].series[0].x.push_back(t), fig.panels[0].series[0].y.push_back(s.r * 1e6);
      fig.panels[0].series[1].x.push_back(t), fig.panels[0].series[1].y.push_back(s.y * 1e6);
      fig.panels[1].series[0].x.push_back(t),
          fig.panels[1].series[0].y.push_back((s.r - s.y) * 1e9);
      fig.panels[2].series[0].x.push_back(t), fig.panels[2].series[0].y.push_back(s.u);
    }
    plot::Render(fig, out / "tracking.svg");
    md << "Reference: "
       << (cp.reference.kind == components::ReferenceKind::kSine
               ? "sine of " + FormatNumber(cp.reference.amplitude_m * 1e6) + " um at " +
                     FormatNumber(cp.reference.frequency_hz) + " Hz"
           : cp.reference.kind == components::ReferenceKind::kStep
               ? "step of " + FormatNumber(cp.reference.amplitude_m * 1e6) + " um"
               : "constant")
       << " for " << FormatNumber(burst_s) << " s.\n\n";
    j["tracking"] = {{"duration_s", burst_s},
                     {"rms_error_nm", std::sqrt(sum2 / static_cast<double>(n)) * 1e9},
                     {"max_error_nm", max_e * 1e9},
                     {"max_abs_u", max_u},
                     {"resets", resets},
                     {"samples", n}};
    md << "| rms error | max error | max abs u | resets |\n|---|---|---|---|\n";
    md << "| " << FormatFixed(std::sqrt(sum2 / static_cast<double>(n)) * 1e9, 2) << " nm | "
       << FormatFixed(max_e * 1e9, 1) << " nm | " << FormatFixed(max_u, 4) << " | " << resets
       << " of " << n << " samples |\n\n";
    md << "![tracking](tracking.svg)\n\n";
    md << "The error includes the encoder's quantisation (the emulator's counts are floor(y / "
          "resolution)): "
          "with a 10 nm encoder it cannot fall much below a few nm rms. The reset flag fires at "
          "every sign "
          "change of the error, so near zero error it fires on most samples.\n";
  } else {
    md << "No reference in this run.\n";
  }

  // 3. Identification.
  md << "\n## 3. Stepped-sine identification\n\n";
  const fs::path plan_file = [&] {
    if (!spec.params.count("frequency_identifier")) return fs::path();
    const components::IdentifierParams ip =
        components::LoadIdentifierParams(spec.params.at("frequency_identifier"));
    return run / (fs::path(ip.output).stem().string() + "_plan.json");
  }();
  if (!plan_file.empty() && fs::exists(plan_file)) {
    const auto points = crone::EstimateSteppedSine(record, studies::ReadPlan(plan_file));
    std::function<Complex(double)> predicted;
    try {
      predicted = studies::PredictedLoop(cp.controller);
    } catch (const InvalidSpec&) {
    }
    md << "The excitation n is added at the sensor; on each line's fundamental T = -Y/N, S = "
          "(Y+N)/N and "
          "L = T/S, from exact DFT bins over whole measurement periods (the describing function of "
          "the "
          "reset loop). Prediction: the describing function of the controller file's reset part "
          "with the "
          "continuous non-reset part and plant (delay included), S = 1/(1+L), T = L/(1+L).\n\n";
    // T comes from y, which the encoder quantises: below one count its fundamental is mostly
    // quantisation error and the T (and L) of that line mean little.
    const double lsb =
        spec.params.count("plant_emulator")
            ? components::LoadEmulatorParams(spec.params.at("plant_emulator")).encoder_resolution_m
            : 0.0;
    md << "| f (Hz) | abs S (dB) | arg S (deg) | abs T (dB) | arg T (deg) | abs L (dB) | arg L "
          "(deg) | predicted abs S / abs T (dB) | y amplitude (nm) | y harmonics 3/5/7 (% of "
          "fundamental) |\n";
    md << "|---|---|---|---|---|---|---|---|---|---|\n";
    int below_lsb = 0;
    plot::Figure fig{"Stepped-sine S and T (points) against the DF prediction (lines)",
                     "frequency (Hz)",
                     true,
                     {},
                     900,
                     300};
    fig.panels = {{"magnitude (dB)", {}}, {"phase (deg)", {}}};
    plot::Series sm{"|S| measured", {}, {}, true}, tm{"|T| measured", {}, {}, true},
        sp{"arg S measured", {}, {}, true}, tp{"arg T measured", {}, {}, true};
    for (const auto& p : points) {
      md << "| " << FormatNumber(p.frequency_hz) << " | " << FormatFixed(Db(p.S), 2) << " | "
         << FormatFixed(Deg(p.S), 1) << " | " << FormatFixed(Db(p.T), 2) << " | "
         << FormatFixed(Deg(p.T), 1) << " | " << FormatFixed(Db(p.L), 2) << " | "
         << FormatFixed(Deg(p.L), 1) << " | ";
      if (predicted) {
        const Complex l = predicted(crone::HzToRadS(p.frequency_hz));
        md << FormatFixed(Db(1.0 / (1.0 + l)), 2) << " / " << FormatFixed(Db(l / (1.0 + l)), 2);
      } else {
        md << "-";
      }
      const bool coarse = std::abs(p.y) < lsb;
      nlohmann::json point = {{"frequency_hz", p.frequency_hz},
                              {"s_db", Db(p.S)},
                              {"s_deg", Deg(p.S)},
                              {"t_db", Db(p.T)},
                              {"t_deg", Deg(p.T)},
                              {"l_db", Db(p.L)},
                              {"l_deg", Deg(p.L)},
                              {"y_amplitude_m", std::abs(p.y)},
                              {"below_one_count", coarse},
                              {"y_harmonics_3_5_7", p.y_harmonics}};
      if (predicted) {
        const Complex l = predicted(crone::HzToRadS(p.frequency_hz));
        point["predicted_s_db"] = Db(1.0 / (1.0 + l));
        point["predicted_t_db"] = Db(l / (1.0 + l));
      }
      j["identification"].push_back(point);
      below_lsb += coarse;
      md << " | " << FormatFixed(std::abs(p.y) * 1e9, 2) << (coarse ? " (below 1 count)" : "");
      md << " | " << FormatFixed(100 * p.y_harmonics[0], 2) << " / "
         << FormatFixed(100 * p.y_harmonics[1], 2) << " / "
         << FormatFixed(100 * p.y_harmonics[2], 2) << " |\n";
      sm.x.push_back(p.frequency_hz), sm.y.push_back(Db(p.S));
      tm.x.push_back(p.frequency_hz), tm.y.push_back(Db(p.T));
      sp.x.push_back(p.frequency_hz), sp.y.push_back(Deg(p.S));
      tp.x.push_back(p.frequency_hz), tp.y.push_back(Deg(p.T));
    }
    if (points.empty()) md << "\nNo line was measured completely in this run (make it longer).\n";
    if (predicted && !points.empty()) {
      plot::Series s{"|S| DF prediction", {}, {}}, t{"|T| DF prediction", {}, {}},
          sa{"arg S DF prediction", {}, {}}, ta{"arg T DF prediction", {}, {}};
      const double f0 = points.front().frequency_hz / 2, f1 = points.back().frequency_hz * 2;
      for (int i = 0; i <= 300; ++i) {
        const double f = f0 * std::pow(f1 / f0, i / 300.0);
        const Complex l = predicted(crone::HzToRadS(f));
        s.x.push_back(f), s.y.push_back(Db(1.0 / (1.0 + l)));
        t.x.push_back(f), t.y.push_back(Db(l / (1.0 + l)));
        sa.x.push_back(f), sa.y.push_back(Deg(1.0 / (1.0 + l)));
        ta.x.push_back(f), ta.y.push_back(Deg(l / (1.0 + l)));
      }
      fig.panels[0].series = {s, t, sm, tm};
      fig.panels[1].series = {sa, ta, sp, tp};
      plot::Render(fig, out / "identification.svg");
      md << "\n![identification](identification.svg)\n";
    }
    if (below_lsb > 0) {
      md << "\n"
         << below_lsb << " line(s) moved the stage by less than one encoder count ("
         << FormatNumber(lsb * 1e9)
         << " nm): their y is mostly quantisation, so T, L and the harmonics there are not "
            "measurements "
            "(S, which is dominated by n, still is). A larger amplitude at those frequencies fixes "
            "it.\n";
    }
    md << "\nThe harmonics of y are the reset's nonlinearity at each line (zero for a linear "
          "loop); the "
          "describing function neglects them, which is where measured and predicted S and T "
          "part.\n";
  } else {
    md << "No identification in this run (no frequency_identifier, or its plan file is missing).\n";
  }
  io::WriteFileAtomically(out / "report.md", md.str());
  io::WriteFileAtomically(out / "report.json", j.dump(2) + "\n");
  std::cout << "report: " << fs::absolute(out / "report.md").string() << "\n";
  return kOk;
}

}  // namespace

void AddReportCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<ReportOptions>();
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

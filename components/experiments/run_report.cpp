#include "experiments/run_report.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "common/format.hpp"
#include "experiments/figures.hpp"
#include "io/json_util.hpp"
#include "io/record.hpp"
#include "io/strict_yaml.hpp"
#include "registry/registry.hpp"
#include "studies/identification.hpp"
#include "studies/in_process_loop.hpp"

namespace crest::experiments {

namespace fs = std::filesystem;
using crone::Complex;

namespace {

// What every section reads and writes.
struct Report {
  Report(const RunReportRequest& request_, runtime::DeploySpec spec_, fs::path out_)
      : request(request_), spec(std::move(spec_)), out(std::move(out_)) {}
  const RunReportRequest& request;
  runtime::DeploySpec spec;
  fs::path out;
  std::vector<crone::LoopSample> record;
  std::ostringstream md;
  nlohmann::json j;  // the same figures for scripts: report.json
};

void Overview(Report& r) {
  const double fs_hz = r.spec.sample_rate_hz;
  nlohmann::json launch;
  try {
    launch = io::ParseJson(ReadTextFile(r.request.run_dir / "launch.json"),
                           (r.request.run_dir / "launch.json").string());
  } catch (const InvalidSpec&) {  // none, or not the launcher's: the report says it is missing
  }
  r.md << "# crest run report: " << r.spec.name << "\n\n";
  r.md << "Deployment `" << r.request.deploy.string() << "`, mode "
       << transport::ToString(r.spec.mode) << ", " << FormatNumber(fs_hz) << " Hz, "
       << r.record.size() << " samples ("
       << FormatNumber(static_cast<double>(r.record.size()) / fs_hz) << " s).\n\n";
  r.md << "| process | host | bus | components |\n|---|---|---|---|\n";
  for (const auto& h : r.spec.hosts)
    for (const auto& p : h.processes) {
      std::string list;
      for (const auto& c : p.components) list += (list.empty() ? "" : ", ") + c;
      r.md << "| " << p.name << " | " << h.name << " | " << p.bus << " | " << list << " |\n";
    }
  if (!launch.is_object()) return;
  r.md << "\ncrest launch: " << launch.value("recorded", 0) << " samples recorded in "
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

// The record against crest simulate of the same deployment: "" when identical, else where not.
std::string CompareWithSimulate(const Report& r, uint64_t* compared) {
  const studies::LoopSetup setup = studies::SetupFromDeploy(r.spec);
  std::vector<studies::LiveUpdate> u;
  if (!r.request.update.empty())
    u.push_back(studies::ParseLiveUpdate(r.request.update, setup.controller, setup.sample_rate_hz));
  std::string difference;
  size_t i = 0;
  const double fs_hz = r.spec.sample_rate_hz;
  studies::SimulateLoop(
      setup, r.record.size(), u, false, [&](std::span<const crone::LoopSample> block) {
        for (const crone::LoopSample& s : block) {
          if (difference.empty() && io::RecordRow(s, fs_hz) != io::RecordRow(r.record[i], fs_hz))
            difference = "first difference at sample " + std::to_string(s.k);
          ++i;
        }
      });
  *compared = i;
  return difference;
}

void DeterminismSection(Report& r) {
  r.md << "\n## 1. Distributed run against crest simulate\n\n";
  if (!r.spec.params.count("plant_emulator")) {
    r.md << "Not compared: the deployment has no plant emulator (a hardware run).\n";
    return;
  }
  uint64_t compared = 0;
  const std::string diff = CompareWithSimulate(r, &compared);
  r.j["identical_to_simulate"] = diff.empty();
  r.j["compared_samples"] = compared;
  r.md << (diff.empty() ? "**Identical.** Every one of the " + std::to_string(compared) +
                              " recorded samples (k, r, y, n, e, u, reset, to 17 digits) equals "
                              "what `crest simulate` computes for the same deployment in one "
                              "process."
                        : "**Different:** " + diff +
                              ". The processes did not compute what one process computes.")
       << "\n";
}

std::string ReferenceDescription(const components::ReferenceParams& ref, double burst_s) {
  const std::string what = ref.kind == components::ReferenceKind::kSine
                               ? "sine of " + FormatNumber(ref.amplitude_m * 1e6) + " um at " +
                                     FormatNumber(ref.frequency_hz) + " Hz"
                           : ref.kind == components::ReferenceKind::kStep
                               ? "step of " + FormatNumber(ref.amplitude_m * 1e6) + " um"
                               : "constant";
  return "Reference: " + what + " for " + FormatNumber(burst_s) + " s.\n\n";
}

void TrackingSection(Report& r, const components::ControllerParams& cp) {
  const double fs_hz = r.spec.sample_rate_hz;
  const double burst_s = cp.reference.kind == components::ReferenceKind::kNone ? 0.0
                         : cp.reference.duration_s > 0.0
                             ? cp.reference.duration_s
                             : static_cast<double>(r.record.size()) / fs_hz;
  r.md << "\n## 2. Tracking\n\n";
  if (!(burst_s > 0.0)) {
    r.md << "No reference in this run.\n";
    return;
  }
  double sum2 = 0.0, max_e = 0.0, max_u = 0.0;
  uint64_t n = 0, resets = 0;
  plot::Figure fig{
      "Tracking: reference, position, error and control input", "time (s)", false, {}, 900, 250};
  fig.panels = {{"position (um)", {{"r", {}, {}}, {"y", {}, {}}}},
                {"r - y (nm)", {{"error", {}, {}}}},
                {"u", {{"u", {}, {}}}}};
  for (const crone::LoopSample& s : r.record) {
    const double t = static_cast<double>(s.k) / fs_hz;
    if (t > burst_s + 0.05) break;
    if (t <= burst_s) {
      sum2 += (s.r - s.y) * (s.r - s.y);
      max_e = std::max(max_e, std::abs(s.r - s.y));
      max_u = std::max(max_u, std::abs(s.u));
      resets += s.reset;
      ++n;
    }
    const double values[] = {s.r * 1e6, s.y * 1e6, (s.r - s.y) * 1e9, s.u};
    plot::Series* series[] = {&fig.panels[0].series[0], &fig.panels[0].series[1],
                              &fig.panels[1].series[0], &fig.panels[2].series[0]};
    for (size_t i = 0; i < 4; ++i) series[i]->x.push_back(t), series[i]->y.push_back(values[i]);
  }
  plot::Render(fig, r.out / "tracking.svg");
  const double rms = std::sqrt(sum2 / static_cast<double>(n));
  r.j["tracking"] = {
      {"duration_s", burst_s}, {"rms_error_nm", rms * 1e9}, {"max_error_nm", max_e * 1e9},
      {"max_abs_u", max_u},    {"resets", resets},          {"samples", n}};
  r.md << ReferenceDescription(cp.reference, burst_s)
       << "| rms error | max error | max abs u | resets |\n|---|---|---|---|\n"
       << "| " << FormatFixed(rms * 1e9, 2) << " nm | " << FormatFixed(max_e * 1e9, 1) << " nm | "
       << FormatFixed(max_u, 4) << " | " << resets << " of " << n << " samples |\n\n"
       << "![tracking](tracking.svg)\n\n"
       << "The error includes the encoder's quantisation (the emulator's counts are floor(y / "
          "resolution)): with a 10 nm encoder it cannot fall much below a few nm rms. The reset "
          "flag fires at every sign change of the error, so near zero error it fires on most "
          "samples.\n";
}

// One line of the identification table, and its point in report.json. Returns whether the line
// moved the stage by less than one encoder count.
// deg: the phases of S, T and L unwrapped along the lines.
bool IdentificationRow(Report& r, const crone::SteppedSinePoint& p,
                       const std::array<double, 3>& deg, const PredictedLoopFn& predicted,
                       double lsb) {
  r.md << "| " << FormatNumber(p.frequency_hz) << " | " << FormatFixed(Db(p.S), 2) << " | "
       << FormatFixed(deg[0], 1) << " | " << FormatFixed(Db(p.T), 2) << " | "
       << FormatFixed(deg[1], 1) << " | " << FormatFixed(Db(p.L), 2) << " | "
       << FormatFixed(deg[2], 1) << " | ";
  const bool coarse = std::abs(p.y) < lsb;
  nlohmann::json point = {{"frequency_hz", p.frequency_hz},
                          {"s_db", Db(p.S)},
                          {"s_deg", deg[0]},
                          {"t_db", Db(p.T)},
                          {"t_deg", deg[1]},
                          {"l_db", Db(p.L)},
                          {"l_deg", deg[2]},
                          {"y_amplitude_m", std::abs(p.y)},
                          {"below_one_count", coarse},
                          {"y_harmonics_db_3_5_7", HarmonicsDbJson(p.y_harmonics)}};
  // Not predicted: no plant to predict with, or a line outside the measured plant's data.
  const Complex l =
      predicted ? predicted(crone::HzToRadS(p.frequency_hz)) : Complex(std::nan(""), 0.0);
  if (std::isfinite(std::abs(l))) {
    point["predicted_s_db"] = Db(1.0 / (1.0 + l));
    point["predicted_t_db"] = Db(l / (1.0 + l));
    r.md << FormatFixed(Db(1.0 / (1.0 + l)), 2) << " / " << FormatFixed(Db(l / (1.0 + l)), 2);
  } else {
    r.md << "-";
  }
  r.j["identification"].push_back(point);
  r.md << " | " << FormatFixed(std::abs(p.y) * 1e9, 2) << (coarse ? " (below 1 count)" : "")
       << " | " << HarmonicText(p.y_harmonics[0]) << " / " << HarmonicText(p.y_harmonics[1])
       << " / " << HarmonicText(p.y_harmonics[2]) << " |\n";
  return coarse;
}

void IdentificationSection(Report& r, const components::ControllerParams& cp) {
  r.md << "\n## 3. Stepped-sine identification\n\n";
  fs::path plan_file;
  if (r.spec.params.count("frequency_identifier")) {
    const components::IdentifierParams ip =
        components::LoadIdentifierParams(r.spec.params.at("frequency_identifier"));
    plan_file = r.request.run_dir / (fs::path(ip.output).stem().string() + "_plan.json");
  }
  if (plan_file.empty() || !fs::exists(plan_file)) {
    r.md << "No identification in this run (no frequency_identifier, or its plan file is "
            "missing).\n";
    return;
  }
  const auto points = crone::EstimateSteppedSine(r.record, studies::ReadPlan(plan_file));
  PredictedLoopFn predicted;
  try {
    predicted = studies::PredictedLoop(cp.controller);
  } catch (const InvalidSpec&) {  // no prediction for this controller: measured points only
  }
  r.md << "The excitation n is added at the sensor; on each line's fundamental T = -Y/N, S = "
          "(Y+N)/N and L = T/S, from exact DFT bins over whole measurement periods (the "
          "describing function of the reset loop). Prediction: the controller file's loop as it "
          "runs (crone::SampledLoop: its discretised sections, the zero-order hold, the latency "
          "budget and the plant's delay; the resets by the describing function of its reset part "
          "over its base), S = 1/(1+L), T = L/(1+L).\n\n";
  // T comes from y, which the encoder quantises: below one count its fundamental is mostly
  // quantisation error and the T (and L) of that line mean little.
  const double lsb =
      r.spec.params.count("plant_emulator")
          ? components::LoadEmulatorParams(r.spec.params.at("plant_emulator")).encoder_resolution_m
          : 0.0;
  r.md << "| f (Hz) | abs S (dB) | arg S (deg) | abs T (dB) | arg T (deg) | abs L (dB) | arg L "
          "(deg) | predicted abs S / abs T (dB) | y amplitude (nm) | y harmonics 3/5/7 (dB re "
          "fundamental) |\n|---|---|---|---|---|---|---|---|---|---|\n";
  int below_lsb = 0;
  std::vector<crone::Complex> s, t, l;
  for (const auto& p : points) s.push_back(p.S), t.push_back(p.T), l.push_back(p.L);
  const std::vector<double> arg_s = crone::UnwrappedPhase(s), arg_t = crone::UnwrappedPhase(t),
                            arg_l = crone::UnwrappedPhase(l);
  for (size_t i = 0; i < points.size(); ++i) {
    const std::array<double, 3> deg = {crone::RadToDeg(arg_s[i]), crone::RadToDeg(arg_t[i]),
                                       crone::RadToDeg(arg_l[i])};
    below_lsb += IdentificationRow(r, points[i], deg, predicted, lsb);
  }
  if (points.empty()) r.md << "\nNo line was measured completely in this run (make it longer).\n";
  if (predicted && !points.empty()) {
    Draw(FrequencyResponseFigure("Stepped-sine S and T (points) against the DF prediction (lines)",
                                 points, predicted, false, points.front().frequency_hz / 2,
                                 points.back().frequency_hz * 2, " measured", " DF prediction"),
         r.out / "identification.svg", false);
    r.md << "\n![identification](identification.svg)\n";
  }
  if (below_lsb > 0) {
    r.md << "\n"
         << below_lsb << " line(s) moved the stage by less than one encoder count ("
         << FormatNumber(lsb * 1e9)
         << " nm): their y is mostly quantisation, so T, L and the harmonics there are not "
            "measurements (S, which is dominated by n, still is). A larger amplitude at those "
            "frequencies fixes it.\n";
  }
  r.md << "\nThe harmonics of y are the reset's nonlinearity at each line (zero for a linear "
          "loop); the describing function neglects them, which is where measured and predicted S "
          "and T part.\n";
}

}  // namespace

fs::path WriteRunReport(const RunReportRequest& request) {
  Report r{request, runtime::LoadDeploy(request.deploy, components::CrestCatalog()),
           request.out.empty() ? request.run_dir : request.out};
  fs::create_directories(r.out);
  r.record = io::ReadRecord(request.run_dir / "loop.csv");
  if (r.record.empty())
    throw InvalidSpec((request.run_dir / "loop.csv").string() + ": the record is empty");
  r.j["deploy"] = request.deploy.string();
  r.j["samples"] = r.record.size();
  Overview(r);
  DeterminismSection(r);
  const components::ControllerParams cp = components::LoadControllerParams(
      r.spec.params.at("reset_controller"), r.spec.sample_rate_hz, r.spec.latency_budget_samples);
  TrackingSection(r, cp);
  IdentificationSection(r, cp);
  io::WriteFileAtomically(r.out / "report.md", r.md.str());
  io::WriteFileAtomically(r.out / "report.json", r.j.dump(2) + "\n");
  return r.out / "report.md";
}

}  // namespace crest::experiments

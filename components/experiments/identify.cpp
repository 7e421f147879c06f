#include "experiments/identify.hpp"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <optional>
#include <sstream>

#include "actuator_output/actuator_params.hpp"
#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "common/format.hpp"
#include "common/limits.hpp"
#include "crone/sim/discrete_controller.hpp"
#include "experiments/figures.hpp"
#include "io/design_report.hpp"
#include "io/record.hpp"
#include "io/strict_yaml.hpp"
#include "registry/launch.hpp"
#include "registry/registry.hpp"
#include "runtime/deploy.hpp"
#include "studies/identification.hpp"
#include "studies/in_process_loop.hpp"

namespace crest::experiments {

namespace fs = std::filesystem;
using crone::Complex;

namespace {

// The preset, then every option on its own.
void CheckRequest(IdentifyRequest& o) {
  if (o.preset == "paper") {
    // The paper's identification: a sweep from 0.1 Hz to 2.5 kHz, target time 120 s, 480 s in all.
    o.method = "sweep", o.f_min_hz = 0.1, o.f_max_hz = 2500.0, o.sweep_s = 120.0, o.periods = 4,
    o.discard_periods = 0;
  } else if (!o.preset.empty()) {
    throw InvalidSpec("--preset " + o.preset + ": the one preset is paper");
  }
  if (o.method != "stepped" && o.method != "multisine" && o.method != "sweep")
    throw InvalidSpec("--method " + o.method + ": stepped, sweep or multisine");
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
  if (o.amplitude_auto && o.method != "stepped")
    throw InvalidSpec(
        "--amplitude-m auto: for --method stepped only (the lines of a multisine or "
        "sweep share one amplitude)");
  if (o.cycles < 1) throw InvalidSpec("--cycles " + std::to_string(o.cycles) + ": at least 1");
  if (!(o.settle_s >= 0.0))
    throw InvalidSpec("--settle-s " + FormatNumber(o.settle_s) + ": must be >= 0");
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
}

// The loop to identify: a lockstep deployment with an identifier that the controller listens to,
// or a design config's loop.
struct Loop {
  std::optional<runtime::DeploySpec> spec;
  studies::LoopSetup setup;
  // Where the plant model of the checks before the run and of the prediction comes from
  // (studies::SetupOfStage); a deployment without an emulator runs only through its processes.
  std::string model_from;
  bool emulated = true;
};

Loop LoadLoop(const std::string& file) {
  Loop loop;
  if (!io::LoadYamlFile(file, io::Source{file})["hosts"].IsDefined()) {
    loop.setup = studies::SetupFromDesign(file);
    return loop;
  }
  loop.spec = runtime::LoadDeploy(file, components::CrestCatalog());
  // crest launch's checks before any process starts (components::CheckDeployment), for an
  // in-process identification of the deployment too: the same refusal, message and exit code.
  components::CheckDeployment(*loop.spec, false);
  loop.setup = studies::SetupOfStage(*loop.spec, &loop.model_from);
  loop.emulated = loop.spec->params.count("plant_emulator") > 0;
  if (!loop.spec->params.count("frequency_identifier"))
    throw InvalidSpec(file + ": the deployment has no frequency_identifier");
  if (!loop.setup.controller.excitation_from_identifier) {
    throw InvalidSpec(
        loop.spec->params.at("reset_controller").string() +
        ": excitation_from_identifier is false: the controller would not inject the excitation");
  }
  return loop;
}

// The identifier's parameters: the deployment's (or the defaults) with the request's excitation.
components::IdentifierParams IdentifierFor(const IdentifyRequest& o,
                                           const studies::LoopSetup& setup) {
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
  p.start_s = o.start_s >= 0.0 ? o.start_s
              : setup.controller.reference.duration_s > 0.0
                  ? setup.controller.reference.duration_s + 0.05
                  : 0.0;
  p.output = "identifier_raw.csv";
  return p;
}

// The identification through the deployment's processes: crest launch with this identifier.
// A run whose drive came within 5 % of the actuator's limit while a line was measured took more
// excitation than the stage can: the line is not a measurement of the linear loop. Fails naming
// the line, the sample and the drive (the run's files are kept).
constexpr const char* kOverdriveAdvice =
    ": more excitation than the stage takes; lower --amplitude-m (the run's files are kept)";

void CheckDriveDuringLines(const std::vector<crone::LoopSample>& record,
                           const std::vector<crone::PlanLine>& lines, double limit) {
  if (record.empty()) return;
  const uint64_t first = record.front().k;
  for (const crone::PlanLine& line : lines) {
    for (uint64_t k = line.measure_start_k; k < line.measure_start_k + line.measure_samples; ++k) {
      if (k < first || k - first >= record.size()) break;
      if (const std::string over = crone::Overdrive(lines, k, record[k - first].u, limit);
          !over.empty())
        throw std::runtime_error(over + kOverdriveAdvice);
    }
  }
}

// The lines measured through the deployment's processes, in lockstep or on the wall clock; with
// the stage's record of what it applied (emulator_record.csv, or a clocked DAC's dac_record.csv),
// stage_plant gets the plant as the stage saw it (crone::EstimatePlantFromStage), one per point.
std::vector<crone::SteppedSinePoint> IdentifyDistributed(const IdentifyRequest& o,
                                                         const runtime::DeploySpec& spec,
                                                         const components::IdentifierParams& p,
                                                         double drive_limit, nlohmann::json& j,
                                                         std::vector<Complex>* stage_plant) {
  // The component makes its plan from the parameter file written here, with the same function.
  const double fs = spec.sample_rate_hz;
  const messages::ExcitationPlan plan = components::ExcitationPlanFor(p, fs, 1);
  const crone::Excitation e(plan, fs);
  j["run"] = "distributed";
  j["mode"] = spec.mode == transport::Mode::kLockstep ? "lockstep" : "realtime";
  j["excitation_s"] = static_cast<double>(e.end_k() - plan.start_k) / fs;
  const fs::path params = fs::absolute(o.out / "identifier.yaml");
  // On the wall clock the identifier stops the excitation itself when the drive nears the limit.
  components::IdentifierParams with_stop = p;
  with_stop.drive_limit = drive_limit;
  io::WriteFileAtomically(params, components::IdentifierParamsYaml(with_stop));
  components::LaunchArgs run;
  run.deploy = o.file;
  run.params = "frequency_identifier=" + params.string();
  // On the wall clock the stage records the drive of ticks 0 .. samples - 2 (the last sample has no
  // tick after it): one sample more, so that the last line's drive is in the record too.
  const uint64_t samples = e.end_k() + (spec.mode == transport::Mode::kRealtime ? 1 : 0);
  run.duration_s = static_cast<double>(samples) / fs;
  run.run_dir = o.out;
  run.record = o.out / "loop.csv";
  run.bus = o.bus;
  run.domain = o.domain;
  run.force = o.force;
  components::LaunchAndWait(run, o.launch_progress);
  const std::vector<crone::LoopSample> record = io::ReadRecord(o.out / "loop.csv");
  CheckDriveDuringLines(record, crone::PlanLines(e, plan), drive_limit);
  std::vector<crone::SteppedSinePoint> points =
      crone::EstimatePlan(record, plan, fs, o.estimator == "welch");
  // A realtime stage keeps a record of what it applied (lockstep has none: there every command is
  // applied at its tick, and the plant comes from the loop, L / C).
  const bool has_stage_record =
      fs::exists(o.out / "emulator_record.csv") || fs::exists(o.out / "dac_record.csv");
  if (stage_plant && has_stage_record && o.estimator != "welch") {
    const fs::path stage = studies::StageRecordIn(o.out);
    *stage_plant = crone::EstimatePlantFromStage(record, studies::LoadStageReplay(stage).commands,
                                                 crone::PlanLines(e, plan));
    j["stage_record"] = stage.string();
  }
  return points;
}

double FiniteOr(double v, double otherwise) { return std::isfinite(v) ? v : otherwise; }

nlohmann::json QualityJson(const crone::LineQuality& q) {
  auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  return {{"y_counts", number(q.y_counts)},
          {"u_steps", number(q.u_steps)},
          {"distortion_db_2f_3f", {number(q.distortion_db[0]), number(q.distortion_db[1])}},
          {"snr_db", number(q.snr_db)},
          {"good", q.good()},
          {"reason", q.good() ? nlohmann::json() : nlohmann::json(q.reason)}};
}

// Each line against crone::LineQualityLimits: the encoder step is what one count of the position
// the controller sees is, the DAC step the actuator's (none without quantisation). Under a
// resetting controller the harmonics are the resets' own (and the plant, from the stage's record,
// is the fundamental of y over that of the applied drive, which they do not touch): distortion is
// judged for a linear controller only.
std::vector<crone::LineQuality> AssessLines(const std::vector<crone::SteppedSinePoint>& points,
                                            const studies::LoopSetup& setup) {
  const components::ActuatorParams& a = setup.actuator;
  const double dac_step = a.dac_bits == 0 ? 0.0 : 2.0 * a.dac_range / std::ldexp(1.0, a.dac_bits);
  const crone::DiscreteController& c = setup.controller.controller.controller;
  crone::LineQualityLimits limits;
  if (c.Resets()) limits.max_distortion_db = INFINITY;
  std::vector<crone::LineQuality> quality;
  for (const auto& p : points)
    quality.push_back(crone::AssessLine(p, setup.encoder.resolution_m, dac_step, limits));
  return quality;
}

// Runs the lines of p on the loop: through the deployment's processes, or in this process.
std::vector<crone::SteppedSinePoint> RunLines(const IdentifyRequest& o, const Loop& loop,
                                              const components::IdentifierParams& p,
                                              nlohmann::json& j,
                                              std::vector<Complex>* stage_plant = nullptr) {
  if (loop.spec && !o.in_process)
    return IdentifyDistributed(o, *loop.spec, p, loop.setup.actuator.limit, j, stage_plant);
  const studies::Identification id =
      studies::IdentifyInProcess(loop.setup, p, o.estimator == "welch", o.progress);
  j["run"] = "in-process";
  j["excitation_s"] = id.excitation_s;
  return id.points;
}

// What --amplitude-m auto aims each line at: four times crone::LineQualityLimits::min_counts.
constexpr double kAutoCounts = 8.0;

// --amplitude-m auto (IdentifyRequest::amplitude_auto): a pre-scan of the same lines at
// o.amplitude_m, two periods each, into out/prescan; then each line's amplitude is the one that
// gives kAutoCounts encoder counts of y and DAC steps of the drive (the responses scale with the
// amplitude: the loop is linear), at most what keeps the drive within half the actuator's limit
// and y within a tenth of the supervisor's travel. A line measured below 0.05 counts at the
// pre-scan is scaled as if it had 0.05 (one more pre-scan would refine it; its quality is still
// judged after the run). Sets p.amplitude_m (the largest) and p.amplitude_scales.
void ChooseAmplitudes(const IdentifyRequest& o, const Loop& loop, components::IdentifierParams& p,
                      nlohmann::json& j) {
  IdentifyRequest pre = o;
  pre.cycles = 2;
  pre.out = o.out / "prescan";
  pre.progress = {};
  fs::create_directories(pre.out);
  components::IdentifierParams pp = IdentifierFor(pre, loop.setup);
  nlohmann::json pj;
  const std::vector<crone::SteppedSinePoint> points = RunLines(pre, loop, pp, pj);
  if (points.size() != p.frequencies_hz.size())
    throw InvalidSpec("--amplitude-m auto: the pre-scan measured " + std::to_string(points.size()) +
                      " of " + std::to_string(p.frequencies_hz.size()) + " lines");
  const std::vector<crone::LineQuality> quality = AssessLines(points, loop.setup);
  const double a0 = pp.amplitude_m;
  const double limit = loop.setup.actuator.limit, travel = loop.setup.controller.travel_m;
  std::vector<double> amplitudes;
  j["amplitude_auto"] = nlohmann::json::array();
  for (size_t i = 0; i < points.size(); ++i) {
    const crone::LineQuality& q = quality[i];
    double want = a0 * kAutoCounts / std::max(q.y_counts, 0.05);
    if (std::isfinite(q.u_steps))
      want = std::max(want, a0 * kAutoCounts / std::max(q.u_steps, 0.05));
    const double drive_cap = 0.5 * limit * a0 / std::max(std::abs(points[i].u), 1e-300);
    const double travel_cap = 0.1 * travel * a0 / std::max(std::abs(points[i].y), 1e-300);
    double a = std::min({want, drive_cap, travel_cap, kMaxTravelM});
    const char* by = a == want ? "counts" : a == drive_cap ? "drive limit" : "travel";
    amplitudes.push_back(a);
    j["amplitude_auto"].push_back(
        {{"frequency_hz", points[i].frequency_hz},
         {"amplitude_m", a},
         {"set_by", by},
         {"prescan_y_counts", q.y_counts},
         {"prescan_u_steps",
          std::isfinite(q.u_steps) ? nlohmann::json(q.u_steps) : nlohmann::json()}});
  }
  p.amplitude_m = *std::max_element(amplitudes.begin(), amplitudes.end());
  p.amplitude_scales.clear();
  for (double a : amplitudes) p.amplitude_scales.push_back(a / p.amplitude_m);
}

// plant.csv: the plant as the loop's controller sees it, P = T/(C S) = L/C with C the known
// discrete controller's response (a linear controller only: a reset controller has no response of
// its own to divide by), in the columns crest design reads (hz, magnitude_db, phase_deg unwrapped
// from the first line, coherence). Every line is kept; a line of low coherence says so in its
// column. Returns the file, or why there is none.
std::string WritePlantResponse(const IdentifyRequest& o,
                               const std::vector<crone::SteppedSinePoint>& points,
                               const std::vector<crone::LineQuality>& quality,
                               const crone::DiscreteController& controller,
                               const std::vector<Complex>& stage_plant) {
  const bool from_stage = stage_plant.size() == points.size();
  if (!from_stage && controller.Resets()) {
    return "no plant.csv: the loop resets (p = " + FormatNumber(controller.p) +
           "), and P = T/(C S) needs a linear controller (identify with p = 1)";
  }
  std::ostringstream csv;
  csv << "hz,magnitude_db,phase_deg,coherence,y_counts,u_steps,snr_db\n" << std::setprecision(12);
  double phase = 0.0;
  bool first = true;
  for (size_t i = 0; i < points.size(); ++i) {
    const crone::SteppedSinePoint& p = points[i];
    const Complex plant =
        from_stage ? stage_plant[i]
                   : p.L / crone::LinearResponse(controller, crone::HzToRadS(p.frequency_hz));
    // A line that fails its quality checks is left out (identification.json says why).
    if (!quality[i].good() || !std::isfinite(std::abs(plant)) || std::abs(plant) == 0.0) continue;
    const double arg = std::arg(plant);
    phase = first ? arg : phase + crone::WrapPi(arg - phase);
    first = false;
    csv << p.frequency_hz << "," << Db(plant) << "," << crone::RadToDeg(phase) << "," << p.coherence
        << "," << quality[i].y_counts << "," << FiniteOr(quality[i].u_steps, -1.0) << ","
        << FiniteOr(quality[i].snr_db, -1.0) << "\n";
  }
  io::WriteFileAtomically(o.out / "plant.csv", csv.str());
  return (o.out / "plant.csv").string();
}

// identification.csv, the points of identification.json and the figure.
void WriteOutputs(const IdentifyRequest& o, const std::vector<crone::SteppedSinePoint>& points,
                  const std::vector<crone::LineQuality>& quality, const PredictedLoopFn& predicted,
                  nlohmann::json& j) {
  std::ostringstream csv;
  csv << "f_hz,abs_s_db,arg_s_deg,abs_t_db,arg_t_deg,abs_l_db,arg_l_deg,coherence,h3_db,h5_db,"
         "h7_db,y_counts,u_steps,d2_db,d3_db,snr_db,good\n"
      << std::setprecision(10);
  j["points"] = nlohmann::json::array();
  // Phases unwrapped along the lines (in frequency order), each from its first line's arg.
  std::vector<Complex> s_values, t_values, l_values;
  for (const auto& p : points)
    s_values.push_back(p.S), t_values.push_back(p.T), l_values.push_back(p.L);
  const std::vector<double> arg_s = crone::UnwrappedPhase(s_values),
                            arg_t = crone::UnwrappedPhase(t_values),
                            arg_l = crone::UnwrappedPhase(l_values);
  for (size_t i = 0; i < points.size(); ++i) {
    const crone::SteppedSinePoint& p = points[i];
    csv << p.frequency_hz << "," << Db(p.S) << "," << crone::RadToDeg(arg_s[i]) << "," << Db(p.T)
        << "," << crone::RadToDeg(arg_t[i]) << "," << Db(p.L) << "," << crone::RadToDeg(arg_l[i])
        << "," << p.coherence << "," << crone::HarmonicDb(p.y_harmonics[0]) << ","
        << crone::HarmonicDb(p.y_harmonics[1]) << "," << crone::HarmonicDb(p.y_harmonics[2]) << ","
        << quality[i].y_counts << "," << quality[i].u_steps << "," << quality[i].distortion_db[0]
        << "," << quality[i].distortion_db[1] << "," << quality[i].snr_db << ","
        << (quality[i].good() ? 1 : 0) << "\n";
    nlohmann::json point = {{"frequency_hz", p.frequency_hz},
                            {"s", {p.S.real(), p.S.imag()}},
                            {"t", {p.T.real(), p.T.imag()}},
                            {"l", {p.L.real(), p.L.imag()}},
                            {"s_db", Db(p.S)},
                            {"t_db", Db(p.T)},
                            {"l_db", Db(p.L)},
                            {"l_deg", crone::RadToDeg(arg_l[i])},
                            {"coherence", p.coherence},
                            {"y_harmonics_db_3_5_7", HarmonicsDbJson(p.y_harmonics)},
                            {"quality", QualityJson(quality[i])}};
    if (predicted) {
      const Complex l = predicted(crone::HzToRadS(p.frequency_hz));
      point["predicted_s_db"] = Db(1.0 / (1.0 + l));
      point["predicted_t_db"] = Db(l / (1.0 + l));
    }
    j["points"].push_back(point);
  }
  io::WriteFileAtomically(o.out / "identification.csv", csv.str());
  if (points.size() < 2) return;
  Draw(FrequencyResponseFigure(
           "Stepped-sine S, T and L (points) against the describing-function prediction (lines)",
           points, predicted, true, points.front().frequency_hz, points.back().frequency_hz,
           " measured", " DF"),
       o.out / "identification.svg", o.png);
}

// The margins the controller file predicts for the loop as it runs, over the band of the lines
// (inside the measured plant's data, below Nyquist): what the measured margins are compared with.
void PredictMargins(const io::ControllerFile& file, IdentifyOutcome& outcome, nlohmann::json& j) {
  j["predicted"] = nullptr;
  if (outcome.points.size() < 2) return;
  const auto predicted =
      studies::PredictMargins(file, crone::HzToRadS(outcome.points.front().frequency_hz),
                              crone::HzToRadS(outcome.points.back().frequency_hz));
  if (predicted) outcome.predicted_margins = predicted->margins;
  j["predicted"] = studies::PredictedMarginsJson(predicted);
}

}  // namespace

IdentifyOutcome Identify(IdentifyRequest o) {
  CheckRequest(o);
  const Loop loop = LoadLoop(o.file);
  if (o.in_process && !loop.emulated)
    throw InvalidSpec(o.file +
                      ": --in-process runs the loop with the plant emulator, and this deployment "
                      "has none (a stage through drivers): identify it through its processes");
  components::IdentifierParams p = IdentifierFor(o, loop.setup);
  studies::CheckExcitation(loop.setup, p);
  fs::create_directories(o.out);
  IdentifyOutcome outcome;
  nlohmann::json& j = outcome.summary;
  j = {{"source", o.file}, {"method", o.method}, {"warnings", nlohmann::json::array()}};
  if (!loop.model_from.empty()) j["model_from"] = loop.model_from;
  const crone::DiscreteController& dc = loop.setup.controller.controller.controller;
  if (o.method == "multisine" && dc.Resets()) {
    j["warnings"].push_back(
        "the loop resets (p = " + FormatNumber(dc.p) +
        "): a multisine's harmonics land on other lines, so "
        "its S and T are not the describing function; use --method stepped for a reset loop");
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (o.amplitude_auto) ChooseAmplitudes(o, loop, p, j);
  studies::CheckExcitation(loop.setup, p);
  std::vector<Complex> stage_plant;
  outcome.points = RunLines(o, loop, p, j, &stage_plant);
  j["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  PredictedLoopFn predicted;
  try {
    predicted = studies::PredictedLoop(loop.setup.controller.controller);
  } catch (const InvalidSpec&) {  // no prediction for this controller: measured points only
  }
  std::vector<crone::LineQuality> quality = AssessLines(outcome.points, loop.setup);
  const bool from_stage = stage_plant.size() == outcome.points.size();
  for (size_t i = 0; from_stage && i < quality.size(); ++i) {
    if (!std::isfinite(std::abs(stage_plant[i])) || std::abs(stage_plant[i]) == 0.0)
      quality[i].reason += std::string(quality[i].reason.empty() ? "" : "; ") +
                           "the stage record has no drive for its whole measurement";
  }
  WriteOutputs(o, outcome.points, quality, predicted, j);
  j["dropped_lines"] = nlohmann::json::array();
  std::string dropped;
  size_t good = 0;
  for (size_t i = 0; i < quality.size(); ++i) {
    if (quality[i].good()) {
      ++good;
      continue;
    }
    j["dropped_lines"].push_back(
        {{"frequency_hz", outcome.points[i].frequency_hz}, {"reason", quality[i].reason}});
    dropped += (dropped.empty() ? "" : "; ") + FormatNumber(outcome.points[i].frequency_hz) +
               " Hz: " + quality[i].reason;
  }
  outcome.dropped = j["dropped_lines"].size();
  const bool linear = !dc.Resets() || from_stage;
  const size_t needed = std::max<size_t>(3, (quality.size() + 1) / 2);
  if (linear && good < needed) {
    // Everything measured is kept (identification.csv and .json, each line with its figures);
    // only the plant, which would rest on too few lines, is not written.
    j["plant_file"] = nullptr;
    j["plant_file_reason"] = "too few good lines: " + std::to_string(good) + " of " +
                             std::to_string(quality.size()) + " (at least " +
                             std::to_string(needed) + ")";
    io::WriteFileAtomically(o.out / "identification.json", j.dump(2) + "\n");
    throw BadData("only " + std::to_string(good) + " of " + std::to_string(quality.size()) +
                  " lines are good enough for plant.csv (at least " + std::to_string(needed) +
                  " needed); dropped " + dropped +
                  ". Raise --amplitude-m (or use --amplitude-m auto); every measured line is in " +
                  (o.out / "identification.json").string());
  }
  // Not a warning when there is none: most identifications are of the reset loop.
  const std::string plant = WritePlantResponse(o, outcome.points, quality, dc, stage_plant);
  j["plant_from"] = from_stage ? "the stage record: Y over the drive the stage applied"
                               : "the loop: L / C with the controller's known response";
  const bool written = plant.rfind("no plant.csv", 0) != 0;
  j["plant_file"] = written ? nlohmann::json(plant) : nlohmann::json();
  if (!written) j["plant_file_reason"] = plant;
  const crone::LoopMargins& m = outcome.margins = crone::MarginsFromPoints(outcome.points);
  j["crossover_hz"] = m.crossover_hz ? nlohmann::json(*m.crossover_hz) : nlohmann::json();
  j["phase_margin_deg"] =
      m.phase_margin_deg ? nlohmann::json(*m.phase_margin_deg) : nlohmann::json();
  j["modulus_margin"] = m.modulus_margin;
  PredictMargins(loop.setup.controller.controller, outcome, j);
  double min_coherence = 1.0;
  for (const auto& pt : outcome.points) min_coherence = std::min(min_coherence, pt.coherence);
  j["min_coherence"] = min_coherence;
  io::WriteFileAtomically(o.out / "identification.json", j.dump(2) + "\n");
  return outcome;
}

}  // namespace crest::experiments

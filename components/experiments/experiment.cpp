#include "experiments/experiment.hpp"

#include <algorithm>
#include <sstream>

#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "common/format.hpp"
#include "design/controller_design.hpp"
#include "experiments/figures.hpp"
#include "io/record.hpp"
#include "registry/launch.hpp"
#include "studies/identification.hpp"
#include "studies/in_process_loop.hpp"

namespace crest::experiments {

namespace fs = std::filesystem;

namespace {

const std::map<double, double> kPaperTrackingRmsNm{
    {1.0, 480.1}, {0.75, 424.5}, {0.5, 385.6}, {0.25, 353.4}, {0.0, 331.5}};
const std::map<double, double> kPaperNoiseReductionDb{{300, 2.85}, {400, 2.50}, {500, 1.90},
                                                      {600, 2.03}, {700, 0.86}, {800, 2.20},
                                                      {900, 1.84}, {1000, 3.44}};
constexpr double kPaperGamma = 0.5;

std::optional<double> Lookup(const std::map<double, double>& table, double key, double gamma) {
  if (gamma != kPaperGamma) return std::nullopt;
  const auto it = table.find(key);
  return it == table.end() ? std::nullopt : std::optional<double>(it->second);
}

std::optional<double> Deg(const std::optional<double>& rad) {
  return rad ? std::optional<double>(crone::RadToDeg(*rad)) : std::nullopt;
}

std::vector<double> Fractions(const ExperimentOptions& o, const std::vector<double>& from_study) {
  return o.p.empty() ? from_study : o.p;
}

}  // namespace

std::optional<double> PaperTrackingRmsNm(double p, double gamma) {
  return Lookup(kPaperTrackingRmsNm, p, gamma);
}
std::optional<double> PaperNoiseReductionDb(double f_hz, double gamma) {
  return Lookup(kPaperNoiseReductionDb, f_hz, gamma);
}

bool IsPapersLoop(const io::DesignConfig& c, double gamma) {
  if (gamma != kPaperGamma || c.reset.strategy != crone::ResetStrategy::kLag ||
      c.design.crossover_hz != 100.0 || c.design.phase_margin_deg != 55.0 || !c.plant.model())
    return false;
  // eq. (plant): 0.5474 / (0.5718 s^2 + 0.95 s + 146.3) e^{-2.5e-4 s}, at four frequencies.
  for (const double hz : {1.0, 10.0, 100.0, 1000.0}) {
    const crone::Complex s(0.0, crone::HzToRadS(hz));
    const crone::Complex paper =
        0.5474 / (0.5718 * s * s + 0.95 * s + 146.3) * std::exp(-2.5e-4 * s);
    if (std::abs(c.plant.Evaluate(s.imag(), true) - paper) > 1e-9 * std::abs(paper)) return false;
  }
  return true;
}

double StudyController::PredictedT(double f_hz) const {
  const crone::Complex l = loop(crone::HzToRadS(f_hz));
  return std::abs(l / (1.0 + l));
}

StudyController DesignStudyController(const io::DesignConfig& config, double gamma, double p) {
  io::DesignConfig c = config;
  c.reset.gamma = gamma;
  c.reset.p = p;
  crone::CertifyOptions certify;
  certify.frequency_domain = false;  // the controller component checks the same certificate
  const design::DesignedController d = design::DesignController(c, certify);
  StudyController k;
  k.p = p;
  k.design = d.design;
  const crone::DesignAnalysis analysis = crone::AnalyzeDesign(d.design, c.plant);
  k.pm_deg = Deg(analysis.margins.phase_margin_rad);
  const auto [w0, w1] = analysis.band_rad_s;
  k.pm_no_delay_deg = Deg(
      crone::ComputeMargins(crone::OpenLoop(d.design, c.plant, false), w0, w1).phase_margin_rad);
  k.certified = d.certificate && d.certificate->certified();
  k.why_not = d.certificate ? d.certificate->reason : d.certificate_error;
  k.loop = studies::PredictedLoop(d.file);
  return k;
}

const StudyController& ControllerFor(const std::vector<StudyController>& controllers, double p) {
  const auto it = std::find_if(controllers.begin(), controllers.end(),
                               [&](const StudyController& c) { return c.p == p; });
  if (it == controllers.end()) throw std::logic_error("no controller for p = " + FormatNumber(p));
  return *it;
}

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
  studies::CheckStudy(
      s, "crest experiment " + command + " (" + o.study.string() + " and the command line)");
  return s;
}

ExperimentRunner::ExperimentRunner(const ExperimentOptions& o, const studies::StudyConfig& study)
    : o_(o), study_(study) {
  const std::string file = o.deploy.empty() ? study.stage.string() : o.deploy.string();
  spec_ = runtime::LoadDeploy(file, components::CrestCatalog());
  if (spec_.sample_rate_hz != study.sample_rate_hz) {
    throw InvalidSpec(file + " runs at " + FormatNumber(spec_.sample_rate_hz) +
                      " Hz, the study's design " + study.design.string() + " at " +
                      FormatNumber(study.sample_rate_hz) + " Hz");
  }
  if (distributed() && spec_.mode != transport::Mode::kLockstep)
    throw InvalidSpec(file + ": crest experiment runs lockstep deployments (its mode is realtime)");
  if (!spec_.params.count("reset_controller"))
    throw InvalidSpec(file + ": the deployment has no reset_controller");
}

std::string ExperimentRunner::where() const {
  return distributed()
             ? "through the processes of " + o_.deploy.string() + " (crest launch, lockstep)"
             : "in one process on " + study_.stage.string();
}

std::vector<crone::LoopSample> ExperimentRunner::Run(const fs::path& dir,
                                                     std::map<std::string, fs::path> params,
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
    r.force = o_.force;
    components::LaunchAndWait(r, o_.progress);
    return io::ReadRecord(record);
  }
  runtime::DeploySpec spec = spec_;
  runtime::OverrideParams(spec, overrides);
  const studies::LoopSetup setup = studies::SetupFromDeploy(spec);
  std::vector<crone::LoopSample> out;
  out.reserve(samples);
  io::RecordWriter writer(record, spec.sample_rate_hz, o_.force);
  studies::SimulateLoop(setup, samples, {}, o_.allow_uncertified,
                        [&](std::span<const crone::LoopSample> block) {
                          for (const crone::LoopSample& s : block)
                            writer.Write(s), out.push_back(s);
                        });
  writer.Commit();
  return out;
}

std::string StudyHeader(const ExperimentOptions& o, const studies::StudyConfig& s,
                        const ExperimentRunner& runner) {
  std::ostringstream md;
  md << "Study `" << o.study.string() << "`: design `" << s.design.string()
     << "` with gamma = " << FormatNumber(s.gamma)
     << ", every p redesigned (nu* for the design's phase margin) and certified (H_beta) before it "
        "runs; run "
     << runner.where() << (s.emulator ? ", emulator parameters `" + s.emulator->string() + "`" : "")
     << ".\n\n";
  return md.str();
}

std::string FractionLabel(double p) {
  return p == 1.0 ? "p = 1 (linear)" : "p = " + FormatNumber(p);
}

plot::Figure StudyBode(const studies::StudyConfig& study, const io::DesignConfig& config,
                       const std::vector<StudyController>& controllers) {
  std::vector<LabelledDesign> designs;
  for (const StudyController& c : controllers)
    designs.push_back({FractionLabel(c.p) + ", nu = " + FormatFixed(c.design.nu, 3), &c.design});
  return OpenLoopBode(
      "open loop of each controller (DF, plant with delay), gamma = " + FormatNumber(study.gamma),
      config.plant, designs, std::max(0.1, config.design.crossover_hz / 1000.0),
      study.sample_rate_hz / 2.0, true);
}

std::string CertificateScopeLine(const io::DesignConfig& config) {
  const double delay_s = config.plant_model ? config.plant_model->delay_s() : 0.0;
  return "Stability certificates are solved with " +
         design::DelayTreatmentInWords(config.stability_delay, delay_s) +
         " (stability.delay: " + config.stability_delay.ToString() + " in " + config.source.name +
         ").\n";
}

std::string CertificateLine(const StudyController& c, bool allowed) {
  if (c.certified) return "";
  if (!allowed) {
    return "- p = " + FormatNumber(c.p) + " was not run: not certified (" + c.why_not +
           "); --allow-uncertified runs it\n";
  }
  return "- p = " + FormatNumber(c.p) +
         " ran **without a stability certificate** (--allow-uncertified): " + c.why_not + "\n";
}

std::string Optional(const std::optional<double>& v, int digits) {
  return v ? FormatFixed(*v, digits) : "-";
}

nlohmann::json Json(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json();
}

}  // namespace crest::experiments

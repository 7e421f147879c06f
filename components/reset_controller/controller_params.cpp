#include "reset_controller/controller_params.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "common/limits.hpp"
#include "crone/sim/loop_as_run.hpp"
#include "design/controller_design.hpp"
#include "io/certificate_json.hpp"
#include "io/design_config.hpp"
#include "io/strict_yaml.hpp"
#include "transport/messages.hpp"

namespace crest::components {

using io::StrictMap;

ReferenceParams ReadReference(StrictMap& r, double sample_rate_hz,
                              const std::string& default_kind) {
  ReferenceParams p;
  const std::string kind = r.String("kind", default_kind);
  if (kind == "none") {
    p.kind = ReferenceKind::kNone;
  } else if (kind == "constant") {
    p.kind = ReferenceKind::kConstant;
    p.position_m = r.Number("position_m");
  } else if (kind == "step") {
    p.kind = ReferenceKind::kStep;
    p.amplitude_m = r.Number("amplitude_m");
    p.at_s = r.Number("at_s", 0.0);
    p.duration_s = r.Number("duration_s", 0.0);
  } else if (kind == "sine") {
    p.kind = ReferenceKind::kSine;
    p.amplitude_m = r.Number("amplitude_m");
    p.frequency_hz = r.Number("frequency_hz");
    p.duration_s = r.Number("duration_s", 0.0);
    io::Require(r, "frequency_hz", p.frequency_hz > 0.0 && p.frequency_hz < sample_rate_hz / 2,
                "must be in (0, Nyquist)");
  } else if (kind == "scan") {
    p.kind = ReferenceKind::kScan;
    p.amplitude_m = r.Number("amplitude_m");
    p.cycles = r.Integer("cycles", 1);
    p.velocity_m_s = r.Number("velocity_m_s");
    p.acceleration_m_s2 = r.Number("acceleration_m_s2");
    p.jerk_m_s3 = r.Number("jerk_m_s3");
    p.snap_m_s4 = r.Number("snap_m_s4");
    p.dwell_s = r.Number("dwell_s", 0.0);
    for (const char* key :
         {"amplitude_m", "velocity_m_s", "acceleration_m_s2", "jerk_m_s3", "snap_m_s4"}) {
      io::Require(r, key, r.Number(key) > 0.0, "must be positive");
    }
    io::Require(r, "cycles", p.cycles >= 1, "must be at least 1");
    io::Require(r, "dwell_s", p.dwell_s >= 0.0, "must be >= 0");
  } else {
    r.Fail("kind", "reference.kind = " + kind + " must be none, constant, step, sine or scan");
  }
  // Positions within a stage's travel, times within a run.
  for (const char* key : {"position_m", "amplitude_m"})
    if (r.Has(key))
      io::Require(r, key, std::abs(r.Number(key)) <= kMaxTravelM,
                  "= " + FormatNumber(r.Number(key)) + " must be within +-" +
                      FormatNumber(kMaxTravelM) + " m");
  for (const char* key : {"at_s", "duration_s", "dwell_s"})
    if (r.Has(key))
      io::Require(
          r, key, r.Number(key) >= 0.0 && r.Number(key) <= kMaxRunS,
          "= " + FormatNumber(r.Number(key)) + " must be in [0, " + FormatNumber(kMaxRunS) + "] s");
  return p;
}

ReferenceParams ReferenceFromText(const std::string& text, const std::string& source,
                                  double sample_rate_hz, double travel_m) {
  const io::Source src{source};
  StrictMap m(io::ParseYaml(text, src), "reference", src);
  const ReferenceParams p = ReadReference(m, sample_rate_hz);
  m.Finish();
  // The largest |r| the reference reaches: a scan's peak is its amplitude.
  const double peak =
      p.kind == ReferenceKind::kConstant ? std::abs(p.position_m) : std::abs(p.amplitude_m);
  const char* key = p.kind == ReferenceKind::kConstant ? "position_m" : "amplitude_m";
  io::Require(m, key, peak <= travel_m,
              "= " + FormatNumber(peak) + " m is beyond the supervisor's travel +-" +
                  FormatNumber(travel_m) + " m (travel_m): the stage would trip");
  return p;
}

double SteadyDriveOf(const ReferenceParams& r, const io::ControllerFile& file) {
  if (!file.basis || r.kind == ReferenceKind::kNone)
    return r.kind == ReferenceKind::kNone ? 0.0 : NAN;
  const crone::SampledLoop loop(file.controller, file.basis->nonreset, file.basis->plant);
  const auto& data = file.basis->plant.data();
  const double lowest = data ? data->omega_rad_s().front() : crone::HzToRadS(0.01);
  const double w = r.kind == ReferenceKind::kSine ? crone::HzToRadS(r.frequency_hz) : lowest;
  if (data && !(w >= data->omega_rad_s().front() && w <= data->omega_rad_s().back())) return NAN;
  if (!(w < loop.nyquist_rad_s())) return NAN;
  const crone::Complex c = crone::LinearResponse(file.controller, w);
  const crone::Complex l = c * loop.PlantResponse(w);
  const double level = r.kind == ReferenceKind::kConstant ? r.position_m : r.amplitude_m;
  return std::abs(c / (1.0 + l)) * std::abs(level);
}

void CheckReferenceDrive(const ReferenceParams& r, const io::ControllerFile& file,
                         double drive_limit, const std::string& source) {
  if (!(drive_limit > 0.0)) return;  // no actuator in the deployment: nothing to bound by
  const double drive = SteadyDriveOf(r, file);
  if (!(drive > drive_limit)) return;  // within, or not predicted (NaN)
  const bool constant = r.kind == ReferenceKind::kConstant;
  const double level = constant ? r.position_m : r.amplitude_m;
  const double most = std::abs(level) * drive_limit / drive;
  throw InvalidSpec(source + ": reference." + (constant ? "position_m" : "amplitude_m") + " = " +
                    FormatNumber(level) + " m" +
                    (r.kind == ReferenceKind::kSine ? " at " + FormatNumber(r.frequency_hz) + " Hz"
                                                    : std::string()) +
                    " needs a drive of " + FormatNumber(drive) +
                    " in the steady state, beyond the "
                    "actuator's limit " +
                    FormatNumber(drive_limit) + ": the stage would follow it saturated (at most " +
                    FormatNumber(most) + " m here)");
}

std::string ReferenceText(const ReferenceParams& p) {
  // Every key of the kind, in the order the parameter file documents them.
  using Keys = std::vector<std::pair<const char*, double>>;
  const char* kind = "none";
  Keys keys;
  switch (p.kind) {
    case ReferenceKind::kNone:
      break;
    case ReferenceKind::kConstant:
      kind = "constant", keys = {{"position_m", p.position_m}};
      break;
    case ReferenceKind::kStep:
      kind = "step",
      keys = {{"amplitude_m", p.amplitude_m}, {"at_s", p.at_s}, {"duration_s", p.duration_s}};
      break;
    case ReferenceKind::kSine:
      kind = "sine", keys = {{"amplitude_m", p.amplitude_m},
                             {"frequency_hz", p.frequency_hz},
                             {"duration_s", p.duration_s}};
      break;
    case ReferenceKind::kScan:
      kind = "scan", keys = {{"amplitude_m", p.amplitude_m},
                             {"cycles", p.cycles},
                             {"velocity_m_s", p.velocity_m_s},
                             {"acceleration_m_s2", p.acceleration_m_s2},
                             {"jerk_m_s3", p.jerk_m_s3},
                             {"snap_m_s4", p.snap_m_s4},
                             {"dwell_s", p.dwell_s}};
      break;
  }
  std::string s = std::string("{kind: ") + kind;
  for (const auto& [key, value] : keys) s += std::string(", ") + key + ": " + FormatExact(value);
  return s + "}";
}

FeedforwardParams ReadFeedforward(StrictMap& f, const io::ControllerFile& controller) {
  // from: plant takes mass, damping, stiffness and gain from the controller's design plant
  // (gain / (m s^2 + c s + k)) and its delay; from: manual gives them here.
  const std::string from = f.String("from", "plant");
  FeedforwardParams ff;
  ff.enabled = true;
  if (from == "plant") {
    if (!controller.basis || !controller.basis->plant.model())
      f.Fail("from",
             "from: plant needs a controller designed from a plant model" +
                 std::string(controller.basis ? " (this one was designed from the measurement " +
                                                    controller.basis->measured_in + ")"
                                              : "") +
                 "; give mass, damping, stiffness and gain with from: manual");
    const crone::Zpk& plant = *controller.basis->plant.model();
    if (plant.poles().size() != 2 || !plant.zeros().empty()) {
      f.Fail("from",
             "from: plant needs a plant gain / (m s^2 + c s + k); give mass, damping, stiffness, "
             "gain");
    }
    // gain / ((s - p1)(s - p2)) = (gain) / (s^2 - (p1 + p2) s + p1 p2): mass 1 in these units.
    const crone::Complex p1 = plant.poles()[0], p2 = plant.poles()[1];
    ff.mass = 1.0;
    ff.damping = -(p1 + p2).real();
    ff.stiffness = (p1 * p2).real();
    ff.gain = plant.gain();
    ff.advance_s = f.Number("advance_s", plant.delay_s());
  } else if (from == "manual") {
    ff.mass = f.Number("mass");
    ff.damping = f.Number("damping", 0.0);
    ff.stiffness = f.Number("stiffness", 0.0);
    ff.gain = f.Number("gain", 1.0);
    ff.advance_s = f.Number("advance_s", 0.0);
    io::Require(f, "gain", ff.gain != 0.0, "must not be 0");
  } else {
    f.Fail("from", "feedforward.from = " + from + " must be plant or manual");
  }
  io::Require(f, "advance_s", ff.advance_s >= 0.0, "must be >= 0");
  return ff;
}

ControllerParams LoadControllerParams(const std::filesystem::path& file, double sample_rate_hz,
                                      int latency_budget_samples) {
  return io::LoadParamsFile(file, [&](StrictMap& m) {
    ControllerParams p;
    StrictMap c = m.Map("controller");
    const bool has_file = c.Has("file"), has_design = c.Has("design");
    if (has_file == has_design) c.Fail("file", "controller needs exactly one of file and design");
    if (has_file && (c.Has("gamma") || c.Has("p"))) {
      c.Fail(c.Has("p") ? "p" : "gamma",
             c.PathOf(c.Has("p") ? "p" : "gamma") +
                 " applies to controller.design only (a controller file is already designed)");
    }
    if (has_file) {
      const std::filesystem::path path = io::PathRelativeTo(file, c.String("file"));
      p.controller = io::LoadControllerFile(path);
      p.controller_source = path.string();
      // Its certificate is checked against what it carries, never believed (a file made by hand,
      // edited or copied): a claim that does not verify becomes a refusal naming what differs.
      if (io::IsCertified(p.controller)) {
        const design::CertificateCheck check = design::VerifyCertificate(p.controller);
        p.controller.certificate =
            check.verified
                ? io::CertificateSummaryJson(*check.certificate)
                : nlohmann::json{{"certified", false},
                                 {"status", "refused"},
                                 {"reason", "its certificate does not verify: " + check.refusal}};
        p.certificate_verified_s = check.seconds;
      }
    } else {
      const std::filesystem::path path = io::PathRelativeTo(file, c.String("design"));
      io::DesignConfig config = io::LoadDesignConfig(path);
      // gamma and p replace the design's reset fractions, and the design follows (nu* is redesigned
      // for the phase margin, then certified): one design config, a family of reset controllers.
      for (const char* key : {"gamma", "p"}) {
        if (!c.Has(key)) continue;
        const double v = c.Number(key);
        io::Require(c, key, std::isfinite(v) && v >= 0.0 && v <= 1.0,
                    "= " + FormatNumber(v) + " outside [0, 1]");
        if (config.reset.strategy == crone::ResetStrategy::kNone)
          c.Fail(key, c.PathOf(key) + ": " + path.string() + " has no reset (strategy none)");
        (std::string(key) == "p" ? config.reset.p : config.reset.gamma) = v;
      }
      // at_deployment_rate: discretised at the deployment's rate instead of the config's (a
      // realtime deployment at a rate its host holds uses the same design).
      if (c.Boolean("at_deployment_rate", false)) config.sample_rate_hz = sample_rate_hz;
      // Designed for the loop as deployed: the deployment's latency budget D adds D periods of
      // delay to the plant's, in the design and its certificate.
      config.latency_budget_samples = latency_budget_samples;
      // The certificate only (the frequency-domain second opinion is for crest stability).
      crone::CertifyOptions certify;
      certify.frequency_domain = false;
      p.controller = design::DesignController(config, certify).file;
      p.controller_source = path.string();
    }
    c.Finish();
    // A certificate covers the loop it was made for: another budget or rate is another loop.
    if (p.controller.latency_budget_samples != latency_budget_samples) {
      throw NotCertified(file.string() + ": controller " + p.controller_source +
                         " was designed for a latency budget of " +
                         std::to_string(p.controller.latency_budget_samples) +
                         " samples, the deployment's is " + std::to_string(latency_budget_samples) +
                         " (latency_budget_samples): its certificate does not cover this loop; "
                         "design it for the deployment");
    }
    if (p.controller.controller.sample_rate_hz != sample_rate_hz) {
      throw NotCertified(
          file.string() + ": controller " + p.controller_source + " was discretised at " +
          FormatNumber(p.controller.controller.sample_rate_hz) + " Hz, the deployment runs at " +
          FormatNumber(sample_rate_hz) + " Hz: its certificate does not cover this loop");
    }
    if (auto r = m.OptionalMap("reference")) {
      p.reference = ReadReference(*r, sample_rate_hz);
      r->Finish();
    }
    if (auto f = m.OptionalMap("feedforward")) {
      p.feedforward = ReadFeedforward(*f, p.controller);
      f->Finish();
    }
    p.feedback = m.Boolean("feedback", p.feedback);
    p.excitation_from_identifier =
        m.Boolean("excitation_from_identifier", p.excitation_from_identifier);
    p.loop_signals_block = m.Integer("loop_signals_block", p.loop_signals_block);
    io::Require(m, "loop_signals_block",
                p.loop_signals_block >= 1 && p.loop_signals_block <= messages::kLoopBlockSamples,
                "must be in 1..100");
    p.allow_uncertified = m.Boolean("allow_uncertified", p.allow_uncertified);
    p.travel_m = m.Number("travel_m", p.travel_m);
    io::Require(
        m, "travel_m", p.travel_m > 0.0 && p.travel_m <= kMaxTravelM,
        "= " + FormatNumber(p.travel_m) + " must be in (0, " + FormatNumber(kMaxTravelM) + "] m");
    return p;
  });
}

}  // namespace crest::components

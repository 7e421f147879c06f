#include "registry/registry.hpp"

#include <optional>

#include "actuator_output/actuator_output.hpp"
#include "common/errors.hpp"
#include "common/format.hpp"
#include "crone/sim/discrete_plant.hpp"
#include "design/controller_design.hpp"
#include "devices/driver_plugin.hpp"
#include "encoder_acquisition/encoder_acquisition.hpp"
#include "frequency_identifier/frequency_identifier.hpp"
#include "io/controller_file.hpp"
#include "io/design_config.hpp"
#include "plant_emulator/plant_emulator.hpp"
#include "reset_controller/reset_controller.hpp"
#include "runtime/host.hpp"
#include "studies/identification.hpp"

namespace crest::components {

std::unique_ptr<runtime::Component> CreateComponent(const std::string& kind) {
  if (kind == "plant_emulator") return std::make_unique<PlantEmulator>();
  if (kind == "encoder_acquisition") return std::make_unique<EncoderAcquisition>();
  if (kind == "reset_controller") return std::make_unique<ResetController>();
  if (kind == "actuator_output") return std::make_unique<ActuatorOutput>();
  if (kind == "frequency_identifier") return std::make_unique<FrequencyIdentifier>();
  throw InvalidSpec("unknown component kind '" + kind + "'");
}

namespace {

// The device a parameter file names exists: built in, or registered by its driver library (which
// is loaded here, so a library built for another ABI version is refused before anything starts).
template <typename Params>
void CheckDevice(const std::filesystem::path& file, const std::string& kind, const Params& params,
                 std::vector<std::string> (*known)()) {
  if (params.driver) {
    try {
      LoadDriverLibrary(params.driver->library);
    } catch (const InvalidSpec& e) {
      throw InvalidSpec(file.string() + ": driver: " + e.what());
    }
  }
  const std::vector<std::string> names = known();
  if (std::find(names.begin(), names.end(), params.device) != names.end()) {
    // Its options, by the driver library itself ("file:line: unknown key driver.options.x").
    if (params.driver) CheckDriverOptions(*params.driver, kind == "encoder_acquisition");
    return;
  }
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  throw InvalidSpec(
      file.string() +
      (params.driver ? ": driver: " + params.driver->library.string() + " registers no device '"
                     : ": device: '") +
      params.device + "'" + (params.driver ? "" : " is not built into this executable") +
      " (known: " + list + "); components/" + kind + "/README.md says how to add a driver");
}

// The parts that meet at the stage agree: the actuator's limit within the stage's drive range, and
// one safe value.
void CheckStageAgrees(const runtime::DeploySpec& spec, const EmulatorParams& stage) {
  const std::filesystem::path& stage_file = spec.params.at("plant_emulator");
  // The encoder reads the emulator's counts: the same count size and the same sense, else the
  // position the controller sees is scaled or has its sign flipped (positive feedback: a stage at
  // 37.5 mm, issue 35 finding 8). On hardware the driver's own counts are the encoder's concern.
  if (spec.params.count("encoder_acquisition")) {
    const std::filesystem::path& file = spec.params.at("encoder_acquisition");
    const EncoderParams e = LoadEncoderParams(file);
    if (e.device == "sim" && e.resolution_m != stage.encoder_resolution_m)
      throw InvalidSpec(io::LocateKey(file, "resolution_m") + " = " + FormatNumber(e.resolution_m) +
                        " differs from the emulator's encoder_resolution_m " +
                        FormatNumber(stage.encoder_resolution_m) + " (" +
                        io::LocateKey(stage_file, "encoder_resolution_m") +
                        "): the controller would see the stage's position scaled by " +
                        FormatNumber(e.resolution_m / stage.encoder_resolution_m));
    if (e.device == "sim" && e.direction != 1)
      throw InvalidSpec(io::LocateKey(file, "direction") + " = " + std::to_string(e.direction) +
                        ": the emulator (" + stage_file.string() +
                        ") counts up as the stage moves up, so the controller would see the "
                        "position with its sign flipped: positive feedback");
  }
  if (spec.params.count("actuator_output")) {
    const std::filesystem::path& file = spec.params.at("actuator_output");
    const ActuatorParams a = LoadActuatorParams(file);
    if (a.limit > stage.drive_range)
      throw InvalidSpec(file.string() + ": limit " + FormatNumber(a.limit) +
                        " is beyond the stage's drive_range " + FormatNumber(stage.drive_range) +
                        " (" + stage_file.string() + ")");
    if (a.safe_value != stage.safe_drive)
      throw InvalidSpec(file.string() + ": safe_value " + FormatNumber(a.safe_value) +
                        " differs from the stage's safe_drive " + FormatNumber(stage.safe_drive) +
                        " (" + stage_file.string() + "): a trip must end in one safe value");
  }
}

// A deployment's identifier excites the loop only as crest identify would (the same check, named by
// the identifier file's keys): lines below Nyquist, the drive |C S| A within the actuator's limit,
// the motion within the travel (issue 35, finding 8: lines at 15 and 25 kHz at 20 kHz sampling
// were reported as 10000 Hz with coherence 0; an amplitude of 0.5 m tripped the saturation
// supervisor). Lines above Nyquist are refused with or without a model; the drive and motion need
// the loop's model (the emulator's, or the design's on a stage behind drivers).
void CheckIdentifierExcitation(const runtime::DeploySpec& spec) {
  const auto it = spec.params.find("frequency_identifier");
  if (it == spec.params.end()) return;
  const std::filesystem::path& file = it->second;
  const IdentifierParams p = LoadIdentifierParams(file);
  studies::ExcitationNames names{io::LocateKey(file, "amplitude_m"),
                                 io::LocateKey(file, "frequencies_hz"), "; nothing was started"};
  studies::CheckLinesBelowNyquist(p, spec.sample_rate_hz, names);
  if (!spec.params.count("reset_controller") || !spec.params.count("actuator_output")) return;
  std::string model_from;
  std::optional<studies::LoopSetup> setup;
  try {
    setup = studies::SetupOfStage(spec, &model_from);
  } catch (const InvalidSpec&) {
    // A stage behind drivers whose controller carries no model: nothing to compute |C S| on (crest
    // identify refuses such a stage; a run of its identifier is the operator's to size).
    if (spec.params.count("plant_emulator")) throw;
    return;
  }
  studies::CheckExcitation(*setup, p, names);
}

// How far a measured plant may lie from the emulator's model for a certificate on the measurement
// to stand for the emulated loop, measured on the loop that the controller closes: the base loop
// L = C P (C the discrete controller's linear response) of the measurement may differ from the
// model's by at most this fraction of the model's return difference, |L_meas - L_model| <= this
// |1 + L_model|, at every measured frequency up to Nyquist. Where |L| >> 1 that is 10 % of |P|
// (0.83 dB or 5.7 deg alone); where the loop is small, the measurement's own error (a stepped sine
// reads T = -Y/N from a y of a few encoder counts above 1 kHz) does not count, as it cannot move
// the loop towards -1. Below 1 the two loops encircle -1 alike (Rouche), which is the Nyquist half
// of what the certificate on the measurement says about the model.
constexpr double kMeasuredLoopTolerance = 0.1;

std::string Polar(crone::Complex v, const char* name) {
  return std::string("|") + name + "| " + FormatNumber(std::abs(v)) + ", arg " + name + " " +
         FormatNumber(crone::RadToDeg(std::arg(v))) + " deg";
}

// Why a certificate on a measured plant does not cover the emulated loop ("" when it does): the
// measurement is not of this stage. It is compared with what the discrete controller sees of the
// emulator's model: the model held by the zero-order hold, sampled, with its delay and the
// deployment's latency budget (the measurement carries the hold's half sample; a model basis
// leaves it out, as the continuous certificate does).
std::string MeasurementDoesNotCover(const runtime::DeploySpec& spec, const EmulatorParams& stage,
                                    const ControllerParams& p) {
  const crone::FrequencyData& measured = *p.controller.basis->plant.data();
  const double t = 1.0 / spec.sample_rate_hz;
  const crone::DiscretePlant model(stage.plant, t);
  const double budget_s = spec.latency_budget_samples * t;
  for (size_t i = 0; i < measured.omega_rad_s().size(); ++i) {
    const double w = measured.omega_rad_s()[i];
    if (w > crone::kPi / t) break;
    const crone::Complex c = crone::LinearResponse(p.controller.controller, w);
    const crone::Complex a = measured.values()[i],
                         b = model.FrequencyResponse(w) * std::polar(1.0, -w * budget_s);
    const double apart = std::abs(c * (a - b)),
                 allowed = kMeasuredLoopTolerance * std::abs(1.0 + c * b);
    if (apart > allowed) {
      return "controller " + p.controller_source + " was certified on the measurement " +
             p.controller.basis->measured_in + ", which is not of the emulator's stage (" +
             spec.params.at("plant_emulator").string() + "): at " +
             FormatNumber(crone::RadSToHz(w)) + " Hz it gives " + Polar(a, "P") +
             ", the emulator's model with the hold, its delay and latency_budget_samples " +
             std::to_string(spec.latency_budget_samples) + " gives " + Polar(b, "P") +
             "; the loops C P differ by " + FormatNumber(apart / std::abs(1.0 + c * b)) +
             " of |1 + L|, more than " + FormatNumber(kMeasuredLoopTolerance);
    }
  }
  return {};
}

// Why the controller's certificate does not cover the deployment's loop ("" when it does): it was
// solved for another total delay (the emulator's plant delay plus D periods) or on another plant
// than the emulator's model, or on a measurement of another stage. The model is what counts: the
// emulator's declared study conditions (model_mismatch, resonances, disturbances) perturb the stage
// on purpose, and the certificate covers the model only (README.md, "Stability certificate").
std::string CertificateDoesNotCover(const runtime::DeploySpec& spec, const EmulatorParams& stage,
                                    const ControllerParams& p) {
  if (!p.controller.basis) return {};
  if (!p.controller.basis->plant.model()) return MeasurementDoesNotCover(spec, stage, p);
  const std::filesystem::path& stage_file = spec.params.at("plant_emulator");
  const std::string controller = "controller " + p.controller_source;
  const double plant_s = EmulatedPlant(stage).delay_s();
  const double loop_s = plant_s + spec.latency_budget_samples / spec.sample_rate_hz;
  const crone::Zpk& basis = *p.controller.basis->plant.model();
  if (std::abs(loop_s - basis.delay_s()) > 1e-12 * std::max(1.0, loop_s) * 1e3) {
    return controller + " was designed for a total delay of " + FormatNumber(basis.delay_s()) +
           " s, the deployment's loop has " + FormatNumber(loop_s) +
           " s (the emulator's plant delay " + FormatNumber(plant_s) + " s in " +
           stage_file.string() + " plus latency_budget_samples " +
           std::to_string(spec.latency_budget_samples) + " at " +
           FormatNumber(spec.sample_rate_hz) + " Hz)";
  }
  // The responses without their delays (compared above), from 1 Hz to Nyquist.
  const crone::Zpk certified(basis.gain(), basis.zeros(), basis.poles()),
      model(stage.plant.gain(), stage.plant.zeros(), stage.plant.poles());
  for (double hz = 1.0; hz <= spec.sample_rate_hz / 2; hz *= 2.0) {
    const double w = crone::HzToRadS(hz);
    const crone::Complex a = certified.Evaluate(w), b = model.Evaluate(w);
    if (std::abs(a - b) > 1e-9 * std::abs(b)) {
      return controller + " was certified on another plant than the emulator's model (" +
             stage_file.string() + "): at " + FormatNumber(hz) + " Hz its plant gives " +
             Polar(a, "P") + ", the emulator's " + Polar(b, "P");
    }
  }
  return {};
}

// What a certified controller's certificate covers, in words, and why the deployment refuses it
// ("" when it does not): its delay treatment against the deploy file's certify.delay. A loop
// without delay (neither the plant nor the latency budget adds one) is covered by any treatment.
struct CertificateScope {
  std::string words, refusal;
};
CertificateScope ScopeOf(const runtime::DeploySpec& spec, const EmulatorParams* stage,
                         const ControllerParams& p) {
  CertificateScope s;
  if (!io::IsCertified(p.controller)) {
    s.words = "none: the controller is not certified (" + io::UncertifiedReason(p.controller) + ")";
    return s;
  }
  const std::string method = p.controller.certificate.value("method", std::string("H_beta"));
  // A certified controller has a basis: the controller's loader verified the certificate on it.
  if (!p.controller.basis) {
    s.refusal = "controller " + p.controller_source + " claims a certificate without a basis";
    return s;
  }
  const io::CertificationBasis& basis = *p.controller.basis;
  const std::string at = " at " + FormatNumber(spec.sample_rate_hz) +
                         " Hz, latency_budget_samples " +
                         std::to_string(spec.latency_budget_samples);
  if (const auto& data = basis.plant.data()) {
    s.words = method + " on the plant measured in " + basis.measured_in + " (" +
              FormatNumber(crone::RadSToHz(data->omega_rad_s().front())) + " to " +
              FormatNumber(crone::RadSToHz(data->omega_rad_s().back())) +
              " Hz) with the loop's delay as measured" + at;
    return s;
  }
  // The treatment the certificate was solved with is its basis's (verified), not its label.
  const crone::DelayTreatment treatment = basis.delay;
  const std::string delay = treatment.ToString();
  const double loop_s =
      stage ? EmulatedPlant(*stage).delay_s() + spec.latency_budget_samples / spec.sample_rate_hz
            : basis.plant.delay_s();
  s.words = method + " with " + design::DelayTreatmentInWords(treatment, loop_s) + at;
  if (treatment.exact || !(loop_s > 0.0)) return s;
  s.words += ", accepted by certify: { delay: " + delay + " } in " + spec.file.string();
  if (delay != spec.certify_delay) {
    s.refusal = "controller " + p.controller_source + " is certified with " +
                design::DelayTreatmentInWords(treatment, loop_s) +
                ", not for the loop as deployed; certify it with stability: { delay: exact } in "
                "its design, or accept this certificate with certify: { delay: " +
                delay + " } in " + spec.file.string() +
                "; nothing was started. Use --allow-uncertified to run it anyway.";
  }
  return s;
}

}  // namespace

DeploymentCheck CheckDeployment(const runtime::DeploySpec& spec, bool allow_uncertified) {
  bool uncertified = false;
  runtime::CheckRunnable(spec);
  std::optional<ControllerParams> controller;
  std::optional<EmulatorParams> stage;  // none on hardware: the stage's delay is not known
  for (const auto& [kind, file] : spec.params) {
    if (kind == "plant_emulator")
      stage = components::LoadEmulatorParams(file);
    else if (kind == "encoder_acquisition")
      CheckDevice(file, kind, components::LoadEncoderParams(file), &EncoderDeviceNames);
    else if (kind == "actuator_output") {
      const ActuatorParams p = components::LoadActuatorParams(file);
      CheckDevice(file, kind, p, &ActuatorDeviceNames);
      // Made (not opened) to ask it: a DAC on the stage's clock needs the stage's clock to run.
      if (spec.mode != transport::Mode::kRealtime)
        CheckClockedMode(*CreateActuatorDevice(p, file), p, false, file);
    } else if (kind == "frequency_identifier") {
      components::LoadIdentifierParams(file);
    } else if (kind == "reset_controller") {
      const components::ControllerParams& p = controller.emplace(
          components::LoadControllerParams(file, spec.sample_rate_hz, spec.latency_budget_samples));
      if (!io::IsCertified(p.controller) && !(allow_uncertified || p.allow_uncertified)) {
        throw NotCertified(file.string() + ": controller " + p.controller_source +
                           " is not certified (" + io::UncertifiedReason(p.controller) +
                           "); nothing was started. Use --allow-uncertified to run it anyway.");
      }
      uncertified = !io::IsCertified(p.controller);
    }
  }
  DeploymentCheck check;
  if (controller) {
    const CertificateScope scope = ScopeOf(spec, stage ? &*stage : nullptr, *controller);
    check.certificate = scope.words;
    if (!scope.refusal.empty()) {
      if (!(allow_uncertified || controller->allow_uncertified))
        throw NotCertified(spec.params.at("reset_controller").string() + ": " + scope.refusal);
      uncertified = true;
    }
  }
  check.uncertified = uncertified;
  CheckIdentifierExcitation(spec);
  if (!stage) return check;
  CheckStageAgrees(spec, *stage);
  if (controller) {
    // A certificate made for another loop: refused like a missing one (exit 3), or run uncertified.
    if (const std::string why = CertificateDoesNotCover(spec, *stage, *controller); !why.empty()) {
      if (!(allow_uncertified || controller->allow_uncertified))
        throw NotCertified(spec.params.at("reset_controller").string() + ": " + why +
                           "; its certificate does not cover this loop. Use --allow-uncertified "
                           "to run it anyway.");
      check.uncertified = true;
    }
  }
  return check;
}

}  // namespace crest::components

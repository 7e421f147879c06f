#include "loop/params.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "io/strict_yaml.hpp"
#include "transport/messages.hpp"

namespace crest::loop {
namespace {

using io::StrictMap;

// Opens a parameter file as a strict root map; f reads the keys; unknown keys are errors.
template <typename F>
auto WithParams(const std::filesystem::path& file, F&& f) {
  io::Source source{file.string()};
  StrictMap root(io::LoadYamlFile(file, source), "", source);
  auto params = f(root);
  root.Finish();
  return params;
}

void Require(StrictMap& m, const std::string& key, bool ok, const std::string& message) {
  if (!ok) m.Fail(key, m.PathOf(key) + " " + message);
}

}  // namespace

std::filesystem::path PathRelativeTo(const std::filesystem::path& file, const std::string& path) {
  std::filesystem::path p(path);
  return p.is_relative() ? file.parent_path() / p : p;
}

EmulatorParams LoadEmulatorParams(const std::filesystem::path& file) {
  return WithParams(file, [&](StrictMap& m) {
    EmulatorParams p;
    const bool inline_plant = m.Has("plant"), from_design = m.Has("plant_from_design");
    if (inline_plant == from_design) m.Fail("plant", "give exactly one of plant and plant_from_design");
    if (from_design) {
      const std::filesystem::path design = PathRelativeTo(file, m.String("plant_from_design"));
      const io::DesignConfig config = io::LoadDesignConfig(design);
      if (!config.plant_model) m.Fail("plant_from_design", design.string() + " has no plant model (numerator, denominator)");
      p.plant = *config.plant_model;
    } else {
      StrictMap plant = m.Map("plant");
      try {
        p.plant = crone::Zpk::FromPolynomials(plant.Numbers("numerator"), plant.Numbers("denominator"),
                                              plant.Number("delay_s", 0.0));
      } catch (const InvalidSpec& e) {
        if (std::string(e.what()).rfind(file.string(), 0) == 0) throw;
        plant.Fail("numerator", e.what());
      }
      plant.Finish();
    }
    p.encoder_resolution_m = m.Number("encoder_resolution_m", p.encoder_resolution_m);
    Require(m, "encoder_resolution_m", p.encoder_resolution_m > 0.0, "must be positive");
    p.initial_position_m = m.Number("initial_position_m", p.initial_position_m);
    p.sensor_noise_m = m.Number("sensor_noise_m", p.sensor_noise_m);
    Require(m, "sensor_noise_m", p.sensor_noise_m >= 0.0, "must be >= 0");
    if (auto d = m.OptionalMap("disturbance")) {
      p.disturbance.bias = d->Number("bias", 0.0);
      p.disturbance.amplitude = d->Number("amplitude", 0.0);
      p.disturbance.frequency_hz = d->Number("frequency_hz", 0.0);
      Require(*d, "frequency_hz", p.disturbance.frequency_hz >= 0.0, "must be >= 0");
      d->Finish();
    }
    if (m.Has("resonances")) {
      for (const auto& row : m.Rows("resonances")) {
        if (row.size() != 2 || !(row[0] > 0.0) || !(row[1] > 0.0))
          m.Fail("resonances", "resonances entries must be [frequency_hz, damping], both positive");
        p.resonances.push_back({row[0], row[1]});
      }
    }
    if (auto mm = m.OptionalMap("model_mismatch")) {
      p.gain_scale = mm->Number("gain_scale", 1.0);
      Require(*mm, "gain_scale", std::isfinite(p.gain_scale) && p.gain_scale > 0.0, "= " + FormatNumber(p.gain_scale) + " must be positive");
      p.mass_scale = mm->Number("mass_scale", 1.0);
      Require(*mm, "mass_scale", std::isfinite(p.mass_scale) && p.mass_scale > 0.0, "= " + FormatNumber(p.mass_scale) + " must be positive");
      if (p.mass_scale != 1.0 && (p.plant.poles().size() != 2 || !p.plant.zeros().empty())) {
        mm->Fail("mass_scale", mm->PathOf("mass_scale") + " needs a plant gain / (m s^2 + c s + k) (two poles, no zeros)");
      }
      mm->Finish();
    }
    p.seed = static_cast<uint64_t>(m.Integer("seed", 1));
    return p;
  });
}

EncoderParams LoadEncoderParams(const std::filesystem::path& file) {
  return WithParams(file, [&](StrictMap& m) {
    EncoderParams p;
    p.device = m.String("device", p.device);
    p.resolution_m = m.Number("resolution_m", p.resolution_m);
    Require(m, "resolution_m", p.resolution_m > 0.0, "must be positive");
    p.offset_m = m.Number("offset_m", p.offset_m);
    p.direction = m.Integer("direction", p.direction);
    Require(m, "direction", p.direction == 1 || p.direction == -1, "must be 1 or -1");
    return p;
  });
}

ReferenceParams ReadReference(StrictMap& r, double sample_rate_hz, const std::string& default_kind) {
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
    Require(r, "frequency_hz", p.frequency_hz > 0.0 && p.frequency_hz < sample_rate_hz / 2, "must be in (0, Nyquist)");
  } else if (kind == "scan") {
    p.kind = ReferenceKind::kScan;
    p.amplitude_m = r.Number("amplitude_m");
    p.cycles = r.Integer("cycles", 1);
    p.velocity_m_s = r.Number("velocity_m_s");
    p.acceleration_m_s2 = r.Number("acceleration_m_s2");
    p.jerk_m_s3 = r.Number("jerk_m_s3");
    p.snap_m_s4 = r.Number("snap_m_s4");
    p.dwell_s = r.Number("dwell_s", 0.0);
    for (const char* key : {"amplitude_m", "velocity_m_s", "acceleration_m_s2", "jerk_m_s3", "snap_m_s4"}) {
      Require(r, key, r.Number(key) > 0.0, "must be positive");
    }
    Require(r, "cycles", p.cycles >= 1, "must be at least 1");
    Require(r, "dwell_s", p.dwell_s >= 0.0, "must be >= 0");
  } else {
    r.Fail("kind", "reference.kind = " + kind + " must be none, constant, step, sine or scan");
  }
  return p;
}

FeedforwardParams ReadFeedforward(StrictMap& f, const io::ControllerFile& controller) {
  // from: plant takes mass, damping, stiffness and gain from the controller's design plant
  // (gain / (m s^2 + c s + k)) and its delay; from: manual gives them here.
  const std::string from = f.String("from", "plant");
  FeedforwardParams ff;
  ff.enabled = true;
  if (from == "plant") {
    if (!controller.basis) f.Fail("from", "from: plant needs a controller designed from a plant model");
    const crone::Zpk& plant = controller.basis->plant;
    if (plant.poles().size() != 2 || !plant.zeros().empty()) {
      f.Fail("from", "from: plant needs a plant gain / (m s^2 + c s + k); give mass, damping, stiffness, gain");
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
    Require(f, "gain", ff.gain != 0.0, "must not be 0");
  } else {
    f.Fail("from", "feedforward.from = " + from + " must be plant or manual");
  }
  Require(f, "advance_s", ff.advance_s >= 0.0, "must be >= 0");
  return ff;
}

ControllerParams LoadControllerParams(const std::filesystem::path& file, double sample_rate_hz) {
  return WithParams(file, [&](StrictMap& m) {
    ControllerParams p;
    StrictMap c = m.Map("controller");
    const bool has_file = c.Has("file"), has_design = c.Has("design");
    if (has_file == has_design) c.Fail("file", "controller needs exactly one of file and design");
    if (has_file && (c.Has("gamma") || c.Has("p"))) {
      c.Fail(c.Has("p") ? "p" : "gamma", c.PathOf(c.Has("p") ? "p" : "gamma") + " applies to controller.design only (a controller file is already designed)");
    }
    if (has_file) {
      const std::filesystem::path path = PathRelativeTo(file, c.String("file"));
      p.controller = io::LoadControllerFile(path);
      p.controller_source = path.string();
    } else {
      const std::filesystem::path path = PathRelativeTo(file, c.String("design"));
      io::DesignConfig config = io::LoadDesignConfig(path);
      // gamma and p replace the design's reset fractions, and the design follows (nu* is redesigned
      // for the phase margin, then certified): one design config, a family of reset controllers.
      for (const char* key : {"gamma", "p"}) {
        if (!c.Has(key)) continue;
        const double v = c.Number(key);
        Require(c, key, std::isfinite(v) && v >= 0.0 && v <= 1.0, "= " + FormatNumber(v) + " outside [0, 1]");
        if (config.reset.strategy == crone::ResetStrategy::kNone) c.Fail(key, c.PathOf(key) + ": " + path.string() + " has no reset (strategy none)");
        (std::string(key) == "p" ? config.reset.p : config.reset.gamma) = v;
      }
      // at_deployment_rate: discretised at the deployment's rate instead of the config's (a
      // realtime deployment at a rate its host holds uses the same design).
      if (c.Boolean("at_deployment_rate", false)) config.sample_rate_hz = sample_rate_hz;
      // The certificate only (the frequency-domain second opinion is for crest stability).
      crone::CertifyOptions certify;
      certify.frequency_domain = false;
      p.controller = io::DesignController(config, certify).file;
      p.controller_source = path.string();
    }
    c.Finish();
    if (p.controller.controller.sample_rate_hz != sample_rate_hz) {
      m.Fail("controller", p.controller_source + " was discretised at " +
                               FormatNumber(p.controller.controller.sample_rate_hz) +
                               " Hz, the deployment runs at " + FormatNumber(sample_rate_hz) + " Hz");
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
    p.excitation_from_identifier = m.Boolean("excitation_from_identifier", p.excitation_from_identifier);
    p.loop_signals_block = m.Integer("loop_signals_block", p.loop_signals_block);
    Require(m, "loop_signals_block", p.loop_signals_block >= 1 && p.loop_signals_block <= messages::kLoopBlockSamples,
            "must be in 1..100");
    p.allow_uncertified = m.Boolean("allow_uncertified", p.allow_uncertified);
    return p;
  });
}

ActuatorParams LoadActuatorParams(const std::filesystem::path& file) {
  return WithParams(file, [&](StrictMap& m) {
    ActuatorParams p;
    p.device = m.String("device", p.device);
    p.limit = m.Number("limit", p.limit);
    Require(m, "limit", p.limit > 0.0, "must be positive");
    p.slew_per_s = m.Number("slew_per_s", p.slew_per_s);
    Require(m, "slew_per_s", p.slew_per_s > 0.0, "must be positive");
    p.dac_bits = m.Integer("dac_bits", p.dac_bits);
    Require(m, "dac_bits", p.dac_bits >= 0 && p.dac_bits <= 32, "must be in 0..32 (0: no quantisation)");
    p.dac_range = m.Number("dac_range", p.dac_range);
    Require(m, "dac_range", p.dac_range > 0.0, "must be positive");
    p.safe_value = m.Number("safe_value", p.safe_value);
    Require(m, "safe_value", std::abs(p.safe_value) <= p.limit, "must be within the limit");
    p.watchdog_periods = m.Integer("watchdog_periods", p.watchdog_periods);
    Require(m, "watchdog_periods", p.watchdog_periods >= 1, "must be >= 1");
    return p;
  });
}

IdentifierParams LoadIdentifierParams(const std::filesystem::path& file) {
  return WithParams(file, [&](StrictMap& m) {
    IdentifierParams p;
    p.method = m.String("method", p.method);
    Require(m, "method", p.method == "stepped" || p.method == "multisine" || p.method == "sweep",
            "= " + p.method + " is not a supported method (stepped, multisine, sweep)");
    if (m.Has("frequencies_hz")) p.frequencies_hz = m.Numbers("frequencies_hz");
    Require(m, "frequencies_hz", !p.frequencies_hz.empty() && p.frequencies_hz.size() <= messages::kMaxPlanLines,
            "needs 1..256 frequencies");
    for (double f : p.frequencies_hz) Require(m, "frequencies_hz", f > 0.0, "entries must be positive");
    p.amplitude_m = m.Number("amplitude_m", p.amplitude_m);
    Require(m, "amplitude_m", p.amplitude_m > 0.0, "must be positive");
    p.settle_cycles = m.Integer("settle_cycles", p.settle_cycles);
    p.measure_cycles = m.Integer("measure_cycles", p.measure_cycles);
    Require(m, "measure_cycles", p.measure_cycles >= 1 && p.settle_cycles >= 0, "needs measure_cycles >= 1, settle_cycles >= 0");
    p.base_hz = m.Number("base_hz", p.base_hz);
    Require(m, "base_hz", p.base_hz >= 0.0, "must be >= 0 (0: no linear grid)");
    p.settle_s = m.Number("settle_s", p.settle_s);
    Require(m, "settle_s", p.settle_s >= 0.0, "must be >= 0");
    p.measure_s = m.Number("measure_s", p.measure_s);
    Require(m, "measure_s", p.measure_s >= 0.0, "must be >= 0");
    p.periods = m.Integer("periods", p.periods);
    p.discard_periods = m.Integer("discard_periods", p.discard_periods);
    Require(m, "periods", p.discard_periods >= 0 && p.periods > p.discard_periods, "needs periods > discard_periods >= 0");
    p.sweep_s = m.Number("sweep_s", p.sweep_s);
    Require(m, "sweep_s", p.sweep_s > 0.0, "must be positive");
    const std::string law = m.String("sweep_law", p.sweep_log ? "log" : "linear");
    Require(m, "sweep_law", law == "log" || law == "linear", "= " + law + " must be log or linear");
    p.sweep_log = law == "log";
    p.start_s = m.Number("start_s", p.start_s);
    Require(m, "start_s", p.start_s >= 0.0, "must be >= 0");
    p.output = m.String("output", p.output);
    return p;
  });
}

std::string IdentifierParamsYaml(const IdentifierParams& p) {
  std::ostringstream y;
  y << std::setprecision(17) << "# written by crest\nmethod: " << p.method << "\nperiods: " << p.periods
    << "\ndiscard_periods: " << p.discard_periods << "\nfrequencies_hz: [";
  for (size_t i = 0; i < p.frequencies_hz.size(); ++i) y << (i ? ", " : "") << p.frequencies_hz[i];
  y << "]\nsweep_s: " << p.sweep_s << "\nsweep_law: " << (p.sweep_log ? "log" : "linear") << "\namplitude_m: " << p.amplitude_m << "\nsettle_cycles: " << p.settle_cycles << "\nmeasure_cycles: " << p.measure_cycles
    << "\nbase_hz: " << p.base_hz << "\nsettle_s: " << p.settle_s << "\nmeasure_s: " << p.measure_s << "\nstart_s: " << p.start_s << "\noutput: " << p.output << "\n";
  return y.str();
}

}  // namespace crest::loop

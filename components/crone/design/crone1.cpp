#include "crone/design/crone1.hpp"

#include <sstream>

#include "common/errors.hpp"
#include "crone/design/oustaloup.hpp"
#include "crone/df/describing_function.hpp"

namespace crest::crone {
namespace {

template <typename T>
[[noreturn]] void Fail(const std::string& key, const T& value, const std::string& why) {
  std::ostringstream msg;
  msg << key << " = " << value << " " << why;
  throw InvalidSpec(key, msg.str());
}

void RequirePositive(const std::string& key, double value) {
  if (!std::isfinite(value) || value <= 0.0) Fail(key, value, "must be a positive number");
}

// (1 + w/s)^n = ((s + w)/s)^n
Zpk IntegralFactor(double omega_rad_s, int n) {
  Zpk f;
  for (int i = 0; i < n; ++i) f = f * Zpk(1.0, {Complex(-omega_rad_s, 0.0)}, {Complex(0.0, 0.0)});
  return f;
}

Zpk Power(const Zpk& factor, int n) {
  Zpk f;
  for (int i = 0; i < n; ++i) f = f * factor;
  return f;
}

}  // namespace

std::string_view ToString(ResetStrategy strategy) {
  switch (strategy) {
    case ResetStrategy::kNone:
      return "none";
    case ResetStrategy::kIntegrator:
      return "integrator";
    case ResetStrategy::kFirstOrderFilter:
      return "fof";
    case ResetStrategy::kLag:
      return "lag";
  }
  return "none";
}

std::optional<ResetStrategy> ParseResetStrategy(std::string_view name) {
  for (ResetStrategy s : {ResetStrategy::kNone, ResetStrategy::kIntegrator,
                          ResetStrategy::kFirstOrderFilter, ResetStrategy::kLag})
    if (ToString(s) == name) return s;
  return std::nullopt;
}

std::string_view ToString(C0Gain gain) {
  return gain == C0Gain::kDescribingFunction ? "describing_function" : "linear";
}

std::optional<C0Gain> ParseC0Gain(std::string_view name) {
  if (name == "describing_function") return C0Gain::kDescribingFunction;
  if (name == "linear") return C0Gain::kLinear;
  return std::nullopt;
}

void Crone1Spec::Validate() const {
  if (!std::isfinite(phase_margin_deg) || phase_margin_deg <= 0.0 || phase_margin_deg >= 180.0)
    Fail("design.phase_margin_deg", phase_margin_deg, "must be in (0, 180)");
  RequirePositive("design.crossover_hz", crossover_hz);
  RequirePositive("design.lead_corner_hz", lead_corner_hz);
  RequirePositive("design.lag_corner_hz", lag_corner_hz);
  RequirePositive("design.integrator_corner_hz", integrator_corner_hz);
  RequirePositive("design.lowpass_corner_hz", lowpass_corner_hz);
  if (lead_corner_hz >= lag_corner_hz) {
    std::ostringstream why;
    why << "must be below design.lag_corner_hz = " << lag_corner_hz << " (w_b < w_h)";
    Fail("design.lead_corner_hz", lead_corner_hz, why.str());
  }
  if (integrator_order < 0 || integrator_order > 4)
    Fail("design.integrator_order", integrator_order, "must be in 0..4");
  if (lowpass_order < 0 || lowpass_order > 4)
    Fail("design.lowpass_order", lowpass_order, "must be in 0..4");
  if (!std::isfinite(gain_factor) || gain_factor <= 0.0)
    Fail("design.gain_factor", gain_factor, "must be a positive number");
  if (oustaloup_cells < 1 || oustaloup_cells > 32)
    Fail("design.oustaloup_cells", oustaloup_cells, "must be in 1..32");
}

void ResetSpec::Validate() const {
  if (!std::isfinite(gamma) || gamma < 0.0 || gamma > 1.0)
    Fail("reset.gamma", gamma, "outside [0, 1]");
  if (!std::isfinite(p) || p < 0.0 || p > 1.0) Fail("reset.p", p, "outside [0, 1]");
}

double FractionalOrder(const Crone1Spec& spec, double plant_phase_rad, double phase_lead_rad) {
  const double wcg = HzToRadS(spec.crossover_hz);
  const double wb = HzToRadS(spec.lead_corner_hz), wh = HzToRadS(spec.lag_corner_hz);
  const double wi = HzToRadS(spec.integrator_corner_hz), wf = HzToRadS(spec.lowpass_corner_hz);
  const double numerator = -kPi + DegToRad(spec.phase_margin_deg) - plant_phase_rad +
                           spec.lowpass_order * std::atan(wcg / wf) +
                           spec.integrator_order * (kPi / 2.0 - std::atan(wcg / wi)) -
                           phase_lead_rad;
  return numerator / (std::atan(wcg / wb) - std::atan(wcg / wh));
}

StateSpace ResetBase(ResetStrategy strategy, const Crone1Spec& spec) {
  const double wb = HzToRadS(spec.lead_corner_hz), wh = HzToRadS(spec.lag_corner_hz);
  const double wi = HzToRadS(spec.integrator_corner_hz);
  auto one = [](double a, double b, double c, double d) {
    return StateSpace{Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Constant(1, 1, b),
                      Eigen::MatrixXd::Constant(1, 1, c), Eigen::MatrixXd::Constant(1, 1, d)};
  };
  switch (strategy) {
    case ResetStrategy::kIntegrator:
      return one(0.0, wi, 1.0, 0.0);
    case ResetStrategy::kFirstOrderFilter:
      return one(-wb, wb, 1.0, 0.0);
    case ResetStrategy::kLag:
      return one(-wb, wb, 1.0 - wb / wh, wb / wh);
    case ResetStrategy::kNone:
      break;
  }
  return StaticGain(1.0);
}

Zpk ResetBaseTransferFunction(ResetStrategy strategy, const Crone1Spec& spec) {
  const double wb = HzToRadS(spec.lead_corner_hz), wh = HzToRadS(spec.lag_corner_hz);
  const double wi = HzToRadS(spec.integrator_corner_hz);
  switch (strategy) {
    case ResetStrategy::kIntegrator:
      return Zpk(wi, {}, {Complex(0.0, 0.0)});
    case ResetStrategy::kFirstOrderFilter:
      return Zpk::LagFactor(wb);
    case ResetStrategy::kLag:
      return Zpk::LeadFactor(wh) * Zpk::LagFactor(wb);
    case ResetStrategy::kNone:
      break;
  }
  return Zpk();
}

double OustaloupExponent(ResetStrategy strategy, double nu) {
  return (strategy == ResetStrategy::kFirstOrderFilter || strategy == ResetStrategy::kLag)
             ? nu + 1.0
             : nu;
}

Zpk NonresetPart(ResetStrategy strategy, const Crone1Spec& spec, double nu) {
  const double wb = HzToRadS(spec.lead_corner_hz), wh = HzToRadS(spec.lag_corner_hz);
  const double wi = HzToRadS(spec.integrator_corner_hz), wf = HzToRadS(spec.lowpass_corner_hz);
  const Zpk fractional = Oustaloup(OustaloupExponent(strategy, nu), wb, wh, spec.oustaloup_cells);
  const Zpk lowpass = Power(Zpk::LagFactor(wf), spec.lowpass_order);
  switch (strategy) {
    case ResetStrategy::kNone:
      return IntegralFactor(wi, spec.integrator_order) * fractional * lowpass;
    case ResetStrategy::kIntegrator: {
      if (spec.integrator_order < 1)
        Fail("design.integrator_order", spec.integrator_order,
             "must be >= 1 for reset.strategy = integrator (the integrator is what resets)");
      // (w_I/s)^(n_I - 1) (1 + s/w_I)^n_I
      Zpk integral = Power(Zpk(wi, {}, {Complex(0.0, 0.0)}), spec.integrator_order - 1) *
                     Power(Zpk::LeadFactor(wi), spec.integrator_order);
      return integral * fractional * lowpass;
    }
    case ResetStrategy::kFirstOrderFilter: {
      if (spec.lowpass_order < 1)
        Fail("design.lowpass_order", spec.lowpass_order,
             "must be >= 1 for reset.strategy = fof (Sigma_nr would be improper)");
      return fractional * Zpk::LeadFactor(wh) * IntegralFactor(wi, spec.integrator_order) * lowpass;
    }
    case ResetStrategy::kLag:
      return fractional * IntegralFactor(wi, spec.integrator_order) * lowpass;
  }
  return Zpk();
}

Complex CroneResetDesign::ResetResponse(double omega_rad_s) const {
  // DesignCroneReset validated the reset part once.
  return DescribingFunctionOfValidated(reset, omega_rad_s);
}

Complex CroneResetDesign::ControllerResponse(double omega_rad_s) const {
  return nonreset.Evaluate(omega_rad_s) * ResetResponse(omega_rad_s);
}

std::pair<Complex, double> CroneResetDesign::ControllerResponseAndPhase(double omega_rad_s) const {
  const Complex reset_value = ResetResponse(omega_rad_s);
  double reset_phase = reset_base_tf.PhaseRad(omega_rad_s);
  if (reset.order() > 0) {
    reset_phase += WrapPi(std::arg(reset_value) - std::arg(reset_base_tf.Evaluate(omega_rad_s)));
  }
  return {nonreset.Evaluate(omega_rad_s) * reset_value,
          nonreset.PhaseRad(omega_rad_s) + reset_phase};
}

CroneResetDesign DesignCroneReset(const Plant& plant, const Crone1Spec& spec,
                                  const ResetSpec& reset) {
  spec.Validate();
  reset.Validate();
  CroneResetDesign d;
  d.spec = spec;
  d.reset_spec = reset;
  const double wcg = HzToRadS(spec.crossover_hz);
  const double plant_phase = plant.PhaseRad(wcg, spec.include_delay_in_design);

  d.reset_base_tf = ResetBaseTransferFunction(reset.strategy, spec);
  const StateSpace base = ResetBase(reset.strategy, spec);
  d.reset = reset.strategy == ResetStrategy::kNone ? ResetSystem{base, Eigen::MatrixXd(0, 0)}
                                                   : ConvexReset(base, reset.gamma, reset.p);
  d.phase_lead_rad = d.reset.order() == 0 ? 0.0 : PhaseLeadRad(d.reset, wcg);

  d.nu_linear = FractionalOrder(spec, plant_phase, 0.0);
  d.nu = FractionalOrder(spec, plant_phase, d.phase_lead_rad);
  if (!(d.nu >= 0.0 && d.nu <= 1.0)) {
    std::ostringstream why;
    why << "is out of reach: a phase margin of " << spec.phase_margin_deg << " deg there needs "
        << (reset.strategy == ResetStrategy::kNone ? "nu = " : "nu* = ") << d.nu
        << ", outside the [0, 1] of CRONE-1 (eq. "
        << (reset.strategy == ResetStrategy::kNone ? "alpha" : "nu*") << "; plant phase "
        << RadToDeg(plant_phase) << " deg, reset phase lead " << RadToDeg(d.phase_lead_rad)
        << " deg); move the crossover, widen [lead_corner_hz, "
        << "lag_corner_hz] or change the phase margin";
    Fail("design.crossover_hz", spec.crossover_hz, why.str());
  }
  const Zpk unit = NonresetPart(reset.strategy, spec, d.nu);
  d.oustaloup_exponent = OustaloupExponent(reset.strategy, d.nu);
  d.oustaloup_phase_ripple_rad =
      OustaloupPhaseRipple(d.oustaloup_exponent, HzToRadS(spec.lead_corner_hz),
                           HzToRadS(spec.lag_corner_hz), spec.oustaloup_cells);

  const double reset_gain = spec.c0_gain == C0Gain::kDescribingFunction
                                ? std::abs(d.ResetResponse(wcg))
                                : d.reset_base_tf.Magnitude(wcg);
  d.c0 = spec.gain_factor / (unit.Magnitude(wcg) * reset_gain * plant.Magnitude(wcg));
  d.nonreset = unit * d.c0;
  return d;
}

}  // namespace crest::crone

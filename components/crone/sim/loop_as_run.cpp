#include "crone/sim/loop_as_run.hpp"

#include <cmath>

#include "common/errors.hpp"
#include "crone/df/describing_function.hpp"

namespace crest::crone {

SampledLoop::SampledLoop(const DiscreteController& controller, const Zpk& nonreset,
                         const Plant& plant)
    : controller_(controller), nonreset_(nonreset), plant_(plant) {
  if (!(controller.sample_rate_hz > 0.0))
    throw InvalidSpec("the loop as run needs the controller's sample rate (it has " +
                      std::to_string(controller.sample_rate_hz) + " Hz)");
  if (plant.model() && !plant.data())
    discrete_plant_ =
        std::make_shared<const DiscretePlant>(*plant.model(), controller.sample_time_s());
  if (controller.reset_base.order() > 0) {
    resets_ = controller.Resets();
    reset_ = ConvexReset(controller.reset_base, controller.gamma, controller.p);
    if (resets_) ValidateForDescribingFunction(reset_);
  }
}

LoopPoint SampledLoop::Controller(double w) const {
  const Complex sampled = LinearResponse(controller_, w);
  Complex continuous = nonreset_.Evaluate(w);
  double phase = nonreset_.PhaseRad(w);
  Complex df_ratio(1.0, 0.0);
  if (reset_.order() > 0) {
    // A first-order base (the three strategies of section III) keeps its phase inside +-90 deg, so
    // its arg is its continuous phase.
    const Complex base = controller_.reset_base.Evaluate(w);
    continuous *= base;
    phase += std::arg(base);
    if (resets_) df_ratio = DescribingFunctionOfValidated(reset_, w) / base;
  }
  phase += std::arg(df_ratio) + WrapPi(std::arg(sampled) - std::arg(continuous));
  return {sampled * df_ratio, phase};
}

LoopPoint SampledLoop::operator()(double w) const {
  const LoopPoint c = Controller(w);
  if (!discrete_plant_)
    return {c.value * plant_.Evaluate(w, true), c.phase_rad + plant_.PhaseRad(w, true)};
  const Complex sampled = discrete_plant_->FrequencyResponse(w);
  const Complex continuous = plant_.Evaluate(w, true);
  // The hold delays by half a sample on average: take it out before comparing the phases.
  const double hold = -w * controller_.sample_time_s() / 2.0;
  const double phase =
      plant_.PhaseRad(w, true) + hold + WrapPi(std::arg(sampled) - std::arg(continuous) - hold);
  return {c.value * sampled, c.phase_rad + phase};
}

Complex SampledLoop::PlantResponse(double w) const {
  return discrete_plant_ ? discrete_plant_->FrequencyResponse(w) : plant_.Evaluate(w, true);
}

LoopFunction SampledLoop::AsFunction() const {
  auto self = std::make_shared<const SampledLoop>(*this);
  return [self](double w) { return (*self)(w); };
}

double BelowNyquistRadS(double sample_rate_hz) { return kPi * sample_rate_hz * (1.0 - 1e-9); }

std::pair<double, double> SampledAnalysisBand(const Crone1Spec& spec, const Plant& plant,
                                              double sample_rate_hz) {
  auto band = AnalysisBand(spec, plant);
  band.second = plant.data() ? std::min(band.second, BelowNyquistRadS(sample_rate_hz))
                             : BelowNyquistRadS(sample_rate_hz);
  return band;
}

SampledDesignAnalysis AnalyzeSampledDesign(const CroneResetDesign& design, const Plant& plant,
                                           const Plant& deployed_plant, double sample_rate_hz,
                                           std::optional<double> prewarp_hz,
                                           int latency_budget_samples) {
  SampledDesignAnalysis a;
  a.continuous = AnalyzeDesign(design, plant);
  a.sample_rate_hz = sample_rate_hz;
  a.latency_budget_samples = latency_budget_samples;
  a.loop_delay_s = deployed_plant.delay_s();
  a.band_rad_s = SampledAnalysisBand(design.spec, deployed_plant, sample_rate_hz);
  const auto [w_min, w_max] = a.band_rad_s;
  auto sampled = [&](const CroneResetDesign& d) {
    return SampledLoop(Discretize(d, sample_rate_hz, prewarp_hz), d.nonreset, deployed_plant);
  };
  const SampledLoop loop = sampled(design);
  a.resets = loop.resets();
  a.loop = loop.AsFunction();
  // The linear reference of the deployed loop: designed on the deployed plant, as the design was.
  ResetSpec linear = design.reset_spec;
  linear.p = 1.0;
  a.linear_loop = sampled(DesignCroneReset(deployed_plant, design.spec, linear)).AsFunction();
  a.margins = ComputeMargins(a.loop, w_min, w_max);
  a.linear_margins = ComputeMargins(a.linear_loop, w_min, w_max);
  return a;
}

}  // namespace crest::crone

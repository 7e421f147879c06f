#include "design/controller_design.hpp"

#include "common/errors.hpp"
#include "crone/stability/closed_loop.hpp"
#include "io/certificate_json.hpp"
#include "io/strict_yaml.hpp"

namespace crest::design {

using io::CertificationBasis;

namespace {

// The loop as deployed: the plant's delay plus D sample periods (the command computed from sample k
// drives the stage at k + D), in the model and in measured data alike.
io::DesignConfig WithLatencyBudget(io::DesignConfig config) {
  const int d = config.latency_budget_samples;
  if (d == 0) return config;
  const double extra_s = d / config.sample_rate_hz;
  if (config.plant_model) {
    const crone::Zpk& m = *config.plant_model;
    config.plant_model = crone::Zpk(m.gain(), m.zeros(), m.poles(), m.delay_s() + extra_s);
    config.plant = crone::Plant::FromModel(*config.plant_model);
  } else if (config.plant.data()) {
    const crone::FrequencyData& data = *config.plant.data();
    std::vector<crone::Complex> values = data.values();
    for (size_t i = 0; i < values.size(); ++i)
      values[i] *= std::polar(1.0, -data.omega_rad_s()[i] * extra_s);
    config.plant = crone::Plant::FromData(crone::FrequencyData(data.omega_rad_s(), values),
                                          config.plant.delay_s() + extra_s);
  }
  return config;
}

}  // namespace

DesignedController DesignController(const io::DesignConfig& given,
                                    const crone::CertifyOptions& options) {
  const io::DesignConfig config = WithLatencyBudget(given);
  DesignedController d;
  d.file.latency_budget_samples = config.latency_budget_samples;
  io::WithSource(config.source, [&] {
    d.design = crone::DesignCroneReset(config.plant, config.design, config.reset);
    d.file.controller = crone::Discretize(d.design, config.sample_rate_hz, config.prewarp_hz);
  });
  try {
    d.certificate =
        crone::CertifyDesign(d.design, config.plant_model, config.stability_delay, options);
    d.file.certificate = io::CertificateSummaryJson(*d.certificate);
  } catch (const InvalidSpec& e) {
    d.certificate_error = e.what();
    d.file.certificate = {{"certified", false}, {"status", "not_computed"}, {"reason", e.what()}};
  }
  if (config.plant_model) {
    d.file.basis =
        CertificationBasis{d.design.nonreset, *config.plant_model, config.stability_delay};
  }
  d.file.design = {{"source", config.source.name},
                   {"strategy", std::string(crone::ToString(config.reset.strategy))},
                   {"gamma", config.reset.gamma},
                   {"p", config.reset.p},
                   {"nu", d.design.nu},
                   {"c0", d.design.c0}};
  return d;
}

crone::StabilityCertificate CertifyWithFractions(const io::ControllerFile& file, double gamma,
                                                 double p) {
  if (!file.basis) {
    throw InvalidSpec(
        "controller file has no certification_basis: new gamma and p cannot be certified");
  }
  crone::ValidateResetFractions(gamma, p, "");
  const crone::DiscreteController& c = file.controller;
  crone::ResetClosedLoop loop = crone::BuildClosedLoop(
      crone::ReducedResetPart(c.reset_base, c.strategy, gamma, p),
      crone::NonresetAndPlant(file.basis->nonreset, file.basis->plant, file.basis->delay));
  loop.delay = file.basis->delay.ToString();
  return crone::CertifyStability(loop);
}

}  // namespace crest::design

#include "design/controller_design.hpp"

#include "common/errors.hpp"
#include "crone/stability/closed_loop.hpp"
#include "io/certificate_json.hpp"
#include "io/strict_yaml.hpp"

namespace crest::design {

using io::CertificationBasis;

DesignedController DesignController(const io::DesignConfig& config,
                                    const crone::CertifyOptions& options) {
  DesignedController d;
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

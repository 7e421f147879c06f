#include "design/controller_design.hpp"

#include <chrono>
#include <cmath>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "crone/stability/closed_loop.hpp"
#include "crone/stability/frequency_domain.hpp"
#include "io/certificate_json.hpp"
#include "io/strict_yaml.hpp"

namespace crest::design {

using io::CertificationBasis;

io::DesignConfig LoopAsDeployed(io::DesignConfig config) {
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
    config.plant = crone::Plant::FromData(
        crone::FrequencyData(data.omega_rad_s(), values, config.plant_integrators),
        config.plant.delay_s() + extra_s);
  }
  return config;
}

std::optional<CertificationBasis> BasisOf(const io::DesignConfig& config,
                                          const crone::Zpk& nonreset) {
  if (config.plant_model)
    return CertificationBasis{nonreset, crone::Plant::FromModel(*config.plant_model),
                              config.stability_delay, ""};
  if (config.plant.data())
    return CertificationBasis{nonreset, config.plant, config.stability_delay,
                              config.plant_data_file.string()};
  return std::nullopt;
}

crone::StabilityCertificate CertifyOnBasis(const crone::ResetSystem& reset_part,
                                           const CertificationBasis& basis,
                                           const crone::CertifyOptions& options) {
  const crone::Plant& plant = basis.plant;
  if (plant.model())
    return crone::CertifyLoop(reset_part, basis.nonreset, *plant.model(), basis.delay, options);
  if (!basis.delay.exact) {
    throw InvalidSpec("stability.delay",
                      "stability.delay = " + basis.delay.ToString() +
                          ": a measured plant is certified with its delay as measured; use exact");
  }
  return crone::CertifyInFrequency(
      reset_part, crone::LoopResponse::FromData(basis.nonreset, *plant.data(), plant.delay_s()),
      "exact");
}

crone::StabilityCertificate CertifyConfigured(const io::DesignConfig& given,
                                              const crone::CroneResetDesign& design,
                                              const crone::CertifyOptions& options) {
  const io::DesignConfig config = LoopAsDeployed(given);
  const std::optional<CertificationBasis> basis = BasisOf(config, design.nonreset);
  if (!basis) return crone::CertifyDesign(design, std::nullopt, config.stability_delay, options);
  return CertifyOnBasis(crone::ReducedResetPart(design), *basis, options);
}

DesignedController DesignController(const io::DesignConfig& given,
                                    const crone::CertifyOptions& options) {
  const io::DesignConfig config = LoopAsDeployed(given);
  DesignedController d;
  d.file.latency_budget_samples = config.latency_budget_samples;
  io::WithSource(config.source, [&] {
    d.design = crone::DesignCroneReset(config.plant, config.design, config.reset);
    d.file.controller = crone::Discretize(d.design, config.sample_rate_hz, config.prewarp_hz);
  });
  try {
    d.certificate = CertifyConfigured(given, d.design, options);
    d.file.certificate = io::CertificateSummaryJson(*d.certificate);
  } catch (const InvalidSpec& e) {
    d.certificate_error = e.what();
    d.file.certificate = {{"certified", false}, {"status", "not_computed"}, {"reason", e.what()}};
  }
  d.file.certificate["scope"] = CertificateScopeJson(given);
  d.file.basis = BasisOf(config, d.design.nonreset);
  d.file.design = {{"source", config.source.name},
                   {"strategy", std::string(crone::ToString(config.reset.strategy))},
                   {"gamma", config.reset.gamma},
                   {"p", config.reset.p},
                   {"nu", d.design.nu},
                   {"c0", d.design.c0}};
  return d;
}

crone::StabilityCertificate CertifyWithFractions(const io::ControllerFile& file, double gamma,
                                                 double p, const crone::CertifyOptions& options) {
  if (!file.basis) {
    throw InvalidSpec(
        "controller file has no certification_basis: new gamma and p cannot be certified");
  }
  crone::ValidateResetFractions(gamma, p, "");
  const crone::DiscreteController& c = file.controller;
  return CertifyOnBasis(crone::ReducedResetPart(c.reset_base, c.strategy, gamma, p), *file.basis,
                        options);
}

namespace {

bool Same(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(std::abs(b), 1e-300); }

// "" when the loaded Sigma_nr is the basis's, discretised as the file says; else what differs.
std::string NonresetDiffers(const crone::DiscreteController& c, const crone::Zpk& basis) {
  const std::optional<double> prewarp =
      c.prewarp_hz ? std::optional<double>(crone::HzToRadS(*c.prewarp_hz)) : std::nullopt;
  const crone::DiscreteCascade want =
      crone::Tustin(crone::ToCascade(basis), c.sample_time_s(), prewarp);
  const crone::DiscreteCascade& have = c.nonreset;
  if (have.sections.size() != want.sections.size())
    return "nonreset has " + std::to_string(have.sections.size()) +
           " sections, the certification basis gives " + std::to_string(want.sections.size());
  if (!Same(have.gain, want.gain))
    return "nonreset.gain is " + FormatNumber(have.gain) + ", the certification basis gives " +
           FormatNumber(want.gain);
  for (size_t i = 0; i < want.sections.size(); ++i) {
    const crone::DiscreteSection &h = have.sections[i], &w = want.sections[i];
    const std::pair<const char*, std::pair<double, double>> coefficients[] = {{"b0", {h.b0, w.b0}},
                                                                              {"b1", {h.b1, w.b1}},
                                                                              {"b2", {h.b2, w.b2}},
                                                                              {"a1", {h.a1, w.a1}},
                                                                              {"a2", {h.a2, w.a2}}};
    for (const auto& [name, v] : coefficients)
      if (!Same(v.first, v.second))
        return "nonreset section " + std::to_string(i) + " " + name + " is " +
               FormatNumber(v.first) + ", the certification basis gives " + FormatNumber(v.second);
  }
  return {};
}

// "" when the loaded reset element is its base's with the file's gamma and p; else what differs.
std::string ResetDiffers(const crone::DiscreteController& c) {
  if (c.strategy == crone::ResetStrategy::kNone)
    return c.reset.order() == 0 ? "" : "reset has states but strategy none";
  const crone::DiscreteReset want = crone::WithResetFractions(c, c.gamma, c.p).reset;
  const std::pair<const char*, std::pair<const Eigen::MatrixXd*, const Eigen::MatrixXd*>>
      matrices[] = {{"Ad", {&c.reset.Ad, &want.Ad}},
                    {"Bd", {&c.reset.Bd, &want.Bd}},
                    {"C", {&c.reset.C, &want.C}},
                    {"D", {&c.reset.D, &want.D}},
                    {"reset_matrix", {&c.reset.reset_matrix, &want.reset_matrix}}};
  for (const auto& [name, m] : matrices) {
    const Eigen::MatrixXd &h = *m.first, &w = *m.second;
    if (h.rows() != w.rows() || h.cols() != w.cols())
      return std::string("reset.") + name + " is " + std::to_string(h.rows()) + "x" +
             std::to_string(h.cols()) + ", its base gives " + std::to_string(w.rows()) + "x" +
             std::to_string(w.cols());
    for (Eigen::Index i = 0; i < w.rows(); ++i)
      for (Eigen::Index j = 0; j < w.cols(); ++j)
        if (!Same(h(i, j), w(i, j)))
          return std::string("reset.") + name + "(" + std::to_string(i) + ", " + std::to_string(j) +
                 ") is " + FormatNumber(h(i, j)) + ", its base with gamma " +
                 FormatNumber(c.gamma) + " and p " + FormatNumber(c.p) + " gives " +
                 FormatNumber(w(i, j));
  }
  return {};
}

}  // namespace

CertificateCheck VerifyCertificate(const io::ControllerFile& file) {
  const auto t0 = std::chrono::steady_clock::now();
  CertificateCheck check;
  const auto done = [&](std::string refusal) {
    check.refusal = std::move(refusal);
    check.verified = check.refusal.empty();
    check.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return check;
  };
  if (!io::IsCertified(file)) return done("it does not claim a certificate");
  if (!file.basis)
    return done("it claims a certificate but has no certification_basis to check it against");
  if (std::string d = NonresetDiffers(file.controller, file.basis->nonreset); !d.empty())
    return done(d + ": the coefficients are not the ones the certificate was made for");
  if (std::string d = ResetDiffers(file.controller); !d.empty())
    return done(d + ": the coefficients are not the ones the certificate was made for");
  try {
    // The certificate and its own checks (the frequency-domain second opinion is crest
    // stability's).
    crone::CertifyOptions options;
    options.frequency_domain = false;
    check.certificate =
        CertifyWithFractions(file, file.controller.gamma, file.controller.p, options);
  } catch (const std::exception& e) {
    return done(std::string("the certificate cannot be solved again: ") + e.what());
  }
  if (!check.certificate->certified())
    return done("solved again on the loaded controller and its plant, it does not hold (" +
                check.certificate->reason + ")");
  return done("");
}

std::string DelayTreatmentInWords(const crone::DelayTreatment& delay, double delay_s) {
  if (!(delay_s > 0.0)) return "a loop without delay";
  const std::string loop = "the loop's " + FormatNumber(delay_s * 1e6) + " us delay";
  if (delay.exact) return loop + " exactly";
  if (delay.ignores_delay()) return loop + " ignored (the paper's choice)";
  return loop + " replaced by its " + delay.ToString() + " approximant";
}

nlohmann::json CertificateScopeJson(const io::DesignConfig& given) {
  const io::DesignConfig config = LoopAsDeployed(given);
  const double loop_delay_s =
      config.plant_model ? config.plant_model->delay_s() : config.plant.delay_s();
  std::string plant = "none";
  if (config.plant_model) {
    plant = "model";
  } else if (const auto& data = config.plant.data()) {
    plant = "measured: " + config.plant_data_file.string() + ", " +
            FormatNumber(crone::RadSToHz(data->omega_rad_s().front())) + " to " +
            FormatNumber(crone::RadSToHz(data->omega_rad_s().back())) + " Hz";
  }
  return {{"delay", config.stability_delay.ToString()},
          {"loop_delay_s", loop_delay_s},
          {"plant", plant},
          {"sample_rate_hz", config.sample_rate_hz},
          {"latency_budget_samples", config.latency_budget_samples},
          {"words", DelayTreatmentInWords(config.stability_delay, loop_delay_s)}};
}

std::vector<CertifiableEdge> CertifiableRange(const io::DesignConfig& config,
                                              const std::vector<double>& gammas,
                                              crone::DelayTreatment delay, double step) {
  if (!config.plant_model && !config.plant.data())
    throw InvalidSpec("plant", "the certifiable range needs a plant model or measured data");
  if (!(step > 0.0 && step < 1.0))
    throw InvalidSpec("range step " + FormatNumber(step) + " must be in (0, 1)");
  crone::CertifyOptions options;
  options.frequency_domain = false;
  options.trajectories = 4;
  io::DesignConfig with_delay = config;
  with_delay.stability_delay = delay;
  const crone::Plant deployed = LoopAsDeployed(config).plant;
  std::vector<CertifiableEdge> edges;
  for (double gamma : gammas) {
    crone::ValidateResetFractions(gamma, 0.5, "range: ");
    auto certified = [&](double p) {
      crone::ResetSpec reset = config.reset;
      reset.gamma = gamma;
      reset.p = p;
      const crone::CroneResetDesign d = crone::DesignCroneReset(deployed, config.design, reset);
      return CertifyConfigured(with_delay, d, options).certified();
    };
    CertifiableEdge edge{gamma, std::nullopt, false};
    const int steps = static_cast<int>(std::floor(1.0 / step + 1e-9));
    int k = 1;  // p = 1 - k step
    for (; k <= steps && certified(std::max(0.0, 1.0 - k * step)); ++k) {
    }
    if (k > 1) {
      double in = 1.0 - (k - 1) * step, out = std::max(0.0, 1.0 - k * step);
      if (k > steps) {
        edge.p_min = std::max(0.0, in);
      } else {
        for (int i = 0; i < 4; ++i) {
          const double mid = 0.5 * (in + out);
          (certified(mid) ? in : out) = mid;
        }
        edge.p_min = in;
        for (int j = k + 1; j <= steps && !edge.gap; ++j)
          edge.gap = certified(std::max(0.0, 1.0 - j * step));
      }
    }
    edges.push_back(edge);
  }
  return edges;
}

}  // namespace crest::design

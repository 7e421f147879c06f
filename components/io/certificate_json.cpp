#include "io/certificate_json.hpp"

#include "io/json_util.hpp"

namespace crest::io {

namespace {

nlohmann::json VectorJson(const Eigen::VectorXd& v) {
  nlohmann::json j = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) j.push_back(v(i));
  return j;
}

nlohmann::json IntervalJson(const std::optional<std::pair<double, double>>& interval) {
  if (!interval) return nullptr;
  auto end = [](double x) {
    return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(x > 0 ? "inf" : "-inf");
  };
  return {end(interval->first), end(interval->second)};
}

}  // namespace

nlohmann::json CertificateSummaryJson(const crone::StabilityCertificate& c) {
  return {{"certified", c.certified()},
          {"status", std::string(crone::ToString(c.status))},
          {"method", c.method},
          {"delay", c.delay},
          {"margin", c.margin},
          {"reason", c.reason.empty() ? nlohmann::json() : nlohmann::json(c.reason)},
          {"beta", VectorJson(c.beta)},
          {"p_rho", MatrixToJson(c.p_rho)}};
}

nlohmann::json CertificateToJson(const crone::StabilityCertificate& c) {
  nlohmann::json j = CertificateSummaryJson(c);
  const auto& v = c.verification;
  j["states"] = c.states;
  j["reset_states"] = c.reset_states;
  j["base_linear_stable"] = c.base_linear_stable;
  j["base_max_real_eigenvalue_rad_s"] = c.base_max_real_eigenvalue;
  j["p_eigenvalues"] = VectorJson(c.p_eigenvalues);
  j["coordinates"] =
      "p_eigenvalues and margin are in the conditioned coordinates x = T x_hat with A_cl divided "
      "by its spectral radius; beta and p_rho in the original ones";
  j["spectral_radius_rad_s"] = c.spectral_radius;
  // The LMI's solution and its independent checks, where the LMI was solved; a certificate of the
  // frequency-domain test (the plant's delay exactly) has no solution to check: its verification is
  // the test's own verdict on its grid and Nyquist count.
  if (c.csdp_status.empty()) {
    j["csdp"] = nullptr;
    j["verification"] = {
        {"passed", c.status == crone::CertificateStatus::kCertified},
        {"by", "the " + c.method +
                   " test itself (its beta interval on its frequency grid and the Nyquist count "
                   "of the base loop): no LMI solution was made, so none is checked"}};
  } else {
    j["csdp"] = {{"code", c.csdp_code}, {"status", c.csdp_status}};
    j["verification"] = {{"passed", v.passed},
                         {"min_p_eigenvalue", v.min_p_eigenvalue},
                         {"max_lyapunov_eigenvalue", v.max_lyapunov_eigenvalue},
                         {"equality_residual", v.equality_residual},
                         {"reset_map_max_eigenvalue", v.reset_map_max_eigenvalue},
                         {"trajectories", v.trajectories},
                         {"resets", v.resets},
                         {"worst_reset_increase", v.worst_reset_increase},
                         {"worst_flow_increase", v.worst_flow_increase}};
  }
  if (c.frequency_domain.applicable) {
    const crone::FrequencyDomainCheck& f = c.frequency_domain;
    j["frequency_domain"] = {{"beta_interval", IntervalJson(f.beta_interval)},
                             {"p_rho", 1.0},
                             {"frequencies", f.frequencies}};
    if (f.nyquist_unstable_poles) {
      auto hz = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
      j["frequency_domain"]["nyquist_unstable_poles"] = *f.nyquist_unstable_poles;
      j["frequency_domain"]["lower_binding"] = f.lower_binding;
      j["frequency_domain"]["upper_binding"] = f.upper_binding;
      j["frequency_domain"]["lower_binding_hz"] = hz(f.lower_binding_hz);
      j["frequency_domain"]["upper_binding_hz"] = hz(f.upper_binding_hz);
    }
  } else {
    j["frequency_domain"] = nullptr;
  }
  j["lmi_beta_interval"] = IntervalJson(c.lmi_beta_interval);
  j["lmi_range_coverage"] =
      c.lmi_range_coverage ? nlohmann::json(*c.lmi_range_coverage) : nlohmann::json();
  j["methods_agree"] = c.methods_agree ? nlohmann::json(*c.methods_agree) : nlohmann::json();
  if (c.beta.size() == 1 && c.p_rho.size() == 1) j["beta_over_p_rho"] = c.beta(0) / c.p_rho(0, 0);
  return j;
}

}  // namespace crest::io

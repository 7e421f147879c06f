// crest stability CONFIG.yaml [--json] [--delay exact|ignore|pade:N] [--range]
#include <cstdio>
#include <iostream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "crest/cli.hpp"
#include "crone/stability/certificate.hpp"
#include "design/controller_design.hpp"
#include "io/certificate_json.hpp"
#include "io/design_config.hpp"

namespace crest::cli {
namespace {

using namespace crest::crone;

struct StabilityOptions {
  std::string config;
  bool json = false;
  std::string delay;
  bool range = false;
};

// The smallest certified p per gamma (design::CertifiableRange), as a table or JSON.
int RunRange(const io::DesignConfig& config, bool json) {
  std::vector<double> gammas;
  for (int i = 0; i < 10; ++i) gammas.push_back(0.1 * i);
  std::vector<design::CertifiableEdge> edges;
  io::WithSource(config.source,
                 [&] { edges = design::CertifiableRange(config, gammas, config.stability_delay); });
  nlohmann::json j = {{"source", config.source.name},
                      {"strategy", std::string(ToString(config.reset.strategy))},
                      {"delay", config.stability_delay.ToString()},
                      {"edges", nlohmann::json::array()}};
  for (const auto& e : edges) {
    j["edges"].push_back({{"gamma", e.gamma},
                          {"p_min", e.p_min ? nlohmann::json(*e.p_min) : nlohmann::json()},
                          {"gap", e.gap}});
  }
  if (json) {
    std::cout << j.dump(2) << "\n";
    return kOk;
  }
  std::cout << "crest stability " << config.source.name << " --range ("
            << j["strategy"].get<std::string>() << ", delay: " << j["delay"].get<std::string>()
            << ")\n"
            << "  gamma  certified for p >=\n";
  for (const auto& e : edges) {
    std::cout << "  " << FormatFixed(e.gamma, 1) << "    "
              << (e.p_min ? FormatFixed(*e.p_min, 3) : std::string("none (p <= 0.95)"))
              << (e.gap ? "  (and again lower: not one interval)" : "") << "\n";
  }
  return kOk;
}

// Numbers for reading, four significant digits ("1.483e-05"), in lists too; --json keeps every
// digit.
std::string Brief(const nlohmann::json& j) {
  if (j.is_number_float()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", j.get<double>());
    return buf;
  }
  if (j.is_array()) {
    std::string s = "[";
    for (size_t i = 0; i < j.size(); ++i) s += (i ? ", " : "") + Brief(j[i]);
    return s + "]";
  }
  return j.is_string() ? j.get<std::string>() : j.dump();
}

std::string Interval(const nlohmann::json& j) {
  if (j.is_null()) return "empty (no beta works)";
  auto end = [](const nlohmann::json& x) {
    return x.is_number() ? std::to_string(x.get<double>()) : x.get<std::string>();
  };
  return "(" + end(j[0]) + ", " + end(j[1]) + ")";
}

int RunStability(const StabilityOptions& o) {
  io::DesignConfig config = io::LoadDesignConfig(o.config);
  if (!o.delay.empty()) config.stability_delay = DelayTreatment::Parse(o.delay);
  if (o.range) return RunRange(config, o.json);
  nlohmann::json j;
  io::WithSource(config.source, [&] {
    if (config.plant_model && config.plant_model->poles().empty()) {
      throw InvalidSpec("plant.denominator",
                        "plant has no states (its denominator is a constant): the stability "
                        "certificate needs a dynamic, strictly proper plant model");
    }
    // Designed as crest design does, on the loop as deployed (the latency budget's delay added).
    const CroneResetDesign design =
        DesignCroneReset(design::LoopAsDeployed(config).plant, config.design, config.reset);
    j = io::CertificateToJson(design::CertifyConfigured(config, design));
  });
  j["source"] = config.source.name;
  j["scope"] = design::CertificateScopeJson(config);
  if (o.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    const auto& v = j["verification"];
    std::cout << "crest stability " << config.source.name << "\n"
              << "  certified           " << (j["certified"].get<bool>() ? "yes" : "NO") << " ("
              << j["status"].get<std::string>() << ", " << j["method"].get<std::string>()
              << ", delay: " << j["delay"].get<std::string>() << ")\n"
              << "  covers              " << j["scope"]["words"].get<std::string>() << "\n";
    if (!j["reason"].is_null())
      std::cout << "  reason              " << j["reason"].get<std::string>() << "\n";
    std::cout << "  states              " << j["states"] << " (" << j["reset_states"] << " reset)\n"
              << "  base linear loop    "
              << (j["base_linear_stable"].get<bool>() ? "stable" : "NOT stable") << "\n";
    if (j["reset_states"].get<int>() > 0 && j["base_linear_stable"].get<bool>()) {
      if (!j["csdp"].is_null())  // the LMI was solved: its solution and independent checks
        std::cout << "  margin t*           " << Brief(j["margin"]) << "\n"
                  << "  beta, P_rho         " << Brief(j["beta"]) << ", " << Brief(j["p_rho"])
                  << "\n"
                  << "  eig P               " << Brief(j["p_eigenvalues"]) << "\n"
                  << "  verification        " << (v["passed"].get<bool>() ? "passed" : "FAILED")
                  << ": min eig P " << Brief(v["min_p_eigenvalue"]) << ", max eig A'P+PA "
                  << Brief(v["max_lyapunov_eigenvalue"]) << ", equality residual "
                  << Brief(v["equality_residual"]) << ", " << v["resets"]
                  << " simulated resets, worst dV/V at a reset " << Brief(v["worst_reset_increase"])
                  << "\n";
      if (j["method"] == "frequency-domain H_beta") {
        const auto& f = j["frequency_domain"];
        std::cout << "  base loop (Nyquist) " << f["nyquist_unstable_poles"]
                  << " closed-loop poles in the right half plane\n"
                  << "  beta interval       " << Interval(f["beta_interval"]) << "\n"
                  << "  bound from below by " << f["lower_binding"].get<std::string>() << "\n"
                  << "  bound from above by " << f["upper_binding"].get<std::string>() << "\n"
                  << "  frequencies         " << Brief(f["frequencies"]) << "\n";
        if (j["certified"].get<bool>()) {
          std::cout << "  beta                " << Brief(j["beta"])
                    << " for P_rho = 1 (min Re H/|H| " << Brief(j["margin"]) << ")\n";
        }
      } else if (!j["frequency_domain"].is_null()) {
        std::cout << "  beta/P_rho          " << Brief(j.value("beta_over_p_rho", 0.0)) << "\n"
                  << "  frequency domain    beta in "
                  << Interval(j["frequency_domain"]["beta_interval"]) << " for P_rho = 1\n"
                  << "  LMI                 beta in " << Interval(j["lmi_beta_interval"])
                  << " for P_rho = 1\n"
                  << "  methods agree       " << (j["methods_agree"].get<bool>() ? "yes" : "NO")
                  << "\n";
      }
    }
  }
  return j["certified"].get<bool>() ? kOk : kNotCertified;
}

}  // namespace

void AddStabilityCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<StabilityOptions>();
  CLI::App* cmd =
      app.add_subcommand("stability", "H_beta stability certificate of a design (Theorem 2)");
  cmd->add_option("config", o->config, "design config (YAML)")->required();
  cmd->add_flag("--json", o->json, "print the certificate as JSON");
  cmd->add_flag("--range", o->range,
                "for gamma = 0, 0.1, ..., 0.9: the smallest certified p of the config's strategy");
  cmd->add_option("--delay", o->delay,
                  "plant delay: exact (frequency-domain H_beta), ignore (paper) or pade:N (LMI); "
                  "overrides the config");
  cmd->callback(
      [o, exit_code] { *exit_code = Guard("stability", [&] { return RunStability(*o); }); });
  cmd->footer("Exit code 0 when certified, 3 when not, 2 for bad input.");
}

}  // namespace crest::cli

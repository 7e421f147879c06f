// crest design CONFIG.yaml [--json] [--eval-hz F1,F2,...] [--out DIR]
#include <cstdio>
#include <iostream>
#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "crest/cli.hpp"
#include "crone/sim/discrete_controller.hpp"
#include "design/controller_design.hpp"
#include "experiments/figures.hpp"
#include "io/certificate_json.hpp"
#include "io/controller_file.hpp"
#include "io/design_report.hpp"

namespace crest::cli {
namespace {

using namespace crest::crone;

struct DesignOptions {
  std::string config;
  bool json = false;
  std::vector<double> eval_hz;
  std::string out;
};

std::string Fixed(const nlohmann::json& v, int digits, const char* unit = "") {
  if (v.is_null()) return "none";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f%s", digits, v.get<double>(), unit);
  return buf;
}

// "    reset design      crossover 100.00 Hz, phase margin 43.01 deg, gain margin 12.10 dB".
std::string MarginLine(const char* what, const nlohmann::json& m) {
  return std::string("    ") + what + "crossover " + Fixed(m["crossover_hz"], 2, " Hz") +
         ", phase margin " + Fixed(m["phase_margin_deg"], 2, " deg") + ", gain margin " +
         Fixed(m["gain_margin_db"], 2, " dB") + "\n";
}

std::string Summary(const nlohmann::json& j) {
  std::ostringstream out;
  const auto& ol = j["open_loop"];
  const auto& lin = j["linear_reference"]["open_loop"];
  const auto& run = j["loop_as_run"];
  out << "crest design " << j["source"].get<std::string>() << "\n"
      << "  reset strategy      " << j["strategy"].get<std::string>()
      << ", gamma = " << j["gamma"].get<double>() << ", p = " << j["p"].get<double>() << "\n"
      << "  nu (eq. alpha)      " << Fixed(j["nu_linear"], 4)
      << "   order of the linear CRONE-1 design\n"
      << "  Phi_r(w_cg)         " << Fixed(j["phase_lead_deg"], 3, " deg")
      << "   describing-function phase lead of Sigma*_r\n"
      << "  nu* (eq. nu*)       " << Fixed(j["nu"], 4) << "   order used\n"
      << "  C0                  " << j["c0"].get<double>() << "   ("
      << j["design_basis"]["c0_gain"].get<std::string>() << " gain)\n"
      << "  Oustaloup           exponent " << Fixed(j["oustaloup"]["exponent"], 4) << ", "
      << j["oustaloup"]["cells"].get<int>() << " cells, phase ripple "
      << Fixed(j["oustaloup"]["phase_ripple_deg"], 3, " deg") << "\n"
      << "  open loop as it runs: " << FormatNumber(run["sample_rate_hz"].get<double>())
      << " Hz, zero-order hold, latency budget " << run["latency_budget_samples"].get<int>()
      << ", plant delay " << FormatNumber(run["plant_delay_s"].get<double>() * 1e6)
      << " us, up to Nyquist" << (j["p"].get<double>() < 1.0 ? " (DF form)" : "") << ":\n"
      << MarginLine("reset design      ", ol) << MarginLine("linear (p = 1)    ", lin)
      << "  open loop continuous (the paper's: no hold), DF, plant with its delay and the budget:\n"
      << MarginLine("reset design      ", j["open_loop_continuous"])
      << MarginLine("linear (p = 1)    ", j["linear_reference"]["open_loop_continuous"]);
  if (const auto& band = j["analysis_band_hz"]; band["within_measured_data"].get<bool>())
    out << "    margins looked for inside the measured data only: "
        << FormatNumber(band["from"].get<double>()) << " to "
        << FormatNumber(band["to"].get<double>()) << " Hz\n";
  for (const auto& a : j["gain_advantage_db"]) {
    out << "  gain advantage      " << Fixed(a["db"], 2, " dB") << " at " << a["hz"].get<double>()
        << " Hz over the linear design (positive is better)\n";
  }
  for (const auto& w : j["warnings"])
    out << "  warning             " << w.get<std::string>() << "\n";
  if (j.contains("certificate")) {
    const auto& c = j["certificate"];
    out << "  stability           "
        << (c.value("certified", false) ? "certified" : "NOT certified");
    if (c.contains("method")) out << " (" << c["method"].get<std::string>() << ")";
    if (c.contains("reason") && !c["reason"].is_null())
      out << ": " << c["reason"].get<std::string>();
    out << "\n";
    if (c.contains("scope"))
      out << "  certificate covers  " << c["scope"]["words"].get<std::string>() << ", "
          << FormatNumber(c["scope"]["sample_rate_hz"].get<double>()) << " Hz\n";
  }
  return out.str();
}

std::string Markdown(const nlohmann::json& j, const std::string& bode_file,
                     const std::string& nyquist_file) {
  std::ostringstream md;
  const auto& ol = j["open_loop"];
  const auto& olc = j["open_loop_continuous"];
  const auto& run = j["loop_as_run"];
  md << "# CRONE reset design: " << j["source"].get<std::string>() << "\n\n"
     << "Strategy **" << j["strategy"].get<std::string>()
     << "** reset, gamma = " << j["gamma"].get<double>() << ", p = " << j["p"].get<double>()
     << ".\n\n"
     << "| quantity | value | meaning |\n|---|---|---|\n"
     << "| nu | " << Fixed(j["nu_linear"], 4)
     << " | order of the linear CRONE-1 design, eq. (alpha) |\n"
     << "| Phi_r(w_cg) | " << Fixed(j["phase_lead_deg"], 3, " deg")
     << " | DF phase lead of Sigma*_r at the crossover |\n"
     << "| nu* | " << Fixed(j["nu"], 4) << " | renewed order, eq. (nu*) |\n"
     << "| C0 | " << j["c0"].get<double>() << " | unit loop gain at w_cg ("
     << j["design_basis"]["c0_gain"].get<std::string>() << " gain) |\n"
     << "| crossover | " << Fixed(ol["crossover_hz"], 2, " Hz") << " | open loop as it runs ("
     << FormatNumber(run["sample_rate_hz"].get<double>())
     << " Hz: sections, zero-order hold, latency budget "
     << run["latency_budget_samples"].get<int>() << ", plant delay; "
     << run["reset_form"].get<std::string>() << ") |\n"
     << "| phase margin | " << Fixed(ol["phase_margin_deg"], 2, " deg") << " | same |\n"
     << "| gain margin | " << Fixed(ol["gain_margin_db"], 2, " dB") << " | same |\n"
     << "| lower gain margin | " << Fixed(ol["lower_gain_margin_db"], 2, " dB") << " | same |\n"
     << "| phase margin asked | " << Fixed(j["spec"]["phase_margin_deg"], 2, " deg")
     << " | the spec, at " << Fixed(j["spec"]["crossover_hz"], 2, " Hz") << " |\n"
     << "| crossover, continuous | " << Fixed(olc["crossover_hz"], 2, " Hz")
     << " | the paper's: continuous controller, DF, plant with its delay (and the budget's), no "
        "hold "
        "|\n"
     << "| phase margin, continuous | " << Fixed(olc["phase_margin_deg"], 2, " deg")
     << " | same |\n"
     << "| gain margin, continuous | " << Fixed(olc["gain_margin_db"], 2, " dB") << " | same |\n";
  for (const auto& a : j["gain_advantage_db"]) {
    md << "| gain advantage at " << a["hz"].get<double>() << " Hz | " << Fixed(a["db"], 2, " dB")
       << " | over the linear design (p = 1); positive is better |\n";
  }
  if (!j["warnings"].empty()) md << "\n";
  for (const auto& w : j["warnings"]) md << "**Warning:** " << w.get<std::string>() << ".\n\n";
  const auto& band = j["analysis_band_hz"];
  md << "\nMargins were looked for from " << FormatNumber(band["from"].get<double>()) << " to "
     << FormatNumber(band["to"].get<double>()) << " Hz"
     << (band["within_measured_data"].get<bool>()
             ? ", inside the plant's measured data: nothing outside it is known or claimed"
             : " (Nyquist)")
     << ".\n";
  md << "\nThe design basis: the plant phase in eq. (alpha) "
     << (j["design_basis"]["include_delay_in_design"].get<bool>() ? "includes" : "leaves out")
     << " the delay (the paper leaves it out); every margin above is computed on the plant with "
        "its delay.\n\n";
  if (const auto& at = run["at_crossover_deg"]; at.is_object())
    md << "At the crossover as run, the zero-order hold costs " << Fixed(at["hold"], 2, " deg")
       << ", the latency budget " << Fixed(at["latency_budget"], 2, " deg")
       << " and the plant's delay " << Fixed(at["plant_delay"], 2, " deg") << " of phase.\n\n";
  if (j.contains("certificate")) {
    const auto& c = j["certificate"];
    md << "**Stability:** " << (c.value("certified", false) ? "certified" : "**not certified**");
    if (c.contains("method")) md << " by the " << c["method"].get<std::string>() << " test";
    if (c.contains("scope")) md << ", with " << c["scope"]["words"].get<std::string>();
    md << ".";
    if (c.contains("reason") && !c["reason"].is_null())
      md << " " << c["reason"].get<std::string>() << ".";
    md << "\n\n";
  }
  if (!bode_file.empty()) md << "![open loop](" << bode_file << ")\n";
  if (!nyquist_file.empty()) md << "\n![Nyquist](" << nyquist_file << ")\n";
  return md.str();
}

int RunDesign(const DesignOptions& o) {
  CheckFrequencies(o.eval_hz, "--eval-hz");
  const io::DesignConfig config = io::LoadDesignConfig(o.config);
  design::DesignedController designed = design::DesignController(config);
  const CroneResetDesign& design = designed.design;
  io::ControllerFile& controller = designed.file;
  // Both on the deployed plant (its delay includes the latency budget, as the design's does): the
  // continuous margins leave out only the hold and the sections as run.
  const crone::Plant deployed = design::LoopAsDeployed(config).plant;
  const SampledDesignAnalysis as_run =
      AnalyzeSampledDesign(design, deployed, deployed, config.sample_rate_hz, config.prewarp_hz,
                           config.latency_budget_samples);
  const DesignAnalysis& analysis = as_run.continuous;
  nlohmann::json report = io::DesignToJson(config, design, as_run, o.eval_hz);
  report["certificate"] =
      designed.certificate ? io::CertificateToJson(*designed.certificate) : controller.certificate;
  report["certificate"]["scope"] = controller.certificate["scope"];
  // The controller file keeps the design's summary (not its frequency evaluations).
  controller.design = report;
  controller.design.erase("eval");
  controller.design.erase("certificate");

  if (!o.out.empty()) {
    // Everything is computed before the first file is written; each file is written atomically.
    const std::filesystem::path dir(o.out);
    // The loops as run (what the margins are of), and the reset design's continuous loop beside
    // them (the paper's).
    const std::vector<experiments::LabelledDesign> designs = {
        {"linear CRONE (p = 1), as run", &analysis.linear_reference, as_run.linear_loop},
        {"reset (DF), continuous", &design},
        {"reset (DF), as run", &design, as_run.loop}};
    const double f_min = config.plant.data() ? analysis.band_rad_s.first / crone::HzToRadS(1.0)
                                             : std::max(0.1, config.design.crossover_hz / 1000.0);
    const double f_max = config.plant.data() ? as_run.band_rad_s.second / crone::HzToRadS(1.0)
                                             : config.sample_rate_hz / 2.0 * (1.0 - 1e-6);
    plot::Render(
        experiments::OpenLoopBode("open loop (DF), plant with delay, as run and continuous",
                                  config.plant, designs, f_min, f_max),
        dir / "bode.svg");
    // The certificate's binding frequencies (the exact-delay test reports them) on the Nyquist
    // plot.
    std::vector<std::pair<std::string, double>> marks;
    if (designed.certificate) {
      const crone::FrequencyDomainCheck& f = designed.certificate->frequency_domain;
      for (const auto& [what, hz] : {std::pair{"beta bound from below", f.lower_binding_hz},
                                     std::pair{"beta bound from above", f.upper_binding_hz}}) {
        if (std::isfinite(hz))
          marks.push_back({std::string(what) + " at " + FormatFixed(hz, 1) + " Hz", hz});
      }
    }
    plot::Render(experiments::NyquistFigure("Nyquist: open loop (DF), plant with delay",
                                            config.plant, designs, f_min, f_max, marks),
                 dir / "nyquist.svg");
    io::WriteFileAtomically(dir / "design.json", report.dump(2) + "\n");
    io::SaveControllerFile(dir / "controller.json", controller);
    io::WriteFileAtomically(dir / "report.md", Markdown(report, "bode.svg", "nyquist.svg"));
  }
  if (o.json) {
    std::cout << report.dump(2) << "\n";
  } else {
    std::cout << Summary(report);
    if (!o.out.empty())
      std::cout << "  wrote               " << o.out
                << "/{design.json, controller.json, report.md, bode.svg, nyquist.svg}\n";
  }
  return kOk;
}

}  // namespace

void AddDesignCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<DesignOptions>();
  CLI::App* cmd =
      app.add_subcommand("design", "Design a CRONE reset controller from a config file");
  cmd->add_option("config", o->config, "design config (YAML)")->required();
  cmd->add_flag("--json", o->json, "print the design as one JSON object");
  cmd->add_option("--eval-hz", o->eval_hz, "frequencies (Hz) at which to evaluate the parts")
      ->delimiter(',');
  cmd->add_option("--out", o->out,
                  "write design.json, controller.json, report.md, bode.svg, nyquist.svg here");
  cmd->callback([o, exit_code] { *exit_code = Guard("design", [&] { return RunDesign(*o); }); });
}

}  // namespace crest::cli

// crest df ELEMENT.yaml --eval-hz F1,F2,... [--harmonics N] [--json]
#include <cstdio>
#include <iostream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "crest/cli.hpp"
#include "crone/df/describing_function.hpp"
#include "io/element_file.hpp"
#include "io/json_util.hpp"

namespace crest::cli {
namespace {

using namespace crest::crone;

struct DfOptions {
  std::string element;
  std::vector<double> eval_hz;
  int harmonics = 1;
  bool json = false;
};

int RunDf(const DfOptions& o) {
  CheckFrequencies(o.eval_hz, "--eval-hz");
  if (o.harmonics < 1)
    throw InvalidSpec("--harmonics = " + std::to_string(o.harmonics) + " must be >= 1");
  const ResetSystem system = io::LoadResetElement(o.element);
  nlohmann::json points = nlohmann::json::array();
  for (double hz : o.eval_hz) {
    const double w = HzToRadS(hz);
    const std::vector<Harmonic> h = Harmonics(system, w, o.harmonics);
    const Complex linear = system.base.Evaluate(w);
    nlohmann::json harmonics = nlohmann::json::array();
    for (const Harmonic& x : h)
      harmonics.push_back({{"n", x.n}, {"re", x.h.real()}, {"im", x.h.imag()}});
    points.push_back(
        {{"hz", hz},
         {"df", io::ComplexToJson(h.front().h)},
         {"linear", io::ComplexToJson(linear)},
         {"phase_lead_deg", RadToDeg(WrapPi(std::arg(h.front().h) - std::arg(linear)))},
         {"harmonics", harmonics}});
  }
  if (o.json) {
    std::cout << nlohmann::json{{"source", o.element}, {"points", points}}.dump(2) << "\n";
    return kOk;
  }
  std::printf("%12s %14s %14s %14s %12s\n", "hz", "|N| (dB)", "arg N (deg)", "|G| (dB)",
              "lead (deg)");
  for (const auto& p : points) {
    const Complex n(p["df"][0].get<double>(), p["df"][1].get<double>());
    const Complex g(p["linear"][0].get<double>(), p["linear"][1].get<double>());
    std::printf("%12.6g %14.6f %14.6f %14.6f %12.6f\n", p["hz"].get<double>(),
                MagnitudeToDb(std::abs(n)), RadToDeg(std::arg(n)), MagnitudeToDb(std::abs(g)),
                p["phase_lead_deg"].get<double>());
    for (const auto& h : p["harmonics"]) {
      if (h["n"].get<int>() == 1) continue;
      const Complex v(h["re"].get<double>(), h["im"].get<double>());
      std::printf("%12s harmonic %2d: %10.3f dB relative to the fundamental\n", "",
                  h["n"].get<int>(), MagnitudeToDb(std::abs(v) / std::abs(n)));
    }
  }
  return kOk;
}

}  // namespace

void AddDfCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<DfOptions>();
  CLI::App* cmd =
      app.add_subcommand("df", "Describing function and odd harmonics of a reset element");
  cmd->add_option("element", o->element,
                  "reset element (YAML: A, B, C, D, gamma or reset_matrix, p)")
      ->required();
  cmd->add_option("--eval-hz", o->eval_hz, "frequencies (Hz)")->delimiter(',')->required();
  cmd->add_option("--harmonics", o->harmonics, "highest odd harmonic to report (default 1)")
      ->check(Within(1, kMaxHarmonic));
  cmd->add_flag("--json", o->json, "print JSON");
  cmd->callback([o, exit_code] { *exit_code = Guard("df", [&] { return RunDf(*o); }); });
}

}  // namespace crest::cli

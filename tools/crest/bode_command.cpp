// crest bode CONFIG.yaml --out FILE.svg|FILE.png [--p 1,0.5,0]
#include <iostream>
#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "crest/cli.hpp"
#include "experiments/figures.hpp"
#include "io/design_config.hpp"

namespace crest::cli {
namespace {

using namespace crest::crone;

struct BodeOptions {
  std::string config;
  std::string out;
  std::vector<double> p;
  double f_min_hz = 0.0, f_max_hz = 0.0;
  bool without_delay = false;
};

int RunBode(const BodeOptions& o) {
  const io::DesignConfig config = io::LoadDesignConfig(o.config);
  std::vector<double> ps = o.p;
  if (ps.empty()) ps = {1.0, config.reset.p};
  std::vector<CroneResetDesign> designs;
  designs.reserve(ps.size());
  io::WithSource(config.source, [&] {
    for (double p : ps) {
      if (!(p >= 0.0 && p <= 1.0))
        throw InvalidSpec("--p = " + FormatNumber(p) + " outside [0, 1]");
      ResetSpec r = config.reset;
      r.p = p;
      designs.push_back(DesignCroneReset(config.plant, config.design, r));
    }
  });
  std::vector<experiments::LabelledDesign> labelled;
  for (size_t i = 0; i < designs.size(); ++i) {
    std::ostringstream label;
    label.precision(3);
    label << std::fixed << (ps[i] == 1.0 ? "linear, p = 1" : "reset (DF), p = ");
    if (ps[i] != 1.0) label << std::defaultfloat << ps[i] << std::fixed;
    label << ", nu = " << designs[i].nu;
    labelled.push_back({label.str(), &designs[i]});
  }
  const double f_min =
      o.f_min_hz > 0 ? o.f_min_hz : std::max(0.1, config.design.crossover_hz / 1000.0);
  const double f_max = o.f_max_hz > 0 ? o.f_max_hz : config.sample_rate_hz / 2.0;
  std::ostringstream title;
  title << "open loop: CRONE-1 " << ToString(config.reset.strategy)
        << " reset, gamma = " << config.reset.gamma << " (DF, plant "
        << (o.without_delay ? "without" : "with") << " delay)";
  plot::Render(experiments::OpenLoopBode(title.str(), config.plant, labelled, f_min, f_max,
                                         !o.without_delay),
               o.out);
  std::cout << "wrote " << o.out << "\n";
  return kOk;
}

}  // namespace

void AddBodeCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<BodeOptions>();
  CLI::App* cmd = app.add_subcommand("bode", "Open-loop Bode plot: linear against reset (DF)");
  cmd->add_option("config", o->config, "design config (YAML)")->required();
  cmd->add_option("--out", o->out, "output figure (.svg or .png)")->required();
  cmd->add_option("--p", o->p, "values of p to draw (default: 1 and the config's p)")
      ->delimiter(',')
      ->check(Within(0, 1));
  cmd->add_option("--f-min-hz", o->f_min_hz, "lowest frequency (default crossover/1000)")
      ->check(Positive(kMaxFrequencyHz));
  cmd->add_option("--f-max-hz", o->f_max_hz, "highest frequency (default Nyquist)")
      ->check(Positive(kMaxFrequencyHz));
  cmd->add_flag("--without-delay", o->without_delay,
                "draw the loop on the plant without its delay (the paper's Fig. bode)");
  cmd->callback([o, exit_code] { *exit_code = Guard("bode", [&] { return RunBode(*o); }); });
}

}  // namespace crest::cli

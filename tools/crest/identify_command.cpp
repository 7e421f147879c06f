// crest identify DEPLOY.yaml|CONFIG.yaml [--method stepped|multisine|sweep] [--f-min-hz F]
//                [--f-max-hz F] [--points N] [--amplitude-m A] [--cycles N] [--settle-s T]
//                [--start-s T] [--in-process] [--bus B] [--domain D] [--out DIR] [--json]
//
// Measures S, T and L = T/S of the loop with an excitation at the sensor (crest::experiments,
// identify.hpp, does the work) and prints the table, the margins read off the points and a warning
// for each line the encoder's quantisation hides.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>

#include "common/format.hpp"
#include "crest/cli.hpp"
#include "experiments/figures.hpp"
#include "experiments/identify.hpp"

namespace crest::cli {
namespace {

struct IdentifyCommand {
  experiments::IdentifyRequest request;
  std::string amplitude;  // --amplitude-m: a number or auto
  std::string out = "identification";
  bool json = false;
};

// "crest identify: 40 %, about 12 s left" on a terminal.
std::function<void(double)> ProgressLine() {
  const auto t0 = std::chrono::steady_clock::now();
  return [t0](double fraction) {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cerr << "crest identify: " << static_cast<int>(100.0 * fraction) << " %, about "
              << static_cast<int>(std::ceil(elapsed * (1.0 - fraction) / std::max(fraction, 1e-9)))
              << " s left   \r" << std::flush;
  };
}

void PrintTable(const experiments::IdentifyOutcome& r) {
  using experiments::Db;
  // Phases unwrapped along the lines, as in identification.csv.
  std::vector<crone::Complex> s, t, l;
  for (const auto& pt : r.points) s.push_back(pt.S), t.push_back(pt.T), l.push_back(pt.L);
  const std::vector<double> arg_s = crone::UnwrappedPhase(s), arg_t = crone::UnwrappedPhase(t),
                            arg_l = crone::UnwrappedPhase(l);
  std::cout << "       f (Hz)   |S| dB  arg S   |T| dB  arg T   |L| dB  arg L  coherence\n"
            << std::fixed;
  for (size_t i = 0; i < r.points.size(); ++i) {
    const auto& pt = r.points[i];
    std::cout << std::setw(13) << std::setprecision(2) << pt.frequency_hz << std::setw(9)
              << Db(pt.S) << std::setw(7) << std::setprecision(1) << crone::RadToDeg(arg_s[i])
              << std::setw(9) << std::setprecision(2) << Db(pt.T) << std::setw(7)
              << std::setprecision(1) << crone::RadToDeg(arg_t[i]) << std::setw(9)
              << std::setprecision(2) << Db(pt.L) << std::setw(7) << std::setprecision(1)
              << crone::RadToDeg(arg_l[i]) << std::setw(11) << std::setprecision(5) << pt.coherence
              << "\n";
  }
  std::cout << std::defaultfloat;
}

int RunIdentify(IdentifyCommand& c) {
  experiments::IdentifyRequest& o = c.request;
  o.out = c.out;
  o.amplitude_auto = c.amplitude == "auto";
  if (!c.amplitude.empty() && !o.amplitude_auto) o.amplitude_m = std::stod(c.amplitude);
  const bool terminal = isatty(2) && !c.json;
  o.launch_progress = terminal;
  if (terminal) o.progress = ProgressLine();
  const experiments::IdentifyOutcome r = experiments::Identify(o);
  if (terminal && r.summary["run"] == "in-process") std::cerr << "\n";
  if (c.json) {
    std::cout << r.summary.dump(2) << "\n";
    return kOk;
  }
  for (const auto& w : r.summary["warnings"])
    std::cout << "warning: " << w.get<std::string>() << "\n";
  std::cout << "crest identify " << o.file << " (" << r.summary["run"].get<std::string>() << ", "
            << r.summary["method"].get<std::string>() << "): " << r.points.size() << " lines, "
            << FormatNumber(r.summary["excitation_s"].get<double>()) << " s of excitation\n";
  PrintTable(r);
  // The lines that failed their quality checks (crone::AssessLine), with every reason.
  for (const auto& d : r.summary["dropped_lines"]) {
    std::cout << "dropped " << FormatNumber(d["frequency_hz"].get<double>())
              << " Hz: " << d["reason"].get<std::string>() << "\n";
  }
  if (r.dropped > 0)
    std::cout << r.dropped << " of " << r.points.size()
              << " lines left out of plant.csv (a larger --amplitude-m, or auto, fixes counts)\n";
  if (r.margins.crossover_hz) {
    std::cout << "crossover " << FormatNumber(*r.margins.crossover_hz) << " Hz, phase margin "
              << FormatNumber(*r.margins.phase_margin_deg) << " deg, modulus margin "
              << FormatNumber(r.margins.modulus_margin) << "\n";
  }
  if (r.predicted_margins && r.predicted_margins->crossover_rad_s) {
    const crone::Margins& m = *r.predicted_margins;
    std::cout << "predicted (" << r.summary["predicted"]["form"].get<std::string>()
              << "): crossover " << FormatNumber(crone::RadSToHz(*m.crossover_rad_s))
              << " Hz, phase margin " << FormatNumber(crone::RadToDeg(*m.phase_margin_rad))
              << " deg\n";
  }
  std::cout << "wrote " << std::filesystem::absolute(o.out).string()
            << "/identification.{csv,json,svg}"
            << (r.summary["plant_file"].is_null() ? "" : " and plant.csv (P = T/(C S))") << "\n";
  return kOk;
}

}  // namespace

void AddIdentifyCommand(CLI::App& app, int* exit_code) {
  auto c = std::make_shared<IdentifyCommand>();
  experiments::IdentifyRequest* o = &c->request;
  CLI::App* cmd = app.add_subcommand(
      "identify", "Measure S, T and L of the loop with a stepped sine at the sensor");
  cmd->add_option("file", o->file,
                  "deploy file (runs its components) or design config (runs in process)")
      ->required();
  cmd->add_option(
      "--method", o->method,
      "stepped (every loop), multisine (linear loops) or sweep (logarithmic sweeps back to back, "
      "estimated as --estimator says)");
  cmd->add_option("--sweep-s", o->sweep_s, "sweep: seconds per sweep (default 30)")
      ->check(Positive(kMaxRunS));
  cmd->add_option(
      "--estimator", o->estimator,
      "sweep: dft (whole sweeps, exact; default) or welch (H1, Hann, half-overlapping segments)");
  cmd->add_option("--preset", o->preset,
                  "paper: the paper's sweep, 0.1 Hz - 2.5 kHz, 120 s a sweep, 4 sweeps (480 s)");
  cmd->add_option("--periods", o->periods,
                  "multisine: periods in all; sweep: sweeps in all (default 6)")
      ->check(Within(1, 10000));
  cmd->add_option("--discard-periods", o->discard_periods,
                  "multisine, sweep: the first ones, to settle (default 2)")
      ->check(Within(0, 9999));
  cmd->add_option("--f-min-hz", o->f_min_hz, "lowest line (default 1)")
      ->check(Positive(kMaxFrequencyHz));
  cmd->add_option("--f-max-hz", o->f_max_hz, "highest line (default 2500)")
      ->check(Positive(kMaxFrequencyHz));
  cmd->add_option("--points", o->points, "lines (default 20)")->check(Within(1, 10000));
  cmd->add_option("--grid", o->grid,
                  "log (f_min .. f_max, default) or linear (f_k = k f_min: harmonics on lines)");
  cmd->add_flag("--png", o->png, "also write identification.png");
  cmd->add_option("--amplitude-m", c->amplitude,
                  "excitation amplitude at the sensor (default 1e-7), or auto: each line's from a "
                  "pre-scan at 1e-7 (enough encoder counts and DAC steps, the drive within its "
                  "limit)")
      ->check(CLI::Validator(
          [positive = Positive(kMaxTravelM)](std::string& text) mutable {
            return text == "auto" ? std::string() : positive(text);
          },
          "auto or a number"));
  cmd->add_option("--cycles", o->cycles,
                  "settle and measure periods per line, at least (default 4)")
      ->check(Within(1, 10000));
  cmd->add_option("--settle-s", o->settle_s, "settle time per line, at least (default 0.3 s)")
      ->check(Within(0, kMaxRunS));
  cmd->add_option("--start-s", o->start_s,
                  "first line starts here (default: after the reference burst)")
      ->check(Within(0, kMaxRunS));
  cmd->add_flag("--in-process", o->in_process,
                "a deploy file's loop in this process instead of its components");
  cmd->add_option("--bus", o->bus, "bus override for the distributed run (as crest launch)");
  cmd->add_option("--domain", o->domain, "DDS domain id for the distributed run")
      ->check(Within(0, kMaxDomainId));
  cmd->add_option("--out", c->out, "output folder (default identification/)");
  cmd->add_flag("--json", c->json, "print the JSON summary");
  cmd->add_flag("--force", o->force, "overwrite an earlier run in --out");
  cmd->callback(
      [c, exit_code] { *exit_code = Guard("identify", [&] { return RunIdentify(*c); }); });
}

}  // namespace crest::cli

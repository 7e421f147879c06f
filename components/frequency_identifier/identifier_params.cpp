#include "frequency_identifier/identifier_params.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "common/limits.hpp"
#include "io/strict_yaml.hpp"
#include "transport/messages.hpp"

namespace crest::components {

using io::StrictMap;

IdentifierParams LoadIdentifierParams(const std::filesystem::path& file) {
  return io::LoadParamsFile(file, [&](StrictMap& m) {
    IdentifierParams p;
    p.method = m.String("method", p.method);
    io::Require(m, "method",
                p.method == "stepped" || p.method == "multisine" || p.method == "sweep",
                "= " + p.method + " is not a supported method (stepped, multisine, sweep)");
    if (m.Has("frequencies_hz")) p.frequencies_hz = m.Numbers("frequencies_hz");
    io::Require(m, "frequencies_hz",
                !p.frequencies_hz.empty() && p.frequencies_hz.size() <= messages::kMaxPlanLines,
                "needs 1..256 frequencies");
    for (double f : p.frequencies_hz)
      io::Require(m, "frequencies_hz", f > 0.0, "entries must be positive");
    p.amplitude_m = m.Number("amplitude_m", p.amplitude_m);
    io::Require(m, "amplitude_m", p.amplitude_m > 0.0 && p.amplitude_m <= kMaxTravelM,
                "must be in (0, " + FormatNumber(kMaxTravelM) + "] m");
    if (m.Has("amplitude_scales")) p.amplitude_scales = m.Numbers("amplitude_scales");
    io::Require(m, "amplitude_scales",
                p.amplitude_scales.empty() || p.amplitude_scales.size() == p.frequencies_hz.size(),
                "needs one scale per frequency (" + std::to_string(p.frequencies_hz.size()) + ")");
    for (double a : p.amplitude_scales)
      io::Require(m, "amplitude_scales", a > 0.0 && a <= 1.0, "entries must be in (0, 1]");
    io::Require(m, "amplitude_scales", p.amplitude_scales.empty() || p.method == "stepped",
                "are for method stepped only");
    p.settle_cycles = m.Integer("settle_cycles", p.settle_cycles);
    p.measure_cycles = m.Integer("measure_cycles", p.measure_cycles);
    io::Require(m, "measure_cycles", p.measure_cycles >= 1 && p.settle_cycles >= 0,
                "needs measure_cycles >= 1, settle_cycles >= 0");
    p.base_hz = m.Number("base_hz", p.base_hz);
    io::Require(m, "base_hz", p.base_hz >= 0.0, "must be >= 0 (0: no linear grid)");
    p.settle_s = m.Number("settle_s", p.settle_s);
    io::Require(m, "settle_s", p.settle_s >= 0.0, "must be >= 0");
    p.measure_s = m.Number("measure_s", p.measure_s);
    io::Require(m, "measure_s", p.measure_s >= 0.0, "must be >= 0");
    p.periods = m.Integer("periods", p.periods);
    p.discard_periods = m.Integer("discard_periods", p.discard_periods);
    io::Require(m, "periods", p.discard_periods >= 0 && p.periods > p.discard_periods,
                "needs periods > discard_periods >= 0");
    p.sweep_s = m.Number("sweep_s", p.sweep_s);
    io::Require(m, "sweep_s", p.sweep_s > 0.0, "must be positive");
    const std::string law = m.String("sweep_law", p.sweep_log ? "log" : "linear");
    io::Require(m, "sweep_law", law == "log" || law == "linear",
                "= " + law + " must be log or linear");
    p.sweep_log = law == "log";
    p.start_s = m.Number("start_s", p.start_s);
    io::Require(m, "start_s", p.start_s >= 0.0, "must be >= 0");
    p.drive_limit = m.Number("drive_limit", p.drive_limit);
    io::Require(m, "drive_limit", std::isfinite(p.drive_limit) && p.drive_limit >= 0.0,
                "= " + FormatNumber(p.drive_limit) + " must be >= 0 (0: not watched)");
    p.output = m.String("output", p.output);
    // Written into the run folder: a plain relative path that stays inside it.
    const std::filesystem::path out(p.output);
    const bool inside = !p.output.empty() && out.is_relative() &&
                        std::none_of(out.begin(), out.end(),
                                     [](const auto& part) { return part == ".." || part == "."; });
    io::Require(m, "output", inside,
                "= '" + p.output + "' must be a relative path inside the run folder (no '..')");
    return p;
  });
}

std::string IdentifierParamsYaml(const IdentifierParams& p) {
  std::ostringstream y;
  y << std::setprecision(17) << "# written by crest\nmethod: " << p.method
    << "\nperiods: " << p.periods << "\ndiscard_periods: " << p.discard_periods
    << "\nfrequencies_hz: [";
  for (size_t i = 0; i < p.frequencies_hz.size(); ++i) y << (i ? ", " : "") << p.frequencies_hz[i];
  y << "]\nsweep_s: " << p.sweep_s << "\nsweep_law: " << (p.sweep_log ? "log" : "linear")
    << "\namplitude_m: " << p.amplitude_m;
  if (!p.amplitude_scales.empty()) {
    y << "\namplitude_scales: [";
    for (size_t i = 0; i < p.amplitude_scales.size(); ++i)
      y << (i ? ", " : "") << p.amplitude_scales[i];
    y << "]";
  }
  y << "\nsettle_cycles: " << p.settle_cycles << "\nmeasure_cycles: " << p.measure_cycles
    << "\nbase_hz: " << p.base_hz << "\nsettle_s: " << p.settle_s << "\nmeasure_s: " << p.measure_s
    << "\nstart_s: " << p.start_s << "\ndrive_limit: " << p.drive_limit << "\noutput: " << p.output
    << "\n";
  return y.str();
}

}  // namespace crest::components

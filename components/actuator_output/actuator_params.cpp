#include "actuator_output/actuator_params.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "common/limits.hpp"
#include "io/driver_spec.hpp"
#include "io/strict_yaml.hpp"

namespace crest::components {

using io::StrictMap;

ActuatorParams LoadActuatorParams(const std::filesystem::path& file) {
  return io::LoadParamsFile(file, [&](StrictMap& m) {
    ActuatorParams p;
    p.driver = io::ReadDevice(m, file, &p.device);
    p.limit = m.Number("limit", p.limit);
    io::Require(m, "limit", p.limit > 0.0, "must be positive");
    p.slew_per_s = m.Number("slew_per_s", p.slew_per_s);
    io::Require(m, "slew_per_s", p.slew_per_s > 0.0, "must be positive");
    p.dac_bits = m.Integer("dac_bits", p.dac_bits);
    io::Require(m, "dac_bits", p.dac_bits >= 0 && p.dac_bits <= 32,
                "must be in 0..32 (0: no quantisation)");
    p.dac_range = m.Number("dac_range", p.dac_range);
    io::Require(m, "dac_range", p.dac_range > 0.0 && p.dac_range <= kMaxDrive,
                "must be in (0, " + FormatNumber(kMaxDrive) + "]");
    io::Require(m, "limit", p.limit <= p.dac_range,
                "= " + FormatNumber(p.limit) + " must be within dac_range (" +
                    FormatNumber(p.dac_range) + "): the DAC cannot drive more");
    p.safe_value = m.Number("safe_value", p.safe_value);
    io::Require(m, "safe_value", std::abs(p.safe_value) <= p.limit, "must be within the limit");
    p.watchdog_periods = m.Integer("watchdog_periods", p.watchdog_periods);
    io::Require(m, "watchdog_periods", p.watchdog_periods >= 1 && p.watchdog_periods <= 10000,
                "must be in 1..10000");
    p.saturation_trip_periods = m.Integer("saturation_trip_periods", p.saturation_trip_periods);
    io::Require(m, "saturation_trip_periods",
                p.saturation_trip_periods >= 0 && p.saturation_trip_periods <= 1000000,
                "must be in 0..1000000 (0: off)");
    return p;
  });
}

double DriveLimitOf(const std::map<std::string, std::filesystem::path>& params) {
  const auto it = params.find("actuator_output");
  return it == params.end() ? 0.0 : LoadActuatorParams(it->second).limit;
}

}  // namespace crest::components

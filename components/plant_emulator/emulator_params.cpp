#include "plant_emulator/emulator_params.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "common/limits.hpp"
#include "io/design_config.hpp"
#include "io/strict_yaml.hpp"

namespace crest::components {

using io::StrictMap;

EmulatorParams LoadEmulatorParams(const std::filesystem::path& file) {
  return io::LoadParamsFile(file, [&](StrictMap& m) {
    EmulatorParams p;
    const bool inline_plant = m.Has("plant"), from_design = m.Has("plant_from_design");
    if (inline_plant == from_design)
      m.Fail("plant", "give exactly one of plant and plant_from_design");
    if (from_design) {
      const std::filesystem::path design = io::PathRelativeTo(file, m.String("plant_from_design"));
      const io::DesignConfig config = io::LoadDesignConfig(design);
      if (!config.plant_model)
        m.Fail("plant_from_design",
               design.string() + " has no plant model (numerator, denominator)");
      p.plant = *config.plant_model;
    } else {
      StrictMap plant = m.Map("plant");
      try {
        p.plant = crone::Zpk::FromPolynomials(
            plant.Numbers("numerator"), plant.Numbers("denominator"), plant.Number("delay_s", 0.0));
      } catch (const InvalidSpec& e) {
        if (std::string(e.what()).rfind(file.string(), 0) == 0) throw;
        plant.Fail("numerator", e.what());
      }
      plant.Finish();
    }
    p.encoder_resolution_m = m.Number("encoder_resolution_m", p.encoder_resolution_m);
    // 1 pm to 1 cm a count: beyond either end a typo (1e-320 lost the feedback, issue 35).
    io::Require(
        m, "encoder_resolution_m",
        p.encoder_resolution_m >= kMinResolutionM && p.encoder_resolution_m <= kMaxResolutionM,
        "= " + FormatNumber(p.encoder_resolution_m) + " outside [1e-12, 0.01] m a count");
    p.initial_position_m = m.Number("initial_position_m", p.initial_position_m);
    io::Require(m, "initial_position_m", std::abs(p.initial_position_m) <= kMaxTravelM,
                "must be within +-" + FormatNumber(kMaxTravelM) + " m");
    p.sensor_noise_m = m.Number("sensor_noise_m", p.sensor_noise_m);
    io::Require(m, "sensor_noise_m", p.sensor_noise_m >= 0.0, "must be >= 0");
    if (auto d = m.OptionalMap("disturbance")) {
      p.disturbance.bias = d->Number("bias", 0.0);
      p.disturbance.amplitude = d->Number("amplitude", 0.0);
      p.disturbance.frequency_hz = d->Number("frequency_hz", 0.0);
      io::Require(*d, "frequency_hz", p.disturbance.frequency_hz >= 0.0, "must be >= 0");
      d->Finish();
    }
    if (m.Has("resonances")) {
      for (const auto& row : m.Rows("resonances")) {
        if (row.size() != 2 || !(row[0] > 0.0) || !(row[1] > 0.0))
          m.Fail("resonances", "resonances entries must be [frequency_hz, damping], both positive");
        p.resonances.push_back({row[0], row[1]});
      }
    }
    if (auto mm = m.OptionalMap("model_mismatch")) {
      p.gain_scale = mm->Number("gain_scale", 1.0);
      io::Require(*mm, "gain_scale", std::isfinite(p.gain_scale) && p.gain_scale > 0.0,
                  "= " + FormatNumber(p.gain_scale) + " must be positive");
      p.mass_scale = mm->Number("mass_scale", 1.0);
      io::Require(*mm, "mass_scale", std::isfinite(p.mass_scale) && p.mass_scale > 0.0,
                  "= " + FormatNumber(p.mass_scale) + " must be positive");
      if (p.mass_scale != 1.0 && (p.plant.poles().size() != 2 || !p.plant.zeros().empty())) {
        mm->Fail("mass_scale", mm->PathOf("mass_scale") +
                                   " needs a plant gain / (m s^2 + c s + k) (two poles, no zeros)");
      }
      mm->Finish();
    }
    p.drive_range = m.Number("drive_range", p.drive_range);
    io::Require(
        m, "drive_range", p.drive_range > 0.0 && p.drive_range <= kMaxDrive,
        "= " + FormatNumber(p.drive_range) + " must be in (0, " + FormatNumber(kMaxDrive) + "]");
    p.safe_drive = m.Number("safe_drive", p.safe_drive);
    io::Require(m, "safe_drive", std::abs(p.safe_drive) <= p.drive_range,
                "= " + FormatNumber(p.safe_drive) + " must be within +-drive_range");
    p.seed = static_cast<uint64_t>(m.Integer("seed", 1));
    return p;
  });
}

}  // namespace crest::components

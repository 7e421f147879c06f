#include "io/design_config.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "common/limits.hpp"

namespace crest::io {

using crone::Complex;

crone::FrequencyData LoadFrequencyDataCsv(const std::filesystem::path& path,
                                          std::optional<int> integrators) {
  std::istringstream in(NormalizedText(ReadTextFile(path), path.string()));
  std::string line;
  std::vector<double> omega;
  std::vector<Complex> values;
  int line_number = 0;
  // The columns by name: hz, phase_deg, and magnitude (linear) or magnitude_db; coherence and
  // others are read past.
  std::vector<std::string> names;
  int hz = -1, magnitude = -1, magnitude_db = -1, phase = -1;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const std::string at = path.string() + ":" + std::to_string(line_number) + ": ";
    std::istringstream row(line);
    std::vector<std::string> cells;
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    if (names.empty()) {
      names = cells;
      for (size_t i = 0; i < names.size(); ++i) {
        int* column = names[i] == "hz"             ? &hz
                      : names[i] == "magnitude"    ? &magnitude
                      : names[i] == "magnitude_db" ? &magnitude_db
                      : names[i] == "phase_deg"    ? &phase
                                                   : nullptr;
        if (column && *column >= 0) throw InvalidSpec(at + "column " + names[i] + " twice");
        if (column) *column = static_cast<int>(i);
      }
      if (hz < 0 || phase < 0 || (magnitude < 0) == (magnitude_db < 0))
        throw InvalidSpec(at + "header '" + line +
                          "' must name hz, phase_deg and one of magnitude (linear) or "
                          "magnitude_db");
      continue;
    }
    if (cells.size() != names.size()) {
      throw InvalidSpec(at + "expected " + std::to_string(names.size()) + " columns (" +
                        std::to_string(cells.size()) + " given)");
    }
    const auto number = [&](int column) {
      const std::string& cell = cells[static_cast<size_t>(column)];
      size_t used = 0;
      double v = 0.0;
      try {
        v = std::stod(cell, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != cell.size() || !std::isfinite(v))
        throw InvalidSpec(at + names[static_cast<size_t>(column)] + " '" + cell +
                          "' is not a finite number");
      return v;
    };
    const double m = magnitude >= 0 ? number(magnitude) : std::pow(10.0, number(magnitude_db) / 20);
    omega.push_back(crone::HzToRadS(number(hz)));
    values.push_back(std::polar(m, crone::DegToRad(number(phase))));
  }
  try {
    return crone::FrequencyData(std::move(omega), std::move(values), integrators);
  } catch (const InvalidSpec& e) {
    throw InvalidSpec(path.string() + ": " + e.what());
  }
}

DesignConfig ReadDesignConfig(StrictMap& root, const std::filesystem::path& base_dir) {
  DesignConfig c;
  c.source = root.source();

  StrictMap plant = root.Map("plant");
  const double delay_s = plant.Number("delay_s", 0.0);
  if (delay_s < 0.0)
    plant.Fail("delay_s", "plant.delay_s = " + FormatNumber(delay_s) + " must be >= 0");
  const bool has_model = plant.Has("numerator") || plant.Has("denominator");
  const bool has_data = plant.Has("frequency_data");
  if (!has_model && !has_data) {
    plant.Fail("numerator", "plant needs numerator and denominator, or frequency_data");
  }
  if (has_model) {
    const std::vector<double> num = plant.Numbers("numerator");
    const std::vector<double> den = plant.Numbers("denominator");
    try {
      c.plant_model = crone::Zpk::FromPolynomials(num, den, delay_s);
    } catch (const InvalidSpec& e) {
      plant.Fail("numerator", std::string("plant: ") + e.what());
    }
    if (c.plant_model->relative_degree() < 0) {
      plant.Fail("numerator",
                 "plant: the numerator degree exceeds the denominator degree (improper plant)");
    }
    c.plant = crone::Plant::FromModel(*c.plant_model);
  }
  std::filesystem::path data_file;
  if (has_data) {
    data_file = plant.String("frequency_data");
    if (data_file.is_relative()) data_file = base_dir / data_file;
    std::optional<int> integrators;
    if (plant.Has("integrators")) {
      integrators = plant.Integer("integrators");
      io::Require(plant, "integrators", *integrators >= 0 && *integrators <= 4,
                  "= " + std::to_string(*integrators) + " must be in 0..4");
    }
    c.plant = crone::Plant::FromData(LoadFrequencyDataCsv(data_file, integrators), delay_s);
    c.plant_data_file = data_file;
    c.plant_integrators = integrators;
  } else if (plant.Has("integrators")) {
    plant.Fail("integrators", "plant.integrators applies to frequency_data only");
  }
  plant.Finish();

  StrictMap design = root.Map("design");
  crone::Crone1Spec& d = c.design;
  d.phase_margin_deg = design.Number("phase_margin_deg");
  d.crossover_hz = design.Number("crossover_hz");
  d.lead_corner_hz = design.Number("lead_corner_hz");
  d.lag_corner_hz = design.Number("lag_corner_hz");
  d.integrator_corner_hz = design.Number("integrator_corner_hz");
  d.lowpass_corner_hz = design.Number("lowpass_corner_hz");
  d.integrator_order = design.Integer("integrator_order", d.integrator_order);
  d.lowpass_order = design.Integer("lowpass_order", d.lowpass_order);
  d.oustaloup_cells = design.Integer("oustaloup_cells", d.oustaloup_cells);
  d.include_delay_in_design = design.Boolean("include_delay_in_design", d.include_delay_in_design);
  d.gain_factor = design.Number("gain_factor", d.gain_factor);
  if (design.Has("c0_gain")) {
    const std::string gain = design.String("c0_gain");
    const auto parsed = crone::ParseC0Gain(gain);
    if (!parsed)
      design.Fail("c0_gain", "design.c0_gain = " + gain + " must be describing_function or linear");
    d.c0_gain = *parsed;
  }
  design.Finish();
  if (const auto& data = c.plant.data()) {
    // The design reads the plant at the crossover; its margins and the reset's phase lead need a
    // decade either side. No measurement supplies more than it measured.
    const double lo_hz = d.crossover_hz / 10.0, hi_hz = d.crossover_hz * 10.0;
    const double from_hz = data->omega_rad_s().front() / crone::HzToRadS(1.0),
                 to_hz = data->omega_rad_s().back() / crone::HzToRadS(1.0);
    if (!(from_hz <= lo_hz * (1 + 1e-12) && to_hz >= hi_hz * (1 - 1e-12))) {
      throw InvalidSpec(c.source.name + ": plant.frequency_data " + data_file.string() +
                        " covers " + FormatNumber(from_hz) + " to " + FormatNumber(to_hz) +
                        " Hz; the design needs the plant from " + FormatNumber(lo_hz) + " to " +
                        FormatNumber(hi_hz) + " Hz (a decade either side of design.crossover_hz " +
                        FormatNumber(d.crossover_hz) + ")");
    }
  }

  StrictMap reset = root.Map("reset");
  const std::string strategy = reset.String("strategy");
  const auto parsed = crone::ParseResetStrategy(strategy);
  if (!parsed) {
    reset.Fail("strategy",
               "reset.strategy = " + strategy + " must be integrator, fof, lag or none");
  }
  c.reset.strategy = *parsed;
  if (c.reset.strategy == crone::ResetStrategy::kNone) {
    c.reset.gamma = reset.Number("gamma", 1.0);
    c.reset.p = reset.Number("p", 1.0);
  } else {
    c.reset.gamma = reset.Number("gamma");
    c.reset.p = reset.Number("p");
  }
  reset.Finish();

  c.sample_rate_hz = root.Number("sample_rate_hz");
  c.latency_budget_samples = root.Integer("latency_budget_samples", 0);
  if (c.latency_budget_samples < 0 || c.latency_budget_samples > kMaxLatencyBudgetSamples) {
    root.Fail("latency_budget_samples",
              "latency_budget_samples = " + std::to_string(c.latency_budget_samples) +
                  " must be in 0.." + std::to_string(kMaxLatencyBudgetSamples));
  }
  if (auto disc = root.OptionalMap("discretization")) {
    const std::string method = disc->String("method", "tustin");
    if (method != "tustin")
      disc->Fail("method", "discretization.method = " + method + " must be tustin");
    c.prewarp_hz = disc->OptionalNumber("prewarp_hz");
    disc->Finish();
  }

  if (auto stability = root.OptionalMap("stability")) {
    const std::string delay = stability->String("delay", "exact");
    try {
      c.stability_delay = crone::DelayTreatment::Parse(delay);
    } catch (const InvalidSpec& e) {
      stability->Fail("delay", e.what());
    }
    stability->Finish();
  }

  WithSource(c.source, [&] {
    d.Validate();
    c.reset.Validate();
    if (c.sample_rate_hz <= 0.0) {
      throw InvalidSpec("sample_rate_hz",
                        "sample_rate_hz = " + FormatNumber(c.sample_rate_hz) + " must be positive");
    }
  });
  return c;
}

DesignConfig ParseDesignConfig(const std::string& text, const std::string& name,
                               const std::filesystem::path& base_dir) {
  Source source{name};
  StrictMap root(ParseYaml(text, source), "", source);
  DesignConfig c = ReadDesignConfig(root, base_dir);
  root.Finish();
  return c;
}

DesignConfig LoadDesignConfig(const std::filesystem::path& path) {
  return ParseDesignConfig(ReadTextFile(path), path.string(), path.parent_path());
}

}  // namespace crest::io

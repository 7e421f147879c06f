#include "studies/identification.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "crone/df/describing_function.hpp"
#include "crone/sim/discrete_controller.hpp"
#include "crone/sim/discrete_plant.hpp"
#include "frequency_identifier/identifier_core.hpp"
#include "io/design_report.hpp"
#include "io/json_util.hpp"
#include "io/strict_yaml.hpp"

namespace crest::studies {

using crone::Complex;
using namespace components;
using namespace crone;

std::vector<PlanLine> ReadPlan(const std::filesystem::path& file) {
  const nlohmann::json j = io::ParseJson(ReadTextFile(file), file.string());
  std::vector<PlanLine> lines;
  if (!j.contains("lines") || !j["lines"].is_array())
    throw InvalidSpec(file.string() + ": lines: missing");
  for (size_t i = 0; i < j["lines"].size(); ++i) {
    const auto& l = j["lines"][i];
    auto get = [&](const char* key) {
      if (!l.contains(key) || !l[key].is_number()) {
        throw InvalidSpec(file.string() + ": lines[" + std::to_string(i) + "]." + key +
                          ": missing or not a number");
      }
      return l[key];
    };
    PlanLine p;
    p.frequency_hz = get("frequency_hz").get<double>();
    p.period_samples = get("period_samples").get<int64_t>();
    p.measure_start_k = get("measure_start_k").get<uint64_t>();
    p.measure_samples = get("measure_samples").get<uint64_t>();
    if (l.contains("cycles_per_segment"))
      p.cycles_per_segment = get("cycles_per_segment").get<int64_t>();
    if (l.contains("shared")) p.shared = l["shared"].is_boolean() && l["shared"].get<bool>();
    if (p.period_samples < 2 || p.measure_samples == 0 ||
        p.measure_samples % static_cast<uint64_t>(p.period_samples) != 0 ||
        p.cycles_per_segment < 1) {
      throw InvalidSpec(file.string() + ": lines[" + std::to_string(i) +
                        "]: the measurement must be whole periods");
    }
    lines.push_back(p);
  }
  return lines;
}

crone::SampledLoop PredictedSampledLoop(const io::ControllerFile& file) {
  if (!file.basis)
    throw InvalidSpec(
        "the controller file has no certification basis: no plant to predict the loop with");
  return crone::SampledLoop(file.controller, file.basis->nonreset, file.basis->plant);
}

std::function<crone::Complex(double)> PredictedLoop(const io::ControllerFile& file) {
  auto loop = std::make_shared<const crone::SampledLoop>(PredictedSampledLoop(file));
  const crone::Plant plant = file.basis->plant;
  return [loop, plant](double w) {
    if (const auto& data = plant.data();
        data && !(w >= data->omega_rad_s().front() && w <= data->omega_rad_s().back()))
      return crone::Complex(std::nan(""), std::nan(""));
    if (!(w <= loop->nyquist_rad_s())) return crone::Complex(std::nan(""), std::nan(""));
    return (*loop)(w).value;
  };
}

std::optional<PredictedMargins> PredictMargins(const io::ControllerFile& file, double lo,
                                               double hi) {
  if (!file.basis) return std::nullopt;
  const crone::SampledLoop loop = PredictedSampledLoop(file);
  hi = std::min(hi, crone::BelowNyquistRadS(loop.sample_rate_hz()));
  if (const auto& data = file.basis->plant.data()) {
    lo = std::max(lo, data->omega_rad_s().front());
    hi = std::min(hi, data->omega_rad_s().back());
  }
  if (!(hi > lo)) return std::nullopt;
  return PredictedMargins{crone::ComputeMargins(loop.AsFunction(), lo, hi),
                          loop.resets() ? "loop as run, describing function of the resets"
                                        : "loop as run, linear (exact)"};
}

nlohmann::json PredictedMarginsJson(const std::optional<PredictedMargins>& predicted) {
  if (!predicted) return nullptr;
  nlohmann::json j = io::MarginsToJson(predicted->margins);
  j["form"] = predicted->form;
  return j;
}

std::function<Complex(double)> DiscreteLinearLoop(const LoopSetup& setup) {
  const double t = 1.0 / setup.sample_rate_hz;
  auto plant = std::make_shared<crone::DiscretePlant>(EmulatedPlant(setup.emulator), t);
  const crone::DiscreteController controller = setup.controller.controller.controller;
  const double sensor =
      setup.encoder.direction * setup.encoder.resolution_m / setup.emulator.encoder_resolution_m;
  const int budget = setup.latency_budget_samples;  // sample k's command drives the stage at k + D
  return [plant, controller, sensor, t, budget](double w) {
    return crone::LinearResponse(controller, w) * plant->FrequencyResponse(w) * sensor *
           std::polar(1.0, -w * t * budget);
  };
}

Identification IdentifyInProcess(LoopSetup setup, const IdentifierParams& params, bool welch,
                                 const std::function<void(double)>& progress) {
  Identification id;
  const double fs = setup.sample_rate_hz;
  for (double f : params.frequencies_hz) {
    if (!(f < fs / 2.0)) {
      throw InvalidSpec("identification: " + FormatNumber(f) + " Hz is at or above Nyquist (" +
                        FormatNumber(fs / 2.0) + " Hz at " + FormatNumber(fs) + " Hz)");
    }
  }
  setup.identifier = params;
  id.plan = ExcitationPlanFor(params, fs, 1);
  Excitation excitation;
  excitation.Set(id.plan, fs);
  id.lines = PlanLines(excitation, id.plan);  // empty for a sweep
  id.samples = excitation.end_k();
  id.excitation_s = static_cast<double>(excitation.end_k() - id.plan.start_k) / fs;
  std::vector<LoopSample> record;
  record.reserve(static_cast<size_t>(id.samples));
  SimulateLoop(setup, id.samples, {}, false, [&](std::span<const LoopSample> block) {
    record.insert(record.end(), block.begin(), block.end());
    if (progress && record.size() % (1u << 20) < block.size())
      progress(static_cast<double>(record.size()) / static_cast<double>(id.samples));
  });
  id.points = EstimatePlan(record, id.plan, fs, welch);
  return id;
}

void CheckLinesBelowNyquist(const IdentifierParams& p, double fs, const ExcitationNames& names) {
  for (double f : p.frequencies_hz) {
    if (!(f < fs / 2.0)) {
      throw InvalidSpec(names.frequencies + ": " + FormatNumber(f) +
                        " Hz is at or above Nyquist (" + FormatNumber(fs / 2.0) + " Hz at " +
                        FormatNumber(fs) + " Hz)" + names.outcome);
    }
  }
}

void CheckExcitation(const LoopSetup& setup, const IdentifierParams& p,
                     const ExcitationNames& names) {
  const double fs = setup.sample_rate_hz;
  CheckLinesBelowNyquist(p, fs, names);
  // A multisine's lines add up (at worst in phase); a stepped sine has one line at a time.
  const auto loop = DiscreteLinearLoop(setup);
  double total = 0.0;
  for (size_t i = 0; i < p.frequencies_hz.size(); ++i) {
    const double f = p.frequencies_hz[i];
    const double w = crone::HzToRadS(f);
    const double amplitude =
        p.amplitude_m * (p.amplitude_scales.empty() ? 1.0 : p.amplitude_scales[i]);
    const double line = std::abs(crone::LinearResponse(setup.controller.controller.controller, w) /
                                 (1.0 + loop(w))) *
                        amplitude;
    total += line;
    const double effort = p.method == "multisine" ? total : line;
    if (effort > setup.actuator.limit) {
      throw InvalidSpec(names.amplitude + " " + FormatNumber(amplitude) + ": at " +
                        FormatNumber(f) + " Hz the controller would need " + FormatNumber(effort) +
                        " of the actuator's " + FormatNumber(setup.actuator.limit) +
                        " (its limit); lower the amplitude or the highest line" + names.outcome);
    }
    const double motion = std::abs(loop(w) / (1.0 + loop(w))) * amplitude;
    const double travel = setup.controller.travel_m;
    if (motion + std::abs(setup.controller.reference.amplitude_m) > travel) {
      throw InvalidSpec(names.amplitude + " " + FormatNumber(amplitude) + ": at " +
                        FormatNumber(f) + " Hz the stage would move " + FormatNumber(motion) +
                        " m, beyond the supervisor's travel of " + FormatNumber(travel) +
                        " m; lower the amplitude" + names.outcome);
    }
  }
  if (p.method != "multisine") return;
  // Every line needs a bin of its own in the period 1 / f_min: two that share one cannot both be
  // measured, and the plan would silently drop one.
  const messages::ExcitationPlan plan = components::MultisinePlan(p, fs, 1);
  if (plan.lines != p.frequencies_hz.size()) {
    const double spacing = fs / static_cast<double>(plan.period_samples);
    throw InvalidSpec("--method multisine: " + std::to_string(p.frequencies_hz.size()) +
                      " lines do not fit a period of 1 / " + FormatNumber(spacing) + " Hz: only " +
                      std::to_string(plan.lines) + " distinct bins " + FormatNumber(spacing) +
                      " Hz apart; use fewer lines or a lower lowest one" + names.outcome);
  }
}

}  // namespace crest::studies

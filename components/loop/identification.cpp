#include "loop/identification.hpp"

#include <fstream>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "crone/df/describing_function.hpp"
#include "crone/sim/harmonics.hpp"

namespace crest::loop {

std::vector<PlanLine> ReadPlan(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InvalidSpec(file.string() + ": cannot be read");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InvalidSpec(file.string() + ": not JSON (" + e.what() + ")");
  }
  std::vector<PlanLine> lines;
  if (!j.contains("lines") || !j["lines"].is_array()) throw InvalidSpec(file.string() + ": lines: missing");
  for (size_t i = 0; i < j["lines"].size(); ++i) {
    const auto& l = j["lines"][i];
    auto get = [&](const char* key) {
      if (!l.contains(key) || !l[key].is_number()) {
        throw InvalidSpec(file.string() + ": lines[" + std::to_string(i) + "]." + key + ": missing or not a number");
      }
      return l[key];
    };
    PlanLine p;
    p.frequency_hz = get("frequency_hz").get<double>();
    p.period_samples = get("period_samples").get<int64_t>();
    p.measure_start_k = get("measure_start_k").get<uint64_t>();
    p.measure_samples = get("measure_samples").get<uint64_t>();
    if (p.period_samples < 2 || p.measure_samples == 0 || p.measure_samples % static_cast<uint64_t>(p.period_samples) != 0) {
      throw InvalidSpec(file.string() + ": lines[" + std::to_string(i) + "]: the measurement must be whole periods");
    }
    lines.push_back(p);
  }
  return lines;
}

std::vector<PlanLine> PlanLines(const Excitation& excitation, const messages::ExcitationPlan& plan) {
  std::vector<PlanLine> lines;
  for (int i = 0; i < excitation.lines(); ++i) {
    lines.push_back({plan.frequency_hz[i], excitation.period_samples(i), excitation.measure_start(i), excitation.measure_samples(i)});
  }
  return lines;
}

std::vector<SteppedSinePoint> EstimateSteppedSine(const std::vector<LoopSample>& record,
                                                  const std::vector<PlanLine>& lines) {
  std::vector<SteppedSinePoint> points;
  if (record.empty()) return points;
  const uint64_t first = record.front().k;
  for (const PlanLine& line : lines) {
    if (line.measure_start_k < first || line.measure_start_k + line.measure_samples > first + record.size()) continue;
    const size_t at = static_cast<size_t>(line.measure_start_k - first);
    std::vector<double> n(line.measure_samples), y(line.measure_samples);
    for (size_t i = 0; i < n.size(); ++i) {
      const LoopSample& s = record[at + i];
      if (s.k != line.measure_start_k + i) throw InvalidSpec("identification: the record has a gap at sample " + std::to_string(s.k));
      n[i] = s.n;
      y[i] = s.y;
    }
    const int cycles = static_cast<int>(line.measure_samples / static_cast<uint64_t>(line.period_samples));
    SteppedSinePoint p;
    p.frequency_hz = line.frequency_hz;
    p.n = crone::SineAmplitude(n, cycles, 1);
    p.y = crone::SineAmplitude(y, cycles, 1);
    p.T = -p.y / p.n;
    p.S = (p.y + p.n) / p.n;
    p.L = p.T / p.S;
    for (int h = 0; h < 3; ++h) {
      const int harmonic = 3 + 2 * h;
      // A harmonic at or above Nyquist has no bin of its own.
      p.y_harmonics[static_cast<size_t>(h)] =
          harmonic * 2 < line.period_samples ? std::abs(crone::SineAmplitude(y, cycles, harmonic)) / std::abs(p.y) : 0.0;
    }
    points.push_back(p);
  }
  return points;
}

std::function<crone::Complex(double)> PredictedLoop(const io::ControllerFile& file) {
  if (!file.basis) throw InvalidSpec("the controller file has no certification basis: no plant to predict the loop with");
  const crone::Zpk nonreset = file.basis->nonreset, plant = file.basis->plant;
  const crone::DiscreteController& c = file.controller;
  const crone::ResetSystem reset = crone::ConvexReset(c.reset_base, c.gamma, c.p);
  return [nonreset, plant, reset](double w) {
    return nonreset.Evaluate(w) * crone::DescribingFunction(reset, w) * plant.Evaluate(w);
  };
}

}  // namespace crest::loop

// Time of the design pipeline for the paper's Table I, in-process (target: under 20 ms for what
// `crest design` computes).
//   build/tools/bench/bench_design
#include <benchmark/benchmark.h>

#include "crone/design/analysis.hpp"
#include "crone/df/describing_function.hpp"
#include "crone/sim/discrete_controller.hpp"
#include "io/design_config.hpp"
#include "io/design_report.hpp"

namespace {

using namespace crest;

const io::DesignConfig& Config() {
  static const io::DesignConfig config =
      io::LoadDesignConfig(CREST_SOURCE_DIR "/deploy/designs/paper_table1.yaml");
  return config;
}

// What `crest design --json` computes: design, discretisation, margins of the design and of its
// linear reference, the report.
void BM_CrestDesignTableI(benchmark::State& state) {
  const io::DesignConfig& c = Config();
  for (auto _ : state) {
    const auto design = crone::DesignCroneReset(c.plant, c.design, c.reset);
    const auto discrete = crone::Discretize(design, c.sample_rate_hz, c.prewarp_hz);
    const auto analysis = crone::AnalyzeSampledDesign(design, c.plant, c.plant, c.sample_rate_hz,
                                                      c.prewarp_hz, c.latency_budget_samples);
    const auto json = io::DesignToJson(c, design, analysis, {});
    benchmark::DoNotOptimize(json.size() + discrete.nonreset.sections.size());
  }
  state.SetLabel("design + discretise + margins (continuous and as run) + report");
}
BENCHMARK(BM_CrestDesignTableI)->Unit(benchmark::kMillisecond);

void BM_DesignOnly(benchmark::State& state) {
  const io::DesignConfig& c = Config();
  for (auto _ : state)
    benchmark::DoNotOptimize(crone::DesignCroneReset(c.plant, c.design, c.reset).c0);
}
BENCHMARK(BM_DesignOnly)->Unit(benchmark::kMicrosecond);

void BM_DescribingFunction(benchmark::State& state) {
  const io::DesignConfig& c = Config();
  const auto design = crone::DesignCroneReset(c.plant, c.design, c.reset);
  double w = 600.0;
  for (auto _ : state) benchmark::DoNotOptimize(crone::DescribingFunction(design.reset, w));
}
BENCHMARK(BM_DescribingFunction)->Unit(benchmark::kMicrosecond);

void BM_ControllerStep(benchmark::State& state) {
  const io::DesignConfig& c = Config();
  crone::DiscreteResetController controller(
      crone::Discretize(crone::DesignCroneReset(c.plant, c.design, c.reset), c.sample_rate_hz));
  double e = 1e-6;
  for (auto _ : state) {
    e = -e;
    benchmark::DoNotOptimize(controller.Step(e));
  }
  state.SetLabel("one 20 kHz sample of the Table I controller");
}
BENCHMARK(BM_ControllerStep)->Unit(benchmark::kNanosecond);

}  // namespace

#pragma once
// The five processes of deploy/local-realtime.yaml with the stage through a driver (tests/plugins,
// CREST_TEST_DRIVER): an encoder and a DAC on one sample clock, as a DAQ card's, and no plant
// emulator; the driver's plant is the emulator's (params/plant_emulator.yaml), so crest simulate
// of local-realtime.yaml is the same loop.
#include <complex>
#include <fstream>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "crone/core/zpk.hpp"
#include "crone/sim/discrete_plant.hpp"
#include "support/runs.hpp"

namespace crest::test {

// The paper's stage as the plant emulator (and the test driver's stage) runs it at fs: held by
// the zero-order hold, sampled, with its 250 us delay (crone::DiscretePlant, the emulator's own
// model).
inline std::function<std::complex<double>(double)> PaperStage(double fs) {
  const crone::DiscretePlant stage(
      crone::Zpk::FromPolynomials({0.5474}, {0.5718, 0.95, 146.3}, 2.5e-4), 1.0 / fs);
  return [stage](double hz) { return stage.FrequencyResponse(2.0 * M_PI * hz); };
}

// Written to dir/stage.yaml (its encoder and DAC files beside it), with more replacements if given.
inline std::string ClockedStage(const std::string& dir,
                                std::vector<std::pair<std::string, std::string>> more = {}) {
  std::ofstream(dir + "/encoder.yaml")
      << "driver:\n  library: " CREST_TEST_DRIVER "\n  name: test_clocked_encoder\n"
      << "  options: { stage: " << kDeploy << "/params/plant_emulator.yaml }\n"
      << "resolution_m: 1.0e-8\noffset_m: 0.0\ndirection: 1\n";
  std::string dac = Text(kDeploy + "/params/realtime/actuator_output.yaml");
  dac.replace(dac.find("device: sim"), 11,
              "driver: { library: " CREST_TEST_DRIVER ", name: test_clocked_dac }");
  std::ofstream(dir + "/dac.yaml") << dac;
  std::vector<std::pair<std::string, std::string>> replace = {
      {"      emulator:   { bus: cyclonedds, components: [plant_emulator] }\n", ""},
      {"      encoder:    { bus: cyclonedds, components: [encoder_acquisition] }",
       "      stage:      { bus: cyclonedds, components: [encoder_acquisition, actuator_output] }"},
      {"      actuator:   { bus: cyclonedds, components: [actuator_output] }\n", ""},
      {"  plant_emulator: params/plant_emulator.yaml\n", ""},
      {"  encoder_acquisition: params/encoder_acquisition.yaml",
       "  encoder_acquisition: " + dir + "/encoder.yaml"},
      {"  actuator_output: params/realtime/actuator_output.yaml",
       "  actuator_output: " + dir + "/dac.yaml"}};
  replace.insert(replace.end(), more.begin(), more.end());
  return Variant("local-realtime.yaml", dir + "/stage.yaml", replace);
}

}  // namespace crest::test

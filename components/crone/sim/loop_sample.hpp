#pragma once
// One sample of a closed loop as the controller sees it: what crest records, compares and
// identifies from.

#include <cstdint>

namespace crest::crone {

// One sample of the loop as the controller sees it (the recorded signals).
struct LoopSample {
  uint64_t k = 0;
  double r = 0.0;  // reference, m
  double y = 0.0;  // measured position, m
  double n = 0.0;  // excitation added at the sensor, m
  double e = 0.0;  // r - (y + n), m
  double u = 0.0;  // controller output, input units
  bool reset = false;
};

}  // namespace crest::crone

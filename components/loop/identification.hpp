#pragma once
// Stepped-sine identification of the loop from its recorded signals, as the paper measures it
// (its identification diagram): the excitation n is added at the sensor, so on each line's
// fundamental
//   T = -Y / N      (from -n to y)
//   S = (Y + N) / N (from n to y + n)
//   L = T / S
// with N and Y the exact DFT bins of n and y over the line's whole measurement periods. For a reset
// loop this is its describing function, and the odd harmonics of y (relative to its fundamental)
// say how far from linear it is.

#include <array>
#include <filesystem>
#include <functional>
#include <vector>

#include "crone/core/types.hpp"
#include "io/controller_file.hpp"
#include "loop/cores.hpp"

namespace crest::loop {

// One line of a stepped-sine plan, as the identifier wrote it (identifier_raw_plan.json).
struct PlanLine {
  double frequency_hz = 0.0;
  int64_t period_samples = 0;
  uint64_t measure_start_k = 0;
  uint64_t measure_samples = 0;  // whole periods
};
// Throws InvalidSpec naming the file and the key.
std::vector<PlanLine> ReadPlan(const std::filesystem::path& file);
// The same lines from the plan itself.
std::vector<PlanLine> PlanLines(const Excitation& excitation, const messages::ExcitationPlan& plan);

struct SteppedSinePoint {
  double frequency_hz = 0.0;
  crone::Complex n, y;                 // fundamentals (sine convention of crone::SineAmplitude)
  crone::Complex S, T, L;
  std::array<double, 3> y_harmonics{};  // |Y_h| / |Y_1| for h = 3, 5, 7
};

// The lines whose whole measurement lies inside the record (samples in order of k, any start);
// lines cut by the end of the run are left out.
std::vector<SteppedSinePoint> EstimateSteppedSine(const std::vector<LoopSample>& record,
                                                  const std::vector<PlanLine>& lines);

// The loop a controller file predicts, continuous, with the plant's delay: L(j w) = Sigma_nr(j w)
// N_r(w) P(j w), N_r the describing function of its reset part. Throws InvalidSpec when the file
// carries no certification basis (no plant to predict with).
std::function<crone::Complex(double omega_rad_s)> PredictedLoop(const io::ControllerFile& file);

}  // namespace crest::loop

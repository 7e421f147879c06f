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
//
// The estimators read a record (crone::LoopSample, in order of k) and the plan that excited it; no
// I/O.

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "crone/core/types.hpp"
#include "crone/identification/excitation.hpp"
#include "crone/sim/loop_sample.hpp"

namespace crest::crone {

// One line of an identification plan, as the identifier wrote it (identifier_raw_plan.json).
// Each line is estimated over whole segments: stepped sine, one period of the line (one cycle per
// segment); multisine, one period of the multisine (k_i cycles of line i per segment).
struct PlanLine {
  double frequency_hz = 0.0;
  int64_t period_samples = 0;  // samples per segment
  uint64_t measure_start_k = 0;
  uint64_t measure_samples = 0;  // whole segments
  int64_t cycles_per_segment = 1;
  // Other lines play at the same time (multisine, sweep): no harmonics of its own.
  bool shared = false;
};
// The same lines from the plan itself.
std::vector<PlanLine> PlanLines(const Excitation& excitation, const messages::ExcitationPlan& plan);

// A drive within 5 % of the actuator's limit (|u| >= 0.95 limit) at sample k of an excitation: more
// than the stage takes, and no measurement of the linear loop. "" when |u| is below that (or limit
// is not positive), else what happened, naming the line ("the drive reached 9.7 (the actuator's
// limit is 10) at sample 4410, during the line at 50 Hz" or "... while settling to the line at 50
// Hz"). The identifier stops its excitation on it while the run goes; crest identify checks the
// record with it too.
inline constexpr double kOverdriveFraction = 0.95;
std::string Overdrive(const std::vector<PlanLine>& lines, uint64_t k, double u, double limit);

// A harmonic relative to the fundamental in dB, the one unit crest gives harmonics in (crest df,
// the frequency_response topic, identification files and reports): -inf for none at all.
inline double HarmonicDb(double ratio) { return 20.0 * std::log10(ratio); }

struct SteppedSinePoint {
  double frequency_hz = 0.0;
  crone::Complex n, y;  // fundamentals (sine convention of crone::SineAmplitude)
  crone::Complex S, T, L;
  std::array<double, 3> y_harmonics{};  // |Y_h| / |Y_1| for h = 3, 5, 7 (stepped sine only: a
                                        // multisine's harmonics land on other lines); files and
                                        // reports give them in dB (HarmonicDb)
  // Coherence of y with n over the measured periods, |sum Y_m N_m*|^2 / (sum |N_m|^2 sum |Y_m|^2)
  // with Y_m, N_m the fundamentals of period m: 1 when every period says the same (steady state,
  // no noise), lower with noise or a transient still dying out. It cannot see a response that is
  // wrong the same way every period (a few encoder counts, a drive below the DAC's step): the
  // figures below can.
  double coherence = 0.0;
  // The controller output's fundamental (what the drive carries), sine convention.
  crone::Complex u;
  // Harmonic distortion at 2f and 3f: the larger of |X_h| / |X_1| for x = y and x = u (stepped
  // sine only; 0 where the harmonic has no bin below Nyquist).
  std::array<double, 2> distortion{};
  // Signal-to-noise ratio in dB: the smaller over y and u of |X_1|^2 over the mean power of the
  // DFT bins of the window that nothing excites (up to 8 on each side of the fundamental, not its
  // harmonics). Noise, and a transient still dying out, land there. NaN where there is no such
  // bin (one measured period, or a multisine or sweep, whose other lines fill them); +inf where
  // they are exactly zero.
  double snr_db = std::nan("");
};

// The lines whose whole measurement lies inside the record (samples in order of k, any start);
// lines cut by the end of the run are left out.
std::vector<SteppedSinePoint> EstimateSteppedSine(const std::vector<LoopSample>& record,
                                                  const std::vector<PlanLine>& lines);

// A swept sine, estimated the way the paper's analyser does: H1 = S_yn / S_nn from Welch-averaged
// auto and cross spectra of n and y over the measured sweeps (Hann window, half-overlapping
// segments of segment_samples), T = -H1, S = S_(y+n)n / S_nn, L = T/S, coherence |S_yn|^2 / (S_nn
// S_yy), at the FFT bin nearest each of the plan's frequencies (reported at that bin's frequency).
std::vector<SteppedSinePoint> EstimateSweep(const std::vector<LoopSample>& record,
                                            const messages::ExcitationPlan& plan,
                                            double sample_rate_hz, size_t segment_samples);
// The plant as the stage saw it, one value per line that EstimateSteppedSine estimates from the
// same record and lines (in the same order): P = Y / U on the line's window, Y the fundamental of
// the position measured at tick k (the record's y: the encoder's count of tick k) and U that of the
// drive the stage applied over tick k (applied[k], the stage record's command: the held one at a
// miss, the safe value once latched). Whatever the controller is (a resetting one too) this is the
// plant with its hold and its own delay; the latency budget, between the controller and the stage,
// is not in it. NaN for a line whose window the stage record does not cover or whose drive is zero.
std::vector<Complex> EstimatePlantFromStage(const std::vector<LoopSample>& record,
                                            const std::vector<double>& applied,
                                            const std::vector<PlanLine>& lines);

// Every point of a plan from its record by exact DFT on whole segments: a stepped sine's periods,
// a multisine's periods, or whole sweeps (back-to-back sweeps are periodic: bins k / T_sweep, no
// leakage). With welch, a sweep is estimated by EstimateSweep instead (segments of 4 periods of
// the lowest frequency, at most a quarter of the measurement), as a spectrum analyser would.
std::vector<SteppedSinePoint> EstimatePlan(const std::vector<LoopSample>& record,
                                           const messages::ExcitationPlan& plan,
                                           double sample_rate_hz, bool welch = false);

// Whether a line can be trusted as a measurement of the plant (crest identify's plant.csv): the
// thresholds a line must meet, each a documented default. Counts: the fundamental's amplitude
// against one step of the quantiser, the encoder's for y and the DAC's for the drive u (a
// response a few counts wide, or a drive below one DAC step, is wrong the same way every period,
// so coherence stays 1); 3 counts keep the plant within 0.5 dB and 3 deg on crest's
// emulator (README, "Identifying the loop").
struct LineQualityLimits {
  double min_counts = 3.0;           // |Y| / encoder step and |U| / DAC step, each at least
  double max_distortion_db = -20.0;  // at 2f and at 3f, of y and of u
  double min_snr_db = 26.0;          // SteppedSinePoint::snr_db (a NaN one is not judged)
  double min_coherence = 0.99;
};
struct LineQuality {
  double y_counts = 0.0;                  // |Y| / encoder step
  double u_steps = INFINITY;              // |U| / DAC step; +inf without quantisation (a step of 0)
  std::array<double, 2> distortion_db{};  // at 2f, 3f (HarmonicDb)
  double snr_db = std::nan("");
  double coherence = 0.0;
  std::string reason;  // every threshold missed, "; "-separated; empty when the line is good
  bool good() const { return reason.empty(); }
};
// encoder_step_m: what one count of the position the controller sees is (> 0); dac_step: the
// drive's quantisation step in its units (0: none).
LineQuality AssessLine(const SteppedSinePoint& point, double encoder_step_m, double dac_step,
                       const LineQualityLimits& limits = {});

// f_min .. f_max with `points` frequencies evenly spaced in log f. Throws InvalidSpec naming the
// option for f_min <= 0, f_max <= f_min, or points < 2.
std::vector<double> LogGrid(double f_min_hz, double f_max_hz, int points);

// Crossover (where |L| crosses 1, interpolated in log f), phase margin there and modulus margin
// (min |1 + L| = 1 / max |S|) of measured points in order of frequency. No crossover: nullopt.
struct LoopMargins {
  std::optional<double> crossover_hz, phase_margin_deg;
  double modulus_margin = 0.0;
};
LoopMargins MarginsFromPoints(const std::vector<SteppedSinePoint>& points);

}  // namespace crest::crone

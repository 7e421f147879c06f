#include "crone/identification/estimators.hpp"

#include <cmath>
#include <functional>
#include <initializer_list>
#include <memory>
#include <span>
#include <unsupported/Eigen/FFT>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "crone/sim/harmonics.hpp"

namespace crest::crone {
namespace {

// SteppedSinePoint::snr_db of signals whose fundamentals are x1, over a window of `cycles` periods
// of the line (bin `cycles`) and `samples` samples.
double SignalToNoiseDb(std::initializer_list<std::reference_wrapper<const std::vector<double>>> xs,
                       std::initializer_list<Complex> x1s, int cycles, uint64_t samples) {
  constexpr int kSide = 8;
  std::vector<int> bins;
  for (int b = std::max(1, cycles - kSide); b <= cycles + kSide; ++b)
    if (b % cycles != 0 && 2 * static_cast<uint64_t>(b) < samples) bins.push_back(b);
  if (bins.empty()) return std::nan("");
  double snr = INFINITY;
  auto x1 = x1s.begin();
  for (const auto& x : xs) {
    double noise = 0.0;
    for (const int b : bins) noise += std::norm(crone::SineAmplitude(x.get(), 1, b));
    noise /= static_cast<double>(bins.size());
    const double signal = std::norm(*x1++);
    snr = std::min(snr, noise > 0.0 ? 10.0 * std::log10(signal / noise) : INFINITY);
  }
  return snr;
}

}  // namespace

std::vector<PlanLine> PlanLines(const Excitation& excitation,
                                const messages::ExcitationPlan& plan) {
  std::vector<PlanLine> lines;
  if (excitation.sweep()) {
    // Back-to-back identical sweeps are a periodic excitation of period T_sweep: after the
    // discarded ones the response is periodic too, and the exact DFT over whole sweeps at the bins
    // k / T_sweep has no leakage. Each requested frequency goes to its nearest bin.
    const auto period = static_cast<int64_t>(excitation.sweep_samples());
    const double fs = static_cast<double>(period) / plan.sweep_duration_s;
    for (uint32_t i = 0; i < plan.lines; ++i) {
      const int64_t bin = std::max<int64_t>(
          1, std::llround(plan.frequency_hz[i] * static_cast<double>(period) / fs));
      if (!lines.empty() && lines.back().cycles_per_segment == bin) continue;
      lines.push_back({static_cast<double>(bin) * fs / static_cast<double>(period), period,
                       excitation.sweep_measure_start(),
                       static_cast<uint64_t>(plan.periods - plan.discard_periods) *
                           static_cast<uint64_t>(period),
                       bin, true});
    }
    return lines;
  }
  for (int i = 0; i < excitation.lines(); ++i) {
    lines.push_back({plan.frequency_hz[i], excitation.period_samples(i),
                     excitation.measure_start(i), excitation.measure_samples(i),
                     excitation.cycles_per_segment(i), excitation.multisine()});
  }
  return lines;
}

std::vector<SteppedSinePoint> EstimateSteppedSine(const std::vector<LoopSample>& record,
                                                  const std::vector<PlanLine>& lines) {
  std::vector<SteppedSinePoint> points;
  if (record.empty()) return points;
  const uint64_t first = record.front().k;
  std::vector<double> n, y, u;
  uint64_t window_start = 0,
           window_samples = 0;  // what n and y hold: lines of a multisine share it
  for (const PlanLine& line : lines) {
    if (line.measure_start_k < first ||
        line.measure_start_k + line.measure_samples > first + record.size())
      continue;
    const size_t at = static_cast<size_t>(line.measure_start_k - first);
    const bool same_window = window_samples == line.measure_samples &&
                             window_start == line.measure_start_k && !n.empty();
    window_start = line.measure_start_k;
    window_samples = line.measure_samples;
    if (!same_window)
      n.resize(line.measure_samples), y.resize(line.measure_samples),
          u.resize(line.measure_samples);
    for (size_t i = 0; i < n.size() && !same_window; ++i) {
      const LoopSample& s = record[at + i];
      if (s.k != line.measure_start_k + i)
        throw InvalidSpec("identification: the record has a gap at sample " + std::to_string(s.k));
      n[i] = s.n;
      y[i] = s.y;
      u[i] = s.u;
    }
    const int segments =
        static_cast<int>(line.measure_samples / static_cast<uint64_t>(line.period_samples));
    const int per_segment = static_cast<int>(line.cycles_per_segment);
    SteppedSinePoint p;
    p.frequency_hz = line.frequency_hz;
    p.n = crone::SineAmplitude(n, segments * per_segment, 1);
    p.y = crone::SineAmplitude(y, segments * per_segment, 1);
    p.u = crone::SineAmplitude(u, segments * per_segment, 1);
    p.T = -p.y / p.n;
    p.S = (p.y + p.n) / p.n;
    p.L = p.T / p.S;
    // Coherence from the fundamentals of each measured segment.
    const size_t segment = static_cast<size_t>(line.period_samples);
    Complex cross(0.0);
    double nn = 0.0, yy = 0.0;
    for (int m = 0; m < segments; ++m) {
      const Complex nm = crone::SineAmplitude(
          std::span<const double>(n).subspan(static_cast<size_t>(m) * segment, segment),
          per_segment, 1);
      const Complex ym = crone::SineAmplitude(
          std::span<const double>(y).subspan(static_cast<size_t>(m) * segment, segment),
          per_segment, 1);
      cross += ym * std::conj(nm);
      nn += std::norm(nm);
      yy += std::norm(ym);
    }
    p.coherence = nn > 0.0 && yy > 0.0 ? std::norm(cross) / (nn * yy) : 0.0;
    for (int h = 0; h < 3 && !line.shared; ++h) {
      const int harmonic = 3 + 2 * h;
      // A harmonic at or above Nyquist has no bin of its own.
      p.y_harmonics[static_cast<size_t>(h)] =
          harmonic * per_segment * 2 < line.period_samples
              ? std::abs(crone::SineAmplitude(y, segments * per_segment, harmonic)) / std::abs(p.y)
              : 0.0;
    }
    if (!line.shared) {
      const int cycles = segments * per_segment;
      for (int h = 2; h <= 3; ++h) {
        if (h * cycles * 2 >= static_cast<int>(line.measure_samples)) continue;
        for (const auto& [x, x1] : {std::pair{&y, p.y}, std::pair{&u, p.u}}) {
          const double ratio = std::abs(crone::SineAmplitude(*x, cycles, h)) / std::abs(x1);
          if (std::isfinite(ratio))
            p.distortion[static_cast<size_t>(h - 2)] =
                std::max(p.distortion[static_cast<size_t>(h - 2)], ratio);
        }
      }
      p.snr_db = SignalToNoiseDb({y, u}, {p.y, p.u}, cycles, line.measure_samples);
    }
    points.push_back(p);
  }
  return points;
}

std::vector<SteppedSinePoint> EstimateSweep(const std::vector<LoopSample>& record,
                                            const messages::ExcitationPlan& plan,
                                            double sample_rate_hz, size_t segment_samples) {
  const Excitation excitation(plan, sample_rate_hz);
  const uint64_t begin = excitation.sweep_measure_start(), end = excitation.end_k();
  std::vector<SteppedSinePoint> points;
  if (record.empty() || begin < record.front().k || end > record.front().k + record.size())
    return points;
  const size_t at = static_cast<size_t>(begin - record.front().k),
               length = static_cast<size_t>(end - begin);
  const size_t ns = std::min(segment_samples, length);
  if (ns < 16)
    throw InvalidSpec("sweep estimation: a segment of " + std::to_string(ns) +
                      " samples is too short");
  std::vector<double> window(ns);
  for (size_t i = 0; i < ns; ++i)
    window[i] =
        0.5 - 0.5 * std::cos(2.0 * crone::kPi * static_cast<double>(i) / static_cast<double>(ns));
  const size_t bins = ns / 2 + 1;
  std::vector<double> snn(bins, 0.0), syy(bins, 0.0);
  std::vector<Complex> syn(bins, Complex(0.0)), ssn(bins, Complex(0.0));
  Eigen::FFT<double> fft;
  std::vector<double> xn(ns), xy(ns), xs(ns);
  std::vector<Complex> fn, fy, fsum;
  for (size_t start = 0; start + ns <= length; start += ns / 2) {
    for (size_t i = 0; i < ns; ++i) {
      const LoopSample& s = record[at + start + i];
      if (s.k != begin + start + i)
        throw InvalidSpec("identification: the record has a gap at sample " + std::to_string(s.k));
      xn[i] = s.n * window[i];
      xy[i] = s.y * window[i];
      xs[i] = (s.y + s.n) * window[i];
    }
    fft.fwd(fn, xn);
    fft.fwd(fy, xy);
    fft.fwd(fsum, xs);
    for (size_t b = 0; b < bins; ++b) {
      snn[b] += std::norm(fn[b]);
      syy[b] += std::norm(fy[b]);
      syn[b] += fy[b] * std::conj(fn[b]);
      ssn[b] += fsum[b] * std::conj(fn[b]);
    }
  }
  for (uint32_t i = 0; i < plan.lines; ++i) {
    const size_t b = static_cast<size_t>(
        std::llround(plan.frequency_hz[i] * static_cast<double>(ns) / sample_rate_hz));
    if (b == 0 || b >= bins || !(snn[b] > 0.0)) continue;
    SteppedSinePoint p;
    p.frequency_hz = static_cast<double>(b) * sample_rate_hz / static_cast<double>(ns);
    const Complex h = syn[b] / snn[b];
    p.T = -h;
    // S from y + n itself: where the loop rejects well, 1 + H would be the difference of two
    // nearly equal numbers and keep only their leakage error.
    p.S = ssn[b] / snn[b];
    p.L = p.T / p.S;
    p.n = Complex(std::sqrt(snn[b]), 0.0);
    p.y = h * p.n;
    p.coherence = syy[b] > 0.0 ? std::norm(syn[b]) / (snn[b] * syy[b]) : 0.0;
    points.push_back(p);
  }
  return points;
}

std::vector<SteppedSinePoint> EstimatePlan(const std::vector<LoopSample>& record,
                                           const messages::ExcitationPlan& plan,
                                           double sample_rate_hz, bool welch) {
  const Excitation excitation(plan, sample_rate_hz);
  if (!excitation.sweep() || !welch)
    return EstimateSteppedSine(record, PlanLines(excitation, plan));
  const size_t measured =
      static_cast<size_t>(excitation.end_k() - excitation.sweep_measure_start());
  const size_t four_periods =
      static_cast<size_t>(std::llround(4.0 * sample_rate_hz / plan.sweep_start_hz));
  return EstimateSweep(record, plan, sample_rate_hz,
                       std::min(four_periods, std::max<size_t>(16, measured / 4)));
}

std::vector<double> LogGrid(double f_min_hz, double f_max_hz, int points) {
  if (!(f_min_hz > 0.0) || !std::isfinite(f_min_hz))
    throw InvalidSpec("--f-min-hz " + FormatNumber(f_min_hz) + ": must be positive");
  if (!(f_max_hz > f_min_hz) || !std::isfinite(f_max_hz)) {
    throw InvalidSpec("--f-max-hz " + FormatNumber(f_max_hz) + ": must be above --f-min-hz " +
                      FormatNumber(f_min_hz));
  }
  if (points < 2) throw InvalidSpec("--points " + std::to_string(points) + ": at least 2");
  std::vector<double> f(static_cast<size_t>(points));
  for (int i = 0; i < points; ++i)
    f[static_cast<size_t>(i)] = f_min_hz * std::pow(f_max_hz / f_min_hz, i / (points - 1.0));
  return f;
}

std::vector<Complex> EstimatePlantFromStage(const std::vector<LoopSample>& record,
                                            const std::vector<double>& applied,
                                            const std::vector<PlanLine>& lines) {
  std::vector<Complex> plant;
  if (record.empty()) return plant;
  const uint64_t first = record.front().k;
  for (const PlanLine& line : lines) {
    // The lines EstimateSteppedSine keeps.
    if (line.measure_start_k < first ||
        line.measure_start_k + line.measure_samples > first + record.size())
      continue;
    if (line.measure_start_k + line.measure_samples > applied.size()) {
      plant.push_back(Complex(std::nan(""), std::nan("")));
      continue;
    }
    const size_t at = static_cast<size_t>(line.measure_start_k - first);
    std::vector<double> y(line.measure_samples);
    for (size_t i = 0; i < y.size(); ++i) y[i] = record[at + i].y;
    const std::span<const double> u(applied.data() + line.measure_start_k, line.measure_samples);
    const int cycles =
        static_cast<int>(line.measure_samples / static_cast<uint64_t>(line.period_samples)) *
        static_cast<int>(line.cycles_per_segment);
    const Complex u1 = crone::SineAmplitude(u, cycles, 1);
    plant.push_back(std::abs(u1) > 0.0 ? crone::SineAmplitude(y, cycles, 1) / u1
                                       : Complex(std::nan(""), std::nan("")));
  }
  return plant;
}

LineQuality AssessLine(const SteppedSinePoint& point, double encoder_step_m, double dac_step,
                       const LineQualityLimits& limits) {
  LineQuality q;
  q.y_counts = std::abs(point.y) / encoder_step_m;
  if (dac_step > 0.0) q.u_steps = std::abs(point.u) / dac_step;
  for (size_t h = 0; h < 2; ++h) q.distortion_db[h] = HarmonicDb(point.distortion[h]);
  q.snr_db = point.snr_db;
  q.coherence = point.coherence;
  std::vector<std::string> missed;
  auto fixed = [](double v, int digits) { return FormatFixed(v, digits); };
  if (!(q.y_counts >= limits.min_counts))
    missed.push_back("y spans " + fixed(q.y_counts, 2) + " encoder counts (at least " +
                     FormatNumber(limits.min_counts) + ")");
  if (!(q.u_steps >= limits.min_counts))
    missed.push_back("the drive spans " + fixed(q.u_steps, 2) + " DAC steps (at least " +
                     FormatNumber(limits.min_counts) + ")");
  for (size_t h = 0; h < 2; ++h) {
    if (q.distortion_db[h] > limits.max_distortion_db)
      missed.push_back("distortion at " + std::to_string(h + 2) + "f " +
                       fixed(q.distortion_db[h], 1) + " dB (at most " +
                       FormatNumber(limits.max_distortion_db) + ")");
  }
  if (q.snr_db < limits.min_snr_db)
    missed.push_back("signal-to-noise " + fixed(q.snr_db, 1) + " dB (at least " +
                     FormatNumber(limits.min_snr_db) + ")");
  if (!(q.coherence >= limits.min_coherence))
    missed.push_back("coherence " + FormatNumber(q.coherence) + " (at least " +
                     FormatNumber(limits.min_coherence) + ")");
  for (const std::string& m : missed) q.reason += (q.reason.empty() ? "" : "; ") + m;
  return q;
}

LoopMargins MarginsFromPoints(const std::vector<SteppedSinePoint>& points) {
  LoopMargins m;
  double max_s = 0.0;
  for (const auto& p : points) max_s = std::max(max_s, std::abs(p.S));
  m.modulus_margin = max_s > 0.0 ? 1.0 / max_s : 0.0;
  for (size_t i = 1; i < points.size(); ++i) {
    const double a = std::abs(points[i - 1].L), b = std::abs(points[i].L);
    if (!(a >= 1.0 && b < 1.0)) continue;
    // Linear in log |L| against log f between the two points; the phase likewise.
    const double s = std::log(a) / (std::log(a) - std::log(b));
    const double f0 = points[i - 1].frequency_hz, f1 = points[i].frequency_hz;
    m.crossover_hz = f0 * std::pow(f1 / f0, s);
    double phase0 = std::arg(points[i - 1].L), phase1 = std::arg(points[i].L);
    if (phase1 - phase0 > crone::kPi) phase1 -= 2.0 * crone::kPi;
    if (phase0 - phase1 > crone::kPi) phase1 += 2.0 * crone::kPi;
    double phase = phase0 + s * (phase1 - phase0);
    while (phase > 0.0) phase -= 2.0 * crone::kPi;
    while (phase <= -2.0 * crone::kPi) phase += 2.0 * crone::kPi;
    m.phase_margin_deg = crone::RadToDeg(phase) + 180.0;
    break;
  }
  return m;
}

std::string Overdrive(const std::vector<PlanLine>& lines, uint64_t k, double u, double limit) {
  if (!(limit > 0.0) || std::abs(u) < kOverdriveFraction * limit) return {};
  std::string where;
  for (const PlanLine& line : lines) {
    if (k >= line.measure_start_k && k < line.measure_start_k + line.measure_samples) {
      where = ", during the line at " + FormatNumber(line.frequency_hz) + " Hz";
      break;
    }
    if (k < line.measure_start_k && where.empty())  // the first line still to come
      where = ", while settling to the line at " + FormatNumber(line.frequency_hz) + " Hz";
  }
  return "the drive reached " + FormatNumber(u) + " (the actuator's limit is " +
         FormatNumber(limit) + ") at sample " + std::to_string(k) + where;
}

}  // namespace crest::crone
